//! Physics outside the vocabulary ("extras"): each is exact physics in the
//! plant, changes the channels its physics says and no others, and the
//! external ones change the momenta by exactly their impulse. Forces and
//! momenta are measured with the independent direct-kinematics code of
//! tests/support, not with the model that produced the runs.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::effects::Effect;
use spacearm::model::Workspace;
use spacearm::ode::{Tolerances, integrate};
use spacearm::params::Params;
use spacearm::recording::Recording;
use spacearm::sim::extras::Extra;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, SimRun, simulate_run};
use support::dual::{Dual, Scalar};
use support::lagrange::Direct;
use support::repo;

fn config(experiment: &str, effects: Vec<Effect>, extras: Vec<Extra>) -> SimConfig {
    SimConfig {
        spread: vec![],
        experiment: experiment.into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects,
        extras,
        seed: 21,
        noise_free: true,
        tol: Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        },
    }
}

fn sim(experiment: &str, extras: Vec<Extra>) -> SimRun {
    simulate_run(&config(experiment, vec![], extras), 0).unwrap()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Largest change per group of channels.
struct Diff {
    q: f64,
    base: f64,
    gyro: f64,
    accel: f64,
    current: f64,
}

fn diff(a: &Recording, b: &Recording) -> Diff {
    let joints = |f: &dyn Fn(usize) -> f64| (0..a.n_joints()).map(f).fold(0.0, f64::max);
    Diff {
        q: joints(&|j| max_diff(&a.q[j], &b.q[j])),
        base: max_diff(&a.base_x, &b.base_x).max(max_diff(&a.base_y, &b.base_y)),
        gyro: max_diff(&a.gyro_rate, &b.gyro_rate),
        accel: max_diff(&a.accel_x, &b.accel_x).max(max_diff(&a.accel_y, &b.accel_y)),
        current: joints(&|j| max_diff(&a.current[j], &b.current[j])),
    }
}

const AT: [f64; 2] = [-0.121, 0.0];

fn tether() -> Extra {
    Extra::Tether {
        anchor: [0.05, -0.1],
        at: AT,
        k: 2.0,
        rest_length: 0.05,
    }
}

/// A base point p (link 0 coordinates) in the Table frame, from the
/// independent kinematics: r_p = r_0 + R(θ)(p − c_0), r_0 the base CM.
fn base_point<S: Scalar>(direct: &Direct, u: &[S], at: [f64; 2]) -> [S; 2] {
    let (cms, angles) = direct.kinematics(u);
    let a = [at[0] - direct.cm[0][0], at[1] - direct.cm[0][1]];
    let (c, s) = (angles[0].cos(), angles[0].sin());
    [
        cms[0][0] + c.scale(a[0]) - s.scale(a[1]),
        cms[0][1] + s.scale(a[0]) + c.scale(a[1]),
    ]
}

/// The tether's force (Table frame) at a base point.
fn tether_force(p: [f64; 2], anchor: [f64; 2], k: f64, rest: f64) -> [f64; 2] {
    let d = [p[0] - anchor[0], p[1] - anchor[1]];
    let len = d[0].hypot(d[1]);
    let s = -k * (len - rest) / len;
    [s * d[0], s * d[1]]
}

/// Momentum theorems with an external force: over a maneuver with the
/// tether on, P(t) − P(0) = ∫F dt and L_cm(t) − L_cm(0) = ∫(r_p − r_cm) × F dt,
/// with F, P and L all from the independent kinematics.
#[test]
fn tether_changes_the_momenta_by_its_impulse() {
    let Extra::Tether {
        anchor, k, rest_length, ..
    } = tether()
    else {
        unreachable!()
    };
    let cfg = config("2dof", vec![], vec![tether()]);
    let m = cfg.scenario.maneuver("2dof").unwrap().clone();
    let plant = spacearm::sim::build_plant(&cfg, &m, &[]).unwrap();
    let direct = Direct::from_params(&cfg.params);
    let d = 5;
    let mut y = vec![0.0; 2 * d + 3];
    y[0] = 0.25;
    y[1] = 0.1;
    y[2] = 0.4;
    y[3] = m.q_start[0];
    y[4] = m.q_start[1];
    y[d] = 0.002;
    let (p0, l0, _) = direct.invariants(&y[..d], &y[d..2 * d]);
    let mut ws = Workspace::new();
    integrate(
        |_, y, dy| {
            plant.rhs(&mut ws, &y[..2 * d], &m.q_end, &mut dy[..2 * d]);
            let p = base_point(&direct, &y[..d], AT);
            let f = tether_force(p, anchor, k, rest_length);
            let r = [p[0] - y[0], p[1] - y[1]];
            dy[2 * d] = f[0];
            dy[2 * d + 1] = f[1];
            dy[2 * d + 2] = r[0] * f[1] - r[1] * f[0];
        },
        0.0,
        &mut y,
        1.5,
        &Tolerances {
            rtol: 1e-11,
            atol: 1e-13,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    let (p1, l1, _) = direct.invariants(&y[..d], &y[d..2 * d]);
    let impulse = [y[2 * d], y[2 * d + 1]];
    assert!(impulse[0].hypot(impulse[1]) > 0.1, "the tether pulled: {impulse:?} N s");
    for c in 0..2 {
        assert!(
            ((p1[c] - p0[c]) - impulse[c]).abs() < 1e-9,
            "ΔP[{c}] = {} kg m/s, ∫F = {} N s",
            p1[c] - p0[c],
            impulse[c]
        );
    }
    assert!(
        y[2 * d + 2].abs() > 1e-3,
        "the tether's moment about the CM: {}",
        y[2 * d + 2]
    );
    assert!(
        ((l1 - l0) - y[2 * d + 2]).abs() < 1e-9,
        "ΔL = {}, ∫τ = {}",
        l1 - l0,
        y[2 * d + 2]
    );
    assert!((y[3] - m.q_start[0]).abs() > 1.0, "the arm swung");
}

/// Virtual work: the generalized force of a point force is Q_m = F·∂r_p/∂u_m
/// (checked against exact derivatives of the independent kinematics). With
/// the CM as translational coordinate a base point moves when a joint turns,
/// so Q_q ≠ 0: that is why `acts_on` of a base force lists the joints.
#[test]
fn tether_generalized_force_is_its_virtual_work() {
    let cfg = config("2dof", vec![], vec![tether()]);
    let m = cfg.scenario.maneuver("2dof").unwrap().clone();
    let plant = spacearm::sim::build_plant(&cfg, &m, &[]).unwrap();
    let direct = Direct::from_params(&cfg.params);
    let u = [0.3, -0.2, 0.7, 1.1, -0.6];
    let ud = [0.0; 5];
    let mut ws = Workspace::new();
    let mut y = [0.0; 10];
    y[..5].copy_from_slice(&u);
    y[5..].copy_from_slice(&ud);
    ws.update(&plant.model, &u[3..], &ud[2..]);
    let mut g = plant.model.zero_force();
    plant.extras[0].add(&plant.model, &ws, &y, &mut g);
    let (f_table, _) = plant.extras[0].force_table(&plant.model, &ws, &y).unwrap();
    let p = base_point(&direct, &u, AT);
    let f = tether_force(p, [0.05, -0.1], 2.0, 0.05);
    assert!((f_table.x - f[0]).abs() < 1e-12 && (f_table.y - f[1]).abs() < 1e-12);
    let (c, s) = (u[2].cos(), u[2].sin());
    for mi in 2..5 {
        let x: Vec<Dual<f64>> = (0..5)
            .map(|j| Dual::new(u[j], if j == mi { 1.0 } else { 0.0 }))
            .collect();
        let dp = base_point(&direct, &x, AT);
        let work = f[0] * dp[0].eps + f[1] * dp[1].eps;
        assert!(
            (g.v[mi] - work).abs() < 1e-12,
            "Q[{mi}] = {}, F·∂r/∂u = {work}",
            g.v[mi]
        );
    }
    // Q_x, Q_y: the force along link 0's axes.
    let fx0 = c * f[0] + s * f[1];
    let fy0 = -s * f[0] + c * f[1];
    assert!((g.v[0] - fx0).abs() < 1e-12 && (g.v[1] - fy0).abs() < 1e-12);
    assert!(
        g.v[3].abs() > 1e-3 && g.v[4].abs() > 1e-3,
        "Q_q = ({}, {})",
        g.v[3],
        g.v[4]
    );
    assert_eq!(
        tether().acts_on(&[1, 2]),
        ["x_cm", "y_cm", "theta", "q1", "q2"].map(String::from)
    );
}

/// A tether is a real external force: the base path changes, the
/// accelerometer senses it (unlike a tilt), and the joints feel it.
#[test]
fn tether_moves_the_base_and_is_sensed() {
    let a = sim("2dof", vec![]);
    let b = sim("2dof", vec![tether()]);
    let dd = diff(&a.recording, &b.recording);
    assert!(
        dd.base > 1e-3 && dd.accel > 1e-3 && dd.q > 1e-7,
        "base {} accel {} q {}",
        dd.base,
        dd.accel,
        dd.q
    );
    assert_eq!(a.recording.thrust, b.recording.thrust);
}

/// Newton's second law for the CM: a constant force fixed in link 0 gives
/// M ⁰a_cm = F exactly, in link 0 components, at every line.
#[test]
fn base_force_accelerates_the_cm_along_the_base() {
    let f = [0.01, 0.03];
    let r = sim(
        "2dof",
        vec![Extra::BaseForce {
            at: [-0.156, 0.127],
            force: f,
        }],
    );
    let m = r.plant.model.total_mass();
    for s in &r.samples {
        assert!((s.cm_acc0.x - f[0] / m).abs() < 1e-14 && (s.cm_acc0.y - f[1] / m).abs() < 1e-14);
    }
    let d = diff(&sim("2dof", vec![]).recording, &r.recording);
    assert!(
        d.base > 1e-3 && d.gyro > 1e-5 && d.accel > 1e-4,
        "base {} gyro {}",
        d.base,
        d.gyro
    );
}

/// An internal torque: a joint spring changes the joint's motion (and the
/// current that fights it) but conserves linear momentum and angular
/// momentum about the CM, like any internal force.
#[test]
fn joint_spring_is_internal() {
    let spring = Extra::JointSpring {
        joint: 2,
        k: 0.5,
        q0: 0.0,
    };
    let a = sim("2dof", vec![]);
    let b = sim("2dof", vec![spring]);
    let d = diff(&a.recording, &b.recording);
    assert!(d.q > 1e-4 && d.current > 1e-3, "q {} current {}", d.q, d.current);
    let direct = Direct::from_params(&Params::load(&repo("params/abv.toml")).unwrap());
    let (p0, l0, _) = direct.invariants(&b.samples[0].y[..5], &b.samples[0].y[5..10]);
    for s in &b.samples {
        let (p, l, _) = direct.invariants(&s.y[..5], &s.y[5..10]);
        assert!((p[0] - p0[0]).hypot(p[1] - p0[1]) < 1e-9 && (l - l0).abs() < 1e-8);
    }
    // Static balance: held before the command, the drive's torque cancels
    // the spring, k_τ i = k (q − q0) (to the ~1 % of the PD's transient
    // left after 1 s).
    let s = &b.samples[99];
    assert!(
        (6.0 * s.current[1] - 0.5 * s.y[4]).abs() < 0.02,
        "i {} q {}",
        s.current[1],
        s.y[4]
    );
    assert!(s.y[4] - b.truth.q_start[1] < -0.05, "the spring pulled the joint back");
    assert_eq!(spring.acts_on(&[1, 2]), vec!["q2".to_string()]);
}

/// On a locked joint the brace holds the spring: nothing changes at all.
#[test]
fn joint_spring_on_a_locked_joint_changes_nothing() {
    let spring = Extra::JointSpring {
        joint: 2,
        k: 0.5,
        q0: 0.0,
    };
    let a = sim("1dof", vec![]);
    let b = sim("1dof", vec![spring]);
    assert_eq!(a.recording, b.recording);
    assert!(b.plant.extras.is_empty());
    assert!(spring.acts_on(&[1]).is_empty());
}

/// A sensor error: the accelerometer fields are k times the specific force,
/// every other field is bit-identical and the motion is untouched.
#[test]
fn accel_scale_changes_the_accelerometer_only() {
    let k = 1.03;
    let a = sim("2dof", vec![]);
    let b = sim("2dof", vec![Extra::AccelScale { k }]);
    for i in 0..a.recording.len() {
        assert_eq!(b.recording.accel_x[i], a.recording.accel_x[i] * k);
        assert_eq!(b.recording.accel_y[i], a.recording.accel_y[i] * k);
    }
    let mut c = b.recording.clone();
    c.accel_x = a.recording.accel_x.clone();
    c.accel_y = a.recording.accel_y.clone();
    assert_eq!(a.recording, c);
    let t = Extra::AccelScale { k }.truth(&[1, 2]);
    assert!(t.acts_on.is_empty() && t.sensor_fields == vec![6, 7]);
}
