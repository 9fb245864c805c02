//! Parameters that differ between runs (issue 21): does one value of a
//! named effect fit every run, or do the runs need their own?
//!
//! The effect's columns are split by run (each run its own copy, every
//! other column shared), so each run gets its own estimate b_r with its
//! variance v_r from the same rows and noise levels as the pooled fit. The
//! runs' estimates are compared with Cochran's Q = Σ_r (b_r − b̄)² / (v_r + f²)
//! per parameter, b̄ their weighted mean and f the effect's model-form
//! floor (a form error may differ from run to run by as much as it shifts
//! the pooled estimate), summed over the effect's parameters. Under one
//! value for all runs Q follows χ² with k (R − 1) degrees of freedom; the
//! parameter is said to vary only when Q exceeds that law's
//! 1 − [`VARY_ALPHA`] quantile *and* the between-run spread τ (the
//! DerSimonian–Laird moment estimate, τ² = (Q − (R − 1)) / (S₁ − S₂/S₁))
//! is at least [`MIN_RELATIVE_SPREAD`] of the effect's size: a spread the
//! runs' own σ explains is never claimed. Where it varies, the σ of the
//! mean is the random-effects one, 1/√Σ 1/(v_r + f² + τ²), which includes
//! the spread.

use crate::diagnose::select::{self, Fit, Normal};
use serde::Serialize;
use std::collections::BTreeMap;

/// The tail probability of the χ² test over runs (one value for all runs
/// rejected at this level): 10⁻³, so that a folder with a dozen named
/// effects claims a spread that is not there about once in a hundred.
pub const VARY_ALPHA: f64 = 1e-3;

/// The smallest between-run spread reported, as a fraction of the
/// effect's size (the norm of its mean parameters): a spread of a few per
/// cent is within what the rows' form shifts between maneuvers.
pub const MIN_RELATIVE_SPREAD: f64 = 0.05;

/// One effect's test of one value against a value per run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Variation {
    /// Cochran's Q, summed over the effect's parameters.
    pub q: f64,
    /// Its degrees of freedom, k (R − 1).
    pub dof: usize,
    /// The χ² quantile Q is compared with (1 − [`VARY_ALPHA`]).
    pub threshold: f64,
    /// The runs need values of their own.
    pub varies: bool,
    /// The mean of each parameter over runs (random-effects weights).
    pub mean: Vec<f64>,
    /// The 1σ between runs of each parameter (0 where it does not vary).
    pub spread: Vec<f64>,
    /// The σ of each parameter's mean, the spread included.
    pub sigma_mean: Vec<f64>,
    /// Each run's estimate of each parameter (runs × parameters).
    pub per_run: Vec<Vec<f64>>,
    /// Each run's estimate's own σ (from the fit, the floor included).
    pub per_run_sigma: Vec<Vec<f64>>,
}

/// The fit with the columns `split` given a copy per run (run r's copy of
/// `split[j]` is column `ncol + r·k + j`), the columns `shared` common to
/// all runs. Returns the fit on the expanded columns (`shared` first,
/// then the copies run by run) and the expanded normals.
pub fn split_fit(normals: &[Normal], shared: &[usize], split: &[usize]) -> Option<(Fit, Vec<Normal>)> {
    let runs = normals.len();
    let ncol = normals.first()?.h.len();
    let k = split.len();
    let n2 = ncol + k * runs;
    let expanded: Vec<Normal> = normals
        .iter()
        .enumerate()
        .map(|(r, nr)| {
            // Column c of the expanded system is an original column, or run
            // r's copy of a split one (zero in the other runs' rows).
            let src = |c: usize| -> Option<usize> {
                if c < ncol {
                    Some(c)
                } else if (c - ncol) / k == r {
                    Some(split[(c - ncol) % k])
                } else {
                    None
                }
            };
            let g = nalgebra::DMatrix::from_fn(n2, n2, |i, j| match (src(i), src(j)) {
                (Some(a), Some(b)) => nr.g[(a, b)],
                _ => 0.0,
            });
            let h = nalgebra::DVector::from_fn(n2, |i, _| src(i).map_or(0.0, |a| nr.h[a]));
            Normal { g, h, c: nr.c, n: nr.n }
        })
        .collect();
    let mut cols: Vec<usize> = shared.iter().copied().filter(|c| !split.contains(c)).collect();
    cols.extend(ncol..n2);
    let all: Vec<usize> = (0..runs).collect();
    let f = select::fit(&expanded, &cols, &all)?;
    Some((f, expanded))
}

/// The χ² quantile of `dof` degrees of freedom (at least one) with upper
/// tail `alpha`: [`crate::stats::dist::chi2_quantile`] (Wilson–Hilferty;
/// 1.2 % above the exact quantile at 5 degrees of freedom and 10⁻³).
pub fn chi2_quantile(dof: usize, alpha: f64) -> f64 {
    crate::stats::dist::chi2_quantile(1.0 - alpha, dof.max(1) as f64)
}

/// Cochran's Q, the weighted mean and the DerSimonian–Laird τ of one
/// parameter's per-run estimates `b` with variances `v`.
pub fn heterogeneity(b: &[f64], v: &[f64]) -> (f64, f64, f64) {
    let w: Vec<f64> = v.iter().map(|x| 1.0 / x.max(1e-300)).collect();
    let s1: f64 = w.iter().sum();
    let s2: f64 = w.iter().map(|x| x * x).sum();
    let mean = b.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>() / s1;
    let q: f64 = b.iter().zip(&w).map(|(x, w)| w * (x - mean).powi(2)).sum();
    let denom = s1 - s2 / s1;
    let tau2 = if denom > 0.0 {
        ((q - (b.len() as f64 - 1.0)) / denom).max(0.0)
    } else {
        0.0
    };
    (q, mean, tau2.sqrt())
}

/// The test of one value against a value per run for the effect whose
/// columns are `split` (its parameters, in order), every column of `cols`
/// fitted beside it and shared; `floor` the effect's model-form floor per
/// parameter. `None` when the split fit cannot be solved (a run that does
/// not see the effect).
pub fn test(normals: &[Normal], cols: &[usize], split: &[usize], floor: &[f64]) -> Option<Variation> {
    let runs = normals.len();
    let k = split.len();
    if runs < 3 || k == 0 {
        return None;
    }
    let (f, _) = split_fit(normals, cols, split)?;
    let base = f.beta.len() - k * runs;
    let mut per_run = vec![vec![0.0; k]; runs];
    let mut per_run_sigma = vec![vec![0.0; k]; runs];
    for r in 0..runs {
        for j in 0..k {
            let i = base + r * k + j;
            per_run[r][j] = f.beta[i];
            let fl = floor.get(j).copied().unwrap_or(0.0);
            per_run_sigma[r][j] = (f.cov[(i, i)].max(0.0) + fl * fl).sqrt();
        }
    }
    let mut q_total = 0.0;
    let (mut mean, mut spread, mut sigma_mean) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
    for j in 0..k {
        let b: Vec<f64> = per_run.iter().map(|p| p[j]).collect();
        let v: Vec<f64> = per_run_sigma.iter().map(|p| p[j] * p[j]).collect();
        let (q, _, tau) = heterogeneity(&b, &v);
        q_total += q;
        // The random-effects mean and its σ, the spread included.
        let w: Vec<f64> = v.iter().map(|x| 1.0 / (x + tau * tau).max(1e-300)).collect();
        let sw: f64 = w.iter().sum();
        mean[j] = b.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>() / sw;
        spread[j] = tau;
        sigma_mean[j] = 1.0 / sw.sqrt();
    }
    let dof = k * (runs - 1);
    let threshold = chi2_quantile(dof, VARY_ALPHA);
    let size = mean.iter().map(|x| x * x).sum::<f64>().sqrt();
    let material = spread.iter().any(|&t| t >= MIN_RELATIVE_SPREAD * size);
    let varies = q_total > threshold && material;
    if !varies {
        spread.iter_mut().for_each(|t| *t = 0.0);
    }
    Some(Variation {
        q: q_total,
        dof,
        threshold,
        varies,
        mean,
        spread,
        sigma_mean,
        per_run,
        per_run_sigma,
    })
}

/// Each run's parameters: `beta` (every column, the pooled fit) with the
/// columns `split` of the effects that vary replaced by each run's own
/// estimates from one split fit of all of them together (the shared
/// columns refitted beside them). `None` when that fit cannot be solved.
pub fn per_run_betas(normals: &[Normal], cols: &[usize], split: &[usize], beta: &[f64]) -> Option<Vec<Vec<f64>>> {
    let runs = normals.len();
    let k = split.len();
    let (f, _) = split_fit(normals, cols, split)?;
    let shared: Vec<usize> = cols.iter().copied().filter(|c| !split.contains(c)).collect();
    let mut out = vec![beta.to_vec(); runs];
    for (r, b) in out.iter_mut().enumerate() {
        for (i, &c) in shared.iter().enumerate() {
            b[c] = f.beta[i];
        }
        for (j, &c) in split.iter().enumerate() {
            b[c] = f.beta[shared.len() + r * k + j];
        }
    }
    Some(out)
}

/// Every run shows the effect on its own (a test in the columns' values):
/// one of its parameters at ≥ `min_z` of its own σ in every run, with the
/// sign of its mean.
pub fn every_run_shows(v: &Variation, min_z: f64) -> bool {
    let k = v.mean.len();
    (0..k).any(|j| {
        let s = v.mean[j].signum();
        v.per_run
            .iter()
            .zip(&v.per_run_sigma)
            .all(|(b, sd)| b[j] * s >= min_z * sd[j])
    })
}

/// A named effect as the test over runs sees it: its columns, its
/// model-form floor on them, and the map from its columns' values to its
/// parameters (affine: a nominal value plus the column, or a change of
/// unit).
pub struct Columns<'a> {
    /// The effect's columns, one per parameter.
    pub split: Vec<usize>,
    /// The model-form floor of each column.
    pub floor: Vec<f64>,
    /// Its parameters from its columns' values.
    pub params: &'a dyn Fn(&[f64]) -> Vec<f64>,
}

/// The test over runs of each named effect (its columns split by run,
/// every other column of `cols` shared), in the effects' parameters; then,
/// when any varies, each run's column values with every varying effect
/// split together ([`per_run_betas`]), for the adequacy checks.
pub fn judge(
    normals: &[Normal],
    cols: &[usize],
    beta: &[f64],
    effects: &[Columns],
) -> (Vec<Option<Variation>>, Option<Vec<Vec<f64>>>) {
    let tests: Vec<Option<Variation>> = effects
        .iter()
        .map(|e| {
            let v = test(normals, cols, &e.split, &e.floor)?;
            in_parameters(v, e.params)
        })
        .collect();
    let split: Vec<usize> = effects
        .iter()
        .zip(&tests)
        .filter(|(_, t)| t.as_ref().is_some_and(|t| t.varies))
        .flat_map(|(e, _)| e.split.iter().copied())
        .collect();
    let betas = if split.is_empty() {
        None
    } else {
        per_run_betas(normals, cols, &split, beta)
    };
    (tests, betas)
}

/// A test in columns' values carried to the parameters (the map is affine,
/// each parameter from its own column).
fn in_parameters(mut v: Variation, params: &dyn Fn(&[f64]) -> Vec<f64>) -> Option<Variation> {
    let k = v.mean.len();
    let p0 = params(&vec![0.0; k]);
    if p0.len() != k {
        return None;
    }
    let scale: Vec<f64> = (0..k)
        .map(|j| {
            let mut e = vec![0.0; k];
            e[j] = 1.0;
            params(&e)[j] - p0[j]
        })
        .collect();
    v.mean = params(&v.mean);
    for r in 0..v.per_run.len() {
        v.per_run[r] = params(&v.per_run[r]);
        for j in 0..k {
            v.per_run_sigma[r][j] *= scale[j].abs();
        }
    }
    for j in 0..k {
        v.spread[j] *= scale[j].abs();
        v.sigma_mean[j] *= scale[j].abs();
    }
    Some(v)
}

/// The per-run values by run name and parameter name, for the JSON
/// (`per_run`, conventions.md) and the spread by parameter name (only the
/// parameters that vary).
pub fn by_name(
    v: &Variation,
    runs: &[String],
    names: &[String],
) -> (BTreeMap<String, f64>, BTreeMap<String, BTreeMap<String, f64>>) {
    let spread = names
        .iter()
        .zip(&v.spread)
        .filter(|(_, t)| **t > 0.0)
        .map(|(n, t)| (n.clone(), *t))
        .collect();
    let per_run = runs
        .iter()
        .zip(&v.per_run)
        .map(|(r, p)| (r.clone(), names.iter().cloned().zip(p.iter().copied()).collect()))
        .collect();
    (spread, per_run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// Normals of rows y = a·x1 + b_r·x2 + noise-free, one run each.
    fn normals(b: &[f64], a: f64) -> Vec<Normal> {
        b.iter()
            .enumerate()
            .map(|(r, &br)| {
                let mut g = DMatrix::zeros(2, 2);
                let mut h = DVector::zeros(2);
                let mut c = 0.0;
                for i in 0..40 {
                    let x = [((i + r) as f64 * 0.37).sin(), ((i * 3 + r) as f64 * 0.21).cos()];
                    let y = a * x[0] + br * x[1];
                    for p in 0..2 {
                        h[p] += x[p] * y;
                        for q in 0..2 {
                            g[(p, q)] += x[p] * x[q];
                        }
                    }
                    c += y * y;
                }
                Normal { g, h, c, n: 40 }
            })
            .collect()
    }

    /// Least squares: a column split by run recovers each run's own
    /// coefficient exactly (noise-free rows), the shared one in common.
    #[test]
    fn the_split_fit_recovers_each_runs_value() {
        let b = [0.5, 0.7, 0.3, 0.55];
        let n = normals(&b, 2.0);
        let per = per_run_betas(&n, &[0, 1], &[1], &[0.0, 0.0]).expect("fit");
        for (r, p) in per.iter().enumerate() {
            assert!((p[0] - 2.0).abs() < 1e-9, "{p:?}");
            assert!((p[1] - b[r]).abs() < 1e-9, "run {r}: {p:?}");
        }
    }

    /// Cochran's Q and the moment estimate of τ: known answers.
    #[test]
    fn heterogeneity_has_its_known_answer() {
        // Equal variances 1: Q = Σ (b − mean)², τ² = (Q − (R−1)) / (R − 1).
        let (q, m, tau) = heterogeneity(&[1.0, 3.0, 5.0, 7.0], &[1.0; 4]);
        assert!((m - 4.0).abs() < 1e-12);
        assert!((q - 20.0).abs() < 1e-12);
        assert!((tau - ((20.0 - 3.0) / 3.0f64).sqrt()).abs() < 1e-12);
        // Estimates within their own σ: no spread.
        let (_, _, tau) = heterogeneity(&[1.0, 1.1, 0.9], &[1.0; 3]);
        assert_eq!(tau, 0.0);
    }

    /// The χ² quantile against tabulated values (χ²₅ 0.999 = 20.515,
    /// χ²₁₀ 0.999 = 29.588, χ²₂₀ 0.95 = 31.410), within 1.5 %.
    #[test]
    fn chi2_quantiles_match_the_tables() {
        for (dof, alpha, exact) in [(5, 1e-3, 20.515), (10, 1e-3, 29.588), (20, 0.05, 31.410)] {
            let q = chi2_quantile(dof, alpha);
            assert!(
                (q - exact).abs() < 0.015 * exact,
                "χ²_{dof}({alpha}) = {q}, table {exact}"
            );
        }
    }

    /// A spread of 40 % with per-run σ of 1 % is found, its τ near the
    /// values' own standard deviation; the same values with σ of 50 % are
    /// explained by their σ and no spread is claimed.
    #[test]
    fn a_spread_is_claimed_only_beyond_the_runs_own_sigma() {
        let b = [0.3, 0.42, 0.18, 0.36, 0.24, 0.3];
        let sd = {
            let m = b.iter().sum::<f64>() / 6.0;
            (b.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 5.0).sqrt()
        };
        // Per-run variances given through the normals: scale each run's
        // rows so that its estimate's σ is 0.003.
        let sharp = with_sigma(&b, 0.003);
        let v = test(&sharp, &[0], &[0], &[0.0]).expect("test");
        assert!(v.varies, "{v:?}");
        assert!((v.spread[0] - sd).abs() < 0.05 * sd, "τ {} vs sd {sd}", v.spread[0]);
        assert!((v.mean[0] - 0.3).abs() < 1e-3);
        assert!(v.sigma_mean[0] >= sd / 6f64.sqrt() * 0.95, "{v:?}");
        let vague = with_sigma(&b, 0.15);
        let v = test(&vague, &[0], &[0], &[0.0]).expect("test");
        assert!(!v.varies && v.spread[0] == 0.0, "{v:?}");
        // A model-form floor as large as the scatter explains it too.
        let v = test(&sharp, &[0], &[0], &[0.2]).expect("test");
        assert!(!v.varies, "{v:?}");
    }

    /// One-column normals whose run r estimates b[r] with σ `s`.
    fn with_sigma(b: &[f64], s: f64) -> Vec<Normal> {
        b.iter()
            .map(|&br| {
                let w = 1.0 / (s * s);
                Normal {
                    g: DMatrix::from_element(1, 1, w),
                    h: DVector::from_element(1, w * br),
                    c: w * br * br,
                    n: 1,
                }
            })
            .collect()
    }
}
