//! The runs of an audit-only diagnosis and each run's misfit with effects:
//! the two-state audit's quiet lines ([`crate::torque_free::audit`]) with
//! the model's ratios held at 1 and the run's nuisance projected out.

use crate::effects::Effect;
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::{self, BasePath, ExternalModel, Misfit};
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use crate::stats::linfit::lstsq;
use crate::torque_free::audit::design::design;
use crate::torque_free::audit::{Design, Form, NoDesign};
use rayon::prelude::*;

/// The runs of an audit-only diagnosis.
pub struct AuditProblem<'a> {
    /// Runs with their nominal models.
    pub runs: &'a [(Recording, Model)],
    /// Each run's signals for the audit.
    pub paths: Vec<BasePath>,
    /// Nominal vehicle.
    pub params: &'a Params,
    /// Experiment.
    pub experiment: &'a Experiment,
    /// The audit's form (windows and drift terms).
    pub form: Form,
    /// Per run, the weights of the attitude and the position rows: the
    /// nominal model's RMS residuals of each (rad, m), so that every run and
    /// both the rotation and the translation weigh alike whatever the
    /// camera's noise (the misfit of real runs is the model's, not the
    /// camera's). `None` for a run with nothing to audit.
    pub weights: Vec<Option<(f64, f64)>>,
    /// The base's inertia (kg m², σ) measured by another phase of the same
    /// runs: the attitude under the thrusters' torque
    /// ([`crate::thrusters::fit::ThrustFit::base_inertia`]). It joins the
    /// vehicle file's prior on link 0's inertia, or stands for it.
    pub measured_base_inertia: Option<(f64, f64)>,
}

/// The tracked point's offset (m, link 0, from the base CM) that a set of
/// effects puts the camera at.
pub fn tracked_point(effects: &[Effect]) -> Vec2 {
    effects
        .iter()
        .rev()
        .find_map(|e| match *e {
            Effect::TrackedPoint { x, y } => Some(Vec2::new(x, y)),
            _ => None,
        })
        .unwrap_or_else(Vec2::zeros)
}

impl<'a> AuditProblem<'a> {
    /// The problem, with the weights from the nominal model.
    pub fn new(runs: &'a [(Recording, Model)], params: &'a Params, experiment: &'a Experiment, form: Form) -> Self {
        let thrusters = !experiment.thrusters.is_empty();
        let mut p = AuditProblem {
            runs,
            paths: runs
                .iter()
                .map(|(r, m)| BasePath::from_recording(m, r, thrusters))
                .collect(),
            params,
            experiment,
            form,
            weights: vec![None; runs.len()],
            measured_base_inertia: None,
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

    /// The model, external forces and tracked point of run `r` with
    /// `effects`; `None` when the effects make the vehicle invalid.
    pub fn model_with(&self, r: usize, effects: &[Effect]) -> Option<(Model, ExternalModel, Vec2)> {
        let (rec, nominal) = &self.runs[r];
        let (p, ext) = momentum::effect_model(self.params, self.experiment, effects);
        let model = if p == *self.params {
            nominal.clone()
        } else {
            crate::analysis::run_model(&p, self.experiment, rec).ok()?.0
        };
        Some((model, ext, tracked_point(effects)))
    }

    /// Run `r`'s two-state design with `effects`.
    pub fn design(&self, r: usize, effects: &[Effect]) -> Result<Design, NoDesign> {
        let Some((model, ext, tracked)) = self.model_with(r, effects) else {
            return Err(NoDesign::NoSpan);
        };
        design(&model, &ext, &self.paths[r], &self.form, tracked)
    }

    /// One run's nominal misfit weighted by the camera's noise (for
    /// outliers and the noise levels).
    pub fn camera_misfit(&self, r: usize) -> Option<Misfit> {
        let d = self.design(r, &[]).ok()?;
        misfit_of(&d, None)
    }

    /// One run's misfit with `effects` in the model.
    pub fn misfit(&self, r: usize, effects: &[Effect]) -> Option<Misfit> {
        let d = self.design(r, effects).ok()?;
        misfit_of(&d, self.weights[r])
    }

    /// Sum of squares of each run (NaN where nothing is audited).
    pub fn chi2(&self, runs: &[usize], effects: &[Effect]) -> Vec<f64> {
        runs.par_iter()
            .map(|&r| self.misfit(r, effects).map_or(f64::NAN, |m| m.chi2()))
            .collect()
    }
}

/// The misfit of a design with the ratios held at 1, rows weighted by
/// `weights` (attitude rad, position m) or by the camera noise.
pub fn misfit_of(d: &Design, weights: Option<(f64, f64)>) -> Option<Misfit> {
    let (xs, ys) = d.rows(weights, false);
    let fit = lstsq(&xs, &ys, &d.breaks)?;
    let (nt, np) = weights.unwrap_or(d.noise);
    Some(Misfit {
        residual: fit.residual,
        n_theta: d.n_theta,
        noise_theta: nt,
        noise_position: np,
    })
}

/// Which recordings can only be audited: none records a current.
pub fn torque_free(runs: &[(Recording, Model)]) -> bool {
    !runs.is_empty() && runs.iter().all(|(r, _)| !r.current_recorded)
}

/// The external model and parameters of a set of effects (for reuse).
pub fn external_of(params: &Params, experiment: &Experiment, effects: &[Effect]) -> (Params, ExternalModel) {
    momentum::effect_model(params, experiment, effects)
}
