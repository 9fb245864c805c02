//! Which candidates the runs support: held-out misfits, the honest σ, the
//! paired comparison with rivals, and the residuals before and after.

use super::*;
use crate::effects::Effect;
use rayon::prelude::*;
use serde::Serialize;

/// Least fraction of runs a named candidate must improve, held out.
pub const MIN_IMPROVED: f64 = 0.6;

/// Paired t over runs below which two candidates are not told apart.
pub const DISTINCT_T: f64 = 2.0;

/// A run's quiet-line residual before and after.
#[derive(Debug, Clone, Serialize)]
pub struct RunResidual {
    /// Run.
    pub run: String,
    /// RMS attitude residual with the nominal model (rad).
    pub theta_rms_before: f64,
    /// With the effects found, fitted without this run (rad).
    pub theta_rms_after: f64,
    /// RMS position residual with the nominal model (m).
    pub position_rms_before: f64,
    /// With the effects found, held out (m).
    pub position_rms_after: f64,
    /// Camera attitude noise (rad).
    pub noise_theta: f64,
    /// Camera position noise (m).
    pub noise_position: f64,
}

/// The selection of the audit-only diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Selection {
    /// Runs the fit used (indices into the diagnosis's runs).
    pub fitted_runs: Vec<usize>,
    /// Every candidate of each step: step 0 against the nominal, step 1 with the first effect found.
    pub steps: Vec<Vec<CandidateFit>>,
    /// Effects named.
    pub found: Vec<CandidateFit>,
    /// The best-supported candidate when the runs cannot tell it apart
    /// from others, with those others: nothing is named then.
    pub ambiguous: Option<AmbiguousFit>,
    /// Outliers.
    pub outliers: Vec<Outlier>,
    /// Whether too few runs were fitted to name anything ([`MIN_RUNS_TO_NAME`]).
    pub too_few_runs: bool,
    /// Why the best-supported candidate is not named when it passed every
    /// test of its own (the mismatch it explains is within the noise).
    pub not_named: Option<String>,
    /// When nothing is named nor best supported: the first step's
    /// candidate with the least held-out misfit among those that failed
    /// only the significance rule (physical, plausible, consistent with the
    /// bench, improving most held-out runs). Never named: it is what a
    /// check on other runs evaluates, to say whether more runs would
    /// confirm it.
    pub leading: Option<CandidateFit>,
}

/// A best-supported candidate that the runs cannot tell apart from others.
#[derive(Debug, Clone, Serialize)]
pub struct AmbiguousFit {
    /// The candidate with the least held-out misfit.
    pub best: CandidateFit,
    /// The others that also pass and whose held-out misfits the runs
    /// cannot tell from its (paired t over runs below [`DISTINCT_T`]).
    pub alternatives: Vec<String>,
    /// Paired t of each alternative against the best.
    pub paired_t: Vec<f64>,
}

impl Selection {
    /// Name nothing: every effect found becomes the best supported (with
    /// the effects after it dropped), for `why`.
    pub fn demote(&mut self, why: String) {
        if self.found.is_empty() {
            return;
        }
        let best = self.found.remove(0);
        self.found.clear();
        self.ambiguous = Some(AmbiguousFit {
            best,
            alternatives: Vec::new(),
            paired_t: Vec::new(),
        });
        self.not_named = Some(why);
    }

    /// The effects named, or the best-supported one when the runs cannot
    /// tell the candidates apart (for the residuals and the check on
    /// other runs, always labelled so).
    pub fn best_supported(&self) -> Vec<&CandidateFit> {
        let mut v: Vec<&CandidateFit> = self.found.iter().collect();
        if let Some(a) = &self.ambiguous {
            v.push(&a.best);
        }
        v
    }
}

/// Fewest runs a jackknife over runs is trusted with: with fewer, a
/// candidate is at best "best supported", never named.
pub const MIN_RUNS_TO_NAME: usize = 5;

/// Most effects the audit-only diagnosis names.
pub const MAX_EFFECTS: usize = 2;

/// The runs the fit uses and the outliers it sets aside: a run with
/// nothing to audit (with its reason), or whose camera-weighted misfit per
/// line exceeds [`OUTLIER_FACTOR`] times the folder's median.
pub fn outliers(prob: &AuditProblem, names: &[String]) -> (Vec<bool>, Vec<Outlier>) {
    let all: Vec<usize> = (0..prob.runs.len()).collect();
    let per_line: Vec<f64> = all
        .par_iter()
        .map(|&r| {
            prob.camera_misfit(r)
                .map_or(f64::NAN, |m| m.chi2() / m.residual.len().max(1) as f64)
        })
        .collect();
    let median = crate::stats::robust::upper_median(per_line.clone());
    let mut out = Vec::new();
    let mut keep = vec![false; all.len()];
    for r in all {
        if !per_line[r].is_finite() {
            if let Some((kind, sentence)) = unaudited_sentence(prob, r) {
                out.push(Outlier {
                    run: names[r].clone(),
                    kind: kind.into(),
                    sentence,
                });
            }
            continue;
        }
        if per_line[r] > OUTLIER_FACTOR * median.max(1.0) {
            out.push(Outlier {
                run: names[r].clone(),
                kind: "moves_without_thrust".into(),
                sentence: outlier_sentence(prob, r, per_line[r] / median.max(1.0)),
            });
        } else {
            keep[r] = true;
        }
    }
    (keep, out)
}

/// The runs that are not outliers (see [`outliers`]).
pub fn camera_keep(prob: &AuditProblem) -> Vec<bool> {
    let names: Vec<String> = prob.paths.iter().map(|p| p.name.clone()).collect();
    outliers(prob, &names).0
}

/// Select the physics that explains the audit of the runs.
pub fn select(prob: &AuditProblem, alt: &AuditProblem, names: &[String]) -> Selection {
    let all: Vec<usize> = (0..prob.runs.len()).collect();
    let nominal = prob.chi2(&all, &[]);
    let (keep, outliers) = self::outliers(prob, names);
    let fitted: Vec<usize> = all.iter().copied().filter(|&r| keep[r]).collect();
    let mut sel = Selection {
        fitted_runs: fitted.clone(),
        steps: Vec::new(),
        found: Vec::new(),
        ambiguous: None,
        outliers,
        too_few_runs: false,
        not_named: None,
        leading: None,
    };
    if fitted.len() < 3 {
        return sel;
    }
    let mut base: Vec<Effect> = Vec::new();
    let mut base_chi2: Vec<f64> = fitted.iter().map(|&r| nominal[r]).collect();
    let mut families = Family::all(prob.params);
    while sel.found.len() < MAX_EFFECTS && !families.is_empty() {
        let mut fits: Vec<CandidateFit> = families
            .iter()
            .map(|&f| fit_candidate(prob, alt, f, &base, &fitted, &base_chi2))
            .collect();
        let need = (MIN_IMPROVED * fitted.len() as f64).ceil() as usize;
        for f in fits.iter_mut() {
            f.rejected = if !f.physical {
                Some("its fitted parameters are not physical".into())
            } else if let Some(why) = implausible(f) {
                Some(why)
            } else if let Some(why) = against_the_bench(f) {
                Some(why)
            } else if f.chi2_held_out.partial_cmp(&f.chi2_nominal) != Some(std::cmp::Ordering::Less) {
                Some("it does not improve the runs it did not see".into())
            } else if f.improved < need {
                Some(format!(
                    "it improves {} of {} held-out runs (at least {need} needed)",
                    f.improved,
                    fitted.len()
                ))
            } else if f.z.is_nan() || f.z < crate::stats::rules::MIN_Z_HONEST {
                Some(format!(
                    "it lies {:.1}σ from the nominal with the jackknife over runs and the model-form floor, below {:.0}σ",
                    f.z,
                    crate::stats::rules::MIN_Z_HONEST
                ))
            } else {
                None
            };
        }
        if base.is_empty() {
            sel.leading = fits
                .iter()
                .filter(|f| {
                    f.physical
                        && implausible(f).is_none()
                        && against_the_bench(f).is_none()
                        && f.chi2_held_out < f.chi2_nominal
                        && f.improved >= need
                })
                .min_by(|a, b| a.chi2_held_out.total_cmp(&b.chi2_held_out))
                .cloned();
        }
        let best = fits
            .iter()
            .enumerate()
            .filter(|(_, f)| f.rejected.is_none())
            .min_by(|a, b| a.1.chi2_held_out.total_cmp(&b.1.chi2_held_out))
            .map(|(i, _)| i);
        let Some(bi) = best else {
            sel.steps.push(fits);
            break;
        };
        // Rivals the runs cannot tell apart: any other candidate that also
        // passes, by a paired comparison of held-out misfits over runs.
        let rivals: Vec<(String, f64)> = fits
            .iter()
            .enumerate()
            .filter(|(i, f)| *i != bi && f.rejected.is_none())
            .map(|(_, f)| (f.term.clone(), paired_t(&fits[bi].held_out, &f.held_out)))
            .filter(|(_, t)| *t < DISTINCT_T)
            .collect();
        let chosen = fits[bi].clone();
        sel.steps.push(fits);
        if fitted.len() < MIN_RUNS_TO_NAME {
            sel.ambiguous = Some(AmbiguousFit {
                best: chosen,
                alternatives: rivals.iter().map(|r| r.0.clone()).collect(),
                paired_t: rivals.iter().map(|r| r.1).collect(),
            });
            sel.too_few_runs = true;
            break;
        }
        if !rivals.is_empty() {
            sel.ambiguous = Some(AmbiguousFit {
                best: chosen,
                alternatives: rivals.iter().map(|r| r.0.clone()).collect(),
                paired_t: rivals.iter().map(|r| r.1).collect(),
            });
            break;
        }
        base.push(chosen.effect());
        base_chi2 = prob.chi2(&fitted, &base);
        families.retain(|f| *f != chosen.family);
        sel.found.push(chosen);
    }
    if !sel.found.is_empty() || sel.ambiguous.is_some() {
        sel.leading = None;
    }
    sel
}

/// Residuals before and after, per run: for a run the fit used, with the
/// effects refitted without it; for the others, with the effects as found.
pub fn residuals(prob: &AuditProblem, sel: &Selection, names: &[String], held_out: &[Vec<Effect>]) -> Vec<RunResidual> {
    (0..prob.runs.len())
        .into_par_iter()
        .filter_map(|r| {
            let before = prob.misfit(r, &[])?;
            let effects = match sel.fitted_runs.iter().position(|x| *x == r) {
                Some(i) => held_out[i].clone(),
                None => sel.best_supported().iter().map(|f| f.effect()).collect(),
            };
            let after = prob.misfit(r, &effects)?;
            let camera = prob.camera_misfit(r)?;
            Some(RunResidual {
                run: names[r].clone(),
                theta_rms_before: before.rms_theta(),
                theta_rms_after: after.rms_theta(),
                position_rms_before: before.rms_position(),
                position_rms_after: after.rms_position(),
                noise_theta: camera.noise_theta,
                noise_position: camera.noise_position,
            })
        })
        .collect()
}

/// The effects found, refitted without each fitted run in turn (each
/// effect's linearised jackknife from the step it was chosen in).
pub fn held_out_effects(sel: &Selection) -> Vec<Vec<Effect>> {
    (0..sel.fitted_runs.len())
        .map(|i| {
            sel.best_supported()
                .iter()
                .map(|f| f.family.effect(&f.loo[i]))
                .collect()
        })
        .collect()
}

/// A candidate whose runs' estimate contradicts what the vehicle file
/// states it knows from the bench (its `uncertainty`) by more than
/// [`crate::stats::rules::MAX_PRIOR_TENSION`]σ: the runs would need the
/// parameter where the bench says it is not, so another explanation is
/// likelier than the change.
fn against_the_bench(f: &CandidateFit) -> Option<String> {
    let pc = f.prior.as_ref()?;
    let (c, worst) = pc
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.tension.total_cmp(&b.1.tension))?;
    (worst.tension > crate::stats::rules::MAX_PRIOR_TENSION).then(|| {
        format!(
            "the runs put {} at {:.4} ± {:.4}, {:.1}σ from what {} says, {:.4} ± {:.4} (more than {:.0}σ)",
            crate::effects::parameter_names(&f.family.effect(&f.value))
                .get(c)
                .map_or(f.term.as_str(), String::as_str),
            worst.data,
            worst.data_sigma,
            worst.tension,
            worst.source,
            worst.prior,
            worst.prior_sigma,
            crate::stats::rules::MAX_PRIOR_TENSION
        )
    })
}
