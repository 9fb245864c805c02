//! A diagnosis for recordings with no torque (no motor current logged):
//! the two-state momentum audit ([`audit`]), the physics that explains it
//! ([`fit`]), every finding checked run by run on runs the fit did not see
//! ([`check`]), and the check on other days' runs ([`check_on`]).

pub mod audit;
pub mod characterise;
pub mod check;
pub mod fit;
pub mod report;

use self::audit::{Drift, FolderAudit, Form, audit_folder};
use self::check::{RunCheck, Tally, check_runs};
use self::fit::{AuditProblem, RunResidual, Selection};
use crate::effects::Effect;
use crate::model::Model;
use crate::momentum::BasePath;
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
    /// The two-state audit with the nominal model, pooled over the runs
    /// the fit used (not the outliers).
    pub nominal: FolderAudit,
    /// The same with the effects found (or the best-supported one).
    pub after: FolderAudit,
    /// The selection.
    pub selection: Selection,
    /// Quiet-line residuals before and after, per run (held out).
    pub residuals: Vec<RunResidual>,
    /// Every run checked with the effects (or the best-supported one), a
    /// fitted run with the effects refitted without it.
    pub held_out: Vec<RunCheck>,
    /// The runs' drift read across the runs: vocabulary effects it shows
    /// (a tilt, base friction) and what is left, characterised.
    pub characterised: characterise::Characterised,
    /// The thrusters' and the table's model fitted to the controlled phase
    /// (issue 18, [`crate::thrusters::fit`]); None when no run commands a
    /// base wrench.
    pub thrust: Option<crate::thrusters::fit::ThrustFit>,
    /// Why no torque-based analysis was possible.
    pub reason: String,
}

impl TorqueFree {
    /// The effects named: the vehicle's from the fit, and those the runs'
    /// drift shows.
    pub fn effects(&self) -> Vec<Effect> {
        let mut v: Vec<Effect> = self.selection.found.iter().map(|f| f.effect()).collect();
        v.extend(self.drift_effects().map(|e| e.effect));
        v
    }
    /// The effects the runs' drift shows that pass the evidence.
    pub fn drift_effects(&self) -> impl Iterator<Item = &characterise::DriftEffect> {
        self.characterised.effects.iter().filter(|e| e.rejected.is_none())
    }
    /// The effects named, or the best-supported one when the runs cannot
    /// tell the candidates apart.
    pub fn best_supported(&self) -> Vec<Effect> {
        self.selection.best_supported().iter().map(|f| f.effect()).collect()
    }
    /// What a check on other runs evaluates, and on what basis: the
    /// effects named or best supported, else the leading candidate that
    /// failed only the significance rule (never named; checked to see
    /// whether other runs would confirm it), else nothing.
    pub fn to_check(&self) -> (Vec<Effect>, Option<String>) {
        let e = self.best_supported();
        if !e.is_empty() {
            let basis =
                (self.selection.found.is_empty()).then(|| "the best-supported candidate, not named".to_string());
            return (e, basis);
        }
        match &self.selection.leading {
            Some(l) => (
                vec![l.effect()],
                Some(format!(
                    "the leading candidate, not named ({:.1}σ, below {:.0}σ): checked to see whether other runs confirm it",
                    l.z,
                    crate::stats::rules::MIN_Z_HONEST
                )),
            ),
            None => (Vec::new(), None),
        }
    }
    /// The held-out tally over the runs the fit used.
    pub fn held_out_tally(&self) -> Tally {
        let fitted: Vec<String> = self
            .selection
            .fitted_runs
            .iter()
            .map(|&r| self.runs[r].clone())
            .collect();
        Tally::of(&self.held_out, Some(&fitted))
    }
}

/// The folder's drift form, decided on the runs that are not outliers.
fn folder_form(
    runs: &[(Recording, Model)],
    params: &Params,
    experiment: &Experiment,
) -> (Drift, Vec<audit::folder::DriftTest>) {
    let full = AuditProblem::new(runs, params, experiment, Form::primary(Drift::ALL));
    let keep = fit::camera_keep(&full);
    let designs: Vec<_> = (0..runs.len())
        .filter(|&r| keep[r])
        .filter_map(|r| full.design(r, &[]).ok())
        .collect();
    audit::folder::drift_form(&designs.iter().collect::<Vec<_>>())
}

/// The runs the torque-free diagnosis sets aside because their base moves
/// with no thrust commanded, far beyond what the joint path can cause:
/// (run, reason). Another analysis of the same runs (the thrust check)
/// must not pool them silently.
pub fn moving_without_thrust(
    runs: &[(Recording, Model)],
    params: &Params,
    experiment: &Experiment,
) -> Vec<(String, String)> {
    let (drift, _) = folder_form(runs, params, experiment);
    let prob = AuditProblem::new(runs, params, experiment, Form::primary(drift));
    let names: Vec<String> = runs.iter().map(|(r, _)| r.name.clone()).collect();
    // Only runs whose quiet windows were audited and misfit far beyond the
    // folder's: a run with no quiet window after its motion (thrust from
    // the start) is not evidence of a base moving without thrust.
    fit::outliers(&prob, &names)
        .1
        .into_iter()
        .filter(|o| o.kind == "moves_without_thrust")
        .filter(|o| {
            names
                .iter()
                .position(|n| *n == o.run)
                .is_some_and(|r| prob.camera_misfit(r).is_some())
        })
        .map(|o| (o.run, o.sentence))
        .collect()
}

/// The two-state audit of every run with `effects`, pooled over `keep`.
fn audit_with(
    prob: &AuditProblem,
    effects: &[Effect],
    keep: &[bool],
    drift: Drift,
    tests: &[audit::folder::DriftTest],
) -> FolderAudit {
    let built: Vec<Option<(Model, crate::momentum::ExternalModel, crate::math::Vec2)>> =
        (0..prob.runs.len()).map(|r| prob.model_with(r, effects)).collect();
    let fallback = crate::momentum::ExternalModel::default();
    let pairs: Vec<(&Model, &BasePath)> = built
        .iter()
        .zip(&prob.paths)
        .zip(prob.runs)
        .map(|((b, p), (_, m))| (b.as_ref().map_or(m, |b| &b.0), p))
        .collect();
    let (ext, tracked) = built
        .iter()
        .flatten()
        .next()
        .map_or((fallback, crate::math::Vec2::zeros()), |b| (b.1.clone(), b.2));
    let mut a = audit_folder(&pairs, &ext, tracked, keep, Some(drift), Form::primary);
    a.drift_tests = tests.to_vec();
    let alt = audit_folder(&pairs, &ext, tracked, keep, Some(drift), Form::alternate);
    if let (Some(p), Some(q)) = (a.pooled.as_mut(), alt.pooled.as_ref()) {
        p.floor = (p.ratio - q.ratio).abs();
        p.sigma = p.sigma.hypot(p.floor);
    }
    a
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
    let (drift, tests) = folder_form(runs, &params, &experiment);
    // The thruster phase first: the base's rotation under the thrusters'
    // torque measures its inertia, which the audit's candidates combine
    // with the vehicle file's prior (issue 19: every phase, every prior).
    let thrust = crate::thrusters::fit::diagnose(runs, &params);
    let measured = thrust.as_ref().and_then(|t| t.base_inertia());
    let mut prob = AuditProblem::new(runs, &params, &experiment, Form::primary(drift));
    let mut alt = AuditProblem::new(runs, &params, &experiment, Form::alternate(drift));
    prob.measured_base_inertia = measured;
    alt.measured_base_inertia = measured;
    let mut selection = fit::select(&prob, &alt, &names);
    let keep: Vec<bool> = (0..runs.len()).map(|r| selection.fitted_runs.contains(&r)).collect();
    let nominal = audit_with(&prob, &[], &keep, drift, &tests);
    // A candidate is named only when the mismatch of the channel it
    // corrects is beyond the noise: the tracked point moves the
    // translation, every vehicle parameter the rotation (a link's mass
    // moves the translation too, but the rotation is where the audit
    // resolves it).
    let channel = |f: &fit::CandidateFit| match f.family {
        fit::Family::TrackedPoint => ("translation", nominal.pooled_translation.as_ref()),
        _ => ("rotation", nominal.pooled.as_ref()),
    };
    if let Some((what, pooled)) = selection.found.first().map(channel) {
        if !report::beyond_noise(pooled) {
            selection.demote(match pooled {
                Some(p) => format!(
                    "the {what} mismatch it would explain is not beyond the noise: the pooled {what} ratio {} lies within {:.0}σ of 1, or too few runs were pooled",
                    report::value_pm(p.ratio, p.sigma),
                    report::BEYOND_NOISE_Z
                ),
                None => format!("no run has a pooled {what} audit"),
            });
        }
    }
    let effects: Vec<Effect> = selection.best_supported().iter().map(|f| f.effect()).collect();
    let after = audit_with(&prob, &effects, &keep, drift, &tests);
    let held = fit::held_out_effects(&selection);
    let residuals = fit::residuals(&prob, &selection, &names, &held);
    let held_out = if effects.is_empty() {
        Vec::new()
    } else {
        check_runs(&prob, &|r| match selection.fitted_runs.iter().position(|x| *x == r) {
            Some(i) => held[i].clone(),
            None => effects.clone(),
        })
    };
    let characterised = characterise::characterise(&nominal, &|run| {
        let r = names.iter().position(|n| n == run)?;
        let span = nominal.runs[r].span?;
        let p = &prob.paths[r];
        Some(
            p.q.iter()
                .map(|q| {
                    let first = (span.start..span.end).find(|&i| q[i].is_finite())?;
                    let m1 = span.motion_end.min(span.end - 1);
                    Some(q[m1] - q[first.max(span.motion_start)])
                })
                .collect::<Option<Vec<f64>>>()?,
        )
    });
    // One table, named once: when the drift after the arm's motion names
    // the table's tilt or slope, the thrust model's in-plane gravity is the
    // same physics seen in another phase, and is not named a second time.
    let mut thrust = thrust;
    if let Some(t) = thrust.as_mut() {
        let table_named = characterised
            .effects
            .iter()
            .any(|e| e.rejected.is_none() && matches!(e.effect, Effect::TableTilt { .. } | Effect::TableSlope { .. }));
        let before = t.effects.len();
        if table_named {
            t.effects.retain(|e| !matches!(e, Effect::TableSlope { .. }));
        }
        if t.effects.len() < before {
            t.findings.push(
                "Thrusters: the table's in-plane gravity is named once, by the drift after the arm's motion; the thrust model's own estimate of it is in the day lines above.".into(),
            );
        }
    }
    TorqueFree {
        thrust,
        dir: dir.to_path_buf(),
        experiment,
        params,
        runs: names,
        failures,
        nominal,
        after,
        selection,
        residuals,
        held_out,
        characterised,
        reason: "no run records a motor current, so the joint torques are unknown and Lagrange's equations cannot be compared; the momentum audit needs no torque and no trustworthy clock, so the diagnosis fits the audit".into(),
    }
}

/// The check of effects found on one folder against the runs of another.
#[derive(Debug, Clone, Serialize)]
pub struct CheckOn {
    /// The folder checked.
    pub dir: PathBuf,
    /// The effects, as found (unchanged).
    pub effects: Vec<Effect>,
    /// Why these effects when they were not named (see [`TorqueFree::to_check`]).
    pub basis: Option<String>,
    /// The checked folder's drift form (decided on its own runs).
    pub drift: Drift,
    /// Per run.
    pub momentum_audit: Vec<RunCheck>,
    /// The runs pooled (audited, not outliers of the checked folder).
    pub pooled_runs: Vec<String>,
    /// Pooled ratio, nominal, over `pooled_runs`.
    pub pooled: Option<audit::Pooled>,
    /// Pooled ratio with the effects, over the same runs.
    pub pooled_after: Option<audit::Pooled>,
    /// How many of the pooled runs improve.
    pub tally: Tally,
    /// Runs set aside as outliers, with the reason.
    pub outliers: Vec<fit::Outlier>,
    /// Runs skipped when reading, with the reason.
    pub skipped: Vec<(String, String)>,
    /// The thrust model of the diagnosed folder evaluated, unchanged, on
    /// these runs (issue 18; filled by the caller through
    /// [`crate::thrusters::fit::check`]).
    pub thrust: Option<crate::thrusters::fit::ThrustCheck>,
}

impl CheckOn {
    /// Most runs improve, in both the ratio and the residual.
    pub fn confirmed(&self) -> bool {
        self.tally.confirmed() && self.tally.audited >= MIN_RUNS_TO_CONFIRM
    }
}

/// Fewest audited runs of another folder on which a check can confirm a
/// finding (with fewer, "most runs improve" is one or two runs' luck).
pub const MIN_RUNS_TO_CONFIRM: usize = 3;

/// Evaluate `effects`, unchanged, on the runs of another folder.
pub fn check_on(
    dir: &std::path::Path,
    experiment: &Experiment,
    params: &Params,
    runs: &[(Recording, Model)],
    failures: &[(PathBuf, String)],
    effects: &[Effect],
    basis: Option<String>,
) -> CheckOn {
    let (drift, tests) = folder_form(runs, params, experiment);
    let prob = AuditProblem::new(runs, params, experiment, Form::primary(drift));
    let names: Vec<String> = runs.iter().map(|(r, _)| r.name.clone()).collect();
    let (keep, outliers) = fit::outliers(&prob, &names);
    let checks = check_runs(&prob, &|_| effects.to_vec());
    let before = audit_with(&prob, &[], &keep, drift, &tests);
    let after = audit_with(&prob, effects, &keep, drift, &tests);
    let pooled_runs: Vec<String> = before.pooled.as_ref().map(|p| p.runs.clone()).unwrap_or_default();
    CheckOn {
        dir: dir.to_path_buf(),
        effects: effects.to_vec(),
        basis,
        drift,
        tally: Tally::of(&checks, Some(&pooled_runs)),
        momentum_audit: checks,
        pooled_runs,
        pooled: before.pooled,
        pooled_after: after.pooled,
        outliers,
        skipped: failures
            .iter()
            .map(|(p, e)| (p.strip_prefix(dir).unwrap_or(p).display().to_string(), e.clone()))
            .collect(),
        thrust: None,
    }
}
