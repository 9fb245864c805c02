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

use crate::support;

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
    /// The class of the matrix it belongs to (its own summary line).
    class: &'static str,
    form: usize,
    experiment: &'static str,
    effects: Vec<Effect>,
    extras: Vec<Extra>,
    seed: u64,
    /// The pucks are moved by the form but the analysis is given the
    /// nominal layout.
    layout_unknown: bool,
    /// The run-to-run spread (1σ) of every parameter of every effect, as a
    /// fraction of the effect's size; 0: the same in every run.
    spread: f64,
}

/// The simulator's `spread` of a case: each real parameter of each effect
/// varies by `c.spread` × the effect's size (1σ) between runs.
fn spread_of(c: &Case) -> Vec<spacearm::effects::Spread> {
    if c.spread == 0.0 {
        return vec![];
    }
    let p = abv();
    c.effects
        .iter()
        .map(|e| {
            spacearm::diagnose::parameter_names(e)
                .into_iter()
                .zip(effect_sizes(e, &p))
                .map(|(n, s)| (n, c.spread * s))
                .collect()
        })
        .collect()
}

/// Each run's true effects (the spread drawn as the simulator draws it).
fn truth_per_run(c: &Case) -> Vec<Vec<Effect>> {
    let sp = spread_of(c);
    (0..RUNS)
        .map(|i| spacearm::effects::resolve_for_run(&c.effects, &sp, i, c.seed).expect("draw"))
        .collect()
}

struct Outcome {
    right: bool,
    false_positive: bool,
    /// A named parameter off by more than the tolerance and by more than
    /// twice its own honest σ: named wrongly as if certain.
    overconfident: bool,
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
        spread: spread_of(c),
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
        // SPOT only (tests/suite/spot_matrix.rs): never in this matrix.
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
    let mut overconfident = false;
    let per_run = truth_per_run(c);
    let mut spread_wrong = false;
    // A spread claimed where every run has the same value is a false
    // positive; where the truth varies, the spread must be said, close to
    // the runs' own standard deviation.
    let false_spread = c.spread == 0.0 && found.iter().any(|f| f.between_runs.as_ref().is_some_and(|v| v.varies));
    if false_spread {
        let _ = write!(note, "a spread between runs claimed, none there; ");
    }
    for (k, t0) in c.effects.iter().enumerate() {
        let t = &mean_effect(t0, per_run.iter().map(|r| r[k]).collect());
        if c.spread > 0.0
            && let Some(f) = found.iter().find(|f| same_effect_kind(&f.effect, t))
        {
            let sizes = effect_sizes(t0, &params);
            match f.between_runs.as_ref().filter(|v| v.varies) {
                // Not said: right only when the runs' own σ would hide the
                // true values' scatter (their χ² over runs with the
                // diagnosis's per-run σ below its threshold).
                None => {
                    let hidden = f.between_runs.as_ref().is_some_and(|v| {
                        (0..sizes.len()).all(|j| {
                            let vals: Vec<f64> = per_run.iter().map(|r| effect_values(&r[k])[j]).collect();
                            let m = vals.iter().sum::<f64>() / vals.len() as f64;
                            let q: f64 = vals
                                .iter()
                                .zip(&v.per_run_sigma)
                                .map(|(x, s)| (x - m).powi(2) / (s[j] * s[j]).max(1e-300))
                                .sum();
                            q < v.threshold
                        })
                    });
                    if !hidden {
                        spread_wrong = true;
                        let _ = write!(note, "{}: its spread between runs not said; ", t.id());
                    }
                }
                Some(v) => {
                    for (j, size) in sizes.iter().enumerate() {
                        let vals: Vec<f64> = per_run.iter().map(|r| effect_values(&r[k])[j]).collect();
                        let sd = sample_sd(&vals);
                        let tau = v.spread.get(j).copied().unwrap_or(0.0);
                        if (tau - sd).abs() > (0.35 * sd).max(TOLERANCE * size * c.spread) {
                            spread_wrong = true;
                            let _ = write!(note, "{}: spread {tau:.4} said, the runs' {sd:.4}; ", t.id());
                        }
                    }
                }
            }
        }
        let Some(f) = found.iter().find(|f| same_effect_kind(&f.effect, t)) else {
            missed = true;
            if let Some(a) = id.ambiguous.iter().find(|a| same_effect_kind(&a.found.effect, t)) {
                let _ = write!(note, "{} ambiguous: {}; ", t.id(), a.reasons.join("; "));
            } else {
                let _ = write!(note, "{} missed; ", t.id());
            }
            continue;
        };
        let names = spacearm::diagnose::parameter_names(&f.effect);
        for (((a, b), size), name) in effect_values(&f.effect)
            .into_iter()
            .zip(effect_values(t))
            .zip(effect_sizes(t, &params))
            .zip(&names)
        {
            let err = (a - b).abs() / size.max(1e-300);
            worst = worst.max(err);
            errors.push(err);
            if err > TOLERANCE {
                within = false;
                let sigma = f.uncertainty.get(name).copied().unwrap_or(0.0);
                if (a - b).abs() > 2.0 * sigma {
                    overconfident = true;
                    let _ = write!(note, "{}.{name} = {a:.4} ± {sigma:.4} named, truth {b:.4}; ", t.id());
                }
            }
        }
    }
    for f in found {
        if !c.effects.iter().any(|t| same_effect_kind(&f.effect, t)) {
            let _ = write!(note, "{} named, not there; ", f.effect.id());
        }
    }
    let false_positive = false_positive || false_spread;
    let effects_right = !false_positive && !missed && within && !spread_wrong;
    let right = if c.extras.is_empty() {
        effects_right && (!c.effects.is_empty() || !unexplained)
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
        ok && effects_right
    };
    if c.effects.is_empty() && c.extras.is_empty() && unexplained {
        let _ = write!(note, "clean runs reported as unexplained; ");
    }
    if std::env::var("RECOVERY_MATRIX_VERBOSE").is_ok() {
        println!("{}", describe(c, id));
    }
    Outcome {
        right,
        false_positive,
        overconfident,
        missed,
        unexplained,
        worst_error: worst,
        errors,
        note,
    }
}

/// Everything a case's identification says, for `RECOVERY_MATRIX_VERBOSE`.
fn describe(c: &Case, id: &Identification) -> String {
    let mut s = format!(
        "=== {} [{}] seed {}: truth {:?} {:?}\n",
        c.group,
        forms()[c.form].0,
        c.seed,
        c.effects,
        c.extras
    );
    for f in &id.found {
        let _ = writeln!(s, "  named {:?} ± {:?} ({:.1}σ)", f.effect, f.uncertainty, f.z);
        if let Some(v) = &f.between_runs {
            let _ = writeln!(
                s,
                "    between runs: Q {:.1} (threshold {:.1}), varies {}, spread {:?}",
                v.q, v.threshold, v.varies, v.spread
            );
        }
    }
    for a in &id.ambiguous {
        let e = &a.found.evidence;
        let _ = writeln!(
            s,
            "  ambiguous {:?}: {} [fit {:?}, jackknife {:?}, floor {:?} ({})]",
            a.found.effect,
            a.reasons.join("; "),
            e.sigma_formal,
            e.sigma_jackknife,
            e.floor,
            e.floor_cause
        );
    }
    for f in &id.unconfirmed {
        let _ = writeln!(s, "  unconfirmed {:?}", f.effect);
    }
    for u in &id.outside {
        let _ = writeln!(s, "  outside {:?}: {}", u.acts_on, u.sentence);
    }
    for ch in id.failing() {
        let _ = writeln!(s, "  failing {} {:.2} (limit {:.2})", ch.what, ch.ratio, ch.limit);
    }
    if let Some(m) = &id.mixed {
        let lab = |v: &[usize]| v.iter().map(|&i| id.candidates[i].label.clone()).collect::<Vec<_>>();
        let _ = writeln!(
            s,
            "  mixed: terms {:?}, chosen {:?}, named {:?}; {}",
            m.terms,
            lab(&m.hypothesis.chosen),
            lab(&m.named),
            m.verdict
        );
        for a in &m.ambiguous {
            let _ = writeln!(s, "    mixed ambiguous {:?}: {}", a.found.effect, a.reasons.join("; "));
        }
        for ch in m.checks.iter().filter(|c| !c.pass) {
            let _ = writeln!(
                s,
                "    mixed failing {} {:.2} (limit {:.2})",
                ch.what, ch.ratio, ch.limit
            );
        }
        for t in &m.told_apart {
            let _ = writeln!(s, "    told apart: {}", t.sentence);
        }
    }
    for st in &id.hypothesis.log {
        let _ = writeln!(
            s,
            "  step {}: Δχ² {:.1}, {:.1}σ, cv {:.1} → {:.1} {}",
            id.candidates[st.candidate].label, st.delta_chi2, st.z, st.cv.0, st.cv.1, st.reason
        );
    }
    s
}

/// The effect with each parameter the mean of the runs' values.
fn mean_effect(e: &Effect, runs: Vec<Effect>) -> Effect {
    let mut out = *e;
    for (j, n) in spacearm::diagnose::parameter_names(e).iter().enumerate() {
        let m = runs.iter().map(|r| effect_values(r)[j]).sum::<f64>() / runs.len() as f64;
        out = out.with_parameter(n, m).unwrap_or(out);
    }
    out
}

/// The standard deviation of values (n − 1).
fn sample_sd(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0).max(1.0)).sqrt()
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

/// The seed sets. The *tuning* seeds are the ones the diagnosis was
/// developed on (the matrix's seeds up to issue 21); the *untouched* ones
/// were never looked at while tuning, and only their score counts.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum SeedSet {
    Tuning,
    Untouched,
}

impl SeedSet {
    fn name(self) -> &'static str {
        match self {
            SeedSet::Tuning => "tuning",
            SeedSet::Untouched => "untouched",
        }
    }
    /// The seed of the k-th repetition (k ≥ 1) of a case under form `form`.
    fn seed(self, k: u64, form: usize) -> u64 {
        match self {
            SeedSet::Tuning => 10 * k + form as u64,
            SeedSet::Untouched => 7000 + 10 * k + form as u64,
        }
    }
}

fn cases(all_forms: bool, seeds: u64, set: SeedSet) -> Vec<Case> {
    let nforms = if all_forms { forms().len() } else { 2 };
    let mut v = Vec::new();
    for form in 0..nforms {
        for k in 1..=seeds {
            let seed = set.seed(k, form);
            for (exp, name, e) in strong_effects() {
                v.push(Case {
                    group: name.into(),
                    class: "vocabulary",
                    form,
                    experiment: exp,
                    effects: e,
                    extras: vec![],
                    seed,
                    layout_unknown: false,
                    spread: 0.0,
                });
            }
            for (name, x) in extras() {
                v.push(Case {
                    group: name.into(),
                    class: "outside the vocabulary",
                    form,
                    experiment: "2dof",
                    effects: vec![],
                    extras: x,
                    seed,
                    layout_unknown: false,
                    spread: 0.0,
                });
            }
            for exp in ["1dof", "2dof", "thruster"] {
                v.push(Case {
                    group: format!("clean {exp}"),
                    class: "clean",
                    form,
                    experiment: exp,
                    effects: vec![],
                    extras: vec![],
                    seed,
                    layout_unknown: false,
                    spread: 0.0,
                });
            }
        }
    }
    v
}

/// Issue 21: each vocabulary effect (alone, at the matrix's stronger
/// magnitudes) beside each force outside the vocabulary (tether, base
/// force, joint spring), under the default form and the back-EMF form.
fn mixed_cases(set: SeedSet) -> Vec<Case> {
    let mut v = Vec::new();
    for form in 0..2 {
        let seed = set.seed(1, form) + 300;
        for (exp, name, e) in strong_effects() {
            if e.len() != 1 {
                continue;
            }
            for (xname, x) in extras()
                .into_iter()
                .filter(|(_, x)| !matches!(x[0], Extra::AccelScale { .. }))
            {
                v.push(Case {
                    group: format!("{name} beside {}", xname.trim_end_matches(" (outside)")),
                    class: "beside a force outside the vocabulary",
                    form,
                    experiment: exp,
                    effects: e.clone(),
                    extras: x,
                    seed,
                    layout_unknown: false,
                    spread: 0.0,
                });
            }
        }
    }
    v
}

/// Issue 21: viscous and Coulomb friction on one joint, 1-DOF and 2-DOF
/// (each joint), at two magnitudes, under every form.
fn split_cases(set: SeedSet) -> Vec<Case> {
    let mut v = Vec::new();
    let pairs: [(&str, &str, usize, f64, f64); 6] = [
        ("1dof", "viscous + Coulomb 1 (1dof)", 1, 0.08, 0.15),
        ("1dof", "viscous + Coulomb 1 strong (1dof)", 1, 0.15, 0.3),
        ("2dof", "viscous + Coulomb 1", 1, 0.08, 0.15),
        ("2dof", "viscous + Coulomb 1 strong", 1, 0.15, 0.3),
        ("2dof", "viscous + Coulomb 2", 2, 0.04, 0.1),
        ("2dof", "viscous + Coulomb 2 strong", 2, 0.08, 0.2),
    ];
    for form in 0..forms().len() {
        let seed = set.seed(1, form) + 600;
        for (exp, name, joint, b, f) in pairs {
            v.push(Case {
                group: name.into(),
                class: "viscous and Coulomb on one joint",
                form,
                experiment: exp,
                effects: vec![Effect::JointViscous { joint, b }, Effect::JointCoulomb { joint, f }],
                extras: vec![],
                seed,
                layout_unknown: false,
                spread: 0.0,
            });
        }
    }
    v
}

/// Issue 21: each vocabulary effect with a parameter (alone, at the
/// matrix's stronger magnitudes) whose value differs between runs by 20 %
/// and 40 % of its size (1σ), under the default form and the back-EMF
/// form. The encoder delay (a whole number of lines) and the clip (a whole
/// alternative, not a column of the rows) are left out: the test over runs
/// splits an effect's columns by run.
fn spread_cases(set: SeedSet) -> Vec<Case> {
    let mut v = Vec::new();
    for form in 0..2 {
        let seed = set.seed(1, form) + 900;
        for (exp, name, e) in strong_effects() {
            if e.len() != 1 || matches!(e[0], Effect::EncoderDelay { .. } | Effect::CurrentClip { .. }) {
                continue;
            }
            for spread in [0.2, 0.4] {
                v.push(Case {
                    group: format!("{name}, ±{:.0} % between runs", 100.0 * spread),
                    class: "a parameter that differs between runs",
                    form,
                    experiment: exp,
                    effects: e.clone(),
                    extras: vec![],
                    seed,
                    layout_unknown: false,
                    spread,
                });
            }
        }
    }
    v
}

/// `RECOVERY_MATRIX_ONLY=a|b` keeps the cases whose group contains `a` or
/// `b`; `RECOVERY_MATRIX_EXCEPT=c|d` drops those whose group contains `c`
/// or `d`.
fn keep(group: &str) -> bool {
    let any = |var: &str| std::env::var(var).ok().map(|v| v.split('|').any(|p| group.contains(p)));
    any("RECOVERY_MATRIX_ONLY").unwrap_or(true) && !any("RECOVERY_MATRIX_EXCEPT").unwrap_or(false)
}

/// The outcomes of a set of cases.
struct Scored {
    cases: Vec<Case>,
    outcomes: Vec<Outcome>,
    elapsed: f64,
}

impl Scored {
    fn right(&self) -> usize {
        self.outcomes.iter().filter(|o| o.right).count()
    }
    fn false_positives(&self) -> usize {
        self.outcomes.iter().filter(|o| o.false_positive).count()
    }
    fn overconfident(&self) -> usize {
        self.outcomes.iter().filter(|o| o.overconfident).count()
    }
    /// (right, false positives, overconfident, folders) of one class.
    fn class(&self, class: &str) -> (usize, usize, usize, usize) {
        let idx: Vec<usize> = (0..self.cases.len())
            .filter(|&i| self.cases[i].class == class)
            .collect();
        (
            idx.iter().filter(|&&i| self.outcomes[i].right).count(),
            idx.iter().filter(|&&i| self.outcomes[i].false_positive).count(),
            idx.iter().filter(|&&i| self.outcomes[i].overconfident).count(),
            idx.len(),
        )
    }
}

/// Run the cases ([`keep`] may keep a few).
fn run_cases(cases: &[Case]) -> Scored {
    let kept: Vec<Case> = cases.iter().filter(|c| keep(&c.group)).cloned().collect();
    let scenario = Scenario::load(&repo("params/scenario.toml")).expect("scenario");
    let t0 = std::time::Instant::now();
    let outcomes: Vec<Outcome> = kept
        .par_iter()
        .map(|c| judge(c, &identify_case(c, &scenario)))
        .collect();
    Scored {
        cases: kept,
        outcomes,
        elapsed: t0.elapsed().as_secs_f64(),
    }
}

/// The table of one seed set: per form, then the cases not right.
fn form_table(r: &Scored, set: SeedSet) -> String {
    let (cases, outcomes) = (&r.cases, &r.outcomes);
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
        let voc: Vec<usize> = idx
            .iter()
            .copied()
            .filter(|&i| !cases[i].effects.is_empty() && cases[i].extras.is_empty())
            .collect();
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
    let _ = writeln!(
        t,
        "\n{} seeds: {} of {n} folders right ({:.1} %), {} with a false positive, {} with a parameter named wrongly as if certain; {RUNS} runs per folder; {:.0} s on this machine.",
        set.name(),
        r.right(),
        100.0 * r.right() as f64 / n.max(1) as f64,
        r.false_positives(),
        r.overconfident(),
        r.elapsed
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
    t
}

/// The classes side by side: the tuning seeds and the untouched ones.
fn class_summary(tuning: &Scored, untouched: &Scored) -> String {
    let mut classes: Vec<&'static str> = Vec::new();
    for c in tuning.cases.iter().chain(&untouched.cases) {
        if !classes.contains(&c.class) {
            classes.push(c.class);
        }
    }
    let mut t = String::from(
        "| class | tuning: right | false positives | named wrongly as if certain | untouched: right | false positives | named wrongly as if certain |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    let cell = |(r, fp, oc, n): (usize, usize, usize, usize)| {
        if n == 0 {
            "— | — | —".to_string()
        } else {
            format!("{r} of {n} ({:.0} %) | {fp} | {oc}", 100.0 * r as f64 / n as f64)
        }
    };
    for c in classes {
        let _ = writeln!(t, "| {c} | {} | {} |", cell(tuning.class(c)), cell(untouched.class(c)));
    }
    t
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
    let r = run_cases(&cases(false, 1, SeedSet::Tuning));
    let table = form_table(&r, SeedSet::Tuning);
    println!("{table}");
    write_table("recovery-matrix-smoke.md", &table);
    assert_eq!(r.false_positives(), 0, "false positives:\n{table}");
    assert!(
        r.right() as f64 >= 0.85 * r.cases.len() as f64,
        "fewer than 85 % right:\n{table}"
    );
}

/// The drag cases with the pucks at the link CMs while the analysis is
/// given the nominal layout: a parameter error outside the vocabulary. The
/// diagnosis cannot recover c within 15 % without the layout (the drag's
/// regressor is wrong), so what is asked is that it names nothing wrong:
/// no effect that is not there, and no drag coefficient off by more than
/// 15 %. Returns the table and the number of folders with a wrong name.
fn layout_mismatch_table(seeds: u64, set: SeedSet) -> (String, usize) {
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
                    class: "layout left out",
                    form,
                    experiment: exp,
                    effects: e,
                    extras: vec![],
                    seed: 100 + set.seed(seed, form),
                    layout_unknown: true,
                    spread: 0.0,
                })
        })
        .filter(|c: &Case| keep(&c.group))
        .collect();
    let outcomes: Vec<(Outcome, Identification)> = cases
        .par_iter()
        .map(|c| {
            let id = identify_case(c, &scenario);
            (judge(c, &id), id)
        })
        .collect();
    let mut t = String::from(
        "\n### The puck layout left out of the parameters ({} seeds)\n\n| case | seed | outcome | unexplained on |\n|---|---:|---|---|\n",
    )
    .replace("{}", set.name());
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

/// Which seed sets to run: `RECOVERY_MATRIX_SET=tuning` (or `untouched`)
/// keeps one; both by default.
fn seed_sets() -> Vec<SeedSet> {
    match std::env::var("RECOVERY_MATRIX_SET").as_deref() {
        Ok("tuning") => vec![SeedSet::Tuning],
        Ok("untouched") => vec![SeedSet::Untouched],
        _ => vec![SeedSet::Tuning, SeedSet::Untouched],
    }
}

/// Every case of a seed set: the matrix up to issue 12 (every form, two
/// seeds) and issue 21's classes.
fn all_cases(set: SeedSet) -> Vec<Case> {
    let mut v = cases(true, 2, set);
    v.extend(mixed_cases(set));
    v.extend(split_cases(set));
    v.extend(spread_cases(set));
    v
}

/// The whole matrix on both seed sets, side by side
/// (`scripts/recovery-matrix.sh`), and the drag cases with the puck layout
/// left out of the parameters. Only the untouched seeds' score is asked to
/// reach the targets: 90 % right in every class, no false positive, no
/// parameter named wrongly as if certain.
#[test]
#[ignore = "about fifteen minutes: scripts/recovery-matrix.sh runs it"]
fn recovery_matrix() {
    let sets = seed_sets();
    let scored: Vec<(SeedSet, Scored)> = sets.iter().map(|&s| (s, run_cases(&all_cases(s)))).collect();
    let empty = Scored {
        cases: vec![],
        outcomes: vec![],
        elapsed: 0.0,
    };
    let pick = |set: SeedSet| scored.iter().find(|(s, _)| *s == set).map(|x| &x.1).unwrap_or(&empty);
    let mut table = class_summary(pick(SeedSet::Tuning), pick(SeedSet::Untouched));
    let mut wrong = 0;
    for (set, r) in &scored {
        let _ = write!(table, "\n### {} seeds\n\n{}", set.name(), form_table(r, *set));
        let (mismatch, w) = layout_mismatch_table(2, *set);
        table.push_str(&mismatch);
        wrong += w;
    }
    println!("{table}");
    write_table("recovery-matrix.md", &table);
    assert_eq!(wrong, 0, "a wrong name with the puck layout left out:\n{table}");
    let u = pick(SeedSet::Untouched);
    assert_eq!(u.false_positives(), 0, "false positives:\n{table}");
    assert_eq!(u.overconfident(), 0, "named wrongly as if certain:\n{table}");
    let mut classes: Vec<&str> = u.cases.iter().map(|c| c.class).collect();
    classes.dedup();
    for c in classes {
        let (right, _, _, n) = u.class(c);
        assert!(right as f64 >= 0.90 * n as f64, "{c}: fewer than 90 % right:\n{table}");
    }
}

/// Issue 21's classes alone (mixed worlds, friction split), one seed set
/// or both: `RECOVERY_MATRIX_SET=tuning cargo test --release --test
/// suite -- --ignored recovery_matrix::issue21_classes`.
#[test]
#[ignore = "several minutes: a development subset of the matrix"]
fn issue21_classes() {
    for set in seed_sets() {
        let mut c = mixed_cases(set);
        c.extend(split_cases(set));
        c.extend(spread_cases(set));
        let r = run_cases(&c);
        let t = format!(
            "{}\n{}",
            class_summary(
                if set == SeedSet::Tuning { &r } else { &EMPTY },
                if set == SeedSet::Untouched { &r } else { &EMPTY }
            ),
            form_table(&r, set)
        );
        println!("{t}");
        write_table(&format!("recovery-matrix-issue21-{}.md", set.name()), &t);
    }
}

static EMPTY: Scored = Scored {
    cases: Vec::new(),
    outcomes: Vec::new(),
    elapsed: 0.0,
};
