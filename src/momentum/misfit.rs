//! How far a run's quiet lines are from the model with the ratios held at 1.

use super::audit::design;
use super::{BasePath, ExternalModel, Lines};
use crate::model::Model;
use crate::stats::linfit::lstsq;

/// How far a run's quiet lines are from the model with the ratios held at
/// the model's (ρ = κ = 1): the likelihood of the audit-only diagnosis.
#[derive(Debug, Clone)]
pub struct Misfit {
    /// Residuals over the camera noise, attitude rows first.
    pub residual: Vec<f64>,
    /// Attitude rows.
    pub n_theta: usize,
    /// Camera attitude noise (rad) of the run.
    pub noise_theta: f64,
    /// Camera position noise (m).
    pub noise_position: f64,
}

impl Misfit {
    /// Sum of squares.
    pub fn chi2(&self) -> f64 {
        self.residual.iter().map(|e| e * e).sum()
    }
    /// RMS attitude residual (rad).
    pub fn rms_theta(&self) -> f64 {
        let r = &self.residual[..self.n_theta];
        self.noise_theta * (r.iter().map(|e| e * e).sum::<f64>() / r.len().max(1) as f64).sqrt()
    }
    /// RMS position residual (m).
    pub fn rms_position(&self) -> f64 {
        let r = &self.residual[self.n_theta..];
        self.noise_position * (r.iter().map(|e| e * e).sum::<f64>() / r.len().max(1) as f64).sqrt()
    }
}

/// The quiet-line misfit of a run with the model's ratios (ρ = κ = 1): the
/// run's initial attitude, angular momentum, CM position and velocity are
/// fitted; what the model says about the arm's effect on the base is not.
/// `noise` fixes the weights (attitude, position) so that misfits of
/// different models of the same run compare; `None` uses the run's own.
/// `None` when the run has nothing to audit.
pub fn misfit(
    model: &Model,
    ext: &ExternalModel,
    p: &BasePath,
    margin: usize,
    noise: Option<(f64, f64)>,
) -> Option<Misfit> {
    let d = design(model, ext, p, Lines::Quiet, margin).ok()?;
    let (nt, np) = noise.unwrap_or((d.noise_theta, d.noise_position));
    let (ft, fp) = (d.noise_theta / nt, d.noise_position / np);
    let mut xs = Vec::with_capacity(d.xs.len());
    let mut ys = Vec::with_capacity(d.ys.len());
    for (k, (x, y)) in d.xs.iter().zip(&d.ys).enumerate() {
        let f = if k < d.n_theta { ft } else { fp };
        xs.push(x[..6].iter().map(|v| v * f).collect::<Vec<f64>>());
        ys.push((y - x[6] - x[7]) * f);
    }
    let fit = lstsq(&xs, &ys, &d.brk)?;
    Some(Misfit {
        residual: fit.residual,
        n_theta: d.n_theta,
        noise_theta: nt,
        noise_position: np,
    })
}
