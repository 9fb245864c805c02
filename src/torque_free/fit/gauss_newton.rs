//! One candidate fitted to every run's quiet lines by Gauss-Newton with the
//! runs' nuisance state projected out, and its linearised jackknife.

use super::*;
use crate::effects::Effect;
use crate::params::prior::Prior;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;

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
    /// With a prior in the vehicle file: how the runs and the prior combine
    /// (then `value`, `sigma` and `z` are the combination's).
    pub prior: Option<Vec<PriorCombination>>,
}

/// One parameter: what the runs say, what the vehicle file says, and both.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PriorCombination {
    /// The runs' estimate (honest σ).
    pub data: f64,
    /// Its σ.
    pub data_sigma: f64,
    /// The file's value.
    pub prior: f64,
    /// Its stated σ.
    pub prior_sigma: f64,
    /// The inverse-variance combination.
    pub combined: f64,
    /// Its σ.
    pub combined_sigma: f64,
    /// |data − prior| in units of their combined σ.
    pub tension: f64,
    /// Where the prior comes from: the vehicle file, the thruster phase's
    /// attitude, or both (inverse-variance).
    pub source: &'static str,
}

impl PriorCombination {
    /// Combine the runs' `data ± data_sigma` with a prior.
    pub fn of(data: f64, data_sigma: f64, p: crate::params::prior::Prior) -> PriorCombination {
        let (wd, wp) = (1.0 / (data_sigma * data_sigma), 1.0 / (p.sigma * p.sigma));
        let combined = if data_sigma > 0.0 && data_sigma.is_finite() {
            (wd * data + wp * p.value) / (wd + wp)
        } else {
            p.value
        };
        PriorCombination {
            data,
            data_sigma,
            prior: p.value,
            prior_sigma: p.sigma,
            combined,
            combined_sigma: if data_sigma > 0.0 && data_sigma.is_finite() {
                (wd + wp).sqrt().recip()
            } else {
                p.sigma
            },
            tension: (data - p.value).abs() / data_sigma.hypot(p.sigma),
            source: "the vehicle file",
        }
    }
}

/// The priors the vehicle file states for a family's parameters.
pub fn priors_of(family: Family, p: &crate::params::Params) -> Option<Vec<crate::params::prior::Prior>> {
    match family {
        Family::Inertia { link } => p.inertia_prior(link).map(|x| vec![x]),
        Family::Mass { link } => p.mass_prior(link).map(|x| vec![x]),
        Family::JointPosition { joint } => p.joint_position_prior(joint).map(|x| x.to_vec()),
        _ => None,
    }
}

/// What the vehicle file's prior on the base's inertia and another phase's
/// measurement of it say together (inverse-variance), and the source's name.
pub fn with_measured(file: Option<Prior>, measured: Option<(f64, f64)>) -> Option<(Prior, &'static str)> {
    match (file, measured) {
        (f, None) => f.map(|p| (p, "the vehicle file")),
        (None, Some((v, s))) => Some((Prior { value: v, sigma: s }, "the thruster phase's attitude")),
        (Some(p), Some((v, s))) => {
            let c = PriorCombination::of(v, s, p);
            Some((
                Prior {
                    value: c.combined,
                    sigma: c.combined_sigma,
                },
                "the vehicle file and the thruster phase's attitude",
            ))
        }
    }
}

impl CandidateFit {
    /// The effect at the fitted parameters.
    pub fn effect(&self) -> Effect {
        self.family.effect(&self.value)
    }
}

/// One run's normal equations: JᵀJ and Jᵀe.
pub(super) type Normal = (DMatrix<f64>, DVector<f64>);

/// Gauss-Newton fit of one family (with `base` effects already in the
/// model) to the runs `runs`; returns the parameters and each run's normal
/// equations (JᵀJ, Jᵀe) at them.
pub(super) fn gauss_newton(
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

pub(super) fn sum_normals(n: &[Normal], k: usize) -> (DMatrix<f64>, DVector<f64>) {
    let mut a = DMatrix::zeros(k, k);
    let mut b = DVector::zeros(k);
    for (ai, bi) in n {
        a += ai;
        b += bi;
    }
    (a, b)
}

pub(super) fn solve(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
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
    let (priors, source) = match family {
        Family::Inertia { link: 0 } => match with_measured(prob.params.inertia_prior(0), prob.measured_base_inertia) {
            Some((p, src)) => (Some(vec![p]), src),
            None => (None, "the vehicle file"),
        },
        _ => (priors_of(family, prob.params), "the vehicle file"),
    };
    let prior = priors.filter(|p| p.len() == k).map(|p| {
        (0..k)
            .map(|c| PriorCombination {
                source,
                ..PriorCombination::of(value[c], sigma[c], p[c])
            })
            .collect::<Vec<_>>()
    });
    let (value, sigma, z) = match &prior {
        Some(pc) => {
            let v: Vec<f64> = pc.iter().map(|c| c.combined).collect();
            let s: Vec<f64> = pc.iter().map(|c| c.combined_sigma).collect();
            let zc = v
                .iter()
                .zip(&nominal)
                .zip(&s)
                .map(|((v, n), s)| ((v - n) / s).powi(2))
                .sum::<f64>()
                .sqrt();
            (v, s, zc)
        }
        None => (value, sigma, z),
    };
    CandidateFit {
        family,
        term: family.term(),
        value,
        nominal,
        sigma_jackknife,
        floor,
        sigma,
        z,
        prior,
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
