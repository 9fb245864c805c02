//! The diagnosis of recordings with no torque: the momentum audit as the
//! measure of fit.
//!
//! A real log often records no motor current (Carleton's SPOT logs do not),
//! so Lagrange's equations cannot be compared. Conservation still can: while
//! no thruster fires, the base's attitude and position follow from the
//! recorded joint path ([`super::momentum`]). Each candidate physics changes
//! that prediction: the base inertia only the rotation, an arm link's mass
//! the rotation and the translation, the shoulder's position both in
//! another proportion, and friction of the base on the table the drift
//! after the motion. Here a candidate's parameters are fitted to the quiet
//! lines of every run (before and after the arm's motion, where a lag of
//! the camera behind the encoders does not enter) with the run's own
//! initial attitude, angular momentum, CM position and velocity projected
//! out, and the model's ratios held at 1, so that the rotation, the
//! translation and the drift all weigh in.
//!
//! The evidence is at the level of runs, which are the independent draws:
//! - each candidate is refitted without each run in turn (a linearised
//!   jackknife: one Gauss-Newton step from the full fit), which gives the
//!   parameter's σ and the misfit of the run it did not see;
//! - a second model form (the quiet lines moved 0.5 s away from the motion)
//!   gives a model-form floor, added to the σ;
//! - a candidate is named when it is physical, lies at least
//!   [`super::evidence::MIN_Z_HONEST`] σ from the nominal and improves most
//!   held-out runs; two candidates whose held-out misfits the runs cannot
//!   tell apart (a paired comparison over runs) are reported as ambiguous.

use super::momentum::{self, BasePath, ExternalModel, Misfit};
use crate::effects::Effect;
use crate::model::Model;
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;

/// Lines beside the motion the second model form leaves out of the quiet
/// lines (0.5 s at SPOT's 20 Hz; 0.25 s at the thesis's 40 Hz).
pub const ALT_MARGIN: usize = 10;

/// Least fraction of runs a named candidate must improve, held out.
pub const MIN_IMPROVED: f64 = 0.6;

/// Paired t over runs below which two candidates are not told apart.
pub const DISTINCT_T: f64 = 2.0;

/// A run's nominal misfit per line, over the folder's median, above which
/// the run is an outlier of the audit (the base moves in a way no
/// candidate of the vocabulary can produce from the joint path alone).
pub const OUTLIER_FACTOR: f64 = 25.0;

/// A family of candidate physics for the audit-only diagnosis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Family {
    /// The inertia of a link (`inertia_error`).
    Inertia {
        /// Link.
        link: usize,
    },
    /// The mass of a link (`mass_error`).
    Mass {
        /// Link.
        link: usize,
    },
    /// The position of a joint on the link before it (`joint_position`).
    JointPosition {
        /// Joint.
        joint: usize,
    },
    /// Friction of the base on the table (`base_friction`).
    BaseFriction,
    /// A tilted table (`table_tilt`): in-plane gravity on the system CM.
    TableTilt,
}

impl Family {
    /// The nominal parameters.
    pub fn nominal(&self, p: &Params) -> Vec<f64> {
        match *self {
            Family::Inertia { link } => vec![p.file.links[link].inertia],
            Family::Mass { link } => vec![p.file.links[link].mass],
            Family::JointPosition { joint } => p.file.links[joint - 1].next.to_vec(),
            Family::BaseFriction | Family::TableTilt => vec![0.0, 0.0],
        }
    }

    /// The effect with parameters `v`.
    pub fn effect(&self, v: &[f64]) -> Effect {
        match *self {
            Family::Inertia { link } => Effect::InertiaError { link, inertia: v[0] },
            Family::Mass { link } => Effect::MassError { link, mass: v[0] },
            Family::JointPosition { joint } => Effect::JointPosition {
                joint,
                x: v[0],
                y: v[1],
            },
            Family::BaseFriction => Effect::BaseFriction { c: v[0], c_rot: v[1] },
            Family::TableTilt => Effect::TableTilt { gx: v[0], gy: v[1] },
        }
    }

    /// Steps for the numerical derivatives.
    fn steps(&self, p: &Params) -> Vec<f64> {
        match *self {
            Family::Inertia { link } => vec![1e-3 * p.file.links[link].inertia.max(1e-3)],
            Family::Mass { link } => vec![1e-3 * p.file.links[link].mass.max(1e-2)],
            Family::JointPosition { .. } => vec![1e-4, 1e-4],
            // N s/m on a ~10 kg base, N m s/rad on ~0.2 kg m².
            Family::BaseFriction => vec![1e-3, 1e-4],
            // m/s²: 0.1 mrad of tilt.
            Family::TableTilt => vec![1e-3, 1e-3],
        }
    }

    /// Whether parameters `v` are physical.
    pub fn physical(&self, v: &[f64]) -> bool {
        match self {
            Family::Inertia { .. } | Family::Mass { .. } => v[0] > 0.0,
            Family::JointPosition { .. } | Family::TableTilt => v.iter().all(|x| x.is_finite() && x.abs() < 10.0),
            Family::BaseFriction => v.iter().all(|x| *x >= 0.0),
        }
    }

    /// The nearest physical parameters (friction is not negative).
    fn clamp(&self, v: Vec<f64>) -> Vec<f64> {
        match self {
            Family::BaseFriction => v.into_iter().map(|x| x.max(0.0)).collect(),
            Family::Inertia { .. } | Family::Mass { .. } => v.into_iter().map(|x| x.max(1e-9)).collect(),
            _ => v,
        }
    }

    /// The candidates for a vehicle: the base inertia, every arm link's
    /// mass, the shoulder's position and the base's friction.
    pub fn all(p: &Params) -> Vec<Family> {
        let mut v = vec![Family::Inertia { link: 0 }];
        v.extend((1..p.file.links.len()).map(|link| Family::Mass { link }));
        v.push(Family::JointPosition { joint: 1 });
        v.push(Family::BaseFriction);
        v.push(Family::TableTilt);
        v
    }

    /// The effect's term name (`inertia_error[0]`).
    pub fn term(&self) -> String {
        super::term_name(&self.effect(&[1.0, 0.0]))
    }
}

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

/// A candidate fitted to the audit.
#[derive(Debug, Clone, Serialize)]
pub struct CandidateFit {
    /// The family.
    pub family: Family,
    /// Term name.
    pub term: String,
    /// Fitted parameters.
    pub value: Vec<f64>,
    /// Nominal parameters.
    pub nominal: Vec<f64>,
    /// Jackknife σ over runs.
    pub sigma_jackknife: Vec<f64>,
    /// Model-form floor: the change with the second form.
    pub floor: Vec<f64>,
    /// Total σ (jackknife and floor in quadrature).
    pub sigma: Vec<f64>,
    /// Distance from the nominal in σ (Mahalanobis for two parameters).
    pub z: f64,
    /// Sum of squares of the runs fitted, nominal and fitted.
    pub chi2_nominal: f64,
    /// With the fit.
    pub chi2_fit: f64,
    /// Held-out sum of squares (each run with the fit that left it out).
    pub chi2_held_out: f64,
    /// Per run (in the order of [`AuditDiagnosis::fitted_runs`]), held out.
    pub held_out: Vec<f64>,
    /// Runs improved when held out.
    pub improved: usize,
    /// Whether the parameters are physical.
    pub physical: bool,
    /// The parameters fitted without each run (linearised jackknife).
    #[serde(skip)]
    pub loo: Vec<Vec<f64>>,
    /// Why it is not named, if it is not.
    pub rejected: Option<String>,
}

impl CandidateFit {
    /// The effect at the fitted parameters.
    pub fn effect(&self) -> Effect {
        self.family.effect(&self.value)
    }
}

/// One run's normal equations: JᵀJ and Jᵀe.
type Normal = (DMatrix<f64>, DVector<f64>);

/// Gauss-Newton fit of one family (with `base` effects already in the
/// model) to the runs `runs`; returns the parameters and each run's normal
/// equations (JᵀJ, Jᵀe) at them.
fn gauss_newton(
    prob: &AuditProblem,
    family: Family,
    base: &[Effect],
    runs: &[usize],
    start: &[f64],
    iterations: usize,
) -> (Vec<f64>, Vec<Normal>) {
    let k = start.len();
    let steps = family.steps(prob.params);
    let mut v = start.to_vec();
    let with = |v: &[f64]| {
        let mut e = base.to_vec();
        e.push(family.effect(v));
        e
    };
    let mut normals = Vec::new();
    for it in 0..=iterations {
        // Per run: the residual and its derivatives (central differences;
        // the nuisance unknowns are projected out at each point).
        normals = runs
            .par_iter()
            .map(|&r| {
                let Some(e0) = prob.misfit(r, &with(&v)) else {
                    return (DMatrix::zeros(k, k), DVector::zeros(k));
                };
                let n = e0.residual.len();
                let mut jac = DMatrix::zeros(n, k);
                for c in 0..k {
                    let mut vp = v.clone();
                    let mut vm = v.clone();
                    vp[c] += steps[c];
                    vm[c] -= steps[c];
                    let (Some(ep), Some(em)) = (prob.misfit(r, &with(&vp)), prob.misfit(r, &with(&vm))) else {
                        continue;
                    };
                    if ep.residual.len() != n || em.residual.len() != n {
                        continue;
                    }
                    for i in 0..n {
                        jac[(i, c)] = (ep.residual[i] - em.residual[i]) / (2.0 * steps[c]);
                    }
                }
                let e = DVector::from_column_slice(&e0.residual);
                (jac.transpose() * &jac, jac.transpose() * e)
            })
            .collect();
        if it == iterations {
            break;
        }
        let (a, b) = sum_normals(&normals, k);
        let Some(delta) = solve(&a, &b) else { break };
        let mut nv: Vec<f64> = v.iter().zip(delta.iter()).map(|(x, d)| x - d).collect();
        if !family.physical(&nv) {
            // Half steps back toward the physical region.
            for _ in 0..10 {
                nv = v.iter().zip(&nv).map(|(a, b)| 0.5 * (a + b)).collect();
                if family.physical(&nv) {
                    break;
                }
            }
            if family.physical(&nv) {
                v = nv;
            } else if matches!(family, Family::BaseFriction) {
                v = nv.iter().map(|x| x.max(0.0)).collect();
            }
            continue;
        }
        let small = delta.iter().zip(&steps).all(|(d, s)| d.abs() < 0.01 * s);
        v = nv;
        if small {
            // One more pass for the normal equations at the solution.
            let (_, n2) = gauss_newton(prob, family, base, runs, &v, 0);
            return (v, n2);
        }
    }
    (v, normals)
}

fn sum_normals(n: &[Normal], k: usize) -> (DMatrix<f64>, DVector<f64>) {
    let mut a = DMatrix::zeros(k, k);
    let mut b = DVector::zeros(k);
    for (ai, bi) in n {
        a += ai;
        b += bi;
    }
    (a, b)
}

fn solve(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let k = a.nrows();
    // A whisker of damping for a flat direction (friction with no drift).
    let damp = 1e-9 * (0..k).map(|i| a[(i, i)]).fold(0.0, f64::max);
    let ad = a + DMatrix::identity(k, k) * damp;
    ad.cholesky().map(|c| c.solve(b))
}

/// Fit a candidate on the runs `runs` with the evidence over runs.
pub fn fit_candidate(
    prob: &AuditProblem,
    alt: &AuditProblem,
    family: Family,
    base: &[Effect],
    runs: &[usize],
    chi2_base: &[f64],
) -> CandidateFit {
    let nominal = family.nominal(prob.params);
    let start = match family {
        Family::BaseFriction => vec![0.01, 0.001],
        _ => nominal.clone(),
    };
    let (value, normals) = gauss_newton(prob, family, base, runs, &start, 8);
    let k = value.len();
    let (a, b) = sum_normals(&normals, k);
    // Leave-one-run-out: one Gauss-Newton step from the full fit.
    let loo: Vec<Vec<f64>> = (0..runs.len())
        .map(|i| {
            let ai = &a - &normals[i].0;
            let bi = &b - &normals[i].1;
            match solve(&ai, &bi) {
                Some(d) => family.clamp(value.iter().zip(d.iter()).map(|(x, d)| x - d).collect()),
                None => value.clone(),
            }
        })
        .collect();
    let n = runs.len() as f64;
    let mean: Vec<f64> = (0..k).map(|c| loo.iter().map(|v| v[c]).sum::<f64>() / n).collect();
    let mut cov: DMatrix<f64> = DMatrix::zeros(k, k);
    for v in &loo {
        for i in 0..k {
            for j in 0..k {
                cov[(i, j)] += (n - 1.0) / n * (v[i] - mean[i]) * (v[j] - mean[j]);
            }
        }
    }
    // The second model form.
    let (alt_value, _) = gauss_newton(alt, family, base, runs, &value, 4);
    let floor: Vec<f64> = value.iter().zip(&alt_value).map(|(a, b)| (a - b).abs()).collect();
    for c in 0..k {
        cov[(c, c)] += floor[c] * floor[c];
    }
    let sigma_jackknife: Vec<f64> = (0..k)
        .map(|c| (cov[(c, c)] - floor[c] * floor[c]).max(0.0).sqrt())
        .collect();
    let sigma: Vec<f64> = (0..k).map(|c| cov[(c, c)].sqrt()).collect();
    let d = DVector::from_iterator(k, value.iter().zip(&nominal).map(|(a, b)| a - b));
    // Only the parameters the runs move: one that no jackknife replicate
    // changes sits on its bound (friction at 0) and carries no evidence;
    // dividing by its zero variance would print an impossible σ.
    let free: Vec<usize> = (0..k).filter(|&c| cov[(c, c)] > 0.0).collect();
    let z = if free.is_empty() {
        0.0
    } else {
        let sub = DMatrix::from_fn(free.len(), free.len(), |i, j| cov[(free[i], free[j])]);
        let ds = DVector::from_iterator(free.len(), free.iter().map(|&c| d[c]));
        match sub.try_inverse() {
            Some(ci) => (ds.transpose() * ci * &ds)[(0, 0)].max(0.0).sqrt(),
            None => f64::NAN,
        }
    };
    // Held-out misfits: each run with the fit that did not see it.
    let held_out: Vec<f64> = runs
        .par_iter()
        .zip(loo.par_iter())
        .map(|(&r, v)| {
            let mut e = base.to_vec();
            e.push(family.effect(v));
            prob.misfit(r, &e).map_or(f64::NAN, |m| m.chi2())
        })
        .collect();
    let mut e = base.to_vec();
    e.push(family.effect(&value));
    let fit = prob.chi2(runs, &e);
    let improved = held_out.iter().zip(chi2_base).filter(|(h, b)| h < b).count();
    let physical = family.physical(&value);
    CandidateFit {
        family,
        term: family.term(),
        value,
        nominal,
        sigma_jackknife,
        floor,
        sigma,
        z,
        chi2_nominal: chi2_base.iter().sum(),
        chi2_fit: fit.iter().sum(),
        chi2_held_out: held_out.iter().sum(),
        held_out,
        improved,
        physical,
        loo,
        rejected: None,
    }
}

/// Paired comparison over runs of two candidates' held-out misfits: the
/// t statistic of `b − a` (positive: `a` fits better).
pub fn paired_t(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).filter(|x| x.is_finite()).collect();
    let n = d.len() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let m = d.iter().sum::<f64>() / n;
    let sd = (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    if sd == 0.0 {
        return if m > 0.0 { f64::INFINITY } else { 0.0 };
    }
    m / (sd / n.sqrt())
}

/// A run the audit-only fit leaves out, with the reason in a sentence.
#[derive(Debug, Clone, Serialize)]
pub struct Outlier {
    /// Run.
    pub run: String,
    /// `moves_without_thrust` or `nothing_to_audit`.
    pub kind: String,
    /// Why.
    pub sentence: String,
}

/// A run's quiet-line residual before and after.
#[derive(Debug, Clone, Serialize)]
pub struct RunResidual {
    /// Run.
    pub run: String,
    /// RMS attitude residual with the nominal model (rad).
    pub theta_rms_before: f64,
    /// With the effects found, fitted without this run (rad).
    pub theta_rms_after: f64,
    /// RMS position residual with the nominal model (m).
    pub position_rms_before: f64,
    /// With the effects found, held out (m).
    pub position_rms_after: f64,
    /// Camera attitude noise (rad).
    pub noise_theta: f64,
    /// Camera position noise (m).
    pub noise_position: f64,
}

/// The selection of the audit-only diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Selection {
    /// Runs the fit used (indices into the diagnosis's runs).
    pub fitted_runs: Vec<usize>,
    /// Every candidate of each step: step 0 against the nominal, step 1 with the first effect found.
    pub steps: Vec<Vec<CandidateFit>>,
    /// Effects named.
    pub found: Vec<CandidateFit>,
    /// The best-supported candidate when the runs cannot tell it apart
    /// from others, with those others: nothing is named then.
    pub ambiguous: Option<AmbiguousFit>,
    /// Outliers.
    pub outliers: Vec<Outlier>,
    /// Whether too few runs were fitted to name anything ([`MIN_RUNS_TO_NAME`]).
    pub too_few_runs: bool,
}

/// A best-supported candidate that the runs cannot tell apart from others.
#[derive(Debug, Clone, Serialize)]
pub struct AmbiguousFit {
    /// The candidate with the least held-out misfit.
    pub best: CandidateFit,
    /// The others that also pass and whose held-out misfits the runs
    /// cannot tell from its (paired t over runs below [`DISTINCT_T`]).
    pub alternatives: Vec<String>,
    /// Paired t of each alternative against the best.
    pub paired_t: Vec<f64>,
}

impl Selection {
    /// The effects named, or the best-supported one when the runs cannot
    /// tell the candidates apart (for the residuals and the check on
    /// other runs, always labelled so).
    pub fn best_supported(&self) -> Vec<&CandidateFit> {
        let mut v: Vec<&CandidateFit> = self.found.iter().collect();
        if let Some(a) = &self.ambiguous {
            v.push(&a.best);
        }
        v
    }
}

/// Fewest runs a jackknife over runs is trusted with: with fewer, a
/// candidate is at best "best supported", never named.
pub const MIN_RUNS_TO_NAME: usize = 5;

/// A fitted mass or inertia further than this factor from the nominal (a
/// weighed mass, a CAD inertia) is not a plausible correction but a fit
/// absorbing something else.
pub const PLAUSIBLE_FACTOR: f64 = 3.0;

/// Largest plausible error of a joint's position (m).
pub const PLAUSIBLE_JOINT_SHIFT: f64 = 0.1;

/// Largest plausible table tilt (m/s²; 5 mrad).
pub const PLAUSIBLE_TILT: f64 = 0.05;

/// Why a fitted candidate is not a plausible correction, if it is not.
fn implausible(f: &CandidateFit) -> Option<String> {
    let v = &f.value;
    let n = &f.nominal;
    match f.family {
        Family::Inertia { .. } | Family::Mass { .. } => {
            let r = v[0] / n[0];
            (!(1.0 / PLAUSIBLE_FACTOR..=PLAUSIBLE_FACTOR).contains(&r)).then(|| {
                format!(
                    "the fit puts it at {:.4} against the nominal {:.4}, {r:.2} times: not a plausible correction (more than {PLAUSIBLE_FACTOR}× off), so it absorbs something else",
                    v[0], n[0]
                )
            })
        }
        Family::JointPosition { .. } => {
            let d = (v[0] - n[0]).hypot(v[1] - n[1]);
            (d > PLAUSIBLE_JOINT_SHIFT).then(|| {
                format!(
                    "the fit moves the joint by {:.0} mm from the drawings, more than {:.0} mm: not a plausible correction",
                    1e3 * d,
                    1e3 * PLAUSIBLE_JOINT_SHIFT
                )
            })
        }
        Family::TableTilt => {
            let g = v[0].hypot(v[1]);
            (g > PLAUSIBLE_TILT).then(|| format!("a tilt of {:.1} mrad is not a plausible table", 1e3 * g / 9.80665))
        }
        Family::BaseFriction => None,
    }
}

/// Most effects the audit-only diagnosis names.
pub const MAX_EFFECTS: usize = 2;

/// Select the physics that explains the audit of the runs.
pub fn select(prob: &AuditProblem, alt: &AuditProblem, names: &[String]) -> Selection {
    let all: Vec<usize> = (0..prob.runs.len()).collect();
    let nominal = prob.chi2(&all, &[]);
    let per_line: Vec<f64> = all
        .par_iter()
        .map(|&r| {
            prob.camera_misfit(r)
                .map_or(f64::NAN, |m| m.chi2() / m.residual.len().max(1) as f64)
        })
        .collect();
    let mut sorted: Vec<f64> = per_line.iter().copied().filter(|x| x.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN);
    let mut outliers = Vec::new();
    let mut fitted = Vec::new();
    for r in all {
        if !per_line[r].is_finite() {
            if let Some((kind, sentence)) = unaudited_sentence(prob, r) {
                outliers.push(Outlier {
                    run: names[r].clone(),
                    kind: kind.into(),
                    sentence,
                });
            }
            continue;
        }
        if per_line[r] > OUTLIER_FACTOR * median.max(1.0) {
            outliers.push(Outlier {
                run: names[r].clone(),
                kind: "moves_without_thrust".into(),
                sentence: outlier_sentence(prob, r, per_line[r] / median.max(1.0)),
            });
        } else {
            fitted.push(r);
        }
    }
    let mut sel = Selection {
        fitted_runs: fitted.clone(),
        steps: Vec::new(),
        found: Vec::new(),
        ambiguous: None,
        outliers,
        too_few_runs: false,
    };
    if fitted.len() < 3 {
        return sel;
    }
    let mut base: Vec<Effect> = Vec::new();
    let mut base_chi2: Vec<f64> = fitted.iter().map(|&r| nominal[r]).collect();
    let mut families = Family::all(prob.params);
    while sel.found.len() < MAX_EFFECTS && !families.is_empty() {
        let mut fits: Vec<CandidateFit> = families
            .iter()
            .map(|&f| fit_candidate(prob, alt, f, &base, &fitted, &base_chi2))
            .collect();
        let need = (MIN_IMPROVED * fitted.len() as f64).ceil() as usize;
        for f in fits.iter_mut() {
            f.rejected = if !f.physical {
                Some("its fitted parameters are not physical".into())
            } else if let Some(why) = implausible(f) {
                Some(why)
            } else if f.chi2_held_out.partial_cmp(&f.chi2_nominal) != Some(std::cmp::Ordering::Less) {
                Some("it does not improve the runs it did not see".into())
            } else if f.improved < need {
                Some(format!(
                    "it improves {} of {} held-out runs (at least {need} needed)",
                    f.improved,
                    fitted.len()
                ))
            } else if f.z.is_nan() || f.z < super::evidence::MIN_Z_HONEST {
                Some(format!(
                    "it lies {:.1}σ from the nominal with the jackknife over runs and the model-form floor, below {:.0}σ",
                    f.z,
                    super::evidence::MIN_Z_HONEST
                ))
            } else {
                None
            };
        }
        let best = fits
            .iter()
            .enumerate()
            .filter(|(_, f)| f.rejected.is_none())
            .min_by(|a, b| a.1.chi2_held_out.total_cmp(&b.1.chi2_held_out))
            .map(|(i, _)| i);
        let Some(bi) = best else {
            sel.steps.push(fits);
            break;
        };
        // Rivals the runs cannot tell apart: any other candidate that also
        // passes, by a paired comparison of held-out misfits over runs.
        let rivals: Vec<(String, f64)> = fits
            .iter()
            .enumerate()
            .filter(|(i, f)| *i != bi && f.rejected.is_none())
            .map(|(_, f)| (f.term.clone(), paired_t(&fits[bi].held_out, &f.held_out)))
            .filter(|(_, t)| *t < DISTINCT_T)
            .collect();
        let chosen = fits[bi].clone();
        sel.steps.push(fits);
        if fitted.len() < MIN_RUNS_TO_NAME {
            sel.ambiguous = Some(AmbiguousFit {
                best: chosen,
                alternatives: rivals.iter().map(|r| r.0.clone()).collect(),
                paired_t: rivals.iter().map(|r| r.1).collect(),
            });
            sel.too_few_runs = true;
            break;
        }
        if !rivals.is_empty() {
            sel.ambiguous = Some(AmbiguousFit {
                best: chosen,
                alternatives: rivals.iter().map(|r| r.0.clone()).collect(),
                paired_t: rivals.iter().map(|r| r.1).collect(),
            });
            break;
        }
        base.push(chosen.effect());
        base_chi2 = prob.chi2(&fitted, &base);
        families.retain(|f| *f != chosen.family);
        sel.found.push(chosen);
    }
    sel
}

/// Least rotation (rad) or travel (m) of a base with no arm motion and no
/// thrust that is called moving (a drift of a few mrad/s over the stretch
/// is not).
pub const MOVES_ROTATION: f64 = 0.1;
/// See [`MOVES_ROTATION`].
pub const MOVES_TRAVEL: f64 = 0.1;

/// Why a run has nothing to audit, as a sentence, with a note when its
/// base moves anyway.
fn unaudited_sentence(prob: &AuditProblem, r: usize) -> Option<(&'static str, String)> {
    let (rec, model) = &prob.runs[r];
    let path = BasePath::from_recording(model, rec, !prob.experiment.thrusters.is_empty());
    let a = momentum::audit_run(model, &ExternalModel::default(), &path, momentum::Lines::Quiet)?;
    let momentum::AuditStatus::NothingToAudit { reason } = a.audit.status else {
        return None;
    };
    let (rot, trans) = base_excursion(&path);
    if rot > MOVES_ROTATION || trans > MOVES_TRAVEL {
        Some((
            "moves_without_thrust",
            format!(
                "the base moves with no thrust commanded: it turns through {rot:.2} rad and travels {trans:.2} m while free-floating, though {reason}; an external push, a tether or a bearing that is not floating"
            ),
        ))
    } else {
        Some(("nothing_to_audit", format!("nothing to audit: {reason}")))
    }
}

/// The base's rotation range (rad) and greatest travel (m) over the
/// free-floating span.
fn base_excursion(path: &BasePath) -> (f64, f64) {
    let (mut rot, mut trans) = (0.0f64, 0.0f64);
    if let Some(s) = momentum::find_span(path) {
        let th: Vec<f64> = path.pose[2][s.start..s.end]
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        if let (Some(a), Some(b)) = (th.iter().copied().reduce(f64::min), th.iter().copied().reduce(f64::max)) {
            rot = b - a;
        }
        let pts: Vec<(f64, f64)> = (s.start..s.end)
            .filter(|&i| path.pose[0][i].is_finite() && path.pose[1][i].is_finite())
            .map(|i| (path.pose[0][i], path.pose[1][i]))
            .collect();
        if let Some(p0) = pts.first() {
            trans = pts.iter().map(|p| (p.0 - p0.0).hypot(p.1 - p0.1)).fold(0.0, f64::max);
        }
    }
    (rot, trans)
}

fn outlier_sentence(prob: &AuditProblem, r: usize, factor: f64) -> String {
    let (rec, model) = &prob.runs[r];
    let path = BasePath::from_recording(model, rec, !prob.experiment.thrusters.is_empty());
    let (rot, trans) = base_excursion(&path);
    format!(
        "the base moves with no thrust commanded: it turns through {:.2} rad and travels {:.2} m while free-floating, which the joint path cannot cause (its misfit per line is {factor:.0}× the folder's median); an external push, a tether or a bearing that is not floating; left out of the fit",
        rot, trans
    )
}

/// Residuals before and after, per run: for a run the fit used, with the
/// effects refitted without it; for the others, with the effects as found.
pub fn residuals(prob: &AuditProblem, sel: &Selection, names: &[String], held_out: &[Vec<Effect>]) -> Vec<RunResidual> {
    (0..prob.runs.len())
        .into_par_iter()
        .filter_map(|r| {
            let before = prob.misfit(r, &[])?;
            let effects = match sel.fitted_runs.iter().position(|x| *x == r) {
                Some(i) => held_out[i].clone(),
                None => sel.best_supported().iter().map(|f| f.effect()).collect(),
            };
            let after = prob.misfit(r, &effects)?;
            let camera = prob.camera_misfit(r)?;
            Some(RunResidual {
                run: names[r].clone(),
                theta_rms_before: before.rms_theta(),
                theta_rms_after: after.rms_theta(),
                position_rms_before: before.rms_position(),
                position_rms_after: after.rms_position(),
                noise_theta: camera.noise_theta,
                noise_position: camera.noise_position,
            })
        })
        .collect()
}

/// The effects found, refitted without each fitted run in turn (each
/// effect's linearised jackknife from the step it was chosen in).
pub fn held_out_effects(sel: &Selection) -> Vec<Vec<Effect>> {
    (0..sel.fitted_runs.len())
        .map(|i| {
            sel.best_supported()
                .iter()
                .map(|f| f.family.effect(&f.loo[i]))
                .collect()
        })
        .collect()
}

/// Which recordings can only be audited: none records a current.
pub fn torque_free(runs: &[(Recording, Model)]) -> bool {
    !runs.is_empty() && runs.iter().all(|(r, _)| !r.current_recorded)
}

/// The external model and parameters of a set of effects (for reuse).
pub fn external_of(params: &Params, experiment: &Experiment, effects: &[Effect]) -> (Params, ExternalModel) {
    momentum::effect_model(params, experiment, effects)
}
