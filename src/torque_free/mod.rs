//! A diagnosis for recordings with no torque (no motor current logged):
//! the momentum audit, the physics that explains it ([`fit`]),
//! the residuals before and after, and the check on other days' runs.

pub mod fit;
pub mod report;

use self::fit::{AuditProblem, RunResidual, Selection};
use crate::effects::Effect;
use crate::model::Model;
use crate::momentum::{self, FolderAudit};
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use serde::Serialize;
use std::path::PathBuf;

/// The diagnosis of a folder whose runs record no torque.
#[derive(Debug, Clone)]
pub struct TorqueFree {
    /// Folder.
    pub dir: PathBuf,
    /// Experiment.
    pub experiment: Experiment,
    /// Nominal vehicle.
    pub params: Params,
    /// Runs read.
    pub runs: Vec<String>,
    /// Runs skipped, with the reason.
    pub failures: Vec<(PathBuf, String)>,
    /// The momentum audit with the nominal model.
    pub nominal: FolderAudit,
    /// The same with the effects found (or the best-supported one).
    pub after: FolderAudit,
    /// The selection.
    pub selection: Selection,
    /// Quiet-line residuals before and after, per run (held out).
    pub residuals: Vec<RunResidual>,
    /// Why no torque-based analysis was possible.
    pub reason: String,
}

impl TorqueFree {
    /// The effects named.
    pub fn effects(&self) -> Vec<Effect> {
        self.selection.found.iter().map(|f| f.effect()).collect()
    }
    /// The effects named, or the best-supported one when the runs cannot
    /// tell the candidates apart.
    pub fn best_supported(&self) -> Vec<Effect> {
        self.selection.best_supported().iter().map(|f| f.effect()).collect()
    }
}

/// Diagnose runs that record no torque.
pub fn diagnose(
    dir: &std::path::Path,
    experiment: Experiment,
    params: Params,
    runs: &[(Recording, Model)],
    failures: Vec<(PathBuf, String)>,
) -> TorqueFree {
    let names: Vec<String> = runs.iter().map(|(r, _)| r.name.clone()).collect();
    let prob = AuditProblem::new(runs, &params, &experiment, 0);
    let alt = AuditProblem::new(runs, &params, &experiment, fit::ALT_MARGIN);
    let nominal = momentum::audit_with_effects(runs, &params, &experiment, &[]);
    let selection = fit::select(&prob, &alt, &names);
    let effects: Vec<Effect> = selection.best_supported().iter().map(|f| f.effect()).collect();
    let after = momentum::audit_with_effects(runs, &params, &experiment, &effects);
    let held = fit::held_out_effects(&selection);
    let residuals = fit::residuals(&prob, &selection, &names, &held);
    TorqueFree {
        dir: dir.to_path_buf(),
        experiment,
        params,
        runs: names,
        failures,
        nominal,
        after,
        selection,
        residuals,
        reason: "no run records a motor current, so the joint torques are unknown and Lagrange's equations cannot be compared; the momentum audit needs no torque and no trustworthy clock, so the diagnosis fits the audit".into(),
    }
}

/// One run of the check on other days.
#[derive(Debug, Clone, Serialize)]
pub struct CheckRun {
    /// Run (its path relative to the checked folder).
    pub run: String,
    /// Audited, or why not.
    pub status: String,
    /// Recorded over predicted base rotation, nominal model.
    pub ratio: f64,
    /// Its σ.
    pub ratio_sigma: f64,
    /// The same with the effects found.
    pub ratio_after: f64,
    /// Its σ.
    pub ratio_after_sigma: f64,
    /// Recorded over predicted translation, nominal.
    pub translation_ratio: f64,
    /// With the effects.
    pub translation_ratio_after: f64,
    /// Predicted rotation, nominal (rad).
    pub predicted_rotation: f64,
    /// Predicted rotation with the effects (rad).
    pub predicted_rotation_after: f64,
    /// Recorded rotation (rad).
    pub recorded_rotation: f64,
    /// Quiet-line RMS attitude residual, nominal (rad).
    pub theta_rms_before: f64,
    /// With the effects (rad).
    pub theta_rms_after: f64,
    /// Quiet-line RMS position residual, nominal (m).
    pub position_rms_before: f64,
    /// With the effects (m).
    pub position_rms_after: f64,
}

/// The check of effects found on one folder against the runs of another.
#[derive(Debug, Clone, Serialize)]
pub struct CheckOn {
    /// The folder checked.
    pub dir: PathBuf,
    /// The effects, as found (unchanged).
    pub effects: Vec<Effect>,
    /// Per run.
    pub momentum_audit: Vec<CheckRun>,
    /// Pooled ratio, nominal, and its σ (jackknife over runs).
    pub ratio: (f64, f64),
    /// Pooled ratio with the effects.
    pub ratio_after: (f64, f64),
    /// Runs whose quiet-line residual fell with the effects.
    pub improved: usize,
    /// Runs audited.
    pub audited: usize,
    /// Runs skipped when reading, with the reason.
    pub skipped: Vec<(String, String)>,
}

/// Evaluate `effects`, unchanged, on the runs of another folder.
pub fn check_on(
    dir: &std::path::Path,
    experiment: &Experiment,
    params: &Params,
    runs: &[(Recording, Model)],
    failures: &[(PathBuf, String)],
    effects: &[Effect],
) -> CheckOn {
    use rayon::prelude::*;
    let before = momentum::audit_with_effects(runs, params, experiment, &[]);
    let after = momentum::audit_with_effects(runs, params, experiment, effects);
    let prob = AuditProblem::new(runs, params, experiment, 0);
    let misfits: Vec<(Option<momentum::Misfit>, Option<momentum::Misfit>)> = (0..runs.len())
        .into_par_iter()
        .map(|r| (prob.misfit(r, &[]), prob.misfit(r, effects)))
        .collect();
    let mut out = Vec::new();
    for (k, (b, a)) in before.runs.iter().zip(&after.runs).enumerate() {
        let (mb, ma) = &misfits[k];
        let nan = f64::NAN;
        out.push(CheckRun {
            run: b.run.clone(),
            status: match &b.status {
                momentum::AuditStatus::Audited => "audited".into(),
                momentum::AuditStatus::NothingToAudit { reason } => format!("nothing to audit: {reason}"),
            },
            ratio: b.ratio,
            ratio_sigma: b.ratio_sigma,
            ratio_after: a.ratio,
            ratio_after_sigma: a.ratio_sigma,
            translation_ratio: b.translation_ratio,
            translation_ratio_after: a.translation_ratio,
            predicted_rotation: b.predicted_rotation,
            predicted_rotation_after: a.predicted_rotation,
            recorded_rotation: b.recorded_rotation,
            theta_rms_before: mb.as_ref().map_or(nan, |m| m.rms_theta()),
            theta_rms_after: ma.as_ref().map_or(nan, |m| m.rms_theta()),
            position_rms_before: mb.as_ref().map_or(nan, |m| m.rms_position()),
            position_rms_after: ma.as_ref().map_or(nan, |m| m.rms_position()),
        });
    }
    let improved = misfits
        .iter()
        .filter(|(b, a)| match (b, a) {
            (Some(b), Some(a)) => a.chi2() < b.chi2(),
            _ => false,
        })
        .count();
    CheckOn {
        dir: dir.to_path_buf(),
        effects: effects.to_vec(),
        momentum_audit: out,
        ratio: (before.ratio, before.ratio_sigma),
        ratio_after: (after.ratio, after.ratio_sigma),
        improved,
        audited: before.audited,
        skipped: failures
            .iter()
            .map(|(p, e)| (p.display().to_string(), e.clone()))
            .collect(),
    }
}
