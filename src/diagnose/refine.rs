//! Output-error refinement of the effects found.
//!
//! The selection ([`crate::diagnose::select`]) fits the effects' parameters in
//! equation form (momentum balances over windows, the integrated
//! accelerometer, the vision CM): linear, fast, and without differentiated
//! angles. Here the effects that act on the motion (joint friction, puck
//! drag, table tilt, torque constants, link inertias) are refitted by
//! *output error*: the augmented model is integrated from line 101 with
//! the recorded torques, as in the thesis's alternate analysis (§4.6), and
//! the parameters are chosen by Levenberg–Marquardt so that the integrated
//! joint angles and base pose match the encoders and ARToolkit. The sensor
//! effects (encoder delay, clipped currents, gyro bias, IMU offset) stay as
//! the selection found them; they are applied to the readings first.
//!
//! The refinement is adopted only if it predicts runs it was not fitted on
//! clearly better ([`ADOPT`]): the runs are split in two folds (even and odd), each fold is
//! fitted and scored on the other, and the pooled held-out output error is
//! compared with that of the equation-error estimates (which saw every run,
//! so the comparison favours them). Each channel's residuals are weighted
//! by their RMS at the equation-error estimate, so that angles and
//! positions count alike. Uncertainties are s²(JᵀJ)⁻¹, inflated by
//! (1+ρ)/(1−ρ) for the lag-1 autocorrelation ρ of the residuals.

use crate::analysis::run_model;
use crate::diagnose::augment::Augmented;
use crate::diagnose::{Found, parameter_names, term_index};
use crate::effects::Effect;
use crate::integrate::fit::{covariance, levenberg_marquardt_until};
use crate::integrate::{IntegrateOptions, prepare};
use crate::model::Model;
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use rayon::prelude::*;
use serde::Serialize;

/// The output-error estimates are adopted only if their held-out output
/// error is below this fraction of the equation-error estimates': the
/// residuals of open-loop integrations are strongly autocorrelated (lag-1
/// ρ ≈ 0.96–0.98 on the bundled data), so a few per cent is within chance.
pub const ADOPT: f64 = 0.9;

/// Levenberg–Marquardt stops after this many iterations ...
const MAX_ITERATIONS: usize = 15;
/// ... or when a step lowers the cost by less than this fraction.
const REL_TOL: f64 = 1e-6;

/// Each parameter of the output-error refit is scaled by its value or by
/// this many of its σ from the equation-error fit, whichever is larger, so
/// that the refit's steps are of comparable size (a conditioning choice,
/// not a measured value).
const SCALE_SIGMAS: f64 = 10.0;

/// The parameters of an effect that act on the motion, in the order of
/// [`parameter_names`]; `None` for the sensor effects.
pub fn motion_parameters(e: &Effect) -> Option<Vec<f64>> {
    match *e {
        Effect::JointViscous { b, .. } => Some(vec![b]),
        Effect::JointCoulomb { f, .. } => Some(vec![f]),
        Effect::PuckDrag { c } => Some(vec![c]),
        Effect::TableTilt { gx, gy } => Some(vec![gx, gy]),
        Effect::TorqueConstant { k_tau, .. } => Some(vec![k_tau]),
        Effect::InertiaError { inertia, .. } => Some(vec![inertia]),
        _ => None,
    }
}

/// `e` with its motion parameters set to `v`.
fn with_parameters(e: &Effect, v: &[f64]) -> Effect {
    match *e {
        Effect::JointViscous { joint, .. } => Effect::JointViscous { joint, b: v[0] },
        Effect::JointCoulomb { joint, .. } => Effect::JointCoulomb { joint, f: v[0] },
        Effect::PuckDrag { .. } => Effect::PuckDrag { c: v[0] },
        Effect::TableTilt { .. } => Effect::TableTilt { gx: v[0], gy: v[1] },
        Effect::TorqueConstant { joint, .. } => Effect::TorqueConstant { joint, k_tau: v[0] },
        Effect::InertiaError { link, .. } => Effect::InertiaError { link, inertia: v[0] },
        other => other,
    }
}

/// Whether two effects are the same term (the same id on the same joint or link).
pub fn same_term(a: &Effect, b: &Effect) -> bool {
    a.id() == b.id() && term_index(a) == term_index(b)
}

/// One refined parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Parameter {
    /// The effect's identifier.
    pub effect: String,
    /// The effect's joint or link, when it has one.
    pub index: Option<usize>,
    /// The parameter's name in the conventions.
    pub name: String,
    /// Equation-error estimate (the selection's).
    pub equation: f64,
    /// Its one-sigma uncertainty.
    pub equation_sigma: f64,
    /// Output-error estimate, all runs.
    pub output: f64,
    /// Its one-sigma uncertainty.
    pub output_sigma: f64,
}

/// The output-error refinement.
#[derive(Debug, Clone, Serialize)]
pub struct Refinement {
    /// The motion parameters, before and after.
    pub parameters: Vec<Parameter>,
    /// Channels compared: base x, y (m), attitude (rad), free joint angles (rad).
    pub channels: Vec<String>,
    /// Each channel's weight: its residual RMS at the equation-error estimate.
    pub channel_scale: Vec<f64>,
    /// Held-out output error (weighted RMS, two folds pooled) with the
    /// equation-error estimates.
    pub held_out_equation: f64,
    /// The same with each fold's output-error fit scored on the other fold.
    pub held_out_output: f64,
    /// Whether the output-error estimates replace the equation-error ones.
    pub adopted: bool,
    /// Levenberg–Marquardt iterations of the all-run fit.
    pub iterations: usize,
    /// Integrations of whole folders, all three fits.
    pub evaluations: usize,
    /// Lag-1 autocorrelation of the all-run fit's residuals.
    pub autocorrelation: f64,
    /// Correlation of the output-error parameters.
    pub correlation: Vec<Vec<f64>>,
    /// Per fold (runs with index parity 0, 1): the effects with that fold's
    /// output-error fit, to predict the other fold.
    #[serde(skip)]
    pub folds: [Vec<Effect>; 2],
}

impl Refinement {
    /// Put the output-error estimates into `found` (when adopted).
    pub fn apply(&self, found: &mut [Found]) {
        if !self.adopted {
            return;
        }
        for f in found.iter_mut() {
            let mine: Vec<&Parameter> = self
                .parameters
                .iter()
                .filter(|p| p.effect == f.effect.id() && p.index == term_index(&f.effect))
                .collect();
            if mine.is_empty() {
                continue;
            }
            let v: Vec<f64> = mine.iter().map(|p| p.output).collect();
            f.effect = with_parameters(&f.effect, &v);
            for p in mine {
                f.uncertainty.insert(p.name.clone(), p.output_sigma);
            }
        }
    }

    /// `effects` with the motion parameters of the fold that did not see
    /// run `run` (when adopted): an honest prediction of that run.
    pub fn held_out_effects(&self, run: usize, effects: &[Effect]) -> Vec<Effect> {
        if !self.adopted {
            return effects.to_vec();
        }
        let other = &self.folds[1 - run % 2];
        effects
            .iter()
            .map(|e| other.iter().find(|o| same_term(o, e)).copied().unwrap_or(*e))
            .collect()
    }
}

/// The output-error problem over a set of runs.
struct Problem<'a> {
    params: &'a Params,
    experiment: &'a Experiment,
    runs: &'a [(Recording, Model)],
    /// All effects found (the sensor ones stay fixed).
    found: Vec<Effect>,
    /// (index into `found`, first parameter, count) of the motion effects.
    slots: Vec<(usize, usize, usize)>,
    /// Equation-error values of the motion parameters.
    start: Vec<f64>,
    /// Parameters fitted in log space (physically positive) or linearly.
    positive: Vec<bool>,
    /// Scale of the linear ones.
    scale: Vec<f64>,
    /// Channel weights.
    weight: Vec<f64>,
}

impl Problem<'_> {
    fn values(&self, u: &[f64]) -> Vec<f64> {
        (0..u.len())
            .map(|j| {
                if self.positive[j] {
                    self.start[j] * u[j].exp()
                } else {
                    self.start[j] + self.scale[j] * u[j]
                }
            })
            .collect()
    }

    fn effects(&self, u: &[f64]) -> Vec<Effect> {
        let v = self.values(u);
        let mut e = self.found.clone();
        for &(i, at, k) in &self.slots {
            e[i] = with_parameters(&e[i], &v[at..at + k]);
        }
        e
    }

    /// Per channel: integrated − recorded, at the lines from 101 on where
    /// the recording has the channel.
    fn run_residuals(&self, r: usize, effects: &[Effect]) -> Option<Vec<Vec<f64>>> {
        let rec = &self.runs[r].0;
        let aug = Augmented::new(self.params, effects);
        let (m1, _) = run_model(&aug.params, self.experiment, rec).ok()?;
        let rec1 = aug.recording(&m1, rec);
        let iopt = IntegrateOptions::default();
        let p1 = prepare(&m1, &self.experiment.thrusters, &rec1, &iopt).ok()?;
        let tr = aug.integrate(&m1, &p1, &iopt.tolerances()).ok()?;
        let first = tr.first;
        let mut out = Vec::with_capacity(3 + tr.q.len());
        let pair = |int: &[f64], rec: &[f64]| -> Vec<f64> {
            int.iter()
                .zip(&rec[first..])
                .filter(|(_, r)| r.is_finite())
                .map(|(i, r)| i - r)
                .collect()
        };
        for c in 0..3 {
            out.push(pair(&tr.base[c], &p1.base[c]));
        }
        for k in 0..tr.q.len() {
            out.push(pair(&tr.q[k], &p1.q[k]));
        }
        out.iter().flatten().all(|x| x.is_finite()).then_some(out)
    }

    /// Weighted residuals of `runs`, flattened.
    fn residuals(&self, runs: &[usize], u: &[f64]) -> Option<Vec<f64>> {
        let effects = self.effects(u);
        let per: Vec<Option<Vec<Vec<f64>>>> = runs.par_iter().map(|&r| self.run_residuals(r, &effects)).collect();
        let mut out = Vec::new();
        for ch in per {
            for (c, v) in ch?.iter().enumerate() {
                let w = self.weight[c];
                out.extend(v.iter().map(|x| x / w));
            }
        }
        Some(out)
    }
}

fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / r.len().max(1) as f64).sqrt()
}

/// Refine the motion effects among `found` by output error over `runs`.
/// `None` when no motion effect was found, or when the runs cannot be
/// integrated (no initial state, an integration failure).
pub fn refine(
    runs: &[(Recording, Model)],
    params: &Params,
    experiment: &Experiment,
    found: &[Found],
) -> Option<Refinement> {
    let effects: Vec<Effect> = found.iter().map(|f| f.effect).collect();
    let mut slots = Vec::new();
    let mut start = Vec::new();
    let mut sigma0 = Vec::new();
    let mut names = Vec::new();
    for (i, f) in found.iter().enumerate() {
        if let Some(v) = motion_parameters(&f.effect) {
            slots.push((i, start.len(), v.len()));
            for (name, x) in parameter_names(&f.effect).into_iter().zip(&v) {
                sigma0.push(f.uncertainty.get(&name).copied().unwrap_or(f64::NAN));
                names.push((f.effect.id().to_string(), term_index(&f.effect), name));
                start.push(*x);
            }
        }
    }
    if slots.is_empty() || runs.len() < 2 {
        return None;
    }
    let positive: Vec<bool> = slots
        .iter()
        .flat_map(|&(i, _, k)| std::iter::repeat_n(!matches!(effects[i], Effect::TableTilt { .. }), k))
        .collect();
    let positive: Vec<bool> = positive.iter().zip(&start).map(|(p, v)| *p && *v > 0.0).collect();
    let scale: Vec<f64> = start
        .iter()
        .zip(&sigma0)
        .map(|(v, s)| {
            let s = if s.is_finite() { *s } else { 0.0 };
            v.abs().max(SCALE_SIGMAS * s).max(1e-6)
        })
        .collect();
    let mut pb = Problem {
        params,
        experiment,
        runs,
        found: effects.clone(),
        slots,
        start: start.clone(),
        positive,
        scale,
        weight: vec![],
    };
    // Channel weights from the equation-error estimate on every run.
    let per: Vec<Option<Vec<Vec<f64>>>> = (0..runs.len())
        .into_par_iter()
        .map(|r| pb.run_residuals(r, &effects))
        .collect();
    let per: Vec<Vec<Vec<f64>>> = per.into_iter().collect::<Option<_>>()?;
    let nch = per[0].len();
    pb.weight = (0..nch)
        .map(|c| {
            let v: Vec<f64> = per.iter().flat_map(|p| p[c].iter().copied()).collect();
            rms(&v).max(1e-9)
        })
        .collect();
    let k = start.len();
    let zero = vec![0.0; k];
    let folds: [Vec<usize>; 2] = [
        (0..runs.len()).filter(|r| r % 2 == 0).collect(),
        (0..runs.len()).filter(|r| r % 2 == 1).collect(),
    ];
    let mut evaluations = 0;
    let mut held_eq = Vec::new();
    let mut held_oe = Vec::new();
    let mut fold_effects: [Vec<Effect>; 2] = [effects.clone(), effects.clone()];
    for f in 0..2 {
        let (fit_on, score_on) = (&folds[f], &folds[1 - f]);
        let (u, _, _, _, calls) =
            levenberg_marquardt_until(zero.clone(), &|u| pb.residuals(fit_on, u), MAX_ITERATIONS, REL_TOL);
        evaluations += calls + 2;
        held_eq.extend(pb.residuals(score_on, &zero)?);
        held_oe.extend(pb.residuals(score_on, &u).unwrap_or_else(|| vec![f64::INFINITY]));
        fold_effects[f] = pb.effects(&u);
    }
    let all: Vec<usize> = (0..runs.len()).collect();
    let (u, r, jac, iterations, calls) =
        levenberg_marquardt_until(zero.clone(), &|u| pb.residuals(&all, u), MAX_ITERATIONS, REL_TOL);
    evaluations += calls;
    let values = pb.values(&u);
    // Covariance in u, then in the parameters (dv/du = v in log space).
    let (cov, correlation, rho) = covariance(&r, &jac);
    let dvdu: Vec<f64> = (0..k)
        .map(|j| if pb.positive[j] { values[j] } else { pb.scale[j] })
        .collect();
    let parameters = (0..k)
        .map(|j| Parameter {
            effect: names[j].0.clone(),
            index: names[j].1,
            name: names[j].2.clone(),
            equation: start[j],
            equation_sigma: sigma0[j],
            output: values[j],
            output_sigma: dvdu[j].abs() * cov[(j, j)].max(0.0).sqrt(),
        })
        .collect();
    let (held_out_equation, held_out_output) = (rms(&held_eq), rms(&held_oe));
    let mut channels = vec!["base_x".to_string(), "base_y".to_string(), "theta".to_string()];
    channels.extend(runs[0].1.free_joints().iter().map(|j| format!("q{j}")));
    Some(Refinement {
        parameters,
        channels,
        channel_scale: pb.weight.clone(),
        held_out_equation,
        held_out_output,
        adopted: held_out_output.is_finite() && held_out_output < ADOPT * held_out_equation,
        iterations,
        evaluations,
        autocorrelation: rho,
        correlation,
        folds: fold_effects,
    })
}
