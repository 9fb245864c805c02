//! Model forms of the simulator: each does what its physics (or sensor
//! model) says, an explicit default is today's simulator bit for bit, and
//! `spacearm simulate --form` records them in `truth.json`.

#![allow(clippy::needless_range_loop)]

use crate::support;

use assert_cmd::Command;
use spacearm::effects::Effect;
use spacearm::math::rotate;
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::recording::Recording;
use spacearm::sim::forms::{self, AttitudeRule, ControllerForm, Forms, PuckAt, PuckLayout};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, SimRun, simulate_run};
use support::lagrange::Direct;
use support::repo;

fn config(experiment: &str, effects: Vec<Effect>, forms: Forms, noisy: bool) -> SimConfig {
    let mut scenario = Scenario::load(&repo("params/scenario.toml")).unwrap();
    scenario.forms = forms;
    SimConfig {
        spread: vec![],
        experiment: experiment.into(),
        params: Params::load(&repo("params/abv.toml")).unwrap(),
        scenario,
        effects,
        extras: vec![],
        seed: 31,
        noise_free: !noisy,
        tol: Tolerances::default(),
    }
}

fn sim(experiment: &str, effects: Vec<Effect>, forms: Forms, noisy: bool) -> SimRun {
    simulate_run(&config(experiment, effects, forms, noisy), 0).unwrap()
}

/// Bit patterns of every channel (NaN dropouts compare equal).
fn bits(r: &Recording) -> Vec<u64> {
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
}

fn thesis_effects() -> Vec<Effect> {
    spacearm::effects::load(&repo("params/effects/thesis-suspected.toml"), 2).unwrap()
}

/// Every form set to its default value is today's simulator, bit for bit,
/// with noise and with friction and drag on.
#[test]
fn explicit_defaults_are_todays_simulator() {
    let explicit = Forms {
        current_noise_before: Some(0.01),
        current_noise_after: Some(0.0),
        initial_attitude: Some(AttitudeRule::Uniform),
        coulomb_smoothing: Some(0.01),
        pucks: Some(PuckLayout::Params),
        encoder_counts: Some(4096),
        controller: Some(ControllerForm::MotorCurve),
        ..Default::default()
    };
    for exp in ["1dof", "thruster"] {
        let a = sim(exp, thesis_effects(), Forms::default(), true);
        let b = sim(exp, thesis_effects(), explicit.clone(), true);
        assert!(
            bits(&a.recording) == bits(&b.recording),
            "{exp}: explicit defaults changed the run"
        );
    }
}

/// Saturation then noise: with noise only before the clip every reading of
/// a saturated drive is the same ADC count; noise after the clip (a real
/// amplifier's ADC jitter) spreads the plateau over neighbouring counts.
#[test]
fn current_noise_after_the_clip_jitters_the_plateau() {
    let clip = vec![Effect::CurrentClip { i_max: 0.6 }];
    let plateau = |r: &SimRun| -> Vec<f64> {
        let mut v: Vec<f64> = (0..r.samples.len())
            .filter(|&i| r.samples[i].current[0] > 0.75)
            .map(|i| r.recording.current[0][i])
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let before = sim("2dof", clip.clone(), Forms::default(), true);
    assert_eq!(plateau(&before).len(), 1, "exact plateau: {:?}", plateau(&before));
    let after = sim(
        "2dof",
        clip,
        Forms {
            current_noise_after: Some(0.01),
            ..Default::default()
        },
        true,
    );
    let p = plateau(&after);
    let lsb = after.recording.current[0]
        .iter()
        .map(|c| c.abs())
        .filter(|c| *c > 0.0)
        .fold(f64::INFINITY, f64::min);
    assert!(p.len() >= 2, "jitter on the plateau: {p:?}");
    assert!(
        p.iter().all(|c| (c - 0.6).abs() < 4.0 * lsb),
        "within a few counts of the clip: {p:?}"
    );
    // Only the current stream after the clip is new: everything else is unchanged.
    let mut c = after.recording.clone();
    c.current = before.recording.current.clone();
    assert!(bits(&c) == bits(&before.recording));
}

/// Zero angular momentum: moving one joint turns the base by a Δθ that
/// depends on the joint's end points only; `attitude_swing` predicts the
/// simulated swing of a 1-DOF run started at rest.
#[test]
fn attitude_swing_is_the_zero_momentum_rotation() {
    let mut cfg = config("1dof", vec![], Forms::default(), false);
    cfg.scenario.initial.velocity_sd = 0.0;
    cfg.scenario.initial.rate_sd = 0.0;
    cfg.tol = Tolerances {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    };
    let r = simulate_run(&cfg, 0).unwrap();
    let (first, last) = (&r.samples[0].y, &r.samples.last().unwrap().y);
    let predicted = forms::attitude_swing(&r.plant.model, &first[3..4], &last[3..4]);
    let simulated = last[2] - first[2];
    assert!(simulated.abs() > 0.5, "the base turned by {simulated} rad");
    assert!(
        (predicted - simulated).abs() < 1e-6,
        "predicted {predicted}, simulated {simulated}"
    );
}

/// The attitude rules: `around` draws θ0 within ±spread of its centre;
/// `half_swing` centres the run's expected swing on zero.
#[test]
fn initial_attitude_rules() {
    let around = Forms {
        initial_attitude: Some(AttitudeRule::Around),
        attitude_centre: Some(0.7),
        attitude_spread: Some(0.1),
        ..Default::default()
    };
    let half = Forms {
        initial_attitude: Some(AttitudeRule::HalfSwing),
        ..Default::default()
    };
    let default = config("2dof", vec![], Forms::default(), false);
    let mut spread_default = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..8 {
        let a = simulate_run(&config("2dof", vec![], around.clone(), false), i).unwrap();
        assert!(
            (a.truth.initial_state[2] - 0.7).abs() <= 0.1,
            "run {i}: θ0 = {}",
            a.truth.initial_state[2]
        );
        let h = simulate_run(&config("2dof", vec![], half.clone(), false), i).unwrap();
        let swing = h.truth.attitude_swing.unwrap();
        assert!(swing.abs() > 0.5, "the sidearm maneuver turns the base: {swing}");
        assert!((h.truth.initial_state[2] + 0.5 * swing).abs() <= forms::ATTITUDE_SPREAD);
        // Everything but θ0 is drawn as before.
        let d = simulate_run(&default, i).unwrap();
        assert_eq!(d.truth.initial_state[3..], h.truth.initial_state[3..]);
        assert_eq!(d.truth.initial_state[..2], h.truth.initial_state[..2]);
        assert!(d.truth.attitude_swing.is_none());
        spread_default.0 = spread_default.0.min(d.truth.initial_state[2]);
        spread_default.1 = spread_default.1.max(d.truth.initial_state[2]);
    }
    assert!(spread_default.1 - spread_default.0 > 2.0, "uniform: {spread_default:?}");
}

/// The Coulomb smoothing width: friction −f·tanh(q̇/ε) with the form's ε;
/// without Coulomb friction the width changes nothing.
#[test]
fn coulomb_smoothing_sets_the_width() {
    let f = 0.2;
    let narrow = Forms {
        coulomb_smoothing: Some(0.005),
        ..Default::default()
    };
    let coulomb = vec![Effect::JointCoulomb { joint: 1, f }];
    let a = sim("2dof", coulomb.clone(), Forms::default(), false);
    let b = sim("2dof", coulomb, narrow.clone(), false);
    assert_eq!(a.plant.drives[0].coulomb_width, 0.01);
    assert_eq!(b.plant.drives[0].friction(0.005), -f * 1f64.tanh());
    assert!(a.recording != b.recording);
    assert_eq!(
        sim("2dof", vec![], Forms::default(), false).recording,
        sim("2dof", vec![], narrow, false).recording
    );
}

/// Newton's second law with a puck under every link CM: the drag on the
/// system is M ⁰a_cm = −c Σ_k ⁰v_k, v_k each link CM's inertial velocity
/// (from the independent kinematics).
#[test]
fn pucks_under_the_link_cms_drag_the_link_cms() {
    let c = 0.8;
    let forms = Forms {
        pucks: Some(PuckLayout::LinkCms),
        ..Default::default()
    };
    let r = sim("2dof", vec![Effect::PuckDrag { c }], forms, false);
    assert_eq!(r.plant.model.pucks().len(), 3);
    let direct = Direct::from_params(&Params::load(&repo("params/abv.toml")).unwrap());
    let m = r.plant.model.total_mass();
    for s in &r.samples {
        let (_, v, _, _) = direct.velocities(&s.y[..5], &s.y[5..10]);
        let sum = v.iter().fold(nalgebra::Vector2::zeros(), |a, w| {
            a + nalgebra::Vector2::new(w[0], w[1])
        });
        let expected = rotate(-s.y[2], sum * (-c / m));
        assert!((s.cm_acc0 - expected).norm() < 1e-12, "{} vs {}", s.cm_acc0, expected);
    }
}

/// Extra pucks are added to the layout; no puck means no drag; an extra
/// puck on a link the vehicle lacks is refused, naming the form.
#[test]
fn puck_layouts() {
    let drag = vec![Effect::PuckDrag { c: 0.8 }];
    let extra = Forms {
        extra_pucks: Some(vec![PuckAt {
            link: 0,
            at: [0.0, 0.0],
        }]),
        ..Default::default()
    };
    assert_eq!(sim("2dof", drag.clone(), extra, false).plant.model.pucks().len(), 6);
    let none = Forms {
        pucks: Some(PuckLayout::None),
        ..Default::default()
    };
    assert_eq!(
        sim("2dof", drag.clone(), none, false).recording,
        sim("2dof", vec![], Forms::default(), false).recording
    );
    let bad = Forms {
        extra_pucks: Some(vec![PuckAt {
            link: 5,
            at: [0.0, 0.0],
        }]),
        ..Default::default()
    };
    let e = simulate_run(&config("2dof", drag, bad, false), 0).unwrap_err();
    assert!(format!("{e:#}").contains("forms.extra_pucks[0].link = 5"), "{e:#}");
}

/// Encoder resolution: every reading is a whole number of counts of the
/// form's resolution, and finer than the 4096 counts/rev of today.
#[test]
fn encoder_counts_set_the_quantum() {
    let r = sim(
        "2dof",
        vec![],
        Forms {
            encoder_counts: Some(16384),
            ..Default::default()
        },
        true,
    );
    let count = |q: f64, n: f64| q / (std::f64::consts::TAU / n);
    let all = r.recording.q.iter().flatten();
    assert!(
        all.clone()
            .all(|&q| (count(q, 16384.0) - count(q, 16384.0).round()).abs() < 1e-6)
    );
    assert!(
        all.clone()
            .any(|&q| (count(q, 4096.0) - count(q, 4096.0).round()).abs() > 0.1)
    );
}

/// The H-bridge drive: the armature's voltage |R i + K_b q̇| never exceeds
/// the supply, it binds during the slew (below the current limit), and the
/// joints slew near the no-load speed V/K_b, which follows the true k_τ.
#[test]
fn back_emf_drive_obeys_the_supply() {
    let emf = Forms {
        controller: Some(ControllerForm::BackEmf),
        ..Default::default()
    };
    let (v, r_arm) = (forms::SUPPLY_VOLTAGE, forms::ARMATURE_RESISTANCE);
    let k1 = 7.2;
    let run = sim("2dof", vec![Effect::TorqueConstant { joint: 1, k_tau: k1 }], emf, false);
    let mut binds = 0;
    let mut top = [0.0f64; 2];
    for s in &run.samples {
        for j in 0..2 {
            let k = if j == 0 { k1 } else { 6.0 };
            let qd = s.y[8 + j];
            let volts = r_arm * s.current[j] + k * qd;
            assert!(volts.abs() <= v * (1.0 + 1e-12), "joint {}: {volts} V", j + 1);
            if volts.abs() > v - 1e-9 && s.current[j].abs() < 0.85 {
                binds += 1;
            }
            top[j] = top[j].max(qd.abs());
        }
    }
    assert!(binds > 20, "the supply limits the slew on {binds} samples");
    // The coupling torques of the other joint and the base can push a joint
    // a little past the no-load speed; the supply stops it near there.
    assert!(
        top[0] <= 1.05 * v / k1 && top[1] <= 1.05 * v / 6.0,
        "top speeds {top:?}"
    );
    let today = sim(
        "2dof",
        vec![Effect::TorqueConstant { joint: 1, k_tau: k1 }],
        Forms::default(),
        false,
    );
    let today_top = today.samples.iter().map(|s| s.y[9].abs()).fold(0.0, f64::max);
    assert!(
        today_top > v / 6.0 + 0.5,
        "today's motor curve lets joint 2 reach {today_top} rad/s"
    );
}

fn spacearm() -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(repo("."));
    c
}

/// `--form` and `[[extra]]` end to end: truth.json lists the forms (with
/// the defaults they depend on) and the extras (with `acts_on`), never an
/// extra under `effects`; without them it has neither key.
#[test]
fn simulate_records_forms_and_extras_in_truth() {
    let dir = tempfile::tempdir().unwrap();
    let effects = dir.path().join("effects.toml");
    std::fs::write(
        &effects,
        "[[effect]]\nid = \"thrust_scale\"\nk = 0.85\n\n[[extra]]\nid = \"tether\"\nanchor = [0.0, 0.0]\nat = [-0.121, 0.0]\nk = 0.5\n\n[[extra]]\nid = \"accel_scale\"\nk = 1.02\n",
    )
    .unwrap();
    let out = dir.path().join("sim");
    spacearm()
        .args([
            "simulate",
            "--experiment",
            "thruster",
            "--runs",
            "2",
            "--seed",
            "3",
            "--quiet",
        ])
        .args(["--form", "controller=back_emf", "--form", "initial_attitude=half_swing"])
        .args(["--form", "current_noise_after=0.004", "--effects"])
        .arg(&effects)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("truth.json")).unwrap()).unwrap();
    let f = &truth["forms"];
    assert_eq!(f["controller"], "back_emf");
    assert_eq!(f["supply_voltage"], 18.0);
    assert_eq!(f["armature_resistance"], 2.5);
    assert_eq!(f["initial_attitude"], "half_swing");
    assert_eq!(f["attitude_spread"], 0.5);
    assert_eq!(f["current_noise_after"], 0.004);
    assert!(f.get("pucks").is_none(), "only the forms that were set: {f}");
    assert!(truth["controller"].as_str().unwrap().contains("K_b = k_tau_true"));
    assert!(truth["runs"][0]["attitude_swing"].is_f64());
    assert_eq!(truth["effects"], serde_json::json!([{"id": "thrust_scale", "k": 0.85}]));
    let x = truth["extras"].as_array().unwrap();
    assert_eq!(x.len(), 2);
    assert_eq!(x[0]["id"], "tether");
    assert_eq!(x[0]["rest_length"], 0.0);
    assert_eq!(
        x[0]["acts_on"],
        serde_json::json!(["x_cm", "y_cm", "theta", "q1", "q2"])
    );
    assert!(x[0]["description"].as_str().unwrap().contains("linear spring"));
    assert_eq!(x[1]["acts_on"], serde_json::json!([]));
    assert_eq!(x[1]["sensor_fields"], serde_json::json!([6, 7]));

    let plain = dir.path().join("plain");
    spacearm()
        .args(["simulate", "--experiment", "2dof", "--runs", "1", "--quiet", "--out"])
        .arg(&plain)
        .assert()
        .success();
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plain.join("truth.json")).unwrap()).unwrap();
    assert!(truth.get("forms").is_none() && truth.get("extras").is_none());
}

/// Bad forms are refused with the key, the value and what was expected.
#[test]
fn simulate_refuses_bad_forms() {
    let dir = tempfile::tempdir().unwrap();
    for (form, says) in [
        (
            "coulomb_smoothing=0",
            "forms.coulomb_smoothing = 0: expected a positive",
        ),
        ("controller=pid", "pid"),
        ("slosh=1", "unknown form `slosh`"),
        ("armature_resistance=2", "needs forms.controller = \"back_emf\""),
        ("pucks", "expected KEY=VALUE"),
    ] {
        let out = spacearm()
            .args([
                "simulate",
                "--experiment",
                "2dof",
                "--runs",
                "1",
                "--quiet",
                "--form",
                form,
                "--out",
            ])
            .arg(dir.path().join("x"))
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(err.contains(says), "--form {form}: {err}");
    }
}
