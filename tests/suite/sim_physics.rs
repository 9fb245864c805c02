//! Physics of the simulator: what a free-floating vehicle must conserve,
//! and the energy bookkeeping of the motors. Invariants are measured with
//! the independent direct-kinematics code of tests/support.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::effects::Effect;
use spacearm::model::Workspace;
use spacearm::ode::{Tolerances, integrate};
use spacearm::params::Params;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate_run};
use support::lagrange::Direct;
use support::repo;

fn config(experiment: &str, effects: Vec<Effect>) -> SimConfig {
    SimConfig {
        spread: vec![],
        experiment: experiment.into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects,
        extras: Vec::new(),
        seed: 11,
        noise_free: true,
        tol: Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        },
    }
}

/// Momentum conservation: with no effect and no thruster, linear momentum
/// and angular momentum about the system CM stay constant through the whole
/// maneuver, although the joints swing by ~3 rad and the base turns.
#[test]
fn free_floating_run_conserves_momentum() {
    let cfg = config("2dof", vec![]);
    let run = simulate_run(&cfg, 0).unwrap();
    let direct = Direct::from_params(&cfg.params);
    let d = 5;
    let (p0, l0, _) = direct.invariants(&run.samples[0].y[..d], &run.samples[0].y[d..2 * d]);
    let mut moved = 0.0f64;
    for s in &run.samples {
        let (p, l, _) = direct.invariants(&s.y[..d], &s.y[d..2 * d]);
        let dp = ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2)).sqrt();
        assert!(dp < 1e-9, "linear momentum changed by {dp:e} kg m/s");
        assert!((l - l0).abs() < 1e-8 * (1.0 + l0.abs()), "angular momentum {l0} → {l}");
        moved = moved.max((s.y[3] - run.samples[0].y[3]).abs());
    }
    assert!(moved > 2.0, "joint 1 moved only {moved} rad");
}

/// Integrate the plant with the work of the motors and of friction as extra
/// states: T(t) − T(0) = W_motor − W_friction.
fn energy_balance(effects: Vec<Effect>) -> (f64, f64, f64, f64) {
    let cfg = config("2dof", effects.clone());
    let m = cfg.scenario.maneuver("2dof").unwrap().clone();
    let plant = spacearm::sim::build_plant(&cfg, &m, &[]).unwrap();
    let direct = Direct::from_params(&cfg.params);
    let d = 5;
    let mut y = vec![0.0; 2 * d + 2];
    y[2] = 0.3;
    y[3] = m.q_start[0];
    y[4] = m.q_start[1];
    y[d + 2] = 0.01;
    let q_end = m.q_end.clone();
    let t0 = direct.invariants(&y[..d], &y[d..2 * d]).2;
    let mut ws = Workspace::new();
    integrate(
        |_, y, dy| {
            plant.rhs(&mut ws, &y[..2 * d], &q_end, &mut dy[..2 * d]);
            let s = plant.evaluate(&mut ws, &y[..2 * d], &q_end);
            dy[2 * d] = (0..2).map(|j| s.motor_torque[j] * y[d + 3 + j]).sum();
            dy[2 * d + 1] = (0..2).map(|j| (s.motor_torque[j] - s.torque[j]) * y[d + 3 + j]).sum();
        },
        0.0,
        &mut y,
        0.35, // mid-maneuver, while the arm is fast
        &Tolerances {
            rtol: 1e-11,
            atol: 1e-13,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    let t1 = direct.invariants(&y[..d], &y[d..2 * d]).2;
    (t0, t1, y[2 * d], y[2 * d + 1])
}

/// Energy: without friction the kinetic energy gained equals the work the
/// motors did, Σ∫τ q̇ dt (checked mid-maneuver, when both are large).
#[test]
fn kinetic_energy_equals_motor_work() {
    let (t0, t1, w, wf) = energy_balance(vec![]);
    assert!(wf.abs() < 1e-14, "no friction, no dissipation");
    assert!(
        ((t1 - t0) - w).abs() < 1e-8 * w.abs().max(1.0),
        "ΔT = {} J, motor work {w} J",
        t1 - t0
    );
    assert!(w.abs() > 0.1, "the motors did work: {w} J");
}

/// Energy with viscous friction: friction dissipates (W_f ≥ 0) and the
/// balance ΔT = W_motor − W_friction still holds.
#[test]
fn friction_dissipates_and_balance_holds() {
    let (t0, t1, w, wf) = energy_balance(vec![
        Effect::JointViscous { joint: 1, b: 0.1 },
        Effect::JointViscous { joint: 2, b: 0.05 },
    ]);
    assert!(wf > 0.01, "friction dissipated {wf} J");
    assert!(((t1 - t0) - (w - wf)).abs() < 1e-8 * w.abs().max(1.0));
}

/// An external force breaks momentum conservation as it should: puck drag
/// changes the linear momentum, thruster 3 accelerates the CM at F/M along
/// its direction.
#[test]
fn external_forces_change_momentum() {
    let cfg = config("2dof", vec![Effect::PuckDrag { c: 1.0 }]);
    let run = simulate_run(&cfg, 0).unwrap();
    let d = 5;
    let v0 = (run.samples[0].y[d], run.samples[0].y[d + 1]);
    let v1 = (run.samples.last().unwrap().y[d], run.samples.last().unwrap().y[d + 1]);
    assert!(((v1.0 - v0.0).powi(2) + (v1.1 - v0.1).powi(2)).sqrt() > 1e-4);

    let cfg = config("thruster", vec![]);
    let run = simulate_run(&cfg, 0).unwrap();
    let t3 = *run.plant.model.thruster(3).unwrap();
    let m = run.plant.model.total_mass();
    for s in &run.samples {
        assert!((s.cm_acc0 - t3.direction * (t3.force / m)).norm() < 1e-12);
    }
}

/// Determinism: the same configuration gives bit-identical recordings.
#[test]
fn simulation_is_deterministic() {
    let mut cfg = config("1dof", vec![Effect::JointCoulomb { joint: 1, f: 0.2 }]);
    cfg.noise_free = false;
    let a = simulate_run(&cfg, 3).unwrap();
    let b = simulate_run(&cfg, 3).unwrap();
    // Compare bit patterns: NaN (dropouts) never equals itself.
    let bits = |r: &spacearm::recording::Recording| -> Vec<u64> {
        let mut v: Vec<u64> = Vec::new();
        for ch in [
            &r.t,
            &r.base_x,
            &r.base_y,
            &r.theta,
            &r.gyro_rate,
            &r.accel_x,
            &r.accel_y,
            &r.thrust,
        ] {
            v.extend(ch.iter().map(|x| x.to_bits()));
        }
        for j in 0..r.n_joints() {
            for ch in [&r.q[j], &r.q_rate_reported[j], &r.current[j]] {
                v.extend(ch.iter().map(|x| x.to_bits()));
            }
        }
        v
    };
    assert!(
        bits(&a.recording) == bits(&b.recording),
        "two runs with the same seed differ"
    );
    cfg.seed += 1;
    let c = simulate_run(&cfg, 3).unwrap();
    assert_ne!(a.recording.t, c.recording.t);
}
