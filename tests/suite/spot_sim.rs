//! The SPOT simulator (`simulate --experiment spot`): its physics against
//! independent computations (tests/suite/support/lagrange.rs's direct
//! kinematics), its phases and clocks, and its logs read back through the
//! real column map unchanged.

use crate::support;

use spacearm::effects::Effect;
use spacearm::math::{Vec2, rotate};
use spacearm::ode::{Tolerances, integrate};
use spacearm::params::Params;
use spacearm::recording::{ColumnMap, read_run_in};
use spacearm::sim::spot::plant::Drive;
use spacearm::sim::spot::scenario::{SpotForms, SpotScenario};
use spacearm::sim::spot::writer::Layout;
use spacearm::sim::spot::{self, SpotConfig, SpotRun};
use support::lagrange::Direct;
use support::repo;

fn config(effects: Vec<Effect>, forms: &[&str], noise_free: bool) -> SpotConfig {
    let params = Params::load(&repo("params/spot/red.toml")).unwrap();
    let base = SpotScenario::load(&repo("params/spot/scenario.toml")).unwrap();
    let mut pairs: Vec<String> = vec!["duration=50".into()];
    pairs.extend(forms.iter().map(|s| s.to_string()));
    let forms = SpotForms::parse(&pairs).unwrap();
    SpotConfig {
        scenario: forms.apply(&base),
        forms,
        params,
        effects,
        spread: vec![],
        extras: vec![],
        seed: 17,
        noise_free,
        tol: Tolerances::default(),
        layout: Layout::Fields81,
    }
}

fn run(cfg: &SpotConfig, i: usize) -> SpotRun {
    spot::simulate_run(cfg, i).unwrap()
}

/// (u, u̇) of a line's true state for the direct kinematics.
fn state(r: &SpotRun, k: usize) -> (Vec<f64>, Vec<f64>) {
    let y = &r.lines[k].inst.y;
    (y[..6].to_vec(), y[6..12].to_vec())
}

/// Conservation: from the power-on (the air floats the base) to the
/// controlled phase nothing external acts, so the linear momentum and the
/// angular momentum about the system CM, computed from the link velocities
/// by direct kinematics, stay what they were while the servos swing the arm.
#[test]
fn momentum_is_conserved_while_the_base_floats_freely() {
    let cfg = config(vec![], &[], true);
    let r = run(&cfg, 0);
    let direct = Direct::from_params(&cfg.params);
    let tl = &r.timeline;
    let (u0, ud0) = state(&r, tl.k_on);
    let (p0, l0, _) = direct.invariants(&u0, &ud0);
    let mut peak_rate: f64 = 0.0;
    let (mut dl, mut dp): (f64, f64) = (0.0, 0.0);
    for k in tl.k_on..tl.k_ctrl {
        let (u, ud) = state(&r, k);
        let (p, l, _) = direct.invariants(&u, &ud);
        dl = dl.max((l - l0).abs());
        dp = dp.max((p[0] - p0[0]).hypot(p[1] - p0[1]));
        peak_rate = peak_rate.max(ud[3].abs());
    }
    assert!(
        peak_rate > 0.1,
        "the arm must swing at power-on (joint 1 peaks at {peak_rate} rad/s)"
    );
    // rtol 1e-8 keeps it to 1e-9 N m s (measured: 5e-12, the arm's swing
    // carrying ~1e-2).
    assert!(dl < 1e-9, "angular momentum drifts by {dl:e} N m s");
    assert!(dp < 1e-9, "linear momentum drifts by {dp:e} N s");
    // And it is not conserved once the thrusters fire.
    let (u, ud) = state(&r, tl.len() - 1);
    let (p, _, _) = direct.invariants(&u, &ud);
    assert!((p[0] - p0[0]).hypot(p[1] - p0[1]) > 1e-4);
}

/// Newton and Euler with the thrusters (and the power-on torque) on: over a
/// short stretch the linear momentum changes by ∫ R(θ) Σ F_i dt and the
/// angular momentum about the system CM by ∫ Σ (p_i − r_cm) × F_i dt + ∫ n dt,
/// the thrusters' points p_i placed by direct kinematics, whatever the
/// servos do inside.
#[test]
fn the_thrusters_change_the_momenta_by_their_impulse() {
    let cfg = config(vec![], &[], true);
    let r = run(&cfg, 0);
    let direct = Direct::from_params(&cfg.params);
    let thr = &cfg.params.file.thrusters;
    let mut rng = spacearm::rng::Rng::new(4);
    let tol = Tolerances {
        rtol: 1e-12,
        atol: 1e-14,
        ..Default::default()
    };
    for trial in 0..20 {
        let k = r.timeline.k_on + 5 + trial * 37;
        let mut y: Vec<f64> = r.lines[k].inst.y[..12].to_vec();
        let mut drive = Drive::resting();
        drive.floating = true;
        drive.powered = true;
        drive.command[..3].copy_from_slice(&[0.3, -0.4, 0.5]);
        for (i, t) in thr.iter().enumerate() {
            drive.thrust[i] = if rng.chance(0.5) { t.force * rng.uniform() } else { 0.0 };
        }
        drive.base_torque = 0.002 * (rng.uniform() - 0.5);
        // The wrench at a state, by direct kinematics: (F_table, torque about the CM).
        let wrench = |y: &[f64]| -> (Vec2, f64) {
            let (p, a) = direct.kinematics::<f64>(&y[..6]);
            let total: f64 = direct.mass.iter().sum();
            let cm = (0..4).fold(Vec2::zeros(), |s, k| {
                s + Vec2::new(p[k][0], p[k][1]) * (direct.mass[k] / total)
            });
            let base = Vec2::new(p[0][0], p[0][1]);
            let (mut f, mut n) = (Vec2::zeros(), drive.base_torque);
            for (i, t) in thr.iter().enumerate() {
                let at = Vec2::new(t.at[0] - direct.cm[0][0], t.at[1] - direct.cm[0][1]);
                let pt = base + rotate(a[0], at);
                let fi = rotate(a[0], Vec2::new(t.direction[0], t.direction[1]) * drive.thrust[i]);
                f += fi;
                let rr = pt - cm;
                n += rr.x * fi.y - rr.y * fi.x;
            }
            (f, n)
        };
        let (u, ud) = (y[..6].to_vec(), y[6..].to_vec());
        let (p0, l0, _) = direct.invariants(&u, &ud);
        let (f0, n0) = wrench(&y);
        let h = 2e-3;
        let mut ws = spacearm::model::Workspace::new();
        let mut mid = vec![0.0; 12];
        let mut y_mid = y.clone();
        integrate(
            |_, yy, dy| r.plant.rhs(&mut ws, yy, &drive, dy),
            0.0,
            &mut y_mid,
            h / 2.0,
            &tol,
            |_| {},
        )
        .unwrap();
        mid.copy_from_slice(&y_mid);
        integrate(
            |_, yy, dy| r.plant.rhs(&mut ws, yy, &drive, dy),
            0.0,
            &mut y,
            h,
            &tol,
            |_| {},
        )
        .unwrap();
        let (f1, n1) = wrench(&y);
        let (fm, nm) = wrench(&mid);
        // Simpson's rule on the wrench along the motion.
        let impulse = (f0 + fm * 4.0 + f1) * (h / 6.0);
        let angular = (n0 + 4.0 * nm + n1) * (h / 6.0);
        let (p1, l1, _) = direct.invariants(&y[..6], &y[6..]);
        let dp = Vec2::new(p1[0] - p0[0], p1[1] - p0[1]);
        // Measured: 1e-16 against impulses of 3e-4 N s and 1e-5 N m s.
        assert!((dp - impulse).norm() < 1e-9 * impulse.norm(), "{dp:?} vs {impulse:?}");
        assert!(
            (l1 - l0 - angular).abs() < 1e-15 + 1e-8 * angular.abs(),
            "{} vs {angular}",
            l1 - l0
        );
    }
}

/// The clocks and phases as in the lab's logs: 20 Hz lines, the first
/// stamp after 108–206 lines of `Time_s` = 0, about one line in five
/// repeating its stamp and holding the pose, the mode turning 1 at about
/// 10 s with the servos reporting exactly 0 until the next line, the
/// thrusters commanded exactly 0 until the controlled phase.
#[test]
fn clocks_phases_and_fields_look_like_the_labs() {
    let cfg = config(vec![], &[], false);
    let r = run(&cfg, 1);
    let rows = &r.rows;
    let zeros = rows.iter().take_while(|f| f[0] == 0.0).count();
    assert!((108..=206).contains(&zeros), "{zeros} lines without a stamp");
    assert_eq!(zeros, r.truth.unstamped_lines);
    let stamped: Vec<&[f64; 81]> = rows[zeros..].iter().collect();
    let repeats = stamped.windows(2).filter(|w| w[1][0] == w[0][0]).count();
    let frac = repeats as f64 / stamped.len() as f64;
    assert!((0.17..0.23).contains(&frac), "{frac} of the lines repeat a stamp");
    for w in stamped.windows(2).filter(|w| w[1][0] == w[0][0]) {
        assert_eq!(
            w[1][4..10],
            w[0][4..10],
            "a repeated stamp holds the pose and the rates"
        );
    }
    let on = r.truth.power_on_line - 1;
    assert!((9.95..10.15).contains(&r.truth.power_on_time));
    assert!(rows[..on].iter().all(|f| f[80] == 0.0) && rows[on..].iter().all(|f| f[80] == 1.0));
    assert!(
        rows[..=on].iter().all(|f| f[64..70].iter().all(|&v| v == 0.0)),
        "servos report 0 before power-on"
    );
    assert!(
        rows[on + 1][64..67].iter().all(|&v| v != 0.0),
        "and their angles after it"
    );
    let ctrl = r.truth.control_start_line - 1;
    assert!(
        rows[..=ctrl].iter().all(|f| f[1..4].iter().all(|&v| v == 0.0)),
        "no thrust commanded before control"
    );
    let commanded = rows[ctrl + 1..].iter().filter(|f| f[1] != 0.0 || f[2] != 0.0).count();
    assert!(commanded as f64 > 0.95 * (rows.len() - ctrl - 1) as f64);
    // The start pose reached within about 1 s, with a little overshoot.
    let start = &cfg.scenario.servos.start_pose;
    let settle = rows[on + 1..]
        .iter()
        .position(|f| (0..3).all(|j| (f[64 + j] - start[j]).abs() < 0.01))
        .unwrap();
    assert!(settle as f64 * 0.05 < 1.2, "settles in {} s", settle as f64 * 0.05);
    // BLUE and the arm's computed points are 0; BLACK is tracked.
    assert!(
        rows.iter()
            .all(|f| f[41..50].iter().chain(&f[58..64]).all(|&v| v == 0.0))
    );
    assert!(rows[zeros..].iter().all(|f| f[24] != 0.0));
}

/// The logs read back through params/columns/spot-red.toml unchanged: each
/// field lands in its quantity (Ay with its sign flipped, the wrench in the
/// Table frame), the power-on aligns the run, and the 80-field layout reads
/// alike.
#[test]
fn the_logs_read_back_through_the_real_column_map() {
    let map = ColumnMap::load(&repo("params/columns/spot-red.toml")).unwrap();
    for layout in [Layout::Fields81, Layout::Fields80] {
        let mut cfg = config(vec![], &[], false);
        cfg.layout = layout;
        let r = run(&cfg, 0);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("sim");
        spot::write_folder(
            &out,
            &cfg,
            std::slice::from_ref(&r),
            &repo("params/spot/red.toml"),
            &repo("params/spot/scenario.toml"),
            &repo("params/columns/spot-red.toml"),
        )
        .unwrap();
        let text = std::fs::read_to_string(out.join(&r.truth.file)).unwrap();
        assert_eq!(text, r.text);
        assert!(text.lines().all(|l| l.split(',').count() == layout.fields()));
        let rec = read_run_in(&out, &out.join(&r.truth.file), &map).unwrap();
        assert_eq!(rec.name, r.truth.file);
        let skip = r.truth.unstamped_lines;
        assert_eq!(rec.len(), r.rows.len() - skip);
        assert_eq!(rec.align + skip, r.truth.power_on_line, "aligned on the power-on line");
        let parsed =
            |i: usize, f: usize| -> f64 { text.lines().nth(i).unwrap().split(',').nth(f).unwrap().parse().unwrap() };
        let w = rec.wrench.as_ref().expect("the wrench is read");
        for i in (0..rec.len()).step_by(97) {
            let line = i + skip;
            if rec.base_x[i].is_finite() {
                assert_eq!(rec.base_x[i], parsed(line, 4));
                assert_eq!(rec.theta[i], parsed(line, 6));
            }
            assert_eq!(rec.accel_x[i], parsed(line, 13));
            assert_eq!(rec.accel_y[i], -parsed(line, 14));
            assert_eq!(rec.gyro_rate[i], parsed(line, 52));
            assert_eq!(
                (w.fx[i], w.fy[i], w.tz[i]),
                (parsed(line, 1), parsed(line, 2), parsed(line, 3))
            );
            if i > rec.align {
                assert_eq!(rec.q[0][i], parsed(line, 64));
            }
        }
        assert!(!rec.current_recorded);
    }
}

/// Each effect changes what its physics says (noise-free logs, the same
/// seed with and without it): a tracked point moves the logged pose by
/// R(θ)(x, y) and, until the controller acts on it, nothing else; a table slope moves the floating base but
/// not the accelerometer, which feels no gravity; the power-on impulse
/// adds exactly J to the angular momentum about the system CM, which the
/// base keeps after the arm stops.
#[test]
fn effects_change_what_their_physics_says() {
    let clean = run(&config(vec![], &[], true), 0);
    let (x, y) = (0.025, -0.01);
    let tp = run(&config(vec![Effect::TrackedPoint { x, y }], &[], true), 0);
    // Until the controlled phase: from then on the lab's controller acts on
    // the point it is shown, so the motion differs too.
    let ctrl = clean.truth.control_start_line;
    for (a, b) in clean.rows[..ctrl]
        .iter()
        .zip(&tp.rows)
        .skip(clean.truth.unstamped_lines)
    {
        let off = rotate(a[6], Vec2::new(x, y));
        // Single-precision millimetres and six printed digits: 1e-5 m.
        assert!((b[4] - a[4] - off.x).abs() < 2e-5 && (b[5] - a[5] - off.y).abs() < 2e-5);
        assert_eq!(a[6], b[6]);
        assert_eq!(a[64..67], b[64..67]);
    }
    let slope = Effect::TableSlope {
        gx: 0.002,
        gy: -0.001,
        gxx: 0.001,
        gxy: 0.0,
        gyx: 0.0,
        gyy: -0.001,
    };
    let sl = run(&config(vec![slope], &[], true), 0);
    let tl = &clean.timeline;
    let (k0, k1) = (tl.k_on + 1, tl.k_ctrl - 1);
    let moved = (sl.rows[k1][4] - clean.rows[k1][4]).hypot(sl.rows[k1][5] - clean.rows[k1][5]);
    assert!(moved > 1e-3, "the slope pulls the floating base: {moved} m");
    for k in k0..k1 {
        assert!(
            (sl.rows[k][13] - clean.rows[k][13]).abs() < 1e-6,
            "line {k}: the accelerometer feels no gravity"
        );
        // The servos' path is the same (to the integrators' steps).
        assert!((0..3).all(|j| (sl.rows[k][64 + j] - clean.rows[k][64 + j]).abs() < 1e-9));
    }
    let j = 0.003;
    let mut cfg = config(vec![], &[], true);
    cfg.extras = vec![spacearm::sim::extras::Extra::PowerOnImpulse {
        impulse: j,
        spread: 0.0,
        duration: 0.5,
        random_sign: false,
    }];
    let kick = run(&cfg, 0);
    assert_eq!(kick.truth.power_on_impulse, Some(j));
    let direct = Direct::from_params(&cfg.params);
    let l = |r: &SpotRun, k: usize| {
        let (u, ud) = state(r, k);
        direct.invariants(&u, &ud).1
    };
    let after = tl.k_ctrl - 1;
    assert!(((l(&kick, after) - l(&kick, tl.k_on)) - j).abs() < 1e-9);
    assert!((l(&clean, after) - l(&clean, tl.k_on)).abs() < 1e-9);
    let rate = |r: &SpotRun| r.lines[after].inst.y[8];
    assert!(rate(&kick) - rate(&clean) > 0.5 * j / 0.3, "the base keeps turning");
}

/// An arm left unpowered reads exactly 0 throughout and stays rigid at its
/// rest pose, with the lab's mode 1 (`unpowered`, as in the 2023-03-26
/// 11:07 log) or 0 (`off`); the thrusters still hold the base.
#[test]
fn an_unpowered_arm_reads_zero_and_stays_rigid() {
    for (form, mode) in [("arm=unpowered", 1.0), ("arm=off", 0.0)] {
        let r = run(&config(vec![], &[form], false), 0);
        assert!(r.rows.iter().all(|f| f[64..70].iter().all(|&v| v == 0.0)));
        let on = r.truth.power_on_line - 1;
        assert!(r.rows[on..].iter().all(|f| f[80] == mode), "{form}");
        let q0 = &r.lines[0].inst.y[3..6];
        assert!(
            r.lines.iter().all(|l| &l.inst.y[3..6] == q0),
            "{form}: the arm is rigid"
        );
        assert!(r.rows[r.truth.control_start_line..].iter().any(|f| f[1] != 0.0));
    }
}

/// Effects that do not apply to SPOT are refused by name, and a spread
/// gives each run its own value, which its physics follows.
#[test]
fn refusals_and_run_to_run_spread() {
    for e in [
        Effect::CurrentClip { i_max: 0.5 },
        Effect::TorqueConstant { joint: 1, k_tau: 2.0 },
        Effect::JointCoulomb { joint: 2, f: 0.01 },
        Effect::PuckDrag { c: 0.1 },
    ] {
        let err = spot::simulate_run(&config(vec![e], &[], true), 0)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(e.id()) && err.contains("cannot be simulated on SPOT"),
            "{err}"
        );
    }
    let mut cfg = config(vec![Effect::MassError { link: 2, mass: 0.335 }], &[], true);
    cfg.spread = vec![[("mass".to_string(), 0.05)].into_iter().collect()];
    let masses: Vec<f64> = (0..3)
        .map(|i| {
            let r = run(&cfg, i);
            match r.effects[0] {
                Effect::MassError { mass, .. } => {
                    let total: f64 = cfg.params.file.links.iter().map(|l| l.mass).sum::<f64>() - 0.335 + mass;
                    assert!((r.plant.model.total_mass() - total).abs() < 1e-12);
                    mass
                }
                _ => unreachable!(),
            }
        })
        .collect();
    assert!(masses[0] != masses[1] && masses[1] != masses[2], "{masses:?}");
    let t = spot::folder_truth(&cfg, &(0..3).map(|i| run(&cfg, i)).collect::<Vec<_>>(), "p", "s");
    let j = serde_json::to_value(&t.effects[0]).unwrap();
    assert_eq!(j["spread"]["mass"], 0.05);
    assert_eq!(j["per_run"][&t.runs[2].file]["mass"], masses[2]);
}
