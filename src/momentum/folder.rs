//! A folder's audit: every run, the ratio pooled over the audited runs, and
//! the audit with effects in the model.

use super::{BasePath, ExternalModel, Lines, RunAudit, audit_run, effect_model};
use crate::model::Model;
use rayon::prelude::*;
use serde::Serialize;

/// A folder's audit: every run, and the ratio pooled over the audited runs.
#[derive(Debug, Clone, Serialize)]
pub struct FolderAudit {
    /// Per run.
    pub runs: Vec<RunAudit>,
    /// Weighted mean ratio of the audited runs.
    pub ratio: f64,
    /// Its uncertainty: the larger of the weighted-mean error and the
    /// scatter between runs (a jackknife over runs).
    pub ratio_sigma: f64,
    /// The same for the translation.
    pub translation_ratio: f64,
    /// Its uncertainty.
    pub translation_sigma: f64,
    /// Runs audited.
    pub audited: usize,
}

/// Pool the runs' ratios: the inverse-variance mean, with an uncertainty
/// that is at least the jackknife over runs (runs are the independent
/// draws; a model-form error common to the lines of a run is not noise).
pub fn pool(v: &[(f64, f64)]) -> (f64, f64) {
    let v: Vec<(f64, f64)> = v
        .iter()
        .copied()
        .filter(|(r, s)| r.is_finite() && s.is_finite() && *s > 0.0)
        .collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = |w: &[(f64, f64)]| {
        let sw: f64 = w.iter().map(|(_, s)| 1.0 / (s * s)).sum();
        (w.iter().map(|(r, s)| r / (s * s)).sum::<f64>() / sw, (1.0 / sw).sqrt())
    };
    let (m, s) = mean(&v);
    if v.len() < 3 {
        return (m, s);
    }
    let loo: Vec<f64> = (0..v.len())
        .map(|k| {
            let w: Vec<(f64, f64)> = v.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, x)| *x).collect();
            mean(&w).0
        })
        .collect();
    let jack = crate::stats::robust::jackknife_sigma(&loo);
    (m, s.max(jack))
}

/// Audit every run of a folder.
pub fn audit_folder(
    model_of: &(dyn Fn(usize) -> Model + Sync),
    ext: &ExternalModel,
    paths: &[BasePath],
) -> FolderAudit {
    let runs: Vec<RunAudit> = paths
        .par_iter()
        .enumerate()
        .map(|(k, p)| {
            audit_run(&model_of(k), ext, p, Lines::Quiet)
                .map(|f| f.audit)
                .unwrap_or_else(|| RunAudit::nothing(&p.name, "could not be audited".into(), None))
        })
        .collect();
    from_runs(runs)
}

/// The folder's audit from its runs' audits: the audited ones pooled.
pub fn from_runs(runs: Vec<RunAudit>) -> FolderAudit {
    let audited: Vec<&RunAudit> = runs.iter().filter(|r| r.audited()).collect();
    let (ratio, ratio_sigma) = pool(&audited.iter().map(|r| (r.ratio, r.ratio_sigma)).collect::<Vec<_>>());
    let (translation_ratio, translation_sigma) = pool(
        &audited
            .iter()
            .map(|r| (r.translation_ratio, r.translation_sigma))
            .collect::<Vec<_>>(),
    );
    FolderAudit {
        audited: audited.len(),
        runs,
        ratio,
        ratio_sigma,
        translation_ratio,
        translation_sigma,
    }
}

/// The folder's audit with each run's own effects (an effect whose value
/// differs between runs enters each run's audit with that run's value).
pub fn audit_with_effects_per_run(
    runs: &[(crate::recording::Recording, Model)],
    params: &crate::params::Params,
    experiment: &crate::recording::Experiment,
    effects_of: &(dyn Fn(usize) -> Vec<crate::effects::Effect> + Sync),
) -> FolderAudit {
    let per: Vec<RunAudit> = (0..runs.len())
        .into_par_iter()
        .map(|r| {
            let mut a = audit_with_effects(&runs[r..=r], params, experiment, &effects_of(r));
            a.runs.remove(0)
        })
        .collect();
    from_runs(per)
}

/// The folder's audit with effects in the model: the external ones (drag,
/// tilt, thrust scale) in the propagation, the parameter ones (inertias,
/// masses) in each run's model, and the sensor ones that move the joint
/// path (a zero offset, an encoder delay) undone in the readings. Joint
/// friction, torque constants and current readings do not enter: they are
/// internal, and the audit needs no torque.
pub fn audit_with_effects(
    runs: &[(crate::recording::Recording, Model)],
    params: &crate::params::Params,
    experiment: &crate::recording::Experiment,
    effects: &[crate::effects::Effect],
) -> FolderAudit {
    use crate::effects::Effect;
    let (p, ext) = effect_model(params, experiment, effects);
    let mut offsets: Vec<(usize, f64)> = Vec::new();
    let mut delay = 0usize;
    for e in effects {
        match *e {
            Effect::JointOffset { joint, angle } => offsets.push((joint, angle)),
            Effect::EncoderDelay { samples } => delay = samples as usize,
            _ => {}
        }
    }
    let models: Vec<Option<Model>> = runs
        .iter()
        .map(|(r, m)| {
            if p == *params {
                Some(m.clone())
            } else {
                crate::analysis::run_model(&p, experiment, r).ok().map(|x| x.0)
            }
        })
        .collect();
    let paths: Vec<BasePath> = runs
        .iter()
        .zip(&models)
        .map(|((r, m), m1)| {
            let m1 = m1.as_ref().unwrap_or(m);
            let mut bp = BasePath::from_recording(m1, r, !experiment.thrusters.is_empty());
            let free = m1.free_joints();
            for (k, &j) in free.iter().enumerate() {
                if delay > 0 {
                    let q = &mut bp.q[k];
                    let n = q.len();
                    for i in 0..n {
                        q[i] = if i + delay < n { q[i + delay] } else { f64::NAN };
                    }
                }
                for &(jj, a) in &offsets {
                    if jj == j {
                        for x in bp.q[k].iter_mut() {
                            *x += a;
                        }
                    }
                }
            }
            bp
        })
        .collect();
    let model_of = |k: usize| models[k].clone().unwrap_or_else(|| runs[k].1.clone());
    audit_folder(&model_of, &ext, &paths)
}
