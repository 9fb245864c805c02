//! Effects checked run by run: on the runs a fit did not see (each fitted
//! run with the effects refitted without it) and on the runs of another
//! folder (the effects unchanged). A run counts as improved only when both
//! its recorded/predicted rotation moves toward 1 and its quiet-line misfit
//! falls; a finding is confirmed only when most runs improve.

use super::audit::{Est, RunAudit, audit_design};
use super::fit::{AuditProblem, misfit_of};
use crate::effects::Effect;
use rayon::prelude::*;
use serde::Serialize;

/// One run, before and after the effects.
#[derive(Debug, Clone, Serialize)]
pub struct RunCheck {
    /// Run.
    pub run: String,
    /// `audited`, or why not.
    pub status: String,
    /// Recorded over predicted rotation, nominal model.
    pub ratio: Est,
    /// With the effects.
    pub ratio_after: Est,
    /// Recorded over predicted translation, nominal.
    pub translation_ratio: Est,
    /// With the effects.
    pub translation_ratio_after: Est,
    /// Predicted rotation, nominal (rad).
    pub predicted_rotation: f64,
    /// Predicted rotation with the effects (rad).
    pub predicted_rotation_after: f64,
    /// Recorded rotation (rad): the nominal ratio times its prediction.
    pub recorded_rotation: f64,
    /// Quiet-line RMS attitude residual with the ratios held at 1, nominal (rad).
    pub theta_rms_before: f64,
    /// With the effects (rad).
    pub theta_rms_after: f64,
    /// Quiet-line RMS position residual, nominal (m).
    pub position_rms_before: f64,
    /// With the effects (m).
    pub position_rms_after: f64,
    /// Camera attitude and position noise (rad, m).
    pub noise: (f64, f64),
    /// The ratio moved toward 1.
    pub ratio_improved: bool,
    /// The quiet-line misfit (attitude and position, each run's weights) fell.
    pub residual_improved: bool,
    /// Both.
    pub improved: bool,
}

impl RunCheck {
    /// Whether the run was audited.
    pub fn audited(&self) -> bool {
        self.status == "audited"
    }
}

/// Check run `r` of `prob` with `effects` against the nominal model.
pub fn check_run(prob: &AuditProblem, r: usize, effects: &[Effect]) -> RunCheck {
    let name = prob.paths[r].name.clone();
    let b = match prob.design(r, &[]) {
        Ok(b) => b,
        Err(e) => return RunCheck::from_audits(&name, &RunAudit::nothing(&name, e.reason(), e.span()), None),
    };
    let ab = audit_design(&name, &b);
    let a = match prob.design(r, effects) {
        Ok(a) => a,
        Err(e) => {
            let mut c = RunCheck::from_audits(&name, &ab, None);
            c.status = format!("not audited with the effects: {}", e.reason());
            return c;
        }
    };
    let aa = audit_design(&name, &a);
    let mut c = RunCheck::from_audits(&name, &ab, Some(&aa));
    if let (Some(mb), Some(ma)) = (misfit_of(&b, prob.weights[r]), misfit_of(&a, prob.weights[r])) {
        c.theta_rms_before = mb.rms_theta();
        c.theta_rms_after = ma.rms_theta();
        c.position_rms_before = mb.rms_position();
        c.position_rms_after = ma.rms_position();
        c.residual_improved = ma.chi2() < mb.chi2();
    }
    c.ratio_improved = (c.ratio_after.value - 1.0).abs() < (c.ratio.value - 1.0).abs();
    c.improved = c.ratio_improved && c.residual_improved;
    c
}

impl RunCheck {
    fn from_audits(name: &str, b: &RunAudit, a: Option<&RunAudit>) -> RunCheck {
        let nan = f64::NAN;
        RunCheck {
            run: name.into(),
            status: match &b.nothing {
                None => "audited".into(),
                Some(why) => format!("nothing to audit: {why}"),
            },
            ratio: b.ratio,
            ratio_after: a.map_or(Est::NONE, |a| a.ratio),
            translation_ratio: b.translation_ratio,
            translation_ratio_after: a.map_or(Est::NONE, |a| a.translation_ratio),
            predicted_rotation: b.predicted_rotation,
            predicted_rotation_after: a.map_or(nan, |a| a.predicted_rotation),
            recorded_rotation: b.ratio.value * b.predicted_rotation,
            theta_rms_before: nan,
            theta_rms_after: nan,
            position_rms_before: nan,
            position_rms_after: nan,
            noise: b.noise,
            ratio_improved: false,
            residual_improved: false,
            improved: false,
        }
    }
}

/// Every run of `prob` checked: run `r` with `effects_of(r)`.
pub fn check_runs(prob: &AuditProblem, effects_of: &(dyn Fn(usize) -> Vec<Effect> + Sync)) -> Vec<RunCheck> {
    (0..prob.runs.len())
        .into_par_iter()
        .map(|r| check_run(prob, r, &effects_of(r)))
        .collect()
}

/// How many of `runs` (names) are audited, and how many improve in the
/// ratio, in the residual, and in both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Tally {
    /// Runs audited.
    pub audited: usize,
    /// Ratio toward 1.
    pub ratio_improved: usize,
    /// Residual fell.
    pub residual_improved: usize,
    /// Both.
    pub improved: usize,
}

impl Tally {
    /// Count over the checks of the runs named in `runs` (all when `None`).
    pub fn of(checks: &[RunCheck], runs: Option<&[String]>) -> Tally {
        let pick: Vec<&RunCheck> = checks
            .iter()
            .filter(|c| c.audited() && runs.is_none_or(|r| r.contains(&c.run)))
            .collect();
        Tally {
            audited: pick.len(),
            ratio_improved: pick.iter().filter(|c| c.ratio_improved).count(),
            residual_improved: pick.iter().filter(|c| c.residual_improved).count(),
            improved: pick.iter().filter(|c| c.improved).count(),
        }
    }
    /// Most runs improve in both (strictly more than half).
    pub fn confirmed(&self) -> bool {
        self.audited > 0 && 2 * self.improved > self.audited
    }
}
