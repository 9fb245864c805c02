//! Every effect of the vocabulary can be switched on, and each changes the
//! channels its physics says it changes, and no others (noise-free runs, the
//! same seed with and without the effect).

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::effects::Effect;
use spacearm::math::rotate;
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::recording::Recording;
use spacearm::sim::plant::{COULOMB_SMOOTHING, Instant};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, SimRun, simulate_run};
use support::dual::{Dual, Scalar};
use support::lagrange::Direct;
use support::{abv, repo};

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

// ---- An independent computation of what each effect must do -------------
//
// The simulator's true state and accelerations at every line (`SimRun::
// samples`) are put into Lagrange's equations built by the direct-kinematics
// code of tests/support (no barycentric vector, no `model::Workspace`):
// Q = H(u) ü + C(u, u̇) is the generalized force the plant applied, in
// u = (x_cm, y_cm, θ, q₁, q₂) with the CM in the Table frame. Each effect's
// force is then computed here from its own law and compared with Q minus
// the motors' torques.

/// u, u̇ and ü of one line of a 2-DOF run.
fn state(s: &Instant) -> ([f64; 5], [f64; 5], [f64; 5]) {
    let a = rotate(s.y[2], s.cm_acc0);
    let mut u = [0.0; 5];
    let mut ud = [0.0; 5];
    u.copy_from_slice(&s.y[..5]);
    ud.copy_from_slice(&s.y[5..10]);
    (u, ud, [a.x, a.y, s.rot_acc[0], s.rot_acc[1], s.rot_acc[2]])
}

/// The generalized force on the chain beyond the motors' torques,
/// H ü + C − (0, 0, 0, τ_motor), by the independent Lagrangian of `p`.
fn applied_beyond_motors(p: &Params, s: &Instant) -> [f64; 5] {
    let direct = Direct::from_params(p);
    let (u, ud, udd) = state(s);
    let (h, _) = direct.h_and_hdot(&u, &ud);
    let c = direct.c(&u, &ud);
    let mut q = [0.0; 5];
    for i in 0..5 {
        q[i] = (0..5).map(|j| h[i][j] * udd[j]).sum::<f64>() + c[i];
    }
    q[3] -= s.motor_torque[0];
    q[4] -= s.motor_torque[1];
    q
}

/// Position of a point `at` of link `link` (link frame, from the joint), by
/// the independent direct kinematics.
fn point<S: Scalar>(direct: &Direct, u: &[S], link: usize, at: [f64; 2]) -> [S; 2] {
    let (p, a) = direct.kinematics(u);
    let r = [at[0] - direct.cm[link][0], at[1] - direct.cm[link][1]];
    let (c, s) = (a[link].cos(), a[link].sin());
    [
        p[link][0] + c.scale(r[0]) - s.scale(r[1]),
        p[link][1] + s.scale(r[0]) + c.scale(r[1]),
    ]
}

/// The point's Table-frame velocity and its Jacobian ∂p/∂u (one column a
/// coordinate), by dual numbers.
fn point_velocity_and_jacobian(
    direct: &Direct,
    u: &[f64; 5],
    ud: &[f64; 5],
    link: usize,
    at: [f64; 2],
) -> ([f64; 2], [[f64; 2]; 5]) {
    let x: Vec<Dual<f64>> = (0..5).map(|m| Dual::new(u[m], ud[m])).collect();
    let v = point(direct, &x, link, at);
    let mut jac = [[0.0; 2]; 5];
    for (i, col) in jac.iter_mut().enumerate() {
        let x: Vec<Dual<f64>> = (0..5)
            .map(|m| Dual::new(u[m], if m == i { 1.0 } else { 0.0 }))
            .collect();
        let p = point(direct, &x, link, at);
        *col = [p[0].eps, p[1].eps];
    }
    ([v[0].eps, v[1].eps], jac)
}

/// The largest |a_i − b_i| over the five coordinates.
fn max_gap(a: &[f64; 5], b: &[f64; 5]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The nominal vehicle with one link's inertia or mass replaced.
fn with_link(mass: Option<(usize, f64)>, inertia: Option<(usize, f64)>) -> Params {
    let mut p = Params::load(&repo("params/abv.toml")).unwrap();
    if let Some((k, m)) = mass {
        p.file.links[k].mass = m;
    }
    if let Some((k, i)) = inertia {
        p.file.links[k].inertia = i;
    }
    p
}

/// Joint friction is a torque in its own joint only, against its rate
/// (Lagrange's equations, independent code): beyond the motors the plant
/// applies exactly −b q̇ (viscous) or −f tanh(q̇/ε) (Coulomb, ε the default
/// smoothing) in that joint, and nothing on the base or the other joint.
#[test]
fn joint_friction_slows_the_joints() {
    let p = abv();
    let base = run(vec![]);
    for e in [
        Effect::JointViscous { joint: 2, b: 0.1 },
        Effect::JointCoulomb { joint: 1, f: 0.3 },
    ] {
        let r = sim("2dof", vec![e]);
        let mut peak = 0.0f64;
        for (i, s) in r.samples.iter().enumerate() {
            let mut want = [0.0; 5];
            let (j, tau) = match e {
                Effect::JointViscous { joint, b } => (joint, -b * s.y[7 + joint]),
                Effect::JointCoulomb { joint, f } => (joint, -f * (s.y[7 + joint] / COULOMB_SMOOTHING).tanh()),
                _ => unreachable!(),
            };
            want[2 + j] = tau;
            assert!(tau * s.y[7 + j] <= 0.0, "{e:?}: friction opposes the rate");
            let got = applied_beyond_motors(&p, s);
            assert!(max_gap(&got, &want) < 1e-8, "{e:?} line {i}: {got:?} against {want:?}");
            peak = peak.max(tau.abs());
        }
        assert!(peak > 0.05, "{e:?}: the friction torque reached only {peak} N m");
        let d = diff(&base, &r.recording);
        assert!(d.q > 1e-3, "{e:?}: joint angles must change ({})", d.q);
    }
}

/// Puck drag is −c v at every puck: by the independent kinematics, the
/// plant's generalized force beyond the motors is Σ_p J_pᵀ(−c v_p) at every
/// line (its x, y part Newton's law for the CM: M a_cm = −c Σ v_p), and the
/// base's recorded path changes.
#[test]
fn puck_drag_moves_the_base() {
    let c = 0.5;
    let p = abv();
    let direct = Direct::from_params(&p);
    let r = sim("2dof", vec![Effect::PuckDrag { c }]);
    let mut peak = 0.0f64;
    for (i, s) in r.samples.iter().enumerate() {
        let (u, ud, _) = state(s);
        let mut want = [0.0; 5];
        for pk in &p.file.pucks {
            let (v, jac) = point_velocity_and_jacobian(&direct, &u, &ud, pk.link, pk.at);
            let f = [-c * v[0], -c * v[1]];
            for k in 0..5 {
                want[k] += jac[k][0] * f[0] + jac[k][1] * f[1];
            }
        }
        let got = applied_beyond_motors(&p, s);
        assert!(max_gap(&got, &want) < 1e-8, "line {i}: {got:?} against {want:?}");
        peak = peak.max(want[0].hypot(want[1]));
    }
    assert!(peak > 1e-3, "the drag on the CM reached only {peak} N");
    let d = diff(&run(vec![]), &r.recording);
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
    let (gx, gy) = (0.01, -0.005);
    let level = run(vec![]);
    let tilted = run(vec![Effect::TableTilt { gx, gy }]);
    // Newton for the CM, internal motion unchanged: the base's recorded
    // position moves by exactly ½ g t² from the level table's (same start).
    let mut drift = 0.0f64;
    for i in 0..level.len() {
        let t = level.t[i] - level.t[0];
        let (dx, dy) = (tilted.base_x[i] - level.base_x[i], tilted.base_y[i] - level.base_y[i]);
        assert!(
            (dx - 0.5 * gx * t * t).abs() < 1e-5 && (dy - 0.5 * gy * t * t).abs() < 1e-5,
            "line {i}, t {t} s: moved ({dx}, {dy}) m, Newton ({}, {}) m",
            0.5 * gx * t * t,
            0.5 * gy * t * t
        );
        drift = drift.max(dx.hypot(dy));
    }
    assert!(drift > 1e-2, "base drift {drift}");
    let d = diff(&level, &tilted);
    assert!(
        d.q < 1e-5 && d.gyro < 1e-4,
        "internal motion unchanged: q {} gyro {}",
        d.q,
        d.gyro
    );
    assert!(d.accel < 1e-4, "accelerometer blind to the tilt: {}", d.accel);
}

/// A higher true torque constant drives the joint harder for the same
/// current: Lagrange's equations (independent code) give joint 1 exactly
/// k_τ = 7.5 N m/A times its current (25 % above the nominal 6.0 the
/// controller assumes) and joint 2 its nominal 6.0.
#[test]
fn torque_constant_changes_motion_not_the_law() {
    let p = abv();
    let k_nominal = [p.file.joints[0].torque_constant, p.file.joints[1].torque_constant];
    assert_eq!(k_nominal, [6.0, 6.0]);
    let r = sim("2dof", vec![Effect::TorqueConstant { joint: 1, k_tau: 7.5 }]);
    let mut peak = 0.0f64;
    for (i, s) in r.samples.iter().enumerate() {
        let mut q = applied_beyond_motors(&p, s);
        q[3] += s.motor_torque[0];
        q[4] += s.motor_torque[1];
        let want = [0.0, 0.0, 0.0, 7.5 * s.current[0], 6.0 * s.current[1]];
        assert!(max_gap(&q, &want) < 1e-8, "line {i}: {q:?} against {want:?}");
        peak = peak.max(((7.5 - k_nominal[0]) * s.current[0]).abs());
    }
    assert!(peak > 0.1, "the extra torque reached only {peak} N m");
    let d = diff(&run(vec![]), &r.recording);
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

/// A different true inertia changes the dynamics: the run satisfies
/// Lagrange's equations (independent code) of the vehicle with I₀ = 0.30,
/// and those of the nominal vehicle (0.251) miss by exactly
/// (0.251 − 0.30) θ̈ on θ, and by nothing elsewhere.
#[test]
fn inertia_error_changes_the_dynamics() {
    let (nominal, truth) = (abv(), with_link(None, Some((0, 0.30))));
    assert_eq!(nominal.file.links[0].inertia, 0.251);
    let r = sim("2dof", vec![Effect::InertiaError { link: 0, inertia: 0.30 }]);
    let mut peak = 0.0f64;
    for (i, s) in r.samples.iter().enumerate() {
        let exact = applied_beyond_motors(&truth, s);
        assert!(max_gap(&exact, &[0.0; 5]) < 1e-8, "line {i}: {exact:?}");
        let want = [0.0, 0.0, (0.251 - 0.30) * s.rot_acc[0], 0.0, 0.0];
        let got = applied_beyond_motors(&nominal, s);
        assert!(max_gap(&got, &want) < 1e-8, "line {i}: {got:?} against {want:?}");
        peak = peak.max(want[2].abs());
    }
    assert!(peak > 1e-2, "the inertia's torque reached only {peak} N m");
    let d = diff(&run(vec![]), &r.recording);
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
    // The run satisfies Lagrange's equations (independent code) of the
    // vehicle with the true mass and not those of the nominal one.
    let (nominal, truth) = (abv(), with_link(Some((0, 15.11)), None));
    let mut miss = 0.0f64;
    for (i, s) in b.samples.iter().enumerate() {
        let exact = applied_beyond_motors(&truth, s);
        assert!(max_gap(&exact, &[0.0; 5]) < 1e-8, "line {i}: {exact:?}");
        miss = miss.max(max_gap(&applied_beyond_motors(&nominal, s), &[0.0; 5]));
    }
    assert!(miss > 1e-2, "the nominal vehicle misses by only {miss}");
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
    // The whole generalized force by the independent kinematics: J_tᵀ of
    // k F along the thruster's direction, turned with the base, at its nozzle.
    let p = abv();
    let direct = Direct::from_params(&p);
    let spec = p.file.thrusters.iter().find(|t| t.id == 3).unwrap();
    for (i, s) in b.samples.iter().enumerate() {
        let (u, ud, _) = state(s);
        let (_, jac) = point_velocity_and_jacobian(&direct, &u, &ud, 0, spec.at);
        let dir = rotate(u[2], spacearm::math::Vec2::new(spec.direction[0], spec.direction[1]));
        let f = dir * (k * spec.force);
        let want: [f64; 5] = std::array::from_fn(|c| jac[c][0] * f.x + jac[c][1] * f.y);
        let got = applied_beyond_motors(&p, s);
        assert!(max_gap(&got, &want) < 1e-8, "line {i}: {got:?} against {want:?}");
    }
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
