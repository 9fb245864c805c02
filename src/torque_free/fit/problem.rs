//! The runs of an audit-only diagnosis and each run's misfit with effects.

use crate::effects::Effect;
use crate::model::Model;
use crate::momentum::{self, BasePath, ExternalModel, Misfit};
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use rayon::prelude::*;

/// Lines beside the motion the second model form leaves out of the quiet
/// lines (0.5 s at SPOT's 20 Hz; 0.25 s at the thesis's 40 Hz).
pub const ALT_MARGIN: usize = 10;

/// The runs of an audit-only diagnosis.
pub struct AuditProblem<'a> {
    /// Runs with their nominal models.
    pub runs: &'a [(Recording, Model)],
    /// Nominal vehicle.
    pub params: &'a Params,
    /// Experiment.
    pub experiment: &'a Experiment,
    /// Lines left out beside the motion.
    pub margin: usize,
    /// Per run, the weights of the attitude and the position rows: the
    /// nominal model's RMS residuals of each (rad, m), so that every run and
    /// both the rotation and the translation weigh alike whatever the
    /// camera's noise (the misfit of real runs is the model's, not the
    /// camera's). `None` for a run with nothing to audit.
    pub weights: Vec<Option<(f64, f64)>>,
}

impl<'a> AuditProblem<'a> {
    /// The problem, with the weights from the nominal model.
    pub fn new(runs: &'a [(Recording, Model)], params: &'a Params, experiment: &'a Experiment, margin: usize) -> Self {
        let mut p = AuditProblem {
            runs,
            params,
            experiment,
            margin,
            weights: vec![None; runs.len()],
        };
        p.weights = (0..runs.len())
            .into_par_iter()
            .map(|r| {
                p.misfit(r, &[])
                    .map(|m| (m.rms_theta().max(m.noise_theta), m.rms_position().max(m.noise_position)))
            })
            .collect();
        p
    }

    /// One run's nominal misfit weighted by the camera's noise (for
    /// outliers and the noise levels).
    pub fn camera_misfit(&self, r: usize) -> Option<Misfit> {
        let (rec, model) = &self.runs[r];
        let path = BasePath::from_recording(model, rec, !self.experiment.thrusters.is_empty());
        let (_, ext) = momentum::effect_model(self.params, self.experiment, &[]);
        momentum::misfit(model, &ext, &path, self.margin, None)
    }

    /// One run's misfit with `effects` in the model.
    pub fn misfit(&self, r: usize, effects: &[Effect]) -> Option<Misfit> {
        let (rec, nominal) = &self.runs[r];
        let (p, ext) = momentum::effect_model(self.params, self.experiment, effects);
        let model = if p == *self.params {
            nominal.clone()
        } else {
            crate::analysis::run_model(&p, self.experiment, rec).ok()?.0
        };
        let path = BasePath::from_recording(&model, rec, !self.experiment.thrusters.is_empty());
        momentum::misfit(&model, &ext, &path, self.margin, self.weights[r])
    }

    /// Sum of squares of each run (NaN where nothing is audited).
    pub fn chi2(&self, runs: &[usize], effects: &[Effect]) -> Vec<f64> {
        runs.par_iter()
            .map(|&r| self.misfit(r, effects).map_or(f64::NAN, |m| m.chi2()))
            .collect()
    }
}

/// Which recordings can only be audited: none records a current.
pub fn torque_free(runs: &[(Recording, Model)]) -> bool {
    !runs.is_empty() && runs.iter().all(|(r, _)| !r.current_recorded)
}

/// The external model and parameters of a set of effects (for reuse).
pub fn external_of(params: &Params, experiment: &Experiment, effects: &[Effect]) -> (Params, ExternalModel) {
    momentum::effect_model(params, experiment, effects)
}
