//! Choosing effects by evidence: weighted least squares on the rows of
//! [`crate::diagnose::rows`], forward selection by the drop in χ² with an information
//! criterion, physical sign constraints, significance, and leave-one-run-out
//! cross-validation (fit on the other runs, score on the held-out one).

pub mod between_runs;
pub mod external;
pub mod forcing;
pub mod forward;
pub mod friction;
pub mod hypothesis;

use crate::diagnose::candidates::Candidate;
use crate::diagnose::rows::{Group, RunRows};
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

/// Relative change below which a refit with re-estimated noise levels is
/// taken as settled (a convergence tolerance: a thousandth of a parameter
/// is far inside every σ the diagnosis reports).
pub const SETTLE_RTOL: f64 = 1e-3;

// The selection's defaults, tuned on the recovery matrix's tuning seeds
// (tests/suite/recovery_matrix.rs; BENCHMARKS.md, "Recovery matrix": 290 of
// 300 folders right there, 0 false positives), and scored on its untouched
// seeds, which were never looked at while tuning.

/// Default [`Thresholds::min_delta_chi2`].
pub const MIN_DELTA_CHI2: f64 = 60.0;
/// Default [`Thresholds::min_z`].
pub const MIN_Z: f64 = 6.0;
/// Default [`Thresholds::min_cv_gain`] (half a percent of the held-out χ²).
pub const MIN_CV_GAIN: f64 = 0.005;
/// A noise key's level is read from its rows clear of an unknown part when
/// it has at least this many (fewer, and they all count; a design bound).
pub const MIN_CLEAR_ROWS: usize = 10;
/// A noise level never falls below this fraction of its rows' raw RMS when
/// their known extra variance is taken off (a guard against a level of
/// zero, not a measured value).
pub const NOISE_FLOOR_FRACTION: f64 = 0.1;

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            min_delta_chi2: MIN_DELTA_CHI2,
            min_z: MIN_Z,
            min_cv_gain: MIN_CV_GAIN,
        }
    }
}

/// A row's variance beyond its group's noise: a censored current's (its
/// torque is known only within an interval), and, in the fit, the unknown
/// part's as a uniform unknown within ±[`row_unknown_bound`] at `hint`.
/// (The fit weighs such rows down rather than profiling their unknown out:
/// a profiled bound costs nothing, so it rewards any co-scaling of masses,
/// inertias and torque constants that makes f look larger; the adequacy
/// checks profile it out, [`row_residual`].)
pub fn row_extra_variance(row: &crate::diagnose::rows::Row, hint: &[f64]) -> f64 {
    let b = row_unknown_bound(row, hint);
    row.extra_var + b * b / 3.0
}

/// The bound of a row's unknown part: Coulomb friction inside its
/// low-speed band lies anywhere within ±f·w (w the band's share of the
/// row's test function), with f from `hint`. Zero where nothing is unknown.
pub fn row_unknown_bound(row: &crate::diagnose::rows::Row, hint: &[f64]) -> f64 {
    row.unknown
        .iter()
        .map(|&(c, w)| hint.get(c).copied().unwrap_or(0.0).abs() * w)
        .sum()
}

/// The part of a row's residual under `hint` that its unknown part takes
/// up: the residual clamped to ±[`row_unknown_bound`]. Friction inside its
/// band is a bounded nuisance, profiled out: a settling joint whose
/// friction holds against the drive at full f is within the model, and
/// only what exceeds the bound is a misfit (the dead zone of a
/// box-constrained unknown, not a variance: a creeping joint's friction
/// sits at the edge of its band in every row, which no variance of a
/// uniform unknown describes).
pub fn row_unknown_shift(row: &crate::diagnose::rows::Row, hint: &[f64]) -> f64 {
    let b = row_unknown_bound(row, hint);
    if b <= 0.0 {
        return 0.0;
    }
    let r = row.y - row.x.iter().zip(hint).map(|(a, b)| a * b).sum::<f64>();
    r.clamp(-b, b)
}

/// A row's residual under `beta`, with its unknown part profiled out.
pub fn row_residual(row: &crate::diagnose::rows::Row, beta: &[f64]) -> f64 {
    row.y - row.x.iter().zip(beta).map(|(a, b)| a * b).sum::<f64>() - row_unknown_shift(row, beta)
}

/// Noise levels per key: the RMS of the residuals, less each row's known
/// extra variance. (A median-based scale would ignore the heavy tails the
/// rows have where the drives switch, and make every small misfit look
/// significant.) Rows with an unknown part are left out where the key has
/// enough others: their profiled residual is zero inside the bound and
/// would read the noise low. Where it has not (a joint at rest before the
/// maneuver is inside its band on every row), they count unprofiled, with
/// the variance of a uniform unknown within the bound taken off.
pub fn noise_levels(runs: &[RunRows], beta: &[f64]) -> BTreeMap<NoiseKey, f64> {
    // Per key: (Σe², Σ extra variance, rows) of the clear rows and of those with an unknown part.
    type Sums = [(f64, f64, usize); 2];
    let mut res: BTreeMap<NoiseKey, Sums> = BTreeMap::new();
    // The rows come in runs of one key: the key's sums are found once per
    // run of rows (each sum accumulates in the rows' order, as one lookup
    // per row would).
    let mut cur: Option<(NoiseKey, Sums)> = None;
    for r in runs {
        for row in &r.rows {
            let k = (row.group, row.t.1 < 0.0);
            if cur.as_ref().is_none_or(|c| c.0 != k) {
                if let Some((ck, acc)) = cur.take() {
                    res.insert(ck, acc);
                }
                cur = Some((k, res.get(&k).copied().unwrap_or_default()));
            }
            let a = &mut cur.as_mut().expect("set above").1;
            let b = row_unknown_bound(row, beta);
            if b > 0.0 {
                let e = row.y - row.x.iter().zip(beta).map(|(a, b)| a * b).sum::<f64>();
                a[1].0 += e * e;
                a[1].1 += row_extra_variance(row, beta);
                a[1].2 += 1;
            } else {
                let e = row_residual(row, beta);
                a[0].0 += e * e;
                a[0].1 += row_extra_variance(row, beta);
                a[0].2 += 1;
            }
        }
    }
    if let Some((ck, acc)) = cur {
        res.insert(ck, acc);
    }
    res.into_iter()
        .map(|(k, [clear, bounded])| {
            let (ss, extra, n) = if clear.2 >= MIN_CLEAR_ROWS {
                clear
            } else {
                (clear.0 + bounded.0, clear.1 + bounded.1, clear.2 + bounded.2)
            };
            let v = ((ss - extra) / n.max(1) as f64).max(NOISE_FLOOR_FRACTION * ss / n.max(1) as f64);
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
/// weighted by 1/(σ² + its extra variance), the unknown part's taken at the
/// parameters `hint` (zeros: none).
pub fn normals(runs: &[RunRows], sigma: &BTreeMap<NoiseKey, f64>, ncol: usize, hint: &[f64]) -> Vec<Normal> {
    runs.iter()
        .map(|r| {
            let mut g = DMatrix::zeros(ncol, ncol);
            let mut h = DVector::zeros(ncol);
            let mut c = 0.0;
            // The rank-one updates in place, each element as w·xᵢ·xⱼ in the
            // same order as g += (w x) xᵀ (no allocation per row). The
            // noise level is looked up once per run of rows of one key.
            let mut key = None;
            let mut s = 1.0;
            let mut nz: Vec<usize> = Vec::with_capacity(ncol);
            for row in &r.rows {
                let k = (row.group, row.t.1 < 0.0);
                if key != Some(k) {
                    s = sigma.get(&k).copied().unwrap_or(1.0);
                    key = Some(k);
                }
                let w = 1.0 / (s * s + row_extra_variance(row, hint));
                let y = row.y;
                let x = &row.x[..ncol];
                // A zero column adds exactly nothing: only the row's
                // non-zero columns are visited (the signatures are sparse:
                // most candidates act on one joint or one coordinate).
                nz.clear();
                nz.extend((0..ncol).filter(|&i| x[i] != 0.0));
                let gs = g.as_mut_slice();
                for &j in &nz {
                    let xj = x[j];
                    let col = &mut gs[j * ncol..(j + 1) * ncol];
                    for &i in &nz {
                        col[i] += (w * x[i]) * xj;
                    }
                }
                let wy = w * y;
                for &i in &nz {
                    h[i] += wy * x[i];
                }
                c += wy * y;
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
    let (offs, _) = crate::diagnose::candidates::column_offsets(cands);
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
    forward_with(cands, normals, th, &[])
}

/// Forward selection with the columns `forced` (beyond the candidates')
/// in every fit: the candidates are chosen beside them.
pub fn forward_with(
    cands: &[Candidate],
    normals: &[Normal],
    th: &Thresholds,
    forced: &[usize],
) -> (Vec<usize>, Vec<Step>) {
    let all: Vec<usize> = (0..normals.len()).collect();
    let with = |c: Vec<usize>| -> Vec<usize> { c.into_iter().chain(forced.iter().copied()).collect() };
    let n_rows: usize = normals.iter().map(|n| n.n).sum();
    let mut chosen: Vec<usize> = Vec::new();
    let mut log = Vec::new();
    // The chosen set was fitted on these normals when it grew; only the
    // forced columns alone (the first round) can be singular here.
    while let Some(base) = fit(normals, &with(columns(cands, &chosen)), &all) {
        let mut best: Option<(usize, f64, f64)> = None;
        for i in 0..cands.len() {
            if chosen.contains(&i) {
                continue;
            }
            let mut set = chosen.clone();
            set.push(i);
            let cols = columns(cands, &set);
            let end = cols.len();
            let Some(f) = fit(normals, &with(cols), &all) else {
                continue;
            };
            let pos: Vec<usize> = (end - cands[i].columns()..end).collect();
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
        let cv0 = cv_chi2(normals, &with(columns(cands, &chosen)));
        let cv1 = cv_chi2(normals, &with(columns(cands, &set)));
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

/// The jackknife-over-runs σ of a fit's parameters at `cols`: the fit
/// repeated with each run left out ([`crate::stats::robust::jackknife_sigma`]);
/// zeros when fewer than [`MIN_JACKKNIFE_FITS`] of those fits exist.
pub fn jackknife(normals: &[Normal], cols: &[usize]) -> Vec<f64> {
    let n = normals.len();
    let loo: Vec<Vec<f64>> = (0..n)
        .filter_map(|r| {
            let others: Vec<usize> = (0..n).filter(|&x| x != r).collect();
            fit(normals, cols, &others).map(|f| f.beta)
        })
        .collect();
    if loo.len() < MIN_JACKKNIFE_FITS {
        return vec![0.0; cols.len()];
    }
    (0..cols.len())
        .map(|i| crate::stats::robust::jackknife_sigma(&loo.iter().map(|b| b[i]).collect::<Vec<_>>()))
        .collect()
}

/// Fewest leave-one-run-out fits a jackknife σ is taken from (with two, the
/// σ rests on one difference).
pub const MIN_JACKKNIFE_FITS: usize = 3;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::rows::{Group, Row};

    fn row(y: f64, x: Vec<f64>, unknown: Vec<(usize, f64)>, t1: f64) -> Row {
        Row {
            group: Group::Momentum(1),
            t: (t1 - 0.2, t1),
            y,
            x,
            scale: 0.0,
            imputed: false,
            extra_var: 0.0,
            unknown,
        }
    }

    /// The normals of rows y = 2 x₀ − 3 x₁ + e (weights 1) of one run.
    fn normals_of(rows: &[(f64, f64, f64)]) -> Normal {
        let mut g = DMatrix::zeros(2, 2);
        let mut h = DVector::zeros(2);
        let mut c = 0.0;
        for &(x0, x1, e) in rows {
            let x = [x0, x1];
            let y = 2.0 * x0 - 3.0 * x1 + e;
            for i in 0..2 {
                h[i] += x[i] * y;
                for j in 0..2 {
                    g[(i, j)] += x[i] * x[j];
                }
            }
            c += y * y;
        }
        Normal { g, h, c, n: rows.len() }
    }

    /// Least squares on a constructed regression: exact data give the
    /// coefficients and χ² = 0; one known perturbation gives the textbook
    /// solution; a column set that cannot be told apart is no fit (None).
    #[test]
    fn a_constructed_regression_is_fitted_exactly() {
        let exact = normals_of(&[(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 1.0, 0.0)]);
        let f = fit(std::slice::from_ref(&exact), &[0, 1], &[0]).unwrap();
        assert!(
            (f.beta[0] - 2.0).abs() < 1e-12 && (f.beta[1] + 3.0).abs() < 1e-12,
            "{:?}",
            f.beta
        );
        assert!(f.chi2.abs() < 1e-10 && (f.chi2_null - 14.0).abs() < 1e-12);
        // y = 1 at x = (1, 0), (2, 0), (3, 0) on column 0 alone: β = Σxy/Σx² = 6/14.
        let one = normals_of(&[(1.0, 0.0, -1.0), (2.0, 0.0, -3.0), (3.0, 0.0, -5.0)]);
        let f = fit(std::slice::from_ref(&one), &[0], &[0]).unwrap();
        assert!((f.beta[0] - 6.0 / 14.0).abs() < 1e-12);
        assert!((f.cov[(0, 0)] - 1.0 / 14.0).abs() < 1e-12);
        // Two identical columns: singular, so no fit rather than a guess.
        let same = normals_of(&[(1.0, 1.0, 0.0)]);
        assert!(fit(std::slice::from_ref(&same), &[0, 1], &[0]).is_none());
    }

    /// The jackknife over runs of a constructed set: run k's rows give the
    /// slope 2 + d_k exactly, so the leave-one-out slopes are known and
    /// their jackknife σ is the one computed from them by hand.
    #[test]
    fn the_jackknife_over_runs_has_the_known_spread() {
        let d = [0.1, -0.2, 0.05, 0.3];
        let normals: Vec<Normal> = d
            .iter()
            .map(|dk| normals_of(&[(1.0, 0.0, *dk), (2.0, 0.0, 2.0 * dk)]))
            .collect();
        // Each run has Σx² = 5, so a fit on the others averages their slopes.
        let loo: Vec<f64> = (0..4)
            .map(|k| {
                2.0 + d
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, v)| v)
                    .sum::<f64>()
                    / 3.0
            })
            .collect();
        let m = 4.0;
        let mean = loo.iter().sum::<f64>() / m;
        let by_hand = ((m - 1.0) / m * loo.iter().map(|x| (x - mean).powi(2)).sum::<f64>()).sqrt();
        let jack = jackknife(&normals, &[0]);
        assert!((jack[0] - by_hand).abs() < 1e-12, "{} vs {by_hand}", jack[0]);
        // Fewer than three leave-one-out fits: no jackknife.
        assert_eq!(jackknife(&normals[..2], &[0]), vec![0.0]);
    }

    /// Friction inside its band is anywhere within ±f·w: a residual within
    /// that bound is no misfit (a joint that creeps with its friction at
    /// full f cannot fail the momentum check), and only what exceeds the
    /// bound is left.
    #[test]
    fn friction_inside_its_band_is_a_bounded_unknown() {
        let hint = [0.5, 0.0];
        // w = 0.2 of the row's test function inside the band: bound 0.1.
        let inside = row(0.08, vec![0.0, 1.0], vec![(0, 0.2)], 1.0);
        assert!((row_unknown_bound(&inside, &hint) - 0.1).abs() < 1e-15);
        assert_eq!(row_residual(&inside, &hint), 0.0);
        let beyond = row(-0.13, vec![0.0, 1.0], vec![(0, 0.2)], 1.0);
        assert!((row_residual(&beyond, &hint) + 0.03).abs() < 1e-12);
        // With no friction fitted (f = 0) nothing is unknown.
        assert!((row_residual(&inside, &[0.0, 0.0]) - 0.08).abs() < 1e-15);
        // The fit weighs it as a uniform unknown: variance bound²/3.
        assert!((row_extra_variance(&inside, &hint) - 0.01 / 3.0).abs() < 1e-15);
    }

    /// The noise level of a key comes from its rows clear of the band when
    /// there are enough: a bounded row's residual (profiled to zero inside
    /// the bound, or the friction itself unprofiled) says nothing of the
    /// sensor noise.
    #[test]
    fn the_noise_level_is_read_from_the_rows_clear_of_the_band() {
        let hint = [0.5, 0.0];
        let mut rows = Vec::new();
        for k in 0..20 {
            let e = if k % 2 == 0 { 0.01 } else { -0.01 };
            rows.push(row(e, vec![0.0, 0.0], vec![], 1.0));
        }
        // Creeping rows: friction at the edge of the bound, 0.1, every time.
        for _ in 0..20 {
            rows.push(row(0.1, vec![0.0, 0.0], vec![(0, 0.2)], 1.0));
        }
        let runs = vec![RunRows {
            run: "run01".into(),
            rows,
        }];
        let sigma = noise_levels(&runs, &hint);
        let s = sigma[&(Group::Momentum(1), false)];
        assert!((s - 0.01).abs() < 1e-12, "noise level {s}, expected 0.01");
    }
}
