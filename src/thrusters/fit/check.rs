//! The thrust model found on one folder, unchanged, on the runs of another:
//! per run the residual and the thrust ratio with the nominal model and
//! with the model. Each run keeps its own delay (the camera's, searched on
//! the run with no decay, the same for before and after); a day the model
//! was not fitted on takes the mean of its days' slopes.

use super::joint::nominal_local;
use super::runs::{centre, prepare_all, run_ratio, window_rms};
use super::series::{NP, design};
use super::*;
use crate::model::Model;
use crate::params::Params;
use crate::recording::Recording;
use crate::thrusters::allocation::Layout;
use rayon::prelude::*;

/// One run of the other folder.
#[derive(Debug, Clone, Serialize)]
pub struct RunThrustCheck {
    /// Run.
    pub run: String,
    /// `checked`, or why not.
    pub status: String,
    /// Delay of the pose behind the command (s).
    pub delay_s: f64,
    /// RMS of observed − modelled system-CM acceleration, nominal (m/s²).
    pub residual_before: f64,
    /// With the model found on the other folder.
    pub residual_after: f64,
    /// Delivered over modelled thrust, nominal.
    pub ratio_before: f64,
    /// With the model.
    pub ratio_after: f64,
}

/// The check of a thrust model on another folder's runs.
#[derive(Debug, Clone, Serialize)]
pub struct ThrustCheck {
    /// The model, in words.
    pub model: String,
    /// Per run.
    pub runs: Vec<RunThrustCheck>,
    /// Runs whose residual falls.
    pub improved: usize,
    /// Runs checked.
    pub checked: usize,
    /// The figure of the runs before and after (file stem, PNG and SVG).
    pub figure: Option<String>,
}

/// Evaluate `fit`, unchanged, on `runs`; None when the fit has no model
/// or no run records a wrench.
pub fn check(fit: &ThrustFit, runs: &[(Recording, Model)], params: &Params) -> Option<ThrustCheck> {
    if fit.status != "fitted" || !runs.iter().any(|(r, _)| r.wrench.is_some()) {
        return None;
    }
    let layout = Layout::from_params(params).ok()?;
    let nt = layout.len();
    let (series, skipped) = prepare_all(runs, &layout);
    let mut th = nominal_local(nt);
    for i in 0..nt {
        if let Some((_, k)) = fit.thruster_k.iter().find(|(id, _)| *id == layout.ids[i]) {
            th[i] = *k;
        }
    }
    let g = fit.table_slope;
    let decay = (fit.m > 0.0).then_some((fit.m, fit.n0));
    let mut rows: Vec<RunThrustCheck> = series
        .par_iter()
        .map(|(s, d)| {
            let d = *d;
            let r = centre(s);
            let mut t1: [f64; NP] = th;
            t1[nt] = g[0] + g[2] * r[0] + g[3] * r[1];
            t1[nt + 1] = g[1] + g[4] * r[0] + g[5] * r[1];
            t1[nt + 2..nt + 6].copy_from_slice(&g[2..6]);
            let d0 = design(s, &layout, None, d, SEGMENT_S, r);
            let d1 = if decay.is_some() {
                design(s, &layout, decay, d, SEGMENT_S, r)
            } else {
                d0.clone()
            };
            let t0 = nominal_local(nt);
            RunThrustCheck {
                run: s.name.clone(),
                status: "checked".into(),
                delay_s: d,
                residual_before: window_rms(&d0, &t0).0,
                residual_after: window_rms(&d1, &t1).0,
                ratio_before: run_ratio(&d0, &t0, nt).0,
                ratio_after: run_ratio(&d1, &t1, nt).0,
            }
        })
        .collect();
    let improved = rows.iter().filter(|r| r.residual_after < r.residual_before).count();
    let checked = rows.len();
    rows.extend(skipped.into_iter().map(|(run, why)| RunThrustCheck {
        run,
        status: why,
        delay_s: f64::NAN,
        residual_before: f64::NAN,
        residual_after: f64::NAN,
        ratio_before: f64::NAN,
        ratio_after: f64::NAN,
    }));
    let mut c = ThrustCheck {
        model: super::output::model_sentence(fit),
        runs: rows,
        improved,
        checked,
        figure: None,
    };
    let drawn = c.charted().next().is_some();
    c.figure = drawn.then(|| super::CHECK.to_string());
    Some(c)
}

impl ThrustCheck {
    /// The runs its figure shows (`crate::plot::thrust_fit::check_figure`):
    /// those checked with finite residuals before and after.
    pub fn charted(&self) -> impl Iterator<Item = &RunThrustCheck> {
        self.runs
            .iter()
            .filter(|r| r.status == "checked" && r.residual_before.is_finite() && r.residual_after.is_finite())
    }
}
