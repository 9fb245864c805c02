//! Every effect of the vocabulary can be switched on, and each changes the
//! channels its physics says it changes, and no others (noise-free runs, the
//! same seed with and without the effect).

#![allow(clippy::needless_range_loop)]

mod support;

use spacearm::effects::Effect;
use spacearm::params::Params;
use spacearm::recording::Recording;
use spacearm::sim::integrator::Tolerances;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, SimRun, simulate_run};
use support::repo;

fn run(effects: Vec<Effect>) -> Recording {
    sim("2dof", effects).recording
}

fn sim(experiment: &str, effects: Vec<Effect>) -> SimRun {
    let cfg = SimConfig {
        spread: vec![],
        experiment: experiment.into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects,
        extras: Vec::new(),
        seed: 21,
        noise_free: true,
        tol: Tolerances::default(),
    };
    simulate_run(&cfg, 0).unwrap()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

struct Diff {
    q: f64,
    base: f64,
    gyro: f64,
    accel: f64,
    current: f64,
}

fn diff(a: &Recording, b: &Recording) -> Diff {
    Diff {
        q: max_diff(&a.q[0], &b.q[0]).max(max_diff(&a.q[1], &b.q[1])),
        base: max_diff(&a.base_x, &b.base_x).max(max_diff(&a.base_y, &b.base_y)),
        gyro: max_diff(&a.gyro_rate, &b.gyro_rate),
        accel: max_diff(&a.accel_x, &b.accel_x).max(max_diff(&a.accel_y, &b.accel_y)),
        current: max_diff(&a.current[0], &b.current[0]).max(max_diff(&a.current[1], &b.current[1])),
    }
}

#[test]
fn joint_friction_slows_the_joints() {
    let base = run(vec![]);
    for e in [
        Effect::JointViscous { joint: 2, b: 0.1 },
        Effect::JointCoulomb { joint: 1, f: 0.3 },
    ] {
        let d = diff(&base, &run(vec![e]));
        assert!(d.q > 1e-3, "{e:?}: joint angles must change ({})", d.q);
    }
}

/// Puck drag is an external force: the base path changes.
#[test]
fn puck_drag_moves_the_base() {
    let d = diff(&run(vec![]), &run(vec![Effect::PuckDrag { c: 0.5 }]));
    assert!(d.base > 1e-4 && d.q > 1e-6, "base {} q {}", d.base, d.q);
}

/// A tilted table pulls every body equally: the CM drifts downhill, but the
/// internal motion and the accelerometer (which senses specific force) are
/// exactly as on a level table.
#[test]
fn table_tilt_moves_the_cm_only() {
    // The two integrations take different adaptive steps, so they agree to
    // the integration error (~1e-6 here), against a 0.011 m/s² pull that
    // moves the base by centimetres.
    let d = diff(&run(vec![]), &run(vec![Effect::TableTilt { gx: 0.01, gy: -0.005 }]));
    assert!(d.base > 1e-2, "base drift {}", d.base);
    assert!(
        d.q < 1e-5 && d.gyro < 1e-4,
        "internal motion unchanged: q {} gyro {}",
        d.q,
        d.gyro
    );
    assert!(d.accel < 1e-4, "accelerometer blind to the tilt: {}", d.accel);
}

/// A higher true torque constant drives the joints harder for the same current.
#[test]
fn torque_constant_changes_motion_not_the_law() {
    let d = diff(
        &run(vec![]),
        &run(vec![Effect::TorqueConstant { joint: 1, k_tau: 7.5 }]),
    );
    assert!(d.q > 1e-3, "{}", d.q);
}

/// Current clipping is a sensor effect: the motion is unchanged, the readings saturate.
#[test]
fn current_clip_only_clips_readings() {
    let a = run(vec![]);
    let b = run(vec![Effect::CurrentClip { i_max: 0.6 }]);
    let d = diff(&a, &b);
    assert!(d.q < 1e-12 && d.base < 1e-12, "motion unchanged");
    assert!(b.current[0].iter().all(|c| c.abs() <= 0.6 + 1e-12));
    assert!(a.current[0].iter().any(|c| c.abs() > 0.8));
}

/// A misplaced IMU changes only the accelerometer.
#[test]
fn imu_offset_changes_the_accelerometer_only() {
    let d = diff(&run(vec![]), &run(vec![Effect::ImuOffset { x: -0.10, y: 0.03 }]));
    assert!(
        d.accel > 0.05 && d.q < 1e-12 && d.gyro < 1e-12,
        "accel {} q {}",
        d.accel,
        d.q
    );
}

/// A gyro bias adds a constant to field 5 (= −θ̇ in deg/s), so θ̇ reads low by it.
#[test]
fn gyro_bias_offsets_the_rate() {
    let a = run(vec![]);
    let b = run(vec![Effect::GyroBias { bias: 0.8 }]);
    for (x, y) in a.gyro_rate.iter().zip(&b.gyro_rate) {
        assert!(((x - y) - 0.8f64.to_radians()).abs() < 1e-12);
    }
    assert!(diff(&a, &b).q < 1e-12);
}

/// A different true inertia changes the dynamics.
#[test]
fn inertia_error_changes_the_dynamics() {
    let d = diff(
        &run(vec![]),
        &run(vec![Effect::InertiaError { link: 0, inertia: 0.30 }]),
    );
    assert!(d.gyro > 1e-3 && d.q > 1e-4, "gyro {} q {}", d.gyro, d.q);
}

/// Encoder delay: fields 9–10 lag the others by exactly k lines.
#[test]
fn encoder_delay_lags_the_encoders() {
    let a = run(vec![]);
    let b = run(vec![Effect::EncoderDelay { samples: 3 }]);
    for i in 3..a.len() {
        assert_eq!(b.q[0][i], a.q[0][i - 3]);
        assert_eq!(b.q[1][i], a.q[1][i - 3]);
    }
    assert_eq!(max_diff(&a.gyro_rate, &b.gyro_rate), 0.0);
    assert_eq!(diff(&a, &b).current, 0.0);
}

/// A different true mass (its CM and inertia kept) changes the mass
/// distribution, so the base's reaction to the arm (gyro) and the joints'
/// motion change; field 8 does not.
#[test]
fn mass_error_changes_the_dynamics() {
    let a = sim("2dof", vec![]);
    let b = sim("2dof", vec![Effect::MassError { link: 0, mass: 15.11 }]);
    let m = &b.plant.model;
    assert_eq!(m.mass(0), 15.11);
    assert_eq!(m.inertia(0), 0.251, "the inertia about the link's CM is kept");
    assert!((m.total_mass() - (15.11 + 4.189 + 3.518)).abs() < 1e-12);
    let d = diff(&a.recording, &b.recording);
    assert!(d.gyro > 1e-3 && d.q > 1e-5, "gyro {} q {}", d.gyro, d.q);
    assert_eq!(a.recording.thrust, b.recording.thrust);
}

/// A zero-calibration error: the encoder reads the true angle minus the
/// offset at every line, and the drive, zeroed like the encoder, holds the
/// joint at command + offset (at rest before line 101, and its law gives
/// no current there).
#[test]
fn joint_offset_shifts_the_encoder_and_the_drive_zero() {
    let off = 0.02;
    let r = sim("2dof", vec![Effect::JointOffset { joint: 1, angle: off }]);
    for (i, s) in r.samples.iter().enumerate() {
        assert_eq!(
            r.recording.q[0][i],
            s.y[3] - off,
            "line {i}: joint 1 reads true − offset"
        );
        assert_eq!(r.recording.q[1][i], s.y[4], "line {i}: joint 2 is exact");
    }
    assert_eq!(
        r.samples[0].y[3],
        r.truth.q_start[0] + off,
        "true start = command + offset"
    );
    let drive = &r.plant.drives[0];
    assert_eq!(drive.zero_offset, off);
    let q_cmd = r.truth.q_end[0];
    assert!(
        drive.current(q_cmd, q_cmd + off, 0.0).abs() < 1e-15,
        "no current at command + offset"
    );
    assert!(
        drive.current(q_cmd, q_cmd, 0.0) > 0.0,
        "at the encoder's command the drive still pushes"
    );
    // Before the command the joint is held where it started.
    assert!((r.samples[100].y[3] - (r.truth.q_start[0] + off)).abs() < 1e-4);
    assert_eq!(r.plant.drives[1].zero_offset, 0.0);
}

/// A locked joint's encoder reads its lock angle minus the offset.
#[test]
fn joint_offset_on_a_locked_joint_shifts_its_reading_only() {
    let a = sim("1dof", vec![]);
    let b = sim("1dof", vec![Effect::JointOffset { joint: 2, angle: -0.03 }]);
    let lock = b.truth.q2_locked.unwrap();
    assert!(b.recording.q[1].iter().all(|&q| q == lock + 0.03));
    assert_eq!(a.recording.q[0], b.recording.q[0]);
    assert_eq!(a.recording.gyro_rate, b.recording.gyro_rate);
}

/// Thrust scale: Newton's second law for the CM, M ⁰a_cm = k F (thruster 3
/// fires throughout), while field 8 keeps the commanded force; with no
/// thruster firing it changes nothing at all.
#[test]
fn thrust_scale_scales_the_delivered_force_only() {
    let k = 0.85;
    let a = sim("thruster", vec![]);
    let b = sim("thruster", vec![Effect::ThrustScale { k }]);
    let t3 = *b.plant.model.thruster(3).unwrap();
    let m = b.plant.model.total_mass();
    for s in &b.samples {
        assert!((s.cm_acc0 - t3.direction * (k * t3.force / m)).norm() < 1e-12);
    }
    assert_eq!(
        a.recording.thrust, b.recording.thrust,
        "the log keeps the commanded force"
    );
    assert!(a.recording.thrust.iter().all(|&f| f == t3.force));
    let d = diff(&a.recording, &b.recording);
    assert!(d.base > 1e-3 && d.accel > 1e-3, "base {} accel {}", d.base, d.accel);
    let (c, e) = (run(vec![]), run(vec![Effect::ThrustScale { k }]));
    assert_eq!(c, e, "no thruster fires in 2dof");
}

/// The thrusters' own effects on the ABV's thruster experiment (thruster 3,
/// along +x of link 0, fires throughout): a scale of that thruster or of
/// its axis scales its delivered force, a scale of another thruster or
/// axis changes nothing, and one valve open alone loses nothing to a
/// shared supply with n0 ≥ 1 (Newton: the CM's acceleration is the
/// delivered force over the total mass).
#[test]
fn thruster_and_axis_scales_act_on_their_thruster_only() {
    use spacearm::effects::ThrustAxis;
    let t3 = *sim("thruster", vec![]).plant.model.thruster(3).unwrap();
    for (e, k) in [
        (Effect::ThrusterScale { thruster: 3, k: 0.8 }, 0.8),
        (
            Effect::ThrustAxisScale {
                axis: ThrustAxis::X,
                k: 0.7,
            },
            0.7,
        ),
        (Effect::ThrustValveDecay { m: 0.2, n0: 0.0 }, 0.8),
        (Effect::ThrustValveDecay { m: 0.2, n0: 1.0 }, 1.0),
        (Effect::ThrusterScale { thruster: 5, k: 0.5 }, 1.0),
        (
            Effect::ThrustAxisScale {
                axis: ThrustAxis::Y,
                k: 0.5,
            },
            1.0,
        ),
    ] {
        let b = sim("thruster", vec![e]);
        let m = b.plant.model.total_mass();
        for s in &b.samples {
            let want = t3.direction * (k * t3.force / m);
            assert!((s.cm_acc0 - want).norm() < 1e-12, "{e:?}");
        }
        assert!(
            b.recording.thrust.iter().all(|&f| f == t3.force),
            "{e:?}: the log keeps the command"
        );
    }
    // A thruster the vehicle does not have is an error naming it.
    let cfg = SimConfig {
        spread: vec![],
        experiment: "thruster".into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: vec![Effect::ThrusterScale { thruster: 11, k: 0.5 }],
        extras: Vec::new(),
        seed: 21,
        noise_free: true,
        tol: Tolerances::default(),
    };
    let err = format!("{:#}", simulate_run(&cfg, 0).unwrap_err());
    assert!(err.contains("thruster 11"), "{err}");
}

/// A slope with no gradient is a tilt, bit for bit; with a gradient the pull
/// follows the CM across the table (Newton: the CM's acceleration is g at
/// the CM), and the accelerometer senses neither.
#[test]
fn a_table_slope_is_gravity_at_the_cm() {
    let tilt = sim("2dof", vec![Effect::TableTilt { gx: 0.01, gy: -0.005 }]);
    let flat = |gxx, gyy| Effect::TableSlope {
        gx: 0.01,
        gy: -0.005,
        gxx,
        gxy: 0.0,
        gyx: 0.0,
        gyy,
    };
    let slope0 = sim("2dof", vec![flat(0.0, 0.0)]);
    assert_eq!(tilt.recording, slope0.recording);
    let level = sim("2dof", vec![]);
    let curved = sim("2dof", vec![flat(0.02, -0.03)]);
    for s in &curved.samples {
        let (x, y, th) = (s.y[0], s.y[1], s.y[2]);
        let g = spacearm::math::Vec2::new(0.01 + 0.02 * x, -0.005 - 0.03 * y);
        assert!((s.gravity0 - spacearm::math::rotate(-th, g)).norm() < 1e-15);
    }
    let d = diff(&tilt.recording, &curved.recording);
    assert!(d.base > 1e-3, "the gradient moves the CM: {}", d.base);
    assert!(diff(&level.recording, &curved.recording).accel < 1e-4);
}

/// The vision system reports the tracked point: the link 0 point at (x, y)
/// from the base CM, which turns with the base; nothing else changes.
#[test]
fn a_tracked_point_moves_the_vision_pose_only() {
    let (x, y) = (0.02, -0.01);
    let a = sim("2dof", vec![]);
    let b = sim("2dof", vec![Effect::TrackedPoint { x, y }]);
    let p = Params::load(&repo("params/abv.toml")).unwrap();
    let cm = p.file.links[0].cm;
    for i in 0..a.recording.len() {
        let th = a.recording.theta[i];
        let off = spacearm::math::rotate(th, spacearm::math::Vec2::new(cm[0] + x, cm[1] + y));
        assert!((b.recording.base_x[i] - a.recording.base_x[i] - off.x).abs() < 1e-12);
        assert!((b.recording.base_y[i] - a.recording.base_y[i] - off.y).abs() < 1e-12);
    }
    assert_eq!(a.recording.theta, b.recording.theta);
    assert_eq!(a.recording.q, b.recording.q);
    assert_eq!(a.recording.accel_x, b.recording.accel_x);
}

/// A spread gives each run its own value, drawn from the run's seed; the
/// runs' physics follows it, and the truth records mean, spread and per-run
/// values. Without one, the runs are as before.
#[test]
fn a_spread_gives_each_run_its_own_value() {
    let cfg = SimConfig {
        spread: vec![[("c".to_string(), 0.2)].into_iter().collect()],
        experiment: "2dof".into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects: vec![Effect::PuckDrag { c: 0.5 }],
        extras: Vec::new(),
        seed: 21,
        noise_free: true,
        tol: Tolerances::default(),
    };
    let runs: Vec<SimRun> = (0..3).map(|i| simulate_run(&cfg, i).unwrap()).collect();
    let c: Vec<f64> = runs.iter().map(|r| r.plant.puck_drag).collect();
    assert!(c[0] != c[1] && c[1] != c[2] && c.iter().all(|&v| v > 0.0), "{c:?}");
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r.effects, cfg.effects_for_run(i).unwrap());
        assert_eq!(r.effects[0], Effect::PuckDrag { c: c[i] });
    }
    let t = spacearm::sim::output::truth(&cfg, &runs, "p", "s");
    let j = serde_json::to_value(&t.effects[0]).unwrap();
    assert_eq!(j["c"], 0.5);
    assert_eq!(j["spread"]["c"], 0.2);
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(j["per_run"][&r.truth.file]["c"], c[i]);
    }
    let mut fixed = cfg.clone();
    fixed.spread.clear();
    let plain = simulate_run(&fixed, 0).unwrap();
    assert_eq!(plain.plant.puck_drag, 0.5);
    assert_eq!(
        plain.recording,
        sim("2dof", vec![Effect::PuckDrag { c: 0.5 }]).recording
    );
}
