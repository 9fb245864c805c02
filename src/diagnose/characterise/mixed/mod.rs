//! Mixed worlds: the vocabulary beside a force it cannot name.
//!
//! Real recordings nearly always hold something the vocabulary has no word
//! for, and one unnamed force must not hide the known ones. When the
//! adequacy checks fail after the selection and [`crate::diagnose::characterise`]
//! has found what acts (library terms on their coordinates), the
//! vocabulary's effects are fitted *together with* that characterised
//! force, and each is judged again against this richer alternative by the
//! same rules of evidence:
//!
//! * it enters the joint selection as any effect enters the selection
//!   (χ² drop over the threshold and the information criterion,
//!   significance, held-out runs), with the library's columns always in;
//! * it is significant with the honest σ (jackknife over runs, model-form
//!   floors under the other forms of the rows, each form's rows extended
//!   with the same library columns);
//! * it predicts the runs held out of the joint fit better than the joint
//!   fit without it;
//! * an external effect (drag, tilt, thrust scale) survives the exact
//!   output-error refit of its companions with the characterised force in
//!   the propagation ([`crate::diagnose::select::forcing`], [`crate::diagnose::select::external`]);
//! * and the joint model passes every physics check of the rows.
//!
//! An effect that holds up is named; the force stays unexplained, with its
//! `acts_on` and its sentence refitted beside the named effects, and the
//! report says how the two were told apart: their columns' correlation in
//! the joint fit, and what each explains (the χ² that dropping it, the
//! other refitted, adds to each row group).

use crate::diagnose::candidates::{Candidate, Kind};
use crate::diagnose::characterise::{self, FittedTerm, Unexplained};
use crate::diagnose::checks::Check;
use crate::diagnose::evidence::{self, Evidence, PositionEvidence};
use crate::diagnose::evidence::{Ambiguous, Found};
use crate::diagnose::rows::library::Term;
use crate::diagnose::rows::{Group, RowForm, RunRows, RunSignals};
use crate::diagnose::select::external::{ExtParam, ExternalProblem, vetoes};
use crate::diagnose::select::forcing::{self, Forcing};
use crate::diagnose::select::hypothesis::Hypothesis;
use crate::diagnose::select::{self, NoiseKey, Thresholds};
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::{BasePath, ExternalModel};
use crate::recording::{Experiment, Recording};
use serde::Serialize;
use std::collections::BTreeMap;

mod judge;

/// How a named effect and the force outside the vocabulary were told apart.
#[derive(Debug, Clone, Serialize)]
pub struct ToldApart {
    /// The named effect (its description).
    pub effect: String,
    /// The force outside the vocabulary (its library terms).
    pub outside: String,
    /// The largest correlation, in the joint fit, between a parameter of
    /// the effect and one of the force.
    pub correlation: f64,
    /// The χ² each row group gains when the effect is dropped and the rest
    /// (the force included) refitted, largest first.
    pub effect_explains: Vec<(String, f64)>,
    /// The same for the force dropped, the effects refitted.
    pub outside_explains: Vec<(String, f64)>,
    /// In a sentence.
    pub sentence: String,
}

/// The joint explanation: the vocabulary beside the characterised force.
#[derive(Debug, Clone)]
pub struct Mixed {
    /// The library terms the characterisation found, fitted beside.
    pub terms: Vec<Term>,
    /// The joint hypothesis: its chosen vocabulary candidates, its rows
    /// (extended with the terms' columns) and its fit (the terms' columns
    /// in `forced`).
    pub hypothesis: Hypothesis,
    /// The chosen candidates that hold up beside the force.
    pub named: Vec<usize>,
    /// The named effects, with their evidence: the named candidates', then
    /// the whole alternatives (encoder delay, clip) that hold up beside it.
    pub found: Vec<Found>,
    /// The chosen ones that do not, with why.
    pub ambiguous: Vec<Ambiguous>,
    /// The physics checks of the rows with the joint fit.
    pub checks: Vec<Check>,
    /// The force outside the vocabulary, refitted beside the effects.
    pub outside: Vec<Unexplained>,
    /// How each named effect and each part of the force were told apart.
    pub told_apart: Vec<ToldApart>,
    /// Why nothing is named beside the force, when nothing is.
    pub verdict: String,
}

/// What the joint explanation reads.
pub struct Setup<'a> {
    /// Runs with their models.
    pub runs: &'a [(Recording, Model)],
    /// The vehicle.
    pub params: &'a crate::params::Params,
    /// The experiment.
    pub experiment: &'a Experiment,
    /// Candidates.
    pub cands: &'a [Candidate],
    /// The runs' base paths.
    pub paths: &'a [BasePath],
    /// Thrusters.
    pub thrusters: &'a [u32],
    /// Thresholds.
    pub thresholds: &'a Thresholds,
    /// Rows (with the numerical columns) from signals in a form.
    pub build: &'a (dyn Fn(&[RunSignals], &RowForm) -> Vec<RunRows> + Sync),
    /// Signals for a delay and a clip, with CM velocities.
    pub sig_with: &'a evidence::SignalsWith<'a>,
    /// The predicted noise of each row group.
    pub row_noise: &'a BTreeMap<NoiseKey, f64>,
    /// Whether thrusters fire.
    pub any_thrust: bool,
    /// The CM velocities the selection's rows were built with.
    pub v_cm: &'a [Option<Vec<Vec2>>],
}

/// Most rounds of growing the force's terms beside the vocabulary (a bound
/// on the loop, not a measured value).
const MAX_GROW_ROUNDS: usize = 3;

/// Least correlation reported as "the two overlap".
const OVERLAP: f64 = 0.5;

/// The vocabulary fitted beside the characterised force `outside`, from
/// the hypothesis `best` (its delay, clip and rows) with its signals
/// `signals`. `None` when the force has no term.
pub fn explain(s: &Setup, best: &Hypothesis, signals: &[RunSignals], outside: &[Unexplained]) -> Option<Mixed> {
    let mut terms: Vec<Term> = Vec::new();
    for t in outside.iter().flat_map(|u| u.terms.iter()) {
        if !terms.contains(&t.term) {
            terms.push(t.term);
        }
    }
    if terms.is_empty() {
        return None;
    }
    let models: Vec<&Model> = s.runs.iter().map(|(_, m)| m).collect();
    let free = models[0].free_joints().to_vec();
    let ncand: usize = s.cands.iter().map(|c| c.columns()).sum();
    let form = RowForm::default();
    let Grown {
        mut h,
        terms,
        mut sigs,
        v_cm,
    } = grow(s, best, signals, terms, &models, &form, ncand);
    let nlib: usize = terms.iter().map(|t| t.columns()).sum();
    let forced: Vec<usize> = (ncand..ncand + nlib).collect();
    h.delay = best.delay;
    h.clip = best.clip;
    let joint = judge::Joint {
        s,
        models: &models,
        terms: &terms,
        form: &form,
        forced: &forced,
        free: &free,
        ncand,
    };
    let (whole, whole_ambiguous) = judge::whole_beside(&joint, best, &mut h, &mut sigs, &v_cm);
    let ev = joint_evidence(s, &h, &sigs, &models, &terms);
    let judge::Judged {
        mut named,
        mut found,
        mut ambiguous,
    } = judge::each_effect(&joint, &h, &ev);
    found.extend(whole);
    ambiguous.extend(whole_ambiguous);
    let (checks, verdict) = judge::verdict(&joint, &h, &mut named, &mut found, &mut ambiguous);
    let outside = refit_outside(&h, &terms, &free, ncand, checks.clone());
    let told_apart = told_apart(s.cands, &h, &named, &terms, &free, ncand);
    Some(Mixed {
        terms,
        hypothesis: h,
        named,
        found,
        ambiguous,
        checks,
        outside,
        told_apart,
        verdict,
    })
}

/// The joint selection once the force's terms have stopped growing.
struct Grown {
    /// The joint hypothesis.
    h: Hypothesis,
    /// The force's terms.
    terms: Vec<Term>,
    /// The signals its rows were built from.
    sigs: Vec<RunSignals>,
    /// The CM velocities in those signals.
    v_cm: Vec<Option<Vec<Vec2>>>,
}

/// The vocabulary selected with the force's `terms` always fitted, its CM
/// velocity propagated with the force when a drag is chosen, and the terms
/// grown by what the joint model still leaves, for at most
/// [`MAX_GROW_ROUNDS`].
fn grow(
    s: &Setup,
    best: &Hypothesis,
    signals: &[RunSignals],
    mut terms: Vec<Term>,
    models: &[&Model],
    form: &RowForm,
    ncand: usize,
) -> Grown {
    let mut sigs: Vec<RunSignals> = signals.to_vec();
    let mut plain: Vec<RunRows> = best.rows.clone();
    let mut v_cm: Vec<Option<Vec<Vec2>>> = s.v_cm.to_vec();
    let mut rounds = 0;
    let h = loop {
        rounds += 1;
        let forced: Vec<usize> = (ncand..ncand + terms.iter().map(|t| t.columns()).sum::<usize>()).collect();
        let mut h = joint_selection(
            s.cands,
            extend(&plain, &sigs, models, &terms, form),
            s.thresholds,
            &forced,
            best,
        );
        // The drag's regressors need the CM's velocity, which a force on the
        // base moves: once more with the velocity the joint model implies
        // (the base propagated with its drag, tilt, thrust scale and the
        // force).
        let base_cols = base_columns(&terms, ncand);
        if h.chosen.iter().any(|&c| s.cands[c].kind == Kind::PuckDrag) && !base_cols.is_empty() {
            v_cm = joint_cm_velocity(s, &h, &terms, &base_cols);
            sigs = (s.sig_with)(best.delay, best.clip, &v_cm);
            plain = (s.build)(&sigs, form);
            h = joint_selection(
                s.cands,
                extend(&plain, &sigs, models, &terms, form),
                s.thresholds,
                &forced,
                best,
            );
        }
        // What the joint model still leaves, characterised beside its
        // effects: a term the vocabulary's wrong choices hid may now earn
        // its place.
        let view = Hypothesis {
            rows: plain.clone(),
            chosen: h.chosen.clone(),
            beta_full: h.beta_full[..ncand].to_vec(),
            forced: Vec::new(),
            ..h.clone()
        };
        let more = characterise::characterise(
            &view,
            s.cands,
            &sigs,
            models,
            s.row_noise,
            s.thresholds,
            s.any_thrust,
            form.ramp,
            characterise::Search {
                preset: &terms,
                describe: true,
            },
        );
        let mut grown = terms.clone();
        for t in more.iter().flat_map(|u| u.terms.iter()) {
            if !grown.contains(&t.term) {
                grown.push(t.term);
            }
        }
        if grown == terms || rounds >= MAX_GROW_ROUNDS {
            break h;
        }
        terms = grown;
    };
    Grown { h, terms, sigs, v_cm }
}

/// The evidence of the joint hypothesis's effects: its rows in the other
/// forms extended with the force's columns, and the exact refit's veto with
/// the force in the propagation.
fn joint_evidence(
    s: &Setup,
    h: &Hypothesis,
    sigs: &[RunSignals],
    models: &[&Model],
    terms: &[Term],
) -> BTreeMap<usize, Evidence> {
    let build_ext = |sg: &[RunSignals], f: &RowForm| extend(&(s.build)(sg, f), sg, models, terms, f);
    let forcings: Vec<Vec<Forcing>> = s
        .runs
        .iter()
        .zip(s.paths)
        .map(|((_, m), p)| forcing::base_forcings(m, p, terms))
        .collect();
    let no_v: Vec<Option<Vec<Vec2>>> = vec![None; s.runs.len()];
    let ctx = evidence::Context {
        runs: s.runs,
        params: s.params,
        experiment: s.experiment,
        cands: s.cands,
        paths: s.paths,
        thrusters: s.thrusters,
        hypothesis: h,
        signals: sigs,
        build: &build_ext,
        sig_with: s.sig_with,
        v_cm: &no_v,
        thresholds: s.thresholds,
    };
    let mut ev = evidence::evidence_for(&ctx, &evidence::alternative_forms());
    veto(s, h, &forcings, &mut ev);
    ev
}

/// Rows with the library's columns of `terms` appended.
pub(super) fn extend(
    rows: &[RunRows],
    sigs: &[RunSignals],
    models: &[&Model],
    terms: &[Term],
    f: &RowForm,
) -> Vec<RunRows> {
    crate::diagnose::rows::library::extended(rows, sigs, models, terms, f.ramp)
}

/// Each run's CM velocity as the joint model implies it.
fn joint_cm_velocity(s: &Setup, h: &Hypothesis, terms: &[Term], base_cols: &[usize]) -> Vec<Option<Vec<Vec2>>> {
    use rayon::prelude::*;
    let (ext, coef) = joint_external(s.cands, h, base_cols, s.thrusters);
    s.runs
        .par_iter()
        .zip(s.paths.par_iter())
        .map(|((_, m), p)| {
            let f = forcing::base_forcings(m, p, terms);
            forcing::cm_velocity(m, &ext, p, &f, &coef)
        })
        .collect()
}

/// The correlations of a covariance.
pub(super) fn correlation_matrix(cov: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
    let k = cov.nrows();
    nalgebra::DMatrix::from_fn(k, k, |i, j| {
        cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).max(1e-300).sqrt()
    })
}

/// The columns (in the extended rows) of the terms that act on the base,
/// in the order of [`forcing::base_forcings`].
fn base_columns(terms: &[Term], ncand: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut off = ncand;
    for t in terms {
        if forcing::on_base(*t) {
            out.extend(off..off + t.columns());
        }
        off += t.columns();
    }
    out
}

/// The joint model's external forces: its drag, tilt and thrust scale,
/// and the coefficients of the force's base columns.
fn joint_external(
    cands: &[Candidate],
    h: &Hypothesis,
    base_cols: &[usize],
    thrusters: &[u32],
) -> (ExternalModel, Vec<f64>) {
    let mut e = ExternalModel {
        thrusters: thrusters.to_vec(),
        ..Default::default()
    };
    let mut pos = 0;
    for &ci in &h.chosen {
        let c = &cands[ci];
        match c.kind {
            Kind::PuckDrag => e.drag = h.fit.beta[pos].max(0.0),
            Kind::TableTilt => e.tilt = Vec2::new(h.fit.beta[pos], h.fit.beta[pos + 1]),
            Kind::ThrustScale => e.thrust_scale = (1.0 + h.fit.beta[pos]).max(0.0),
            _ => {}
        }
        pos += c.columns();
    }
    let coef = base_cols.iter().map(|&c| h.beta_full[c]).collect();
    (e, coef)
}

/// The selection of the vocabulary with the forced columns always fitted,
/// from two starts (the levels with the force alone fitted, and with
/// every candidate beside it), the likelier kept; then the friction law
/// completed as in the selection.
pub(super) fn joint_selection(
    cands: &[Candidate],
    rows: Vec<RunRows>,
    th: &Thresholds,
    forced: &[usize],
    from: &Hypothesis,
) -> Hypothesis {
    let ncol = forced.last().map_or(0, |l| l + 1);
    let all: Vec<usize> = (0..rows.len()).collect();
    let levels = |cols: &[usize]| {
        let mut hint = vec![0.0; ncol];
        let mut sigma = select::noise_levels(&rows, &hint);
        for _ in 0..2 {
            let normals = select::normals(&rows, &sigma, ncol, &hint);
            if let Some(f) = select::fit(&normals, cols, &all) {
                hint = vec![0.0; ncol];
                for (i, &c) in cols.iter().enumerate() {
                    hint[c] = f.beta[i];
                }
                sigma = select::noise_levels(&rows, &hint);
            }
        }
        (sigma, hint)
    };
    let every: Vec<usize> = (0..ncol).collect();
    let (s_force, h_force) = levels(forced);
    let (s_every, h_every) = levels(&every);
    let a = crate::diagnose::select::forward::select_from(cands, &rows, th, s_every, h_every, forced);
    let b = crate::diagnose::select::forward::select_from(cands, &rows, th, s_force, h_force, forced);
    let n_rows: usize = rows.iter().map(|r| r.rows.len()).sum();
    let score = |h: &Hypothesis| h.log_var_per_row * n_rows as f64 + h.fit.beta.len() as f64 * (n_rows as f64).ln();
    let possible = |h: &Hypothesis| {
        let mut pos = 0;
        h.chosen.iter().all(|&i| {
            let k = cands[i].columns();
            let ok = cands[i].admissible(&h.fit.beta[pos..pos + k]);
            pos += k;
            ok
        })
    };
    let mut best = if !possible(&a) || (possible(&b) && score(&b) < score(&a)) {
        b
    } else {
        a
    };
    best.delay = from.delay;
    best.clip = from.clip;
    let mut best = crate::diagnose::select::friction::complete(cands, &rows, th, best);
    best.rows = rows;
    best
}

/// The exact refit's veto for the external effects among the chosen, with
/// the force's base columns as forcings of the propagation.
fn veto(s: &Setup, h: &Hypothesis, forcings: &[Vec<Forcing>], ev: &mut BTreeMap<usize, Evidence>) {
    let ext_of = |ci: usize| match s.cands[ci].kind {
        Kind::PuckDrag => Some(ExtParam::Drag),
        Kind::TableTilt => Some(ExtParam::Tilt),
        Kind::ThrustScale => Some(ExtParam::ThrustScale),
        _ => None,
    };
    let set: Vec<(usize, ExtParam)> = h.chosen.iter().filter_map(|&ci| ext_of(ci).map(|p| (ci, p))).collect();
    if set.is_empty() {
        return;
    }
    let mut c_hat = 0.0;
    let mut pos = 0;
    for &ci in &h.chosen {
        if s.cands[ci].kind == Kind::PuckDrag {
            c_hat = h.fit.beta[pos];
        }
        pos += s.cands[ci].columns();
    }
    let models: Vec<Model> = s.runs.iter().map(|(_, m)| m.clone()).collect();
    let Some(problem) = ExternalProblem::with_forcing(&models, s.paths, s.thrusters, 2.0 * c_hat.max(0.0), forcings)
    else {
        return;
    };
    let params: Vec<ExtParam> = set.iter().map(|(_, p)| *p).collect();
    let (fit, vs) = vetoes(&problem, &params);
    for (ci, p) in &set {
        let Some(e) = ev.get_mut(ci) else { continue };
        e.exact = Some(match p {
            ExtParam::Drag => vec![fit.drag],
            ExtParam::Tilt => fit.tilt.to_vec(),
            ExtParam::ThrustScale => vec![fit.thrust_scale],
        });
        if let Some(v) = vs.iter().find(|v| v.param == *p) {
            e.survives_exact = Some(v.survives);
            e.position = Some(PositionEvidence {
                what: "the held-out runs' camera attitude and position, base propagated with the effects and the force outside the vocabulary (χ²)".into(),
                with: v.with,
                without: v.without,
                runs_improved: v.runs_improved,
                runs: v.runs,
                improves: v.survives,
            });
        }
    }
}

/// The force outside the vocabulary as refitted beside the effects.
fn refit_outside(h: &Hypothesis, terms: &[Term], free: &[usize], ncand: usize, checks: Vec<Check>) -> Vec<Unexplained> {
    let ncol = h.beta_full.len();
    let normals = h.normals(ncol);
    let cols: Vec<usize> = h.fit.cols.clone();
    let jack = select::jackknife(&normals, &cols);
    let mut fitted = Vec::new();
    let mut off = ncand;
    for t in terms {
        let pos: Vec<usize> = (off..off + t.columns())
            .map(|c| cols.iter().position(|&x| x == c).expect("forced column"))
            .collect();
        let value: Vec<f64> = pos.iter().map(|&p| h.fit.beta[p]).collect();
        let sigma: Vec<f64> = pos
            .iter()
            .map(|&p| jack[p].max(h.fit.cov[(p, p)].max(0.0).sqrt()))
            .collect();
        let z = value
            .iter()
            .zip(&sigma)
            .map(|(v, s)| (v / s.max(1e-300)).powi(2))
            .sum::<f64>()
            .sqrt();
        fitted.push(FittedTerm {
            term: *t,
            name: t.name(free),
            value,
            sigma,
            z,
        });
        off += t.columns();
    }
    characterise::group(&fitted, free, checks)
}

/// χ² per row group of the rows under `beta` (full length), each row
/// weighed by its noise level and its known extra variance.
fn chi2_by_group(h: &Hypothesis, beta: &[f64]) -> BTreeMap<Group, f64> {
    let mut out: BTreeMap<Group, f64> = BTreeMap::new();
    for r in &h.rows {
        for row in &r.rows {
            let s = h.sigma.get(&(row.group, row.t.1 < 0.0)).copied().unwrap_or(1.0);
            let w = 1.0 / (s * s + select::row_extra_variance(row, &h.beta_full));
            let e = row.y - row.x.iter().zip(beta).map(|(a, b)| a * b).sum::<f64>();
            *out.entry(row.group).or_default() += w * e * e;
        }
    }
    out
}

/// The χ² each row group gains when the columns `drop` leave the joint fit
/// and the rest is refitted, largest first (groups that gain less than one
/// left out).
fn explains(h: &Hypothesis, drop: &[usize], free: &[usize]) -> Vec<(String, f64)> {
    let ncol = h.beta_full.len();
    let normals = h.normals(ncol);
    let all: Vec<usize> = (0..normals.len()).collect();
    let rest: Vec<usize> = h.fit.cols.iter().copied().filter(|c| !drop.contains(c)).collect();
    let Some(f) = select::fit(&normals, &rest, &all) else {
        return Vec::new();
    };
    let mut beta = vec![0.0; ncol];
    for (i, &c) in rest.iter().enumerate() {
        beta[c] = f.beta[i];
    }
    let with = chi2_by_group(h, &h.beta_full);
    let without = chi2_by_group(h, &beta);
    let mut v: Vec<(String, f64)> = without
        .iter()
        .map(|(g, x)| (g.name(free), x - with.get(g).copied().unwrap_or(0.0)))
        .filter(|(_, d)| *d >= 1.0)
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    v
}

/// How each named effect and each group of the force's terms were told apart.
fn told_apart(
    cands: &[Candidate],
    h: &Hypothesis,
    named: &[usize],
    terms: &[Term],
    free: &[usize],
    ncand: usize,
) -> Vec<ToldApart> {
    let cols = h.fit.cols.clone();
    let corr = correlation_matrix(&h.fit.cov);
    // The force's parts as the report groups them: the base's terms
    // together, each joint's, the accelerometer's.
    let mut parts: Vec<(String, Vec<usize>)> = Vec::new();
    let mut off = ncand;
    for t in terms {
        let key = part_of(*t, free);
        let c: Vec<usize> = (off..off + t.columns()).collect();
        match parts.iter_mut().find(|p| p.0 == key) {
            Some(p) => p.1.extend(c),
            None => parts.push((key, c)),
        }
        off += t.columns();
    }
    let mut out = Vec::new();
    for &ci in named {
        let mine = select::columns(cands, &[ci]);
        let effect_explains = explains(h, &mine, free);
        for (name, pc) in &parts {
            let mut r: f64 = 0.0;
            for m in &mine {
                for p in pc {
                    let (i, j) = (
                        cols.iter().position(|x| x == m).expect("chosen"),
                        cols.iter().position(|x| x == p).expect("forced"),
                    );
                    if corr[(i, j)].abs() > r.abs() {
                        r = corr[(i, j)];
                    }
                }
            }
            let outside_explains = explains(h, pc, free);
            let top = |v: &[(String, f64)]| {
                v.iter()
                    .take(2)
                    .map(|(g, d)| format!("{g} (Δχ² {d:.0})"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let sentence = format!(
                "{} and {name} were told apart in one fit of both: their columns correlate at {r:+.2}; without the {} the χ² rises most on {}, without {name} on {}.",
                cands[ci].label,
                cands[ci].label,
                if effect_explains.is_empty() {
                    "no row group".to_string()
                } else {
                    top(&effect_explains)
                },
                if outside_explains.is_empty() {
                    "no row group".to_string()
                } else {
                    top(&outside_explains)
                },
            );
            out.push(ToldApart {
                effect: cands[ci].label.clone(),
                outside: name.clone(),
                correlation: r,
                effect_explains: effect_explains.clone(),
                outside_explains,
                sentence,
            });
        }
    }
    out
}

/// The part of the force outside the vocabulary a library term belongs to,
/// as the report groups them ([`crate::diagnose::characterise`]): the base's terms
/// together, each joint's, the accelerometer's.
pub fn part_of(t: Term, free: &[usize]) -> String {
    match t {
        Term::JointTorque(k) | Term::JointSpring(k) => {
            format!("the torque outside the vocabulary on joint {}", free[k])
        }
        Term::AccelScale => "the accelerometer's scale error".into(),
        _ => "the force outside the vocabulary on the base".into(),
    }
}

/// How the effects named beside `u` (one part of the force) were told
/// apart from it.
pub fn told_apart_from<'a>(m: &'a Mixed, u: &Unexplained, free: &[usize]) -> Vec<&'a ToldApart> {
    let parts: Vec<String> = u.terms.iter().map(|t| part_of(t.term, free)).collect();
    m.told_apart.iter().filter(|t| parts.contains(&t.outside)).collect()
}
