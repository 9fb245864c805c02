//! From rows to named effects: the selection, the evidence, and the gate.
//!
//! 1. **Selection** (as before): forward selection by the drop in χ² over an
//!    information criterion, physical signs, formal significance and
//!    leave-one-run-out prediction, with the noise levels re-estimated from
//!    the residuals; the encoder delay and the clip as whole alternatives.
//!    The drag's regressors use the CM velocity that the model with the
//!    current estimates of the external forces implies, so the selection is
//!    repeated until those estimates settle.
//! 2. **Evidence** ([`crate::diagnose::evidence`]): each chosen effect's uncertainty
//!    from a jackknife over runs as well as from the fit, a model-form floor
//!    from refits under other forms of the rows, the exact output-error
//!    refit of the external effects, and the held-out runs' positions.
//! 3. **The gate**: an effect is named only if it is significant with the
//!    honest uncertainty, exceeds its model-form floor, survives the exact
//!    refit of its companions and improves the held-out runs' positions.
//!    Otherwise it is reported as ambiguous, with the alternatives.
//! 4. **Adequacy** ([`crate::diagnose::checks`]): with the named effects every physics
//!    check is back at its sensors' noise, or nothing is named and the
//!    mismatch is reported as outside the vocabulary.

mod audit;
mod selection;

use crate::diagnose::candidates::Candidate;
use crate::diagnose::checks::noise::SensorNoise;
use crate::diagnose::checks::{Check, group_checks, predicted_noise};
use crate::diagnose::evidence::{self, Evidence, Gate};
use crate::diagnose::evidence::{Ambiguous, Found};
use crate::diagnose::rows::{self, RowForm, RunRows, RunSignals};
use crate::diagnose::select::hypothesis::{Hypothesis, full_beta};
use crate::diagnose::select::{self, NoiseKey, Thresholds};
use crate::diagnose::{adc_step, parameter_names, term_name};
use crate::effects::Effect;
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::ExternalModel;
use crate::recording::Recording;
use audit::audit_with;
use selection::{Selection, Setup, nominal_hypothesis, select_settled};
use std::collections::BTreeMap;

/// The result of the identification.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The effects named (empty when they leave a physics check failing).
    pub found: Vec<Found>,
    /// Effects the selection chose that the gate did not name.
    pub ambiguous: Vec<Ambiguous>,
    /// Effects the gate named that leave a physics check failing: the
    /// mismatch is not (only) of the vocabulary, so they are not named.
    pub unconfirmed: Vec<Found>,
    /// The physics checks on the residual with the named effects.
    pub adequacy: Vec<Check>,
    /// The physics checks of the nominal model.
    pub nominal_checks: Vec<Check>,
    /// The chosen hypothesis (its fit is the named effects').
    pub hypothesis: Hypothesis,
    /// The candidates.
    pub candidates: Vec<Candidate>,
    /// The nominal hypothesis (no effect) for comparisons.
    pub nominal: Hypothesis,
    /// Correlations between the named effects' parameters.
    pub correlation: Vec<Vec<f64>>,
    /// Names of the correlated parameters.
    pub parameter_names: Vec<String>,
    /// The floors the report states: below these, an effect is not told
    /// from the model-form error of these maneuvers.
    pub floors: Vec<String>,
    /// The sensors' noise per run.
    pub sensor_noise: Vec<SensorNoise>,
    /// The predicted noise of each row group.
    pub row_noise: BTreeMap<NoiseKey, f64>,
    /// The external model the drag regressors were built with.
    pub external: ExternalModel,
    /// The rows' signals per run (for the characterisation of a mismatch).
    pub signals: Vec<RunSignals>,
    /// The momentum audit with the nominal model.
    pub audit: crate::momentum::FolderAudit,
    /// The momentum audit with the named effects.
    pub audit_after: crate::momentum::FolderAudit,
    /// What the vocabulary cannot name, characterised by the library of
    /// state functions (empty when every check holds, or when no term of
    /// the library earns its place).
    pub outside: Vec<crate::diagnose::characterise::Unexplained>,
    /// The vocabulary fitted beside that force and judged again
    /// ([`crate::diagnose::characterise::mixed`]): when it names effects, they are `found` and the
    /// force's terms in `outside` are refitted beside them.
    pub mixed: Option<crate::diagnose::characterise::mixed::Mixed>,
}

impl Identification {
    /// Every effect fitted: the named ones, or the unconfirmed ones when the
    /// fit leaves a physics check failing.
    pub fn fitted(&self) -> impl Iterator<Item = &Found> {
        self.found.iter().chain(self.unconfirmed.iter())
    }

    /// The physics checks that still fail with the effects fitted.
    pub fn failing(&self) -> Vec<&Check> {
        self.adequacy.iter().filter(|c| !c.pass).collect()
    }

    /// The joint explanation when it names effects beside a force outside
    /// the vocabulary.
    pub fn beside(&self) -> Option<&crate::diagnose::characterise::mixed::Mixed> {
        self.mixed.as_ref().filter(|m| !m.found.is_empty())
    }

    /// The effects of the model the diagnosis holds with their parameters
    /// fitted without run `r` (for its held-out comparison): the chosen
    /// linear effects (the ambiguous ones kept beside the named, as the
    /// adequacy checks have them; beside a force outside the vocabulary,
    /// the joint fit's, the force itself not being an effect), then the
    /// encoder delay and the clip.
    pub fn held_out_effects(&self, r: usize, imu_nominal: [f64; 2]) -> Option<Vec<Effect>> {
        let h = self.beside().map_or(&self.hypothesis, |m| &m.hypothesis);
        let normals = h.normals(h.beta_full.len());
        let cols = h.cols(&self.candidates);
        let others: Vec<usize> = (0..normals.len()).filter(|&x| x != r).collect();
        let fit = select::fit(&normals, &cols, &others)?;
        let mut effects = Vec::new();
        let mut pos = 0;
        for &ci in &h.chosen {
            let c = &self.candidates[ci];
            let k = c.columns();
            effects.push(c.effect(&fit.beta[pos..pos + k], imu_nominal));
            pos += k;
        }
        effects.extend(
            self.fitted()
                .filter(|f| matches!(f.effect, Effect::EncoderDelay { .. } | Effect::CurrentClip { .. }))
                .map(|f| f.effect),
        );
        Some(effects)
    }
}

/// Everything the identification reads from the runs.
pub struct Inputs<'a> {
    /// Runs with their models.
    pub runs: &'a [(Recording, Model)],
    /// The vehicle.
    pub params: &'a crate::params::Params,
    /// The experiment.
    pub experiment: &'a crate::recording::Experiment,
    /// Thresholds.
    pub thresholds: &'a Thresholds,
}

/// Identify the effects in a set of runs.
pub fn identify(inp: &Inputs) -> Identification {
    let s = Setup::new(inp);
    let imu = s.params.file.imu.at;
    let Selection {
        mut best,
        base,
        alternative_cv,
        v_cm,
        ext,
    } = select_settled(&s);
    let sigs = s.signals(best.delay, best.clip, &v_cm);

    // ---------------------------------------------------------------- evidence and the gate
    let build_ref = |sg: &[RunSignals], f: &RowForm| s.rows(sg, f);
    let sig_ref = |d, c, v: &[Option<Vec<Vec2>>]| s.signals(d, c, v);
    let gate_of = |h: &Hypothesis| -> Gate {
        let ctx = evidence::Context {
            runs: s.runs,
            params: s.params,
            experiment: s.experiment,
            cands: &s.cands,
            paths: &s.paths,
            thrusters: s.thrusters,
            hypothesis: h,
            signals: &sigs,
            build: &build_ref,
            sig_with: &sig_ref,
            v_cm: &v_cm,
            thresholds: s.th,
        };
        evidence::gate(&ctx)
    };
    let (gate, ev) = gate_and_refit(&s, &mut best, &gate_of);
    let (named_set, gate_ambiguous) = present_in_every_run(&best, &s.cands, &gate, &ev, imu);
    let Named {
        mut found,
        named_ci,
        impossible,
    } = named_effects(&s, &best, &named_set, &ev);
    found.extend(whole_alternatives(&s, &best, &base, alternative_cv));
    let mut ambiguous: Vec<Ambiguous> = gate_ambiguous;
    ambiguous.extend(impossible);

    // ---------------------------------------------------------------- adequacy
    let Adequacy {
        noise,
        row_noise,
        adequacy,
        nominal_checks,
        audit,
        audit_after,
    } = adequacy_checks(&s, &best, &base, &sigs, &mut found, &named_ci);
    let free = s.model0().free_joints().to_vec();
    // A force on the base acts on the attitude too when the angular
    // momentum check fails with the vocabulary alone.
    let theta_fails = adequacy
        .iter()
        .any(|c| !c.pass && c.what == rows::Group::Momentum(0).name(&free));
    let adequate = adequacy.iter().all(|c| c.pass);
    let unconfirmed = if adequate {
        Vec::new()
    } else {
        std::mem::take(&mut found)
    };
    let outside = if adequate {
        Vec::new()
    } else {
        let models: Vec<&Model> = s.runs.iter().map(|(_, m)| m).collect();
        let mut v = crate::diagnose::characterise::characterise(
            &best,
            &s.cands,
            &sigs,
            &models,
            &row_noise,
            s.th,
            s.any_thrust(),
            s.form.ramp,
            Default::default(),
        );
        add_theta(&mut v, theta_fails);
        v
    };
    // ---------------------------------------------------------------- the vocabulary beside it
    // When a force outside the vocabulary is characterised, the
    // vocabulary's effects are fitted beside it and judged again; those
    // that hold up are named, the force stays unexplained.
    let mixed = if outside.is_empty() || std::env::var("SPACEARM_NO_MIXED").is_ok() {
        None
    } else {
        let setup = crate::diagnose::characterise::mixed::Setup {
            runs: s.runs,
            params: s.params,
            experiment: s.experiment,
            cands: &s.cands,
            paths: &s.paths,
            thrusters: s.thrusters,
            thresholds: s.th,
            build: &build_ref,
            sig_with: &sig_ref,
            row_noise: &row_noise,
            any_thrust: s.any_thrust(),
            v_cm: &v_cm,
        };
        crate::diagnose::characterise::mixed::explain(&setup, &best, &sigs, &outside)
    };
    let (mut found, mut unconfirmed, mut outside, mut audit_after) = (found, unconfirmed, outside, audit_after);
    if let Some(m) = mixed.as_ref().filter(|m| !m.found.is_empty()) {
        found = m.found.clone();
        unconfirmed = Vec::new();
        ambiguous = m.ambiguous.clone();
        outside = m.outside.clone();
        add_theta(&mut outside, theta_fails);
        audit_after = audit_with(s.runs, s.params, s.experiment, &found);
    }
    // Correlations of every kept effect's parameters (the ambiguous ones
    // are fitted beside the named ones), named by term.
    let (correlation, names) = match mixed.as_ref().filter(|m| !m.found.is_empty()) {
        Some(m) => mixed_correlation(&s.cands, m, s.params, &free),
        None => {
            let names = parameter_labels(&s.cands, &best.chosen, imu);
            (correlation(&best.fit.cov, best.fit.beta.len().min(names.len())), names)
        }
    };
    let all: Vec<usize> = (0..s.runs.len()).collect();
    let nominal = nominal_hypothesis(&base, s.ncol, &all);
    Identification {
        mixed,
        found,
        ambiguous,
        unconfirmed,
        adequacy,
        nominal_checks,
        hypothesis: best,
        candidates: s.cands,
        nominal,
        correlation,
        parameter_names: names,
        floors: gate.floors,
        sensor_noise: noise,
        row_noise,
        external: ext,
        signals: sigs,
        outside,
        audit,
        audit_after,
    }
}

/// The gate on the selection's effects, then the model the rest works
/// with: the named effects with the ambiguous ones beside them (they are
/// real structure of the rows, only not told apart from their
/// alternatives), but without those a force outside the vocabulary
/// explains as well (that force is characterised instead), refitted and
/// judged again. Returns the first pass's gate and the evidence of the
/// effects kept.
fn gate_and_refit(
    s: &Setup,
    best: &mut Hypothesis,
    gate_of: &dyn Fn(&Hypothesis) -> Gate,
) -> (Gate, BTreeMap<usize, Evidence>) {
    let gate = gate_of(best);
    let mut kept: Vec<usize> = best
        .chosen
        .iter()
        .copied()
        .filter(|c| !gate.challenged.contains(c))
        .collect();
    let normals = best.normals(s.ncol);
    let all: Vec<usize> = (0..s.runs.len()).collect();
    let mut cols = select::columns(&s.cands, &kept);
    // A subset of a fitted set: singular only through rounding, and then
    // nothing is kept.
    let fit = match select::fit(&normals, &cols, &all) {
        Some(f) => f,
        None => {
            kept.clear();
            cols.clear();
            select::fit(&normals, &[], &all).expect("a fit of no columns always exists")
        }
    };
    best.beta_full = full_beta(s.ncol, &cols, &fit.beta);
    best.fit = fit;
    best.chosen = kept;
    if best.chosen.is_empty() {
        return (gate, BTreeMap::new());
    }
    let mut g = gate_of(best);
    // Keep the first pass's position and exact-refit evidence where the
    // refit has none (they are about the same effects).
    for (k, e) in g.evidence.iter_mut() {
        if let Some(old) = gate.evidence.get(k) {
            if e.position.is_none() {
                e.position = old.position.clone();
            }
            if e.exact.is_none() {
                e.exact = old.exact.clone();
                e.survives_exact = old.survives_exact;
            }
        }
    }
    (gate, g.evidence)
}

/// The linear effects the gate names, and those it cannot.
struct Named {
    /// The named effects with their honest σ.
    found: Vec<Found>,
    /// Their candidates.
    named_ci: Vec<usize>,
    /// Named by the evidence, but at a value no vehicle can have.
    impossible: Vec<Ambiguous>,
}

/// The chosen candidates in `named_set` as effects with their evidence.
/// A value no vehicle can have (a mass, an inertia or a torque constant at
/// or below zero, a negative friction or drag) is never named, whatever
/// its evidence.
fn named_effects(s: &Setup, best: &Hypothesis, named_set: &[usize], ev: &BTreeMap<usize, Evidence>) -> Named {
    let imu = s.params.file.imu.at;
    let mut found = Vec::new();
    let mut named_ci = Vec::new();
    let mut impossible = Vec::new();
    let mut pos = 0;
    for &ci in &best.chosen {
        let c = &s.cands[ci];
        let k = c.columns();
        if !named_set.contains(&ci) {
            pos += k;
            continue;
        }
        let beta: Vec<f64> = (pos..pos + k).map(|i| best.fit.beta[i]).collect();
        let effect = c.effect(&beta, imu);
        let e = ev.get(&ci).cloned().unwrap_or_default();
        if !c.admissible(&beta) {
            impossible.push(Ambiguous {
                found: Found {
                    effect,
                    uncertainty: BTreeMap::new(),
                    z: e.z_honest,
                    delta_chi2: f64::NAN,
                    cv: (f64::NAN, f64::NAN),
                    label: c.label.clone(),
                    evidence: e,
                    between_runs: None,
                },
                reasons: vec![
                    "its fitted value is physically impossible (at or below zero), so the fit is not this effect"
                        .into(),
                ],
                alternatives: Vec::new(),
            });
            pos += k;
            continue;
        }
        let mut unc = BTreeMap::new();
        for (name, s) in parameter_names(&effect).into_iter().zip(&e.sigma_honest) {
            let s = if name == "bias" { s.to_degrees() } else { *s };
            unc.insert(name.clone(), s);
        }
        let step = best.log.iter().find(|s| s.candidate == ci);
        found.push(Found {
            effect,
            uncertainty: unc,
            z: e.z_honest,
            delta_chi2: step.map(|s| s.delta_chi2).unwrap_or(f64::NAN),
            cv: step.map(|s| s.cv).unwrap_or((f64::NAN, f64::NAN)),
            label: c.label.clone(),
            evidence: e,
            between_runs: None,
        });
        named_ci.push(ci);
        pos += k;
    }
    Named {
        found,
        named_ci,
        impossible,
    }
}

/// The whole alternatives the selection chose: an encoder delay (a whole
/// number of lines chosen by likelihood: no standard error) and a clip
/// (its level known to within the band of clipped readings).
fn whole_alternatives(s: &Setup, best: &Hypothesis, base: &Hypothesis, alternative_cv: (f64, f64)) -> Vec<Found> {
    let mut found = Vec::new();
    let n_rows: usize = best.rows.iter().map(|r| r.rows.len()).sum();
    if best.delay > 0 {
        found.push(Found {
            effect: Effect::EncoderDelay {
                samples: best.delay as u32,
            },
            uncertainty: BTreeMap::new(),
            z: f64::NAN,
            delta_chi2: ((base.log_var_per_row - best.log_var_per_row) * n_rows as f64).max(0.0),
            cv: alternative_cv,
            label: "encoder delay".into(),
            evidence: Evidence::default(),
            between_runs: None,
        });
    }
    if let Some(c) = best.clip {
        let model0 = s.model0();
        found.push(Found {
            effect: Effect::CurrentClip { i_max: c.i_max },
            uncertainty: BTreeMap::from([(
                "i_max".into(),
                (c.i_max - c.threshold).max(0.5 * adc_step(&s.runs[0].0.current[model0.free_joints()[0] - 1])) / 3.0,
            )]),
            z: f64::NAN,
            delta_chi2: f64::NAN,
            cv: alternative_cv,
            label: "clipped current readings".into(),
            evidence: Evidence::default(),
            between_runs: None,
        });
    }
    found
}

/// The physics checks against the sensors' noise, nominal and with the
/// effects, and the momentum audit both ways.
struct Adequacy {
    /// The sensors' noise per run.
    noise: Vec<SensorNoise>,
    /// The predicted noise of each row group.
    row_noise: BTreeMap<NoiseKey, f64>,
    /// The checks with the effects fitted (the audit's first).
    adequacy: Vec<Check>,
    /// The checks of the nominal model (the audit's first).
    nominal_checks: Vec<Check>,
    /// The momentum audit with the nominal model.
    audit: crate::momentum::FolderAudit,
    /// The momentum audit with the named effects.
    audit_after: crate::momentum::FolderAudit,
}

/// Measure the sensors' noise on the quiet lines, predict each row group's
/// noise from it, and check every group, nominal and with the effects
/// (one value for all runs, or each run's own where an effect varies
/// between runs: `found` gets its spread), and the momentum audit.
fn adequacy_checks(
    s: &Setup,
    best: &Hypothesis,
    base: &Hypothesis,
    sigs: &[RunSignals],
    found: &mut [Found],
    named_ci: &[usize],
) -> Adequacy {
    let noise: Vec<SensorNoise> = sigs
        .iter()
        .map(|sg| SensorNoise::measure(sg, 0..sg.align.saturating_sub(best.delay)))
        .collect();
    let bf = |r: usize, sg: &RunSignals| rows::build(&s.runs[r].1, s.thrusters, sg, &s.cands, &s.form);
    // (the numerical columns do not change a row's y, so the noise needs none)
    let row_noise = predicted_noise(sigs, &noise, &bf, &best.rows, 0x5eed);
    let free = s.model0().free_joints().to_vec();
    let any_thrust = s.any_thrust();
    // One value for all runs, or a value per run: each named effect's
    // columns split by run; the checks with each run's own values where
    // an effect varies.
    // Each test over runs starts from the gate's values and σ (a refit on
    // rebuilt rows replaces the test's, never adds to it).
    let untested: Vec<Found> = found.to_vec();
    let mut per_run_beta = vary_between_runs(found, named_ci, best, &s.cands, s.params.file.imu.at);
    // A drag that differs between runs also moves each run's CM velocity,
    // which the drag's columns read: the runs' rows are rebuilt with the
    // velocity each run's own drag implies and the values refitted on them,
    // until no run's drag moves by more than OWN_DRAG_RTOL of the mean.
    let mut own_drag: Option<Vec<RunRows>> = None;
    for _ in 0..OWN_DRAG_ROUNDS {
        let Some((rows, dcol)) = per_run_beta.as_ref().and_then(|b| rows_with_own_drag(s, best, sigs, b)) else {
            break;
        };
        let before: Vec<f64> = per_run_beta.iter().flatten().map(|b| b[dcol]).collect();
        let h = best.with_rows(rows);
        found.clone_from_slice(&untested);
        per_run_beta = vary_between_runs(found, named_ci, &h, &s.cands, s.params.file.imu.at);
        own_drag = Some(h.rows);
        let after: Vec<f64> = per_run_beta.iter().flatten().map(|b| b[dcol]).collect();
        let mean = after.iter().sum::<f64>() / after.len().max(1) as f64;
        let moved = before
            .iter()
            .zip(&after)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if after.len() != before.len() || moved <= OWN_DRAG_RTOL * mean.abs() {
            break;
        }
    }
    let betas: Vec<&[f64]> = match &per_run_beta {
        Some(b) => b.iter().map(|v| v.as_slice()).collect(),
        None => vec![best.beta_full.as_slice()],
    };
    let checked = own_drag.as_deref().unwrap_or(&best.rows);
    let mut adequacy = group_checks(checked, &betas, &row_noise, &free, any_thrust, true);
    let mut nominal_checks = group_checks(&base.rows, &[&vec![0.0; s.ncol]], &row_noise, &free, any_thrust, false);
    // The momentum audit: the base's rotation and translation along the
    // recorded joint path against conservation, nominal and with the effects.
    let audit = crate::momentum::audit_with_effects(s.runs, s.params, s.experiment, &[]);
    if let Some(c) = crate::diagnose::checks::audit_check(&audit, false) {
        nominal_checks.insert(0, c);
    }
    let audit_after = audit_with(s.runs, s.params, s.experiment, found);
    if let Some(c) = crate::diagnose::checks::audit_check(&audit_after, true) {
        adequacy.insert(0, c);
    }
    Adequacy {
        noise,
        row_noise,
        adequacy,
        nominal_checks,
        audit,
        audit_after,
    }
}

/// Most rounds of rows rebuilt with each run's own drag (a bound on the
/// loop). On the suite's folder with c = 3 N s/m ±40 % between runs, the
/// farthest run's c (truth 6.19) reads 5.33 from the mean's velocity, then
/// 5.98, 6.17 and 6.23 over three rounds.
const OWN_DRAG_ROUNDS: usize = 5;
/// A round that moves no run's drag by more than this fraction of the
/// runs' mean ends the loop (a convergence tolerance, below the runs' own
/// σ there, 0.13 N s/m or 3.5 % of the mean).
const OWN_DRAG_RTOL: f64 = 0.01;

/// Where the puck drag differs between runs, each run's rows with the CM
/// velocity that run's own drag implies: the selection's rows take the
/// velocity propagated with the runs' mean c, and the drag's columns read
/// it, so a run whose c is far from the mean is checked against the wrong
/// signature. None where no drag is named or it is one value for all;
/// with the rows, the drag's column.
fn rows_with_own_drag(
    s: &Setup,
    best: &Hypothesis,
    sigs: &[RunSignals],
    betas: &[Vec<f64>],
) -> Option<(Vec<RunRows>, usize)> {
    use rayon::prelude::*;
    let drag = *best
        .chosen
        .iter()
        .find(|&&ci| s.cands[ci].kind == crate::diagnose::candidates::Kind::PuckDrag)?;
    let dcol = select::columns(&s.cands, &[drag])[0];
    if betas.len() != s.runs.len()
        || betas.iter().any(|b| b.len() != s.ncol)
        || betas.iter().all(|b| b[dcol] == betas[0][dcol])
    {
        return None;
    }
    let cols = select::columns(&s.cands, &best.chosen);
    let rows = (0..s.runs.len())
        .into_par_iter()
        .map(|r| {
            let beta: Vec<f64> = cols.iter().map(|&c| betas[r][c]).collect();
            let ext = selection::external_of(&s.cands, &best.chosen, &beta, s.thrusters);
            let mut sg = sigs[r].clone();
            sg.v_cm = crate::momentum::cm_velocity(&s.runs[r].1, &ext, &s.paths[r]).map(|v| v[..sg.t.len()].to_vec());
            s.run_rows(r, &sg, &s.form)
        })
        .collect();
    Some((rows, dcol))
}

/// Each chosen candidate's parameters named `<term>.<parameter>`.
fn parameter_labels(cands: &[Candidate], chosen: &[usize], imu: [f64; 2]) -> Vec<String> {
    let mut names = Vec::new();
    for &ci in chosen {
        let c = &cands[ci];
        let e = c.effect(&vec![0.0; c.columns()], imu);
        for name in parameter_names(&e) {
            names.push(format!("{}.{name}", term_name(&e)));
        }
    }
    names
}

/// The correlation matrix of the first `k` parameters of covariance `cov`.
fn correlation(cov: &nalgebra::DMatrix<f64>, k: usize) -> Vec<Vec<f64>> {
    (0..k)
        .map(|i| {
            (0..k)
                .map(|j| cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt())
                .collect()
        })
        .collect()
}

/// Each named linear effect tested for a value per run
/// ([`crate::diagnose::select::between_runs`]); where one varies, its parameters become the
/// runs' mean, its σ the mean's with the spread included (never below the
/// honest σ), and the per-run column values of the fit are returned.
fn vary_between_runs(
    found: &mut [Found],
    named_ci: &[usize],
    h: &Hypothesis,
    cands: &[Candidate],
    imu: [f64; 2],
) -> Option<Vec<Vec<f64>>> {
    let normals = h.normals(h.beta_full.len());
    let cols = h.cols(cands);
    let maps: Vec<Box<dyn Fn(&[f64]) -> Vec<f64>>> = named_ci
        .iter()
        .map(|&ci| {
            let c = cands[ci].clone();
            Box::new(move |b: &[f64]| c.effect(b, imu).real_parameters().iter().map(|p| p.1).collect())
                as Box<dyn Fn(&[f64]) -> Vec<f64>>
        })
        .collect();
    let effects: Vec<crate::diagnose::select::between_runs::Columns> = named_ci
        .iter()
        .zip(found.iter())
        .zip(&maps)
        .map(|((&ci, f), m)| crate::diagnose::select::between_runs::Columns {
            split: select::columns(cands, &[ci]),
            floor: f.evidence.floor.clone(),
            params: m.as_ref(),
        })
        .collect();
    let (tests, betas) = crate::diagnose::select::between_runs::judge(&normals, &cols, &h.beta_full, &effects);
    for (f, t) in found.iter_mut().zip(tests) {
        if let Some(v) = t.as_ref().filter(|v| v.varies) {
            for (j, name) in parameter_names(&f.effect).iter().enumerate() {
                if let Some(e) = f.effect.with_parameter(name, v.mean[j]) {
                    f.effect = e;
                }
                let s = f.uncertainty.entry(name.clone()).or_insert(0.0);
                *s = s.max(v.sigma_mean[j]);
            }
        }
        f.between_runs = t;
    }
    betas
}

/// The gate's named effects, and its ambiguous ones less those held back
/// only by their honest σ when that σ is wide because the value differs
/// between runs: such an effect is named when the runs need values of
/// their own ([`crate::diagnose::select::between_runs::test`]) and every run shows it at
/// ≥ 5σ of its own σ (the floor included), with one sign.
fn present_in_every_run(
    h: &Hypothesis,
    cands: &[Candidate],
    gate: &Gate,
    ev: &BTreeMap<usize, Evidence>,
    imu: [f64; 2],
) -> (Vec<usize>, Vec<Ambiguous>) {
    let mut named = gate.named.clone();
    let mut ambiguous = Vec::new();
    let normals = h.normals(h.beta_full.len());
    let cols = h.cols(cands);
    for a in &gate.ambiguous {
        let only_sigma = !a.reasons.is_empty()
            && a.reasons
                .iter()
                .all(|r| r.starts_with("its significance with the honest"));
        let ci = h.chosen.iter().copied().find(|&ci| {
            let c = &cands[ci];
            term_name(&c.effect(&vec![0.0; c.columns()], imu)) == term_name(&a.found.effect)
        });
        let every_run = only_sigma
            && ci.is_some_and(|ci| {
                let floor = ev.get(&ci).map(|e| e.floor.clone()).unwrap_or_default();
                crate::diagnose::select::between_runs::test(&normals, &cols, &select::columns(cands, &[ci]), &floor)
                    .is_some_and(|v| {
                        v.varies && crate::diagnose::select::between_runs::every_run_shows(&v, evidence::MIN_Z_HONEST)
                    })
            });
        match ci.filter(|_| every_run) {
            Some(ci) => named.push(ci),
            None => ambiguous.push(a.clone()),
        }
    }
    (named, ambiguous)
}

/// A force on the base acts on the attitude too when the angular momentum
/// check fails with the vocabulary alone.
fn add_theta(v: &mut [crate::diagnose::characterise::Unexplained], theta_fails: bool) {
    for u in v.iter_mut() {
        if u.acts_on.iter().any(|a| a == "x_cm") && theta_fails && !u.acts_on.iter().any(|a| a == "theta") {
            u.acts_on.push("theta".into());
        }
    }
}

/// The correlations of the joint fit's parameters: the effects', then the
/// force's (named `outside: <term>.<k>`).
fn mixed_correlation(
    cands: &[Candidate],
    m: &crate::diagnose::characterise::mixed::Mixed,
    params: &crate::params::Params,
    free: &[usize],
) -> (Vec<Vec<f64>>, Vec<String>) {
    let h = &m.hypothesis;
    let mut names = parameter_labels(cands, &h.chosen, params.file.imu.at);
    for t in &m.terms {
        for k in 0..t.columns() {
            names.push(format!("outside: {}.{k}", t.name(free)));
        }
    }
    let k = h.fit.beta.len().min(names.len());
    (correlation(&h.fit.cov, k), names)
}
