//! The alternate analysis (thesis §4.6): integration against recorded
//! positions with measured, PD and fitted torques.

use crate::support;

use spacearm::effects::Effect;
use spacearm::integrate::fit::current_noise_envelope;
use spacearm::integrate::folder::{Choice, Settings, integrate_recording};
use spacearm::integrate::{IntegrateOptions, PdVariant, TorqueLaw, fill_gaps, integrate_run, prepare, thesis_pd};
use spacearm::math::Vec2;
use spacearm::model::{Assembly, Model, Workspace};
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::recording::Recording;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate_run};
use support::repo;

fn params() -> Params {
    Params::load(&repo("params/abv.toml")).unwrap()
}

fn sim(effects: Vec<Effect>, noise_free: bool, index: usize) -> Recording {
    let cfg = SimConfig {
        spread: vec![],
        experiment: "2dof".into(),
        params: params(),
        scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
        effects,
        extras: Vec::new(),
        seed: 77,
        noise_free,
        tol: Tolerances::default(),
    };
    simulate_run(&cfg, index).unwrap().recording
}

fn model() -> Model {
    Model::new(&params(), &Assembly::default()).unwrap()
}

fn only(choices: Vec<Choice>) -> Settings {
    Settings {
        choices,
        ..Default::default()
    }
}

/// A run with no effect, integrated from its recorded initial state with its
/// recorded currents, reproduces its recorded angles: with perfect sensors
/// to the accuracy of interpolating the currents between lines (< 0.05 rad),
/// and with the real sensors within three times what the current sensors'
/// own noise explains (Monte Carlo over that noise).
#[test]
fn measured_currents_reproduce_a_clean_run_within_the_noise() {
    let m = model();
    for noise_free in [true, false] {
        for run in 0..3 {
            let rec = sim(vec![], noise_free, run);
            let r = integrate_recording(&m, &[], &rec, &only(vec![Choice::Measured])).unwrap();
            let err = |c: &str| r.results[0].rms.iter().find(|x| x.0 == c).unwrap().1;
            if noise_free {
                // Exact currents: what remains is the linear interpolation of
                // the torque between lines, integrated open-loop for 3.5 s.
                assert!(
                    r.results[0].rms_joints < 0.05,
                    "noise-free run {run}: {:.4} rad",
                    r.results[0].rms_joints
                );
                // The base follows from momentum conservation: within millimetres.
                for (c, lim) in [("base_x", 0.005), ("base_y", 0.005), ("theta", 0.01)] {
                    assert!(err(c) < lim, "noise-free run {run}: {c} {:.4}", err(c));
                }
            } else {
                // Every channel, base included, within what the current
                // sensors' own noise explains (a Monte Carlo of it), plus
                // ARToolkit's noise on the base.
                let env = r.noise_envelope.unwrap();
                assert!(
                    r.results[0].rms_joints < 3.0 * env,
                    "noisy run {run}: {:.4} rad against a noise envelope of {env:.4} rad",
                    r.results[0].rms_joints
                );
                for (c, e) in &r.noise_envelopes {
                    let vision = if c.starts_with("base_") { 0.001 } else { 0.005 };
                    assert!(
                        err(c) < 3.0 * e + vision,
                        "noisy run {run}: {c} {:.4} against an envelope of {e:.4}",
                        err(c)
                    );
                }
            }
        }
    }
}

/// On clean simulated data the fitted PD law recovers the simulator's
/// controller: gains within 2 %, torque limit = k_τ × 0.9 A within 1 %.
#[test]
fn fitted_gains_recover_the_controller() {
    let m = model();
    for run in 0..2 {
        let rec = sim(vec![], false, run);
        let r = integrate_recording(&m, &[], &rec, &only(vec![Choice::Fitted])).unwrap();
        let fit = r.fit.unwrap();
        let get = |n: &str| fit.params.iter().find(|p| p.name == n).unwrap().value;
        for (name, truth, tol) in [
            ("kp1", 25.0, 0.02),
            ("kd1", 2.0, 0.02),
            ("kp2", 12.0, 0.02),
            ("kd2", 0.8, 0.02),
            ("tau_max1", 5.4, 0.01),
            ("tau_max2", 5.4, 0.01),
        ] {
            assert!(
                (get(name) - truth).abs() <= tol * truth,
                "run {run}: {name} = {} (truth {truth})",
                get(name)
            );
        }
        assert!(r.fit_limited, "the drives saturate: a limit must be kept");
        assert!(
            r.results[0].rms_joints < 0.002,
            "fitted law tracks to {:.4} rad",
            r.results[0].rms_joints
        );
    }
}

/// Momentum conservation: the integrated state of a free-floating run (no
/// thrust) keeps linear momentum and angular momentum about the CM.
#[test]
fn integrated_state_conserves_momentum() {
    let m = model();
    let rec = sim(vec![], false, 0);
    let p = prepare(&m, &[], &rec, &IntegrateOptions::default()).unwrap();
    let law = TorqueLaw::Pd(thesis_pd(
        &spacearm::integrate::THESIS_GAINS,
        &p.q_ss,
        PdVariant::Corrected,
    ));
    let tr = integrate_run(
        &m,
        &p,
        &law,
        &Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        },
    )
    .unwrap();
    let mut ws = Workspace::new();
    let d = 5;
    let l_of = |ws: &mut Workspace, y: &[f64]| {
        ws.update(&m, &y[3..d], &y[d + 2..2 * d]);
        ws.angular_momentum(&m)
    };
    let l0 = l_of(&mut ws, &tr.states[0]);
    let v0 = Vec2::new(tr.states[0][d], tr.states[0][d + 1]);
    for y in &tr.states {
        let l = l_of(&mut ws, y);
        assert!((l - l0).abs() < 1e-8 * (1.0 + l0.abs()), "L {l0} → {l}");
        assert!((Vec2::new(y[d], y[d + 1]) - v0).norm() < 1e-12);
    }
    assert!((tr.q[0][tr.q[0].len() - 1] - tr.q[0][0]).abs() > 1.0, "the arm moved");
}

/// Where the recorded torques under-read (a torque-constant error, or
/// clipped current readings), the measured torques drift away from the
/// recording, the fitted law tracks it, and the report says so.
#[test]
fn under_reading_torques_drift_and_the_report_says_so() {
    let m = model();
    for effects in [
        vec![
            Effect::TorqueConstant { joint: 1, k_tau: 7.5 },
            Effect::TorqueConstant { joint: 2, k_tau: 7.5 },
        ],
        vec![Effect::CurrentClip { i_max: 0.6 }],
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let cfg = SimConfig {
            spread: vec![],
            experiment: "2dof".into(),
            params: params(),
            scenario: Scenario::load(&repo("params/scenario.toml")).unwrap(),
            effects: effects.clone(),
            extras: Vec::new(),
            seed: 5,
            noise_free: false,
            tol: Tolerances::default(),
        };
        let runs = spacearm::sim::simulate(&cfg, 3).unwrap();
        spacearm::sim::output::write_folder(
            tmp.path(),
            &cfg,
            &runs,
            &repo("params/abv.toml"),
            &repo("params/scenario.toml"),
        )
        .unwrap();
        let fi = spacearm::integrate::folder::integrate_folder(
            tmp.path(),
            &Default::default(),
            &repo("params/abv.toml"),
            &Settings::default(),
            true,
            &|| {},
        )
        .unwrap();
        for r in &fi.runs {
            let meas = r
                .results
                .iter()
                .find(|c| c.choice == Choice::Measured)
                .unwrap()
                .rms_joints;
            let fit = r
                .results
                .iter()
                .find(|c| c.choice == Choice::Fitted)
                .unwrap()
                .rms_joints;
            // Each run beyond the noise; the folder's median (the verdict) beyond three times it.
            assert!(
                meas > 1.5 * r.noise_envelope.unwrap(),
                "{effects:?}: measured {meas:.4} vs envelope {:.4}",
                r.noise_envelope.unwrap()
            );
            assert!(fit < 0.02, "{effects:?}: fitted {fit:.4}");
        }
        let verdict = spacearm::integrate::output::verdict(&fi).join(" ");
        assert!(verdict.contains("do not reproduce the motion"), "{verdict}");
        if matches!(effects[0], Effect::TorqueConstant { .. }) {
            assert!(verdict.contains("read low"), "{verdict}");
        }
    }
    let _ = m;
}

/// The thesis's printed τ₂ uses q̇₁; the corrected law uses q̇₂.
#[test]
fn pd_variants_differ_in_the_rate_of_joint_two() {
    let q_ss = [0.5, -0.5];
    let mut t = [0.0; 2];
    thesis_pd(&spacearm::integrate::THESIS_GAINS, &q_ss, PdVariant::Printed).torque(&[0.5, -0.5], &[1.0, 0.0], &mut t);
    assert_eq!(t, [-7.0, -8.0]);
    thesis_pd(&spacearm::integrate::THESIS_GAINS, &q_ss, PdVariant::Corrected).torque(
        &[0.5, -0.5],
        &[1.0, 0.0],
        &mut t,
    );
    assert_eq!(t, [-7.0, 0.0]);
}

/// Dropouts are filled linearly and marked.
#[test]
fn gaps_are_filled_and_marked() {
    let (v, f) = fill_gaps(&[1.0, f64::NAN, f64::NAN, 4.0, f64::NAN]);
    assert_eq!(v, vec![1.0, 2.0, 3.0, 4.0, 4.0]);
    assert_eq!(f, vec![false, true, true, false, true]);
}

#[test]
fn noise_envelope_is_zero_without_noise() {
    let m = model();
    let rec = sim(vec![], true, 0);
    let p = prepare(&m, &[], &rec, &IntegrateOptions::default()).unwrap();
    // Without sensor noise only the controller's microampere corrections at rest remain.
    assert!(current_noise_envelope(&m, &p, &Tolerances::default(), 3, 1) < 1e-4);
}
