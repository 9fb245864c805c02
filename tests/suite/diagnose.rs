//! The missing-physics diagnosis: each effect of the conventions' vocabulary
//! is found alone and in company, with its parameters; clean runs (ours, the
//! bundled ones, the independent simulator's, with and without sensor noise)
//! name nothing; a mismatch outside the vocabulary is reported as
//! unexplained, not forced onto an effect; the report speaks the vocabulary.

use crate::support;

use spacearm::diagnose::{Diagnosis, Options, diagnose_folder, report};
use spacearm::effects::Effect;
use spacearm::recording::{ColumnMap, ExperimentOverrides, read_runs, write_run};
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, output::write_folder, simulate};
use std::path::{Path, PathBuf};
use support::{abv, effect_sizes, effect_values as values, repo, same_effect_kind as same_kind};

/// Simulate `runs` runs of `experiment` with `effects` into a fresh folder.
fn sim_folder(name: &str, experiment: &str, effects: &[Effect], seed: u64, runs: usize) -> PathBuf {
    sim_folder_with(name, experiment, effects, seed, runs, false)
}

/// [`sim_folder`], optionally without sensor noise.
fn sim_folder_with(
    name: &str,
    experiment: &str,
    effects: &[Effect],
    seed: u64,
    runs: usize,
    noise_free: bool,
) -> PathBuf {
    sim_folder_spread(name, experiment, effects, &[], seed, runs, noise_free).0
}

/// [`sim_folder_with`] with a run-to-run `spread` of the effects; returns
/// the folder and each run's true effects.
fn sim_folder_spread(
    name: &str,
    experiment: &str,
    effects: &[Effect],
    spread: &[spacearm::effects::Spread],
    seed: u64,
    runs: usize,
    noise_free: bool,
) -> (PathBuf, Vec<Vec<Effect>>) {
    let dir = std::env::temp_dir().join(format!("spacearm-diagnose-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = SimConfig {
        spread: spread.to_vec(),
        experiment: experiment.into(),
        params: abv(),
        scenario: Scenario::load(&repo("params/scenario.toml")).expect("scenario"),
        effects: effects.to_vec(),
        extras: Vec::new(),
        seed,
        noise_free,
        tol: Default::default(),
    };
    let sims = simulate(&cfg, runs).expect("simulate");
    write_folder(
        &dir,
        &cfg,
        &sims,
        &repo("params/abv.toml"),
        &repo("params/scenario.toml"),
    )
    .expect("write folder");
    (dir, sims.into_iter().map(|s| s.effects).collect())
}

fn diagnose(dir: &Path) -> Diagnosis {
    support::diagnose_dir(dir)
}

/// The chapter-4 windows left unexplained, as "label ratio×".
fn unexplained_windows(d: &Diagnosis) -> Vec<String> {
    d.unexplained
        .iter()
        .map(|u| format!("{} {:.1}×", u.label, u.ratio))
        .collect()
}

/// Every true effect found with each parameter within `tol` of its size
/// (support::effect_sizes: the perturbation of a nominal value) or,
/// when `sigmas` is given, within that many of its own standard errors
/// (effects with overlapping signatures share their uncertainty); and
/// nothing else named.
fn assert_found_within(d: &Diagnosis, truth: &[Effect], tol: f64, sigmas: Option<f64>) {
    let found: Vec<Effect> = d.identification.found.iter().map(|f| f.effect).collect();
    for t in truth {
        let k = found
            .iter()
            .position(|f| same_kind(f, t))
            .unwrap_or_else(|| panic!("{}: {t:?} not found; found {found:?}", d.dir.display()));
        let (f, unc) = (&found[k], &d.identification.found[k].uncertainty);
        let names = spacearm::diagnose::parameter_names(f);
        let sizes = effect_sizes(t, &d.params);
        for (((a, b), name), size) in values(f).iter().zip(values(t)).zip(&names).zip(sizes) {
            let sigma = unc.get(name).copied().unwrap_or(0.0);
            let allowed = (tol * size).max(sigmas.map_or(0.0, |n| n * sigma));
            assert!(
                (a - b).abs() <= allowed,
                "{}: {f:?} against the truth {t:?} (σ {sigma:.3e}, tolerance {tol})",
                d.dir.display()
            );
        }
    }
    for f in &found {
        assert!(
            truth.iter().any(|t| same_kind(f, t)),
            "{}: {f:?} named but not in the truth {truth:?}",
            d.dir.display()
        );
    }
}

fn assert_found(d: &Diagnosis, truth: &[Effect], tol: f64) {
    assert_found_within(d, truth, tol, None)
}

fn assert_nothing(d: &Diagnosis) {
    let named: Vec<Effect> = d.identification.found.iter().map(|f| f.effect).collect();
    assert!(
        named.is_empty(),
        "{}: no effect was switched on, yet {named:?} named",
        d.dir.display()
    );
    // Nor is any mismatch located: no 0.2-s window beyond the noise.
    let spans: Vec<String> = d
        .located
        .iter()
        .map(|u| format!("{} {:.1}×", u.label, u.ratio))
        .collect();
    assert!(spans.is_empty(), "{}: clean runs, yet {spans:?}", d.dir.display());
    assert!(d.unexplained.is_empty(), "{}", d.dir.display());
    let failing: Vec<String> = d
        .identification
        .failing()
        .iter()
        .map(|c| format!("{} {:.1}", c.what, c.ratio))
        .collect();
    assert!(
        failing.is_empty(),
        "{}: physics checks fail on clean runs: {failing:?}",
        d.dir.display()
    );
}

/// Each effect of the vocabulary that the 2-DOF runs can show, alone: named,
/// with its parameters within 15 % of the effect's size, and nothing else
/// named.
#[test]
fn each_effect_alone_is_found_with_its_parameters() {
    let cases: Vec<(&str, Effect)> = vec![
        ("viscous1", Effect::JointViscous { joint: 1, b: 0.08 }),
        ("viscous2", Effect::JointViscous { joint: 2, b: 0.04 }),
        ("coulomb1", Effect::JointCoulomb { joint: 1, f: 0.15 }),
        ("coulomb2", Effect::JointCoulomb { joint: 2, f: 0.1 }),
        ("drag", Effect::PuckDrag { c: 0.3 }),
        ("tilt", Effect::TableTilt { gx: 0.01, gy: -0.005 }),
        ("kt1", Effect::TorqueConstant { joint: 1, k_tau: 7.2 }),
        ("kt2", Effect::TorqueConstant { joint: 2, k_tau: 5.0 }),
        ("clip", Effect::CurrentClip { i_max: 0.6 }),
        ("imu", Effect::ImuOffset { x: -0.09, y: 0.03 }),
        ("bias", Effect::GyroBias { bias: 0.5 }),
        ("inertia0", Effect::InertiaError { link: 0, inertia: 0.30 }),
        (
            "inertia1",
            Effect::InertiaError {
                link: 1,
                inertia: 0.018,
            },
        ),
        (
            "inertia2",
            Effect::InertiaError {
                link: 2,
                inertia: 0.0075,
            },
        ),
        ("delay", Effect::EncoderDelay { samples: 2 }),
    ];
    for (name, e) in cases {
        let dir = sim_folder(name, "2dof", &[e], 42, 10);
        let d = diagnose(&dir);
        assert_found(&d, &[e], 0.15);
        assert!(
            d.identification.failing().is_empty(),
            "{name}: checks still fail with the effect fitted"
        );
        // A delay or a clip is a whole alternative fit: it must have
        // predicted the runs held out of its fit better.
        for f in &d.identification.found {
            if matches!(f.effect, Effect::EncoderDelay { .. } | Effect::CurrentClip { .. }) {
                assert!(f.cv.1 < f.cv.0, "{name}: held-out score {:?}", f.cv);
            }
        }
        // Nothing else is reported: no mismatch is left unexplained.
        let left = unexplained_windows(&d);
        assert!(left.is_empty(), "{name}: unexplained with the effect fitted: {left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Effects in company, including ones whose signatures overlap (viscous and
/// Coulomb friction on one joint; a torque constant and a link inertia):
/// each within 15 % or 3 of its standard errors.
#[test]
fn effects_in_pairs_are_told_apart() {
    let cases: Vec<(&str, Vec<Effect>)> = vec![
        (
            "visc-drag",
            vec![Effect::JointViscous { joint: 1, b: 0.08 }, Effect::PuckDrag { c: 0.3 }],
        ),
        (
            "kt-coulomb",
            vec![
                Effect::TorqueConstant { joint: 1, k_tau: 7.2 },
                Effect::JointCoulomb { joint: 2, f: 0.1 },
            ],
        ),
        (
            "tilt-bias",
            vec![
                Effect::TableTilt { gx: 0.01, gy: -0.005 },
                Effect::GyroBias { bias: 0.5 },
            ],
        ),
        (
            "imu-inertia0",
            vec![
                Effect::ImuOffset { x: -0.09, y: 0.03 },
                Effect::InertiaError { link: 0, inertia: 0.3 },
            ],
        ),
        (
            "delay-visc",
            vec![
                Effect::EncoderDelay { samples: 2 },
                Effect::JointViscous { joint: 1, b: 0.08 },
            ],
        ),
        (
            "clip-drag",
            vec![Effect::CurrentClip { i_max: 0.6 }, Effect::PuckDrag { c: 0.3 }],
        ),
        (
            "visc-coulomb1",
            vec![
                Effect::JointViscous { joint: 1, b: 0.08 },
                Effect::JointCoulomb { joint: 1, f: 0.15 },
            ],
        ),
        (
            "kt2-inertia1",
            vec![
                Effect::TorqueConstant { joint: 2, k_tau: 5.0 },
                Effect::InertiaError {
                    link: 1,
                    inertia: 0.018,
                },
            ],
        ),
    ];
    for (name, e) in cases {
        let dir = sim_folder(name, "2dof", &e, 42, 10);
        let d = diagnose(&dir);
        if name == "visc-coulomb1" {
            // Issue 21's rule for both frictions on one joint: each named
            // within 15 %, or the one not named reported ambiguous with its
            // reasons (never named wrongly as if certain).
            let named: Vec<Effect> = e
                .iter()
                .copied()
                .filter(|t| d.identification.found.iter().any(|f| same_kind(&f.effect, t)))
                .collect();
            assert!(!named.is_empty(), "{name}: neither friction named");
            assert_found_within(&d, &named, 0.15, Some(3.0));
            for t in e.iter().filter(|t| !named.iter().any(|n| same_kind(n, t))) {
                assert!(
                    d.identification
                        .ambiguous
                        .iter()
                        .any(|a| same_kind(&a.found.effect, t) && !a.reasons.is_empty()),
                    "{name}: {t:?} neither named nor reported ambiguous"
                );
            }
        } else {
            assert_found_within(&d, &e, 0.15, Some(3.0));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The 1-DOF and thruster experiments: a braced joint 2 and a firing
/// thruster are part of the model, not effects.
#[test]
fn other_experiments() {
    let cases: Vec<(&str, &str, Vec<Effect>)> = vec![
        ("1dof-clean", "1dof", vec![]),
        ("1dof-viscous", "1dof", vec![Effect::JointViscous { joint: 1, b: 0.08 }]),
        ("1dof-drag", "1dof", vec![Effect::PuckDrag { c: 0.3 }]),
        ("thr-clean", "thruster", vec![]),
        ("thr-drag", "thruster", vec![Effect::PuckDrag { c: 0.3 }]),
        ("thr-tilt", "thruster", vec![Effect::TableTilt { gx: 0.01, gy: -0.005 }]),
    ];
    for (name, exp, e) in cases {
        let dir = sim_folder(name, exp, &e, 7, 10);
        let d = diagnose(&dir);
        assert_found(&d, &e, 0.15);
        if e.is_empty() {
            assert_nothing(&d);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Strong Coulomb friction on the 1-DOF runs (f = 0.5 N m, the issue's
/// case): after the swing the joint creeps toward its target for seconds,
/// with its friction holding against the drive at the edge of its band.
/// That friction is an unknown within ±f, not noise: f is named within
/// 15 %, the joint's momentum check passes with it, and no window of the
/// chapter-4 comparison is left unexplained.
#[test]
fn strong_coulomb_friction_on_a_settling_joint_is_named() {
    let e = Effect::JointCoulomb { joint: 1, f: 0.5 };
    for seed in [10, 20] {
        let dir = sim_folder(&format!("1dof-coulomb-{seed}"), "1dof", &[e], seed, 6);
        let d = diagnose(&dir);
        assert_found(&d, &[e], 0.15);
        let failing: Vec<String> = d.identification.failing().iter().map(|c| c.what.clone()).collect();
        assert!(
            failing.is_empty(),
            "seed {seed}: checks still fail with f fitted: {failing:?}"
        );
        // Nor does the chapter-4 comparison leave the settling unexplained:
        // at low speed the friction's sign comes from a longer local fit of
        // the encoder, not from its differenced rate (0 or ±1 count a step).
        let left = unexplained_windows(&d);
        assert!(left.is_empty(), "seed {seed}: unexplained with f fitted: {left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Clean runs name nothing and pass every physics check: ours (bundled),
/// and the independent simulator's, with sensor noise and without.
#[test]
fn clean_runs_name_nothing() {
    for exp in ["1dof", "2dof", "thruster"] {
        assert_nothing(&diagnose(&repo(&format!("data/clean/{exp}"))));
    }
    let samples = support::samples();
    // No experiment.toml there: the experiment is inferred from the runs.
    for (dir, exp) in [
        ("clean-1dof", "1dof"),
        ("clean-2dof", "2dof"),
        ("clean-thruster", "thruster"),
        ("noisefree-2dof", "2dof"),
    ] {
        let d = diagnose(&samples.join(dir));
        assert_eq!(d.experiment.kind.name(), exp, "{dir}: experiment inferred wrongly");
        assert!(d.experiment.inferred.is_some());
        assert_nothing(&d);
    }
}

/// The independent simulator's viscous-friction sample, read blind: both
/// joints' b within 15 % of its truth.json, nothing else named.
#[test]
fn independent_viscous_sample_is_recovered() {
    let dir = support::samples().join("viscous-2dof");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    let effects: Vec<Effect> = serde_json::from_value(truth["effects"].clone()).expect("truth effects");
    assert_eq!(effects.len(), 2);
    assert_found(&diagnose(&dir), &effects, 0.15);
}

/// The bundled thesis-like data: all seven effects the thesis suspected.
#[test]
fn bundled_data_names_the_thesis_suspects() {
    let dir = repo("data/2dof");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    let effects: Vec<Effect> = serde_json::from_value(truth["effects"].clone()).expect("truth effects");
    assert_eq!(effects.len(), 7);
    let d = diagnose(&dir);
    // Each of the seven is named within 15 %, or reported as ambiguous with
    // its reasons, and at least five are named; nothing else is named. The
    // viscous/Coulomb split of joint 2 is the weak one: the two correlate at
    // −0.78, the Coulomb part moves with the window of the momentum rows
    // beyond its noise (an honest floor), and the viscous part sits near the
    // 5σ rule (4.7σ with the noise levels read clear of the friction band,
    // 2026-12-20; named before).
    let named: Vec<Effect> = effects
        .iter()
        .copied()
        .filter(|t| d.identification.found.iter().any(|f| same_kind(&f.effect, t)))
        .collect();
    assert!(named.len() >= 5, "named {named:?}");
    assert_found(&d, &named, 0.15);
    for t in &effects {
        let amb = d
            .identification
            .ambiguous
            .iter()
            .find(|a| same_kind(&a.found.effect, t));
        assert!(
            named.iter().any(|n| same_kind(n, t)) || amb.is_some_and(|a| !a.reasons.is_empty()),
            "{t:?} neither named nor reported as ambiguous"
        );
    }
    assert!(
        d.identification.failing().is_empty(),
        "{:?}",
        d.identification.failing()
    );
    // The fit improves on held-out runs where the effects act: the
    // accelerations of the joints and the base (friction, torque constants)
    // and the integrated base position (drag: its force, ~1e-3 m/s² on the
    // CM, is below the accelerometer's noise but moves the base by cm).
    for ch in ["theta_dd", "q1_dd", "q2_dd", "base_x", "base_y", "theta"] {
        let b = d
            .accelerations
            .iter()
            .chain(&d.positions)
            .find(|b| b.channel == ch)
            .unwrap_or_else(|| panic!("no {ch}"));
        assert!(
            b.after < 0.5 * b.before,
            "{ch}: held-out RMS {} → {}",
            b.before,
            b.after
        );
    }
}

/// The machine-readable report: every effect is a valid entry of the
/// vocabulary once the report's own additions are removed.
#[test]
fn json_effects_are_in_the_vocabulary() {
    let truth = [Effect::JointViscous { joint: 2, b: 0.04 }, Effect::PuckDrag { c: 0.3 }];
    let dir = sim_folder("json", "2dof", &truth, 3, 6);
    let d = diagnose(&dir);
    let j = report::json(&d);
    let effects = j["effects"].as_array().expect("effects array");
    assert_eq!(effects.len(), 2, "{j:#}");
    for e in effects {
        let mut e = e.clone();
        let obj = e.as_object_mut().unwrap();
        assert!(obj.remove("uncertainty").is_some() && obj.remove("evidence").is_some());
        let parsed: Effect = serde_json::from_value(e.clone()).unwrap_or_else(|err| panic!("{e}: {err}"));
        parsed.check(2).expect("valid effect");
    }
    assert!(
        j["unexplained"].as_array().expect("unexplained array").is_empty(),
        "{:#}",
        j["unexplained"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A mismatch outside the vocabulary (the gyro's scale 5 % high, the
/// accelerometer's x scale 10 % high) is not forced onto an effect: nothing
/// is named and the report says what stays unexplained.
#[test]
fn non_vocabulary_mismatch_is_reported_unexplained() {
    let src = sim_folder("scale-src", "2dof", &[], 42, 10);
    for (what, gyro, accel) in [("gyro-scale", 1.05, 1.0), ("accel-scale", 1.0, 1.1)] {
        let dst = std::env::temp_dir().join(format!("spacearm-diagnose-{}-{what}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dst);
        std::fs::create_dir_all(&dst).unwrap();
        std::fs::copy(src.join("experiment.toml"), dst.join("experiment.toml")).unwrap();
        // Paths in experiment.toml are relative to it, and dst sits beside src.
        for mut r in read_runs(&src, &ColumnMap::data_txt()).unwrap().runs {
            r.gyro_rate.iter_mut().for_each(|g| *g *= gyro);
            r.accel_x.iter_mut().for_each(|a| *a *= accel);
            write_run(&dst.join(r.source.file_name().unwrap()), &r).unwrap();
        }
        let d = diagnose(&dst);
        let named: Vec<Effect> = d.identification.found.iter().map(|f| f.effect).collect();
        assert!(
            named.is_empty(),
            "{what}: {named:?} named for a mismatch outside the vocabulary"
        );
        let j = report::json(&d);
        assert!(
            !j["unexplained"].as_array().unwrap().is_empty(),
            "{what}: nothing reported unexplained"
        );
        assert!(
            report::markdown(&d).contains("No effect of the vocabulary explains"),
            "{what}"
        );
        let _ = std::fs::remove_dir_all(&dst);
    }
    let _ = std::fs::remove_dir_all(&src);
}

/// Output error with the exact physics: on noise-free runs with viscous
/// friction in joint 1 and a wrong torque constant in joint 2, the
/// refinement started 20 % off the truth returns to it and predicts the
/// held-out fold several times better. This checks that the augmented
/// integration (friction as an extra generalized force, the torque constant
/// in the drive) and the simulator's plant are the same physics.
#[test]
fn output_error_refinement_returns_to_the_truth_on_noise_free_runs() {
    use spacearm::diagnose::{Found, refine};
    let truth = [
        Effect::JointViscous { joint: 1, b: 0.1 },
        Effect::TorqueConstant { joint: 2, k_tau: 6.5 },
    ];
    let dir = sim_folder_with("oe", "2dof", &truth, 41, 4, true);
    let experiment = spacearm::recording::resolve(&dir, &ExperimentOverrides::default(), &repo("params/abv.toml"))
        .expect("experiment");
    let params = abv();
    let runs: Vec<_> = read_runs(&dir, &experiment.columns)
        .expect("runs")
        .runs
        .into_iter()
        .map(|r| {
            let (m, _) = spacearm::analysis::run_model(&params, &experiment, &r).expect("model");
            (r, m)
        })
        .collect();
    let start = [
        Effect::JointViscous { joint: 1, b: 0.08 },
        Effect::TorqueConstant { joint: 2, k_tau: 7.8 },
    ];
    let found: Vec<Found> = start
        .iter()
        .map(|e| Found {
            effect: *e,
            uncertainty: Default::default(),
            z: f64::NAN,
            delta_chi2: f64::NAN,
            cv: (f64::NAN, f64::NAN),
            label: String::new(),
            evidence: Default::default(),
            between_runs: None,
        })
        .collect();
    let r = refine::refine(&runs, &params, &experiment, &found).expect("refinement");
    assert!(r.adopted, "{r:#?}");
    assert!(r.held_out_output < 0.2 * r.held_out_equation, "{r:#?}");
    for (p, t) in r.parameters.iter().zip([0.1, 6.5]) {
        assert!(
            (p.output - t).abs() < 0.02 * t,
            "{} = {} against the truth {t}",
            p.name,
            p.output
        );
    }
    let mut found = found;
    r.apply(&mut found);
    assert!(matches!(found[0].effect, Effect::JointViscous { joint: 1, b } if (b - 0.1).abs() < 0.002));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--output-error` on noisy runs: the refinement is reported beside the
/// equation-error estimate (Markdown table, JSON `fit.output_error`), and
/// the reported effect is whichever estimate the held-out rule kept.
#[test]
fn the_output_error_refinement_is_reported() {
    let truth = [Effect::JointViscous { joint: 1, b: 0.1 }];
    let dir = sim_folder("oe-report", "2dof", &truth, 43, 6);
    let d = diagnose_folder(
        &dir,
        &ExperimentOverrides::default(),
        &repo("params/abv.toml"),
        &Options {
            output_error: true,
            ..Options::default()
        },
        true,
        &|| {},
    )
    .expect("diagnosis");
    let r = d
        .refinement
        .as_ref()
        .expect("a motion effect was found, so it is refined");
    let p = &r.parameters[0];
    assert_eq!(
        (p.effect.as_str(), p.index, p.name.as_str()),
        ("joint_viscous", Some(1), "b")
    );
    let reported = match d.identification.found[0].effect {
        Effect::JointViscous { b, .. } => b,
        ref e => panic!("found {e:?}"),
    };
    assert_eq!(reported, if r.adopted { p.output } else { p.equation });
    assert!(report::markdown(&d).contains("## Output-error refinement"));
    let json = report::json(&d);
    assert_eq!(json["fit"]["output_error"]["parameters"][0]["name"], "b");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A drag of the independent simulator's size (0.8 N s/m, its samples use
/// 0.6-0.8) differing between runs by ±40 % (1σ, issue 21): named once,
/// the runs' mean within 15 %, a spread within 35 % of the runs' own
/// standard deviation, `spread` and `per_run` in the JSON and the spread in
/// the sentence; the same drag in every run claims none.
#[test]
fn a_drag_that_differs_between_runs_is_named_with_its_spread() {
    drag_spread_case(0.8, 0.32, 0.15);
}

/// A drag that differs between runs by ±40 % (1σ, issue 21): named once,
/// with the runs' mean within 15 %, said to vary with a spread within 35 %
/// of the runs' own standard deviation, `spread` and `per_run` in the JSON
/// and the spread in the sentence; the same drag in every run claims none.
#[test]
fn a_strong_drag_that_differs_between_runs_is_named_with_its_spread() {
    drag_spread_case(3.0, 1.2, 0.5);
}

fn drag_spread_case(c0: f64, s0: f64, min_sd: f64) {
    let truth = [Effect::PuckDrag { c: c0 }];
    let spread = vec![spacearm::effects::Spread::from([("c".to_string(), s0)])];
    let (dir, per_run) = sim_folder_spread(&format!("drag-spread-{c0}"), "2dof", &truth, &spread, 905, 6, false);
    let d = diagnose(&dir);
    let c: Vec<f64> = per_run
        .iter()
        .map(|r| match r[0] {
            Effect::PuckDrag { c } => c,
            ref e => panic!("{e:?}"),
        })
        .collect();
    let mean = c.iter().sum::<f64>() / c.len() as f64;
    let sd = (c.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (c.len() - 1) as f64).sqrt();
    assert!(sd > min_sd, "the draw must differ between runs: {c:?}");
    let f = d
        .identification
        .found
        .iter()
        .find(|f| matches!(f.effect, Effect::PuckDrag { .. }))
        .unwrap_or_else(|| panic!("drag not named: {:?}", d.identification.found));
    let Effect::PuckDrag { c: named } = f.effect else {
        unreachable!()
    };
    assert!(
        (named - mean).abs() <= 0.15 * mean,
        "c {named} against the runs' mean {mean}"
    );
    let v = f.between_runs.as_ref().expect("tested between runs");
    assert!(v.varies, "{v:?}");
    assert!(
        (v.spread[0] - sd).abs() <= 0.35 * sd,
        "spread {} against the runs' {sd}",
        v.spread[0]
    );
    assert!(
        f.uncertainty["c"] >= 0.8 * sd / 6f64.sqrt(),
        "the σ of the mean includes the spread: {:?}",
        f.uncertainty
    );
    let json = report::json(&d);
    let e = json["effects"]
        .as_array()
        .expect("effects")
        .iter()
        .find(|e| e["id"] == "puck_drag")
        .expect("drag in the JSON");
    assert!(e["spread"]["c"].as_f64().is_some_and(|s| s > 0.0), "{e}");
    assert_eq!(e["per_run"].as_object().map(|o| o.len()), Some(6), "{e}");
    assert!(report::markdown(&d).contains("varying by ±"));
    let _ = std::fs::remove_dir_all(&dir);
    // The same drag in every run: one value fits all runs.
    let dir = sim_folder(
        &format!("drag-constant-{c0}"),
        "2dof",
        &[Effect::PuckDrag { c: mean }],
        905,
        6,
    );
    let d = diagnose(&dir);
    assert_found(&d, &[Effect::PuckDrag { c: mean }], 0.15);
    let v = d.identification.found[0].between_runs.as_ref().expect("tested");
    assert!(!v.varies, "a spread claimed where none is: {v:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
