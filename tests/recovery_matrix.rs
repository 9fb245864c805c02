//! The diagnosis's recovery matrix: robustness, not only recovery.
//!
//! Every effect of the vocabulary at the stronger magnitudes the thesis
//! suspected and beyond (drag c = 3 N s/m, Coulomb f = 0.5 N m, tilt
//! 3 mrad), and four kinds of physics outside the vocabulary (a tether, a
//! constant force fixed in the body, a joint spring, an accelerometer scale
//! error), each simulated under several model forms that differ in the
//! field: the drive (an H-bridge with back-EMF instead of a motor curve),
//! the friction's smoothing width, the current noise after the clip, the
//! spread of the initial attitude (similar attitudes, which make some
//! model errors point the same way in every run), the puck layout and the
//! encoder resolution. Clean runs under each form too.
//!
//! A vocabulary case is *right* when the effects named are exactly the ones
//! switched on, each parameter within 15 % of the effect's size. A *false
//! positive* is any named effect that was not switched on. A case outside
//! the vocabulary is right when nothing is named and it is reported as
//! unexplained (outside the vocabulary) with the coordinates the force acts
//! on (its dominant ones, and none it does not act on).
//!
//! `recovery_matrix_smoke` runs a subset with the rest of `cargo test`;
//! the whole matrix is `#[ignore]`d (about 5 minutes on two cores):
//! `scripts/recovery-matrix.sh` runs it and writes its table, which
//! BENCHMARKS.md quotes.

mod support;

use rayon::prelude::*;
use spacearm::diagnose::{Identification, Inputs, identify, select::Thresholds};
use spacearm::effects::Effect;
use spacearm::recording::{ColumnMap, Experiment, ExperimentKind, Recording};
use spacearm::sim::extras::Extra;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{SimConfig, simulate};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use support::{abv, effect_sizes, effect_values, repo, same_effect_kind};

/// A parameter is right within this fraction of the effect's size.
const TOLERANCE: f64 = 0.15;
/// Runs per folder.
const RUNS: usize = 6;

/// The model forms, as `--form` overrides of the scenario. A lab describes
/// its own vehicle, so where a form moves the pucks, the analysis is given
/// a parameter file with that layout (the layout left out of the parameters
/// is a parameter error outside the vocabulary: `puck_layout_mismatch`).
fn forms() -> Vec<(&'static str, Vec<&'static str>)> {
    vec![
        ("default", vec![]),
        (
            "back-EMF drive, ε 0.005, noise after the clip, half-swing attitudes",
            vec![
                "controller=back_emf",
                "coulomb_smoothing=0.005",
                "current_noise_before=0.012",
                "current_noise_after=0.004",
                "initial_attitude=half_swing",
            ],
        ),
        (
            "similar attitudes (±0.2 rad)",
            vec!["initial_attitude=around", "attitude_centre=0.4", "attitude_spread=0.2"],
        ),
        ("pucks at the link CMs", vec!["pucks=link_cms"]),
        ("1024-count encoders", vec!["encoder_counts=1024"]),
    ]
}

#[derive(Clone)]
struct Case {
    group: String,
    form: usize,
    experiment: &'static str,
    effects: Vec<Effect>,
    extras: Vec<Extra>,
    seed: u64,
    /// The pucks are moved by the form but the analysis is given the
    /// nominal layout.
    layout_unknown: bool,
}

struct Outcome {
    right: bool,
    false_positive: bool,
    missed: bool,
    /// Reported as unexplained (clean: a false alarm; outside: expected).
    unexplained: bool,
    worst_error: f64,
    errors: Vec<f64>,
    note: String,
}

fn experiment(kind: &str) -> Experiment {
    let kind = ExperimentKind::from_name(kind).expect("kind");
    let (thrusters, locks) = kind.preset();
    Experiment {
        kind,
        params_path: repo("params/abv.toml"),
        thrusters,
        locks,
        columns: ColumnMap::data_txt(),
        inferred: None,
        warnings: Vec::new(),
        glitches: Vec::new(),
    }
}

/// The nominal parameters with the simulator's `pucks=link_cms` layout.
fn params_with_pucks_at_link_cms() -> spacearm::params::Params {
    let mut p = abv();
    p.file.pucks = spacearm::sim::pucks_at_link_cms(&p);
    p
}

fn identify_case(c: &Case, scenario: &Scenario) -> Identification {
    let form = &forms()[c.form].1;
    // The analysis is told the vehicle's puck layout, unless the case is one
    // of the layout left out of the parameters.
    let analysis_params = if form.contains(&"pucks=link_cms") && !c.layout_unknown {
        params_with_pucks_at_link_cms()
    } else {
        abv()
    };
    let params = abv();
    let mut s = scenario.clone();
    let overrides: Vec<String> = form.iter().map(|x| x.to_string()).collect();
    s.forms = s.forms.with_overrides(&overrides).expect("form");
    let cfg = SimConfig {
        spread: vec![],
        experiment: c.experiment.into(),
        params: params.clone(),
        scenario: s,
        effects: c.effects.clone(),
        extras: c.extras.clone(),
        seed: c.seed,
        noise_free: false,
        tol: Default::default(),
    };
    let runs = simulate(&cfg, RUNS).expect("simulate");
    let exp = experiment(c.experiment);
    let pairs: Vec<(Recording, spacearm::model::Model)> = runs
        .into_iter()
        .map(|r| {
            let (m, _) = spacearm::analysis::run_model(&analysis_params, &exp, &r.recording).expect("model");
            (r.recording, m)
        })
        .collect();
    identify(&Inputs {
        runs: &pairs,
        params: &analysis_params,
        experiment: &exp,
        thresholds: &Thresholds::default(),
    })
}

/// The coordinates an extra must be reported on (its dominant ones) and may
/// be (all it acts on).
fn acts_on(x: &Extra) -> (BTreeSet<String>, BTreeSet<String>) {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<BTreeSet<_>>();
    match x {
        Extra::Tether { .. } | Extra::BaseForce { .. } => {
            (s(&["x_cm", "y_cm"]), s(&["x_cm", "y_cm", "theta", "q1", "q2"]))
        }
        Extra::JointSpring { joint, .. } => {
            let q = format!("q{joint}");
            (s(&[&q]), s(&[&q]))
        }
        Extra::AccelScale { .. } => (s(&[]), s(&[])),
        // SPOT only (tests/spot_matrix.rs): never in this matrix.
        Extra::PowerOnImpulse { .. } => (s(&["theta"]), s(&["theta"])),
    }
}

fn judge(c: &Case, id: &Identification) -> Outcome {
    let params = abv();
    let found = &id.found;
    let false_positive = found
        .iter()
        .any(|f| !c.effects.iter().any(|t| same_effect_kind(&f.effect, t)));
    let unexplained = !id.outside.is_empty() || !id.failing().is_empty();
    let mut missed = false;
    let mut within = true;
    let mut worst: f64 = 0.0;
    let mut errors = Vec::new();
    let mut note = String::new();
    for t in &c.effects {
        let Some(f) = found.iter().find(|f| same_effect_kind(&f.effect, t)) else {
            missed = true;
            if let Some(a) = id.ambiguous.iter().find(|a| same_effect_kind(&a.found.effect, t)) {
                let _ = write!(note, "{} ambiguous: {}; ", t.id(), a.reasons.join("; "));
            } else {
                let _ = write!(note, "{} missed; ", t.id());
            }
            continue;
        };
        for ((a, b), size) in effect_values(&f.effect)
            .into_iter()
            .zip(effect_values(t))
            .zip(effect_sizes(t, &params))
        {
            let err = (a - b).abs() / size.max(1e-300);
            worst = worst.max(err);
            errors.push(err);
            if err > TOLERANCE {
                within = false;
            }
        }
    }
    for f in found {
        if !c.effects.iter().any(|t| same_effect_kind(&f.effect, t)) {
            let _ = write!(note, "{} named, not there; ", f.effect.id());
        }
    }
    let right = if c.extras.is_empty() {
        !false_positive && !missed && within && (!c.effects.is_empty() || !unexplained)
    } else {
        let ok = c.extras.iter().all(|x| {
            let (need, may) = acts_on(x);
            id.outside.iter().any(|u| {
                let a: BTreeSet<String> = u.acts_on.iter().cloned().collect();
                need.is_subset(&a) && a.is_subset(&may)
            })
        });
        if !ok {
            let _ = write!(
                note,
                "outside the vocabulary reported as {:?}; ",
                id.outside.iter().map(|u| u.acts_on.clone()).collect::<Vec<_>>()
            );
        }
        ok && !false_positive
    };
    if c.effects.is_empty() && c.extras.is_empty() && unexplained {
        let _ = write!(note, "clean runs reported as unexplained; ");
    }
    Outcome {
        right,
        false_positive,
        missed,
        unexplained,
        worst_error: worst,
        errors,
        note,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The vocabulary at the stronger magnitudes.
fn strong_effects() -> Vec<(&'static str, &'static str, Vec<Effect>)> {
    vec![
        (
            "2dof",
            "joint_viscous 1",
            vec![Effect::JointViscous { joint: 1, b: 0.15 }],
        ),
        (
            "2dof",
            "joint_viscous 2",
            vec![Effect::JointViscous { joint: 2, b: 0.08 }],
        ),
        (
            "2dof",
            "joint_coulomb 1",
            vec![Effect::JointCoulomb { joint: 1, f: 0.5 }],
        ),
        (
            "2dof",
            "joint_coulomb 2",
            vec![Effect::JointCoulomb { joint: 2, f: 0.3 }],
        ),
        (
            "1dof",
            "joint_coulomb 1 (1dof)",
            vec![Effect::JointCoulomb { joint: 1, f: 0.5 }],
        ),
        ("2dof", "puck_drag 3", vec![Effect::PuckDrag { c: 3.0 }]),
        ("2dof", "puck_drag 1.5", vec![Effect::PuckDrag { c: 1.5 }]),
        (
            "2dof",
            "table_tilt 3 mrad",
            vec![Effect::TableTilt { gx: 0.024, gy: -0.017 }],
        ),
        (
            "2dof",
            "torque_constant 1",
            vec![Effect::TorqueConstant { joint: 1, k_tau: 7.5 }],
        ),
        (
            "2dof",
            "torque_constant 2",
            vec![Effect::TorqueConstant { joint: 2, k_tau: 4.8 }],
        ),
        ("2dof", "current_clip", vec![Effect::CurrentClip { i_max: 0.6 }]),
        ("2dof", "imu_offset", vec![Effect::ImuOffset { x: -0.08, y: 0.03 }]),
        ("2dof", "gyro_bias", vec![Effect::GyroBias { bias: 0.8 }]),
        (
            "2dof",
            "inertia_error 0",
            vec![Effect::InertiaError { link: 0, inertia: 0.33 }],
        ),
        (
            "2dof",
            "inertia_error 1",
            vec![Effect::InertiaError { link: 1, inertia: 0.02 }],
        ),
        (
            "2dof",
            "inertia_error 2",
            vec![Effect::InertiaError {
                link: 2,
                inertia: 0.008,
            }],
        ),
        ("2dof", "encoder_delay", vec![Effect::EncoderDelay { samples: 3 }]),
        ("2dof", "mass_error 0", vec![Effect::MassError { link: 0, mass: 15.8 }]),
        ("2dof", "mass_error 1", vec![Effect::MassError { link: 1, mass: 4.7 }]),
        (
            "2dof",
            "joint_offset 1",
            vec![Effect::JointOffset { joint: 1, angle: 0.03 }],
        ),
        ("thruster", "thrust_scale", vec![Effect::ThrustScale { k: 0.8 }]),
        (
            "2dof",
            "drag 2 + Coulomb 0.3",
            vec![Effect::PuckDrag { c: 2.0 }, Effect::JointCoulomb { joint: 1, f: 0.3 }],
        ),
        (
            "2dof",
            "tilt 2 mrad + torque constant",
            vec![
                Effect::TableTilt { gx: -0.01, gy: 0.017 },
                Effect::TorqueConstant { joint: 1, k_tau: 5.4 },
            ],
        ),
    ]
}

fn extras() -> Vec<(&'static str, Vec<Extra>)> {
    vec![
        (
            "tether (outside)",
            vec![Extra::Tether {
                anchor: [0.9, 0.7],
                at: [-0.121, 0.0],
                k: 0.6,
                rest_length: 0.0,
            }],
        ),
        (
            "body-fixed force (outside)",
            vec![Extra::BaseForce {
                at: [0.1, 0.1],
                force: [0.03, -0.02],
            }],
        ),
        (
            "joint spring (outside)",
            vec![Extra::JointSpring {
                joint: 1,
                k: 0.3,
                q0: 0.0,
            }],
        ),
        ("accelerometer scale (outside)", vec![Extra::AccelScale { k: 1.1 }]),
    ]
}

fn cases(all_forms: bool, seeds: u64) -> Vec<Case> {
    let nforms = if all_forms { forms().len() } else { 2 };
    let mut v = Vec::new();
    for form in 0..nforms {
        for seed in 1..=seeds {
            for (exp, name, e) in strong_effects() {
                v.push(Case {
                    group: name.into(),
                    form,
                    experiment: exp,
                    effects: e,
                    extras: vec![],
                    seed: 10 * seed + form as u64,
                    layout_unknown: false,
                });
            }
            for (name, x) in extras() {
                v.push(Case {
                    group: name.into(),
                    form,
                    experiment: "2dof",
                    effects: vec![],
                    extras: x,
                    seed: 10 * seed + form as u64,
                    layout_unknown: false,
                });
            }
            for exp in ["1dof", "2dof", "thruster"] {
                v.push(Case {
                    group: format!("clean {exp}"),
                    form,
                    experiment: exp,
                    effects: vec![],
                    extras: vec![],
                    seed: 10 * seed + form as u64,
                    layout_unknown: false,
                });
            }
        }
    }
    v
}

/// `RECOVERY_MATRIX_ONLY=text` keeps the cases whose group contains `text`.
fn only_group() -> Option<String> {
    std::env::var("RECOVERY_MATRIX_ONLY").ok()
}

/// Run the cases and write the table; returns (right, false positives, cases).
///
/// [`only_group`] may keep a few rows (the table then covers only those).
fn run_matrix(cases: &[Case]) -> (usize, usize, usize, String) {
    let only = only_group();
    let kept: Vec<Case> = cases
        .iter()
        .filter(|c| only.as_ref().is_none_or(|o| c.group.contains(o.as_str())))
        .cloned()
        .collect();
    let cases = &kept[..];
    let scenario = Scenario::load(&repo("params/scenario.toml")).expect("scenario");
    let t0 = std::time::Instant::now();
    let outcomes: Vec<Outcome> = cases
        .par_iter()
        .map(|c| judge(c, &identify_case(c, &scenario)))
        .collect();
    let elapsed = t0.elapsed().as_secs_f64();
    let mut t = String::new();
    let forms = forms();
    let _ = writeln!(
        t,
        "| form | folders | right | false positives | vocabulary effects recovered | outside the vocabulary characterised | clean runs reported unexplained | median error / effect size |\n|---|---:|---:|---:|---:|---:|---:|---:|"
    );
    for (fi, (fname, _)) in forms.iter().enumerate() {
        let idx: Vec<usize> = (0..cases.len()).filter(|&i| cases[i].form == fi).collect();
        if idx.is_empty() {
            continue;
        }
        let right = idx.iter().filter(|&&i| outcomes[i].right).count();
        let fp = idx.iter().filter(|&&i| outcomes[i].false_positive).count();
        let voc: Vec<usize> = idx.iter().copied().filter(|&i| !cases[i].effects.is_empty()).collect();
        let voc_right = voc.iter().filter(|&&i| outcomes[i].right).count();
        let out: Vec<usize> = idx.iter().copied().filter(|&i| !cases[i].extras.is_empty()).collect();
        let out_right = out.iter().filter(|&&i| outcomes[i].right).count();
        let clean: Vec<usize> = idx
            .iter()
            .copied()
            .filter(|&i| cases[i].effects.is_empty() && cases[i].extras.is_empty())
            .collect();
        let clean_un = clean.iter().filter(|&&i| outcomes[i].unexplained).count();
        let med = median(voc.iter().flat_map(|&i| outcomes[i].errors.iter().copied()).collect());
        let _ = writeln!(
            t,
            "| {fname} | {} | {right} | {fp} | {voc_right} of {} | {out_right} of {} | {clean_un} of {} | {:.1} % |",
            idx.len(),
            voc.len(),
            out.len(),
            clean.len(),
            100.0 * med
        );
    }
    let n = cases.len();
    let right = outcomes.iter().filter(|o| o.right).count();
    let fp = outcomes.iter().filter(|o| o.false_positive).count();
    let _ = writeln!(
        t,
        "\n{right} of {n} folders right ({:.1} %), {fp} with a false positive; {RUNS} runs per folder; {:.0} s on this machine.",
        100.0 * right as f64 / n as f64,
        elapsed
    );
    let _ = writeln!(t, "\n| case | form | seed | outcome |\n|---|---|---:|---|");
    for (i, c) in cases.iter().enumerate() {
        let o = &outcomes[i];
        if !o.right {
            let _ = writeln!(
                t,
                "| {} | {} | {} | {}{} |",
                c.group,
                forms[c.form].0,
                c.seed,
                o.note,
                if o.missed || o.worst_error <= TOLERANCE {
                    String::new()
                } else {
                    format!("a parameter off by {:.0} % of the effect's size", 100.0 * o.worst_error)
                }
            );
        }
    }
    println!("{t}");
    (right, fp, n, t)
}

/// Write a table to `RECOVERY_MATRIX_OUT`, or to `target/{out_name}`.
fn write_table(out_name: &str, t: &str) {
    let out = std::env::var("RECOVERY_MATRIX_OUT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| repo(&format!("target/{out_name}")));
    spacearm::io::atomic_write(&out, t.as_bytes()).expect("write the table");
}

/// A subset with the rest of the suite: the default and the
/// independent-simulator-like forms, one seed.
#[test]
fn recovery_matrix_smoke() {
    let cases = cases(false, 1);
    let (right, fp, n, table) = run_matrix(&cases);
    write_table("recovery-matrix-smoke.md", &table);
    assert_eq!(fp, 0, "false positives:\n{table}");
    assert!(right as f64 >= 0.85 * n as f64, "fewer than 85 % right:\n{table}");
}

/// The drag cases with the pucks at the link CMs while the analysis is
/// given the nominal layout: a parameter error outside the vocabulary. The
/// diagnosis cannot recover c within 15 % without the layout (the drag's
/// regressor is wrong), so what is asked is that it names nothing wrong:
/// no effect that is not there, and no drag coefficient off by more than
/// 15 %. Returns the table and the number of folders with a wrong name.
fn layout_mismatch_table(seeds: u64) -> (String, usize) {
    let scenario = Scenario::load(&repo("params/scenario.toml")).expect("scenario");
    let form = forms()
        .iter()
        .position(|f| f.1.contains(&"pucks=link_cms"))
        .expect("form");
    let cases: Vec<Case> = (1..=seeds)
        .flat_map(|seed| {
            strong_effects()
                .into_iter()
                .filter(|(_, _, e)| e.iter().any(|x| matches!(x, Effect::PuckDrag { .. })))
                .map(move |(exp, name, e)| Case {
                    group: name.into(),
                    form,
                    experiment: exp,
                    effects: e,
                    extras: vec![],
                    seed: 100 + 10 * seed + form as u64,
                    layout_unknown: true,
                })
        })
        .filter(|c: &Case| only_group().is_none_or(|o| c.group.contains(o.as_str())))
        .collect();
    let outcomes: Vec<(Outcome, Identification)> = cases
        .par_iter()
        .map(|c| {
            let id = identify_case(c, &scenario);
            (judge(c, &id), id)
        })
        .collect();
    let mut t = String::from(
        "\n### The puck layout left out of the parameters\n\n| case | seed | outcome | unexplained on |\n|---|---:|---|---|\n",
    );
    let mut wrong = 0;
    for (c, (o, id)) in cases.iter().zip(&outcomes) {
        let bad = o.false_positive || (!o.missed && o.worst_error > TOLERANCE);
        wrong += bad as usize;
        let outcome = if o.right {
            "recovered within 15 %".to_string()
        } else if bad {
            format!("**wrong**: {}", o.note)
        } else {
            format!("nothing wrong named: {}", o.note)
        };
        let on: BTreeSet<String> = id.outside.iter().flat_map(|u| u.acts_on.iter().cloned()).collect();
        let _ = writeln!(t, "| {} | {} | {} | {:?} |", c.group, c.seed, outcome, on);
    }
    let _ = writeln!(
        t,
        "\n{} of {} folders with a wrong name (an effect not there, or c off by more than 15 %).",
        wrong,
        cases.len()
    );
    (t, wrong)
}

/// The whole matrix: every form, two seeds (`scripts/recovery-matrix.sh`),
/// and the drag cases with the puck layout left out of the parameters.
#[test]
#[ignore = "about five minutes: scripts/recovery-matrix.sh runs it"]
fn recovery_matrix() {
    let cases = cases(true, 2);
    let (right, fp, n, mut table) = run_matrix(&cases);
    let (mismatch, wrong) = layout_mismatch_table(2);
    println!("{mismatch}");
    table.push_str(&mismatch);
    write_table("recovery-matrix.md", &table);
    assert_eq!(wrong, 0, "a wrong name with the puck layout left out:\n{table}");
    assert_eq!(fp, 0, "false positives:\n{table}");
    assert!(right as f64 >= 0.90 * n as f64, "fewer than 90 % right:\n{table}");
}
