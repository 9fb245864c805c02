//! One run's two-state audit: the recorded over predicted rotation and
//! translation, and the state changes across the motion, with σ.

use super::design::{Design, Form, col, design};
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::{BasePath, ExternalModel, Span};
use crate::stats::linfit::{LinFit, lstsq};
use serde::Serialize;

/// A value with its σ (NaN when not fitted).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Est {
    /// Value.
    pub value: f64,
    /// One-σ uncertainty.
    pub sigma: f64,
}

impl Est {
    /// Not fitted.
    pub const NONE: Est = Est {
        value: f64::NAN,
        sigma: f64::NAN,
    };
    /// Whether fitted.
    pub fn is_some(&self) -> bool {
        self.value.is_finite()
    }
    /// Distance from `x` in σ.
    pub fn z_from(&self, x: f64) -> f64 {
        (self.value - x).abs() / self.sigma.max(1e-300)
    }
}

/// The two-state audit of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunAudit {
    /// Run.
    pub run: String,
    /// `None` when audited; otherwise why not.
    pub nothing: Option<String>,
    /// The span.
    pub span: Option<Span>,
    /// Predicted rotation over the motion (rad).
    pub predicted_rotation: f64,
    /// Recorded over predicted rotation. Its σ holds the fit's (camera
    /// noise, AR(1)-inflated) and the timing of the state change inside
    /// the motion ([`timing_sigma`]).
    pub ratio: Est,
    /// The timing part of the ratio's σ alone.
    pub ratio_timing_sigma: f64,
    /// The timing part of the translation ratio's σ alone.
    pub translation_timing_sigma: f64,
    /// Predicted translation of the tracked point over the motion (m).
    pub predicted_translation: f64,
    /// Recorded over predicted translation (NaN when the motion moves the
    /// tracked point too little to measure).
    pub translation_ratio: Est,
    /// Angular momentum step across the motion ΔL (N m s), when the form has it.
    pub impulse: Est,
    /// The base's rate after the motion that ΔL implies (rad/s).
    pub rate_step: Est,
    /// Angular acceleration after the motion (rad/s²), when the form has it.
    pub angular_acceleration: Est,
    /// CM velocity step across the motion (m/s, Table frame).
    pub velocity_step: [Est; 2],
    /// CM acceleration after the motion (m/s², Table frame).
    pub acceleration: [Est; 2],
    /// CM velocity before the motion (m/s, Table frame).
    pub velocity_before: [Est; 2],
    /// The base's rate after the motion, (L + ΔL) / H_θθ (rad/s).
    pub rate_after: Est,
    /// CM velocity after the motion, v + Δv (m/s, Table frame).
    pub velocity_after: [Est; 2],
    /// CM position at the motion (m, Table frame), for a slope's map.
    pub position: [f64; 2],
    /// Camera noise of attitude (rad) and position (m).
    pub noise: (f64, f64),
    /// RMS residual of the attitude (rad) and position (m) rows.
    pub rms: (f64, f64),
    /// Lines in the before- and after-windows.
    pub lines: (usize, usize),
    /// H_θθ at the end of the motion (kg m²).
    pub h: f64,
}

impl RunAudit {
    /// A run with nothing to audit.
    pub fn nothing(run: &str, why: String, span: Option<Span>) -> RunAudit {
        RunAudit {
            run: run.into(),
            nothing: Some(why),
            span,
            predicted_rotation: f64::NAN,
            ratio: Est::NONE,
            ratio_timing_sigma: f64::NAN,
            translation_timing_sigma: f64::NAN,
            predicted_translation: f64::NAN,
            translation_ratio: Est::NONE,
            impulse: Est::NONE,
            rate_step: Est::NONE,
            angular_acceleration: Est::NONE,
            velocity_step: [Est::NONE; 2],
            acceleration: [Est::NONE; 2],
            velocity_before: [Est::NONE; 2],
            rate_after: Est::NONE,
            velocity_after: [Est::NONE; 2],
            position: [f64::NAN; 2],
            noise: (f64::NAN, f64::NAN),
            rms: (f64::NAN, f64::NAN),
            lines: (0, 0),
            h: f64::NAN,
        }
    }
    /// Whether audited.
    pub fn audited(&self) -> bool {
        self.nothing.is_none()
    }
}

/// Least predicted translation, in camera position noise, for the
/// translation ratio to be fitted.
pub const MIN_TRANSLATION_NOISE: f64 = 3.0;

/// The σ a state change inside the motion adds to the level after it:
/// the audit counts it from the motion's start, but it happens at an
/// unknown time within the motion's duration T (taken as uniform over
/// [0, T]), so the rotation or travel it adds before the after-window is
/// known to |Δ| T / √3 (the RMS of the uniform about the start).
pub fn timing_sigma(step: f64, duration: f64) -> f64 {
    step.abs() * duration / 3f64.sqrt()
}

/// Audit one run with `model`, the external forces `ext`, the form and
/// the tracked point (m, link 0, from the base CM).
pub fn audit_run(model: &Model, ext: &ExternalModel, p: &BasePath, form: &Form, tracked: Vec2) -> RunAudit {
    let d = match design(model, ext, p, form, tracked) {
        Ok(d) => d,
        Err(e) => return RunAudit::nothing(&p.name, e.reason(), e.span()),
    };
    audit_design(&p.name, &d)
}

/// Audit one run's design.
pub fn audit_design(name: &str, d: &Design) -> RunAudit {
    let with_kappa = d.predicted_translation > MIN_TRANSLATION_NOISE * d.noise.1;
    let (mut xs, ys) = d.rows(None, true);
    if !with_kappa {
        for r in xs.iter_mut() {
            r.pop();
        }
    }
    let Some(fit) = lstsq(&xs, &ys, &d.breaks) else {
        return RunAudit::nothing(
            name,
            "the quiet lines cannot separate the drift from the arm's effect".into(),
            Some(d.span),
        );
    };
    let est = |c: usize| -> Est {
        match d.index_of(c) {
            Some(i) if i < fit.beta.len() && (c != col::KAPPA || with_kappa) => Est {
                value: fit.beta[i],
                sigma: fit.sigma(i),
            },
            _ => Est::NONE,
        }
    };
    let impulse = est(col::DL);
    let rate_step = if impulse.is_some() {
        Est {
            value: impulse.value / d.h_end,
            sigma: impulse.sigma / d.h_end,
        }
    } else {
        Est::NONE
    };
    let timing = if rate_step.is_some() {
        timing_sigma(rate_step.value, d.motion_duration) / d.predicted_rotation.abs()
    } else {
        0.0
    };
    let rho = est(col::RHO);
    let dv = [est(col::DVX), est(col::DVY)];
    let kappa = est(col::KAPPA);
    let timing_kappa = if dv[0].is_some() && kappa.is_some() && d.predicted_translation > 0.0 {
        timing_sigma(dv[0].value.hypot(dv[1].value), d.motion_duration) / d.predicted_translation
    } else {
        0.0
    };
    // A sum of two fitted columns (the second absent: the first alone).
    let sum = |a: usize, b: usize, scale: f64| -> Est {
        match (d.index_of(a), d.index_of(b)) {
            (Some(i), Some(j)) => Est {
                value: (fit.beta[i] + fit.beta[j]) / scale,
                sigma: (fit.cov[(i, i)] + fit.cov[(j, j)] + 2.0 * fit.cov[(i, j)])
                    .max(0.0)
                    .sqrt()
                    / scale,
            },
            (Some(i), None) => Est {
                value: fit.beta[i] / scale,
                sigma: fit.sigma(i) / scale,
            },
            _ => Est::NONE,
        }
    };
    let rms = rms_parts(&fit, d);
    RunAudit {
        run: name.into(),
        nothing: None,
        span: Some(d.span),
        predicted_rotation: d.predicted_rotation,
        ratio: Est {
            value: rho.value,
            sigma: rho.sigma.hypot(timing),
        },
        ratio_timing_sigma: timing,
        predicted_translation: d.predicted_translation,
        translation_ratio: Est {
            value: kappa.value,
            sigma: kappa.sigma.hypot(timing_kappa),
        },
        translation_timing_sigma: timing_kappa,
        impulse,
        rate_step,
        angular_acceleration: est(col::ALPHA),
        velocity_step: dv,
        acceleration: [est(col::AX), est(col::AY)],
        velocity_before: [est(col::V0X), est(col::V0Y)],
        rate_after: sum(col::L0, col::DL, d.h_end),
        velocity_after: [sum(col::V0X, col::DVX, 1.0), sum(col::V0Y, col::DVY, 1.0)],
        position: [d.midpoint.0.x, d.midpoint.0.y],
        noise: d.noise,
        rms,
        lines: d.lines,
        h: d.h_end,
    }
}

/// RMS residual of the attitude and the position rows, in rad and m.
fn rms_parts(fit: &LinFit, d: &Design) -> (f64, f64) {
    let part = |r: &[f64], scale: f64| scale * (r.iter().map(|e| e * e).sum::<f64>() / r.len().max(1) as f64).sqrt();
    (
        part(&fit.residual[..d.n_theta], d.noise.0),
        part(&fit.residual[d.n_theta..], d.noise.1),
    )
}
