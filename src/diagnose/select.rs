//! Choosing effects by evidence: weighted least squares on the rows of
//! [`super::rows`], forward selection by the drop in χ² with an information
//! criterion, physical sign constraints, significance, and leave-one-run-out
//! cross-validation (fit on the other runs, score on the held-out one).

use super::candidates::Candidate;
use super::rows::{Group, RunRows};
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeMap;

/// Noise key: a row group, split into the rows before the maneuver and the
/// rows during and after it (encoder quantisation only shows in motion).
pub type NoiseKey = (Group, bool);

/// Per-run sufficient statistics for every column: G = Σ w x xᵀ, h = Σ w x y,
/// c = Σ w y², n = rows.
#[derive(Debug, Clone)]
pub struct Normal {
    /// Σ w x xᵀ.
    pub g: DMatrix<f64>,
    /// Σ w x y.
    pub h: DVector<f64>,
    /// Σ w y².
    pub c: f64,
    /// Rows.
    pub n: usize,
}

/// Thresholds of the selection.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Thresholds {
    /// Least drop in χ² for an effect to enter (beyond the BIC penalty).
    pub min_delta_chi2: f64,
    /// Least significance |β|/σ (Mahalanobis for two parameters).
    pub min_z: f64,
    /// Least relative improvement of the held-out χ².
    pub min_cv_gain: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            min_delta_chi2: 60.0,
            min_z: 6.0,
            min_cv_gain: 0.005,
        }
    }
}

/// A row's variance beyond its group's noise: the known part (a censored
/// current) and the parts known only within ±β·w (the Coulomb friction in
/// its low-speed band), uniform, with β from `hint`.
pub fn row_extra_variance(row: &super::rows::Row, hint: &[f64]) -> f64 {
    row.extra_var
        + row
            .unknown
            .iter()
            .map(|&(c, w)| {
                let b = hint.get(c).copied().unwrap_or(0.0);
                (b * w).powi(2) / 3.0
            })
            .sum::<f64>()
}

/// Noise levels per key: the RMS of the residuals, less each row's known
/// extra variance. (A median-based scale would ignore the heavy tails the
/// rows have where the drives switch, and make every small misfit look
/// significant.)
pub fn noise_levels(runs: &[RunRows], beta: &[f64]) -> BTreeMap<NoiseKey, f64> {
    let mut res: BTreeMap<NoiseKey, (f64, f64, usize)> = BTreeMap::new();
    for r in runs {
        for row in &r.rows {
            let e = row.y - row.x.iter().zip(beta).map(|(a, b)| a * b).sum::<f64>();
            let a = res.entry((row.group, row.t.1 < 0.0)).or_default();
            a.0 += e * e;
            a.1 += row_extra_variance(row, beta);
            a.2 += 1;
        }
    }
    res.into_iter()
        .map(|(k, (ss, extra, n))| {
            let v = ((ss - extra) / n as f64).max(0.1 * ss / n as f64);
            (k, v.sqrt().max(1e-300))
        })
        .collect()
}

/// Σ over noise keys of n_k ln σ_k², per row, with σ_k the RMS residual of
/// the rows of key k under `beta`: −2 ln L per row of a Gaussian model
/// whose levels are estimated, up to a constant.
pub fn log_variance_per_row(runs: &[RunRows], beta: &[f64]) -> f64 {
    let lv = noise_levels(runs, beta);
    let mut n_by: BTreeMap<NoiseKey, usize> = BTreeMap::new();
    for r in runs {
        for row in &r.rows {
            *n_by.entry((row.group, row.t.1 < 0.0)).or_default() += 1;
        }
    }
    let n: usize = n_by.values().sum();
    n_by.iter()
        .map(|(k, c)| *c as f64 * lv.get(k).copied().unwrap_or(1.0).powi(2).max(1e-300).ln())
        .sum::<f64>()
        / n.max(1) as f64
}

/// Sufficient statistics per run with the given noise levels; each row is
/// weighted by 1/(σ² + its extra variance), the extra variance of the
/// Coulomb band taken at the parameters `hint` (zeros: none).
pub fn normals(runs: &[RunRows], sigma: &BTreeMap<NoiseKey, f64>, ncol: usize, hint: &[f64]) -> Vec<Normal> {
    runs.iter()
        .map(|r| {
            let mut g = DMatrix::zeros(ncol, ncol);
            let mut h = DVector::zeros(ncol);
            let mut c = 0.0;
            for row in &r.rows {
                let s = sigma.get(&(row.group, row.t.1 < 0.0)).copied().unwrap_or(1.0);
                let w = 1.0 / (s * s + row_extra_variance(row, hint));
                let x = DVector::from_column_slice(&row.x);
                g += w * &x * x.transpose();
                h += w * row.y * &x;
                c += w * row.y * row.y;
            }
            Normal {
                g,
                h,
                c,
                n: r.rows.len(),
            }
        })
        .collect()
}

/// The column indices of a set of candidates.
pub fn columns(cands: &[Candidate], set: &[usize]) -> Vec<usize> {
    let mut offs = Vec::new();
    let mut o = 0;
    for c in cands {
        offs.push(o);
        o += c.columns();
    }
    let mut cols = Vec::new();
    for &i in set {
        for k in 0..cands[i].columns() {
            cols.push(offs[i] + k);
        }
    }
    cols
}

/// A weighted least-squares fit of some columns.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The columns.
    pub cols: Vec<usize>,
    /// Estimates.
    pub beta: Vec<f64>,
    /// Covariance (with unit weights = 1/σ²).
    pub cov: DMatrix<f64>,
    /// χ² after the fit.
    pub chi2: f64,
    /// χ² with no effect.
    pub chi2_null: f64,
    /// Rows.
    pub n: usize,
}

/// Fit `cols` on the runs `use_runs`.
pub fn fit(normals: &[Normal], cols: &[usize], use_runs: &[usize]) -> Option<Fit> {
    let k = cols.len();
    let mut a: DMatrix<f64> = DMatrix::zeros(k, k);
    let mut b: DVector<f64> = DVector::zeros(k);
    let mut c = 0.0;
    let mut n = 0;
    for &r in use_runs {
        let nr = &normals[r];
        for (i, &ci) in cols.iter().enumerate() {
            b[i] += nr.h[ci];
            for (j, &cj) in cols.iter().enumerate() {
                a[(i, j)] += nr.g[(ci, cj)];
            }
        }
        c += nr.c;
        n += nr.n;
    }
    if k == 0 {
        return Some(Fit {
            cols: vec![],
            beta: vec![],
            cov: DMatrix::zeros(0, 0),
            chi2: c,
            chi2_null: c,
            n,
        });
    }
    // Scale for conditioning.
    let d: Vec<f64> = (0..k).map(|i| a[(i, i)].sqrt().max(1e-300)).collect();
    let mut an = a.clone();
    for i in 0..k {
        for j in 0..k {
            an[(i, j)] /= d[i] * d[j];
        }
    }
    let chol = an.clone().cholesky()?;
    let bn = DVector::from_iterator(k, (0..k).map(|i| b[i] / d[i]));
    let xn = chol.solve(&bn);
    let beta: Vec<f64> = (0..k).map(|i| xn[i] / d[i]).collect();
    let inv = chol.inverse();
    let cov = DMatrix::from_fn(k, k, |i, j| inv[(i, j)] / (d[i] * d[j]));
    let chi2 = c - beta.iter().zip(b.iter()).map(|(x, y)| x * y).sum::<f64>();
    Some(Fit {
        cols: cols.to_vec(),
        beta,
        cov,
        chi2: chi2.max(0.0),
        chi2_null: c,
        n,
    })
}

/// χ² of held-out run `r` under estimates fitted without it.
pub fn cv_chi2(normals: &[Normal], cols: &[usize]) -> f64 {
    let all: Vec<usize> = (0..normals.len()).collect();
    let mut total = 0.0;
    for r in 0..normals.len() {
        let others: Vec<usize> = all.iter().copied().filter(|&x| x != r).collect();
        let nr = &normals[r];
        match fit(normals, cols, &others) {
            Some(f) => {
                let mut e = nr.c;
                for (i, &ci) in cols.iter().enumerate() {
                    e -= 2.0 * f.beta[i] * nr.h[ci];
                    for (j, &cj) in cols.iter().enumerate() {
                        e += f.beta[i] * f.beta[j] * nr.g[(ci, cj)];
                    }
                }
                total += e;
            }
            None => return f64::INFINITY,
        }
    }
    total
}

/// Significance of a candidate's parameters within a fit: |β|/σ for one
/// parameter, the Mahalanobis norm for several.
pub fn z_of(f: &Fit, positions: &[usize]) -> f64 {
    if positions.len() == 1 {
        let i = positions[0];
        return f.beta[i].abs() / f.cov[(i, i)].max(1e-300).sqrt();
    }
    let k = positions.len();
    let sub = DMatrix::from_fn(k, k, |a, b| f.cov[(positions[a], positions[b])]);
    let v = DVector::from_iterator(k, positions.iter().map(|&i| f.beta[i]));
    match sub.try_inverse() {
        Some(inv) => (v.transpose() * inv * v)[(0, 0)].max(0.0).sqrt(),
        None => 0.0,
    }
}

/// One step of the selection, for the report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Step {
    /// Candidate index.
    pub candidate: usize,
    /// Drop in χ².
    pub delta_chi2: f64,
    /// Significance.
    pub z: f64,
    /// Held-out χ² before and after.
    pub cv: (f64, f64),
    /// Accepted?
    pub accepted: bool,
    /// Why not, if not.
    pub reason: String,
}

/// Forward selection; returns the chosen candidates and the log of steps.
pub fn forward(cands: &[Candidate], normals: &[Normal], th: &Thresholds) -> (Vec<usize>, Vec<Step>) {
    let all: Vec<usize> = (0..normals.len()).collect();
    let n_rows: usize = normals.iter().map(|n| n.n).sum();
    let mut chosen: Vec<usize> = Vec::new();
    let mut log = Vec::new();
    loop {
        let base = fit(normals, &columns(cands, &chosen), &all).expect("empty fit");
        let mut best: Option<(usize, f64, f64)> = None;
        for i in 0..cands.len() {
            if chosen.contains(&i) {
                continue;
            }
            let mut set = chosen.clone();
            set.push(i);
            let cols = columns(cands, &set);
            let Some(f) = fit(normals, &cols, &all) else { continue };
            let pos: Vec<usize> = (cols.len() - cands[i].columns()..cols.len()).collect();
            let beta: Vec<f64> = pos.iter().map(|&p| f.beta[p]).collect();
            if !cands[i].admissible(&beta) {
                continue;
            }
            let delta = base.chi2 - f.chi2;
            let z = z_of(&f, &pos);
            if best.map(|b| delta > b.1).unwrap_or(true) {
                best = Some((i, delta, z));
            }
        }
        let Some((i, delta, z)) = best else { break };
        let penalty = cands[i].columns() as f64 * (n_rows as f64).ln();
        let mut set = chosen.clone();
        set.push(i);
        let cv0 = cv_chi2(normals, &columns(cands, &chosen));
        let cv1 = cv_chi2(normals, &columns(cands, &set));
        let mut reason = String::new();
        if delta < th.min_delta_chi2 + penalty {
            reason = format!("χ² drop {delta:.1} below {:.1}", th.min_delta_chi2 + penalty);
        } else if z < th.min_z {
            reason = format!("significance {z:.1}σ below {:.1}σ", th.min_z);
        } else if cv1 > cv0 * (1.0 - th.min_cv_gain) {
            reason = format!("held-out χ² {cv0:.1} → {cv1:.1}: no gain on unseen runs");
        }
        let accepted = reason.is_empty();
        log.push(Step {
            candidate: i,
            delta_chi2: delta,
            z,
            cv: (cv0, cv1),
            accepted,
            reason,
        });
        if !accepted {
            break;
        }
        chosen.push(i);
    }
    (chosen, log)
}
