//! Small least-squares fits with honest uncertainties: the residual scatter
//! sets the noise, and a residual that is correlated from line to line
//! counts for fewer independent samples than it has lines.

use nalgebra::{DMatrix, DVector};

/// A least-squares solution.
#[derive(Debug, Clone)]
pub struct LinFit {
    /// Estimates.
    pub beta: Vec<f64>,
    /// Covariance of the estimates, from the residual scatter and inflated
    /// for the residual's autocorrelation.
    pub cov: DMatrix<f64>,
    /// Residuals, in the order of the rows.
    pub residual: Vec<f64>,
    /// RMS of the residuals (with the degrees of freedom).
    pub rms: f64,
    /// Variance inflation for correlated residuals (≥ 1).
    pub inflation: f64,
}

impl LinFit {
    /// One-sigma uncertainty of parameter `i`.
    pub fn sigma(&self, i: usize) -> f64 {
        self.cov[(i, i)].max(0.0).sqrt()
    }
}

/// Variance inflation of a mean over a series whose residuals `r` (in time
/// order, `breaks` marking where a new independent segment starts) have
/// lag-1 autocorrelation ρ: (1 + ρ)/(1 − ρ), the AR(1) effective-sample-size
/// factor, never below 1.
pub fn ar1_inflation(r: &[f64], breaks: &[bool]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..r.len() {
        den += r[i] * r[i];
        if i > 0 && !breaks[i] {
            num += r[i] * r[i - 1];
        }
    }
    if den <= 0.0 {
        return 1.0;
    }
    let rho = (num / den).clamp(0.0, 0.95);
    ((1.0 + rho) / (1.0 - rho)).max(1.0)
}

/// Ordinary least squares of `y` on the columns `x` (one row per sample),
/// with `breaks[i]` true where row i does not follow row i − 1 in time (a
/// new run or segment). `None` when the columns are degenerate.
pub fn lstsq(x: &[Vec<f64>], y: &[f64], breaks: &[bool]) -> Option<LinFit> {
    let n = y.len();
    let k = x.first().map(|r| r.len()).unwrap_or(0);
    if n <= k || k == 0 {
        return None;
    }
    let a = DMatrix::from_fn(n, k, |i, j| x[i][j]);
    let b = DVector::from_column_slice(y);
    // Scale the columns for conditioning.
    let scale: Vec<f64> = (0..k)
        .map(|j| (0..n).map(|i| a[(i, j)] * a[(i, j)]).sum::<f64>().sqrt().max(1e-300))
        .collect();
    let an = DMatrix::from_fn(n, k, |i, j| a[(i, j)] / scale[j]);
    let ata = an.transpose() * &an;
    let chol = ata.clone().cholesky()?;
    let atb = an.transpose() * &b;
    let sol = chol.solve(&atb);
    // A near-singular system shows up as a huge condition number.
    let inv = chol.inverse();
    let diag_max = (0..k).map(|i| inv[(i, i)]).fold(0.0f64, f64::max);
    if !diag_max.is_finite() || diag_max > 1e12 {
        return None;
    }
    let beta: Vec<f64> = (0..k).map(|j| sol[j] / scale[j]).collect();
    let residual: Vec<f64> = (0..n)
        .map(|i| y[i] - (0..k).map(|j| x[i][j] * beta[j]).sum::<f64>())
        .collect();
    let rss: f64 = residual.iter().map(|r| r * r).sum();
    let s2 = rss / (n - k) as f64;
    let inflation = ar1_inflation(&residual, breaks);
    let cov = DMatrix::from_fn(k, k, |i, j| inv[(i, j)] / (scale[i] * scale[j]) * s2 * inflation);
    Some(LinFit {
        beta,
        cov,
        residual,
        rms: s2.sqrt(),
        inflation,
    })
}

/// The white-noise level of a series from its first differences, robustly:
/// the median absolute difference / (0.6745 √2). A slow deterministic trend
/// hardly changes consecutive differences, so this is the sensor's scatter
/// even while the signal moves slowly. NaN entries are skipped.
pub fn difference_noise(v: &[f64]) -> f64 {
    let mut d: Vec<f64> = v
        .windows(2)
        .filter(|w| w[0].is_finite() && w[1].is_finite())
        .map(|w| (w[1] - w[0]).abs())
        .collect();
    if d.is_empty() {
        return f64::NAN;
    }
    let med = super::robust::upper_median_in_place(&mut d);
    med / (super::robust::NORMAL_Q3 * std::f64::consts::SQRT_2)
}

/// The scatter of a series about a smooth local fit: the RMS residual of a
/// straight line through each window of `w` consecutive finite values
/// (windows centred on each sample), with the line's two degrees of freedom
/// accounted for. Robust to quantised readings (unlike a median of
/// differences, which is 0 when most steps are 0).
pub fn local_line_noise(v: &[f64], w: usize) -> f64 {
    let pts: Vec<(usize, f64)> = v.iter().copied().enumerate().filter(|(_, x)| x.is_finite()).collect();
    if pts.len() < w.max(3) {
        return f64::NAN;
    }
    let (mut ss, mut dof) = (0.0, 0usize);
    let mut k = 0;
    while k + w <= pts.len() {
        let seg = &pts[k..k + w];
        let n = w as f64;
        let mt = seg.iter().map(|p| p.0 as f64).sum::<f64>() / n;
        let mv = seg.iter().map(|p| p.1).sum::<f64>() / n;
        let stt: f64 = seg.iter().map(|p| (p.0 as f64 - mt).powi(2)).sum();
        let b = if stt > 0.0 {
            seg.iter().map(|p| (p.0 as f64 - mt) * (p.1 - mv)).sum::<f64>() / stt
        } else {
            0.0
        };
        ss += seg
            .iter()
            .map(|p| (p.1 - mv - b * (p.0 as f64 - mt)).powi(2))
            .sum::<f64>();
        dof += w - 2;
        k += w;
    }
    if dof == 0 { f64::NAN } else { (ss / dof as f64).sqrt() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_fitted_exactly_and_noise_sets_the_uncertainty() {
        let x: Vec<Vec<f64>> = (0..50).map(|i| vec![1.0, i as f64]).collect();
        let y: Vec<f64> = (0..50).map(|i| 2.0 + 0.5 * i as f64).collect();
        let f = lstsq(&x, &y, &[false; 50]).unwrap();
        assert!((f.beta[0] - 2.0).abs() < 1e-10 && (f.beta[1] - 0.5).abs() < 1e-12);
        assert!(f.rms < 1e-9);
        let mut r = crate::rng::Rng::new(3);
        let yn: Vec<f64> = y.iter().map(|v| v + 0.1 * r.normal()).collect();
        let f = lstsq(&x, &yn, &[false; 50]).unwrap();
        // σ of the slope for white noise: 0.1 / sqrt(Σ (i − ī)²) = 0.1 / 102.0 ≈ 0.00098.
        assert!((f.sigma(1) / 0.00098 - 1.0).abs() < 0.4, "{}", f.sigma(1));
    }

    #[test]
    fn degenerate_columns_are_refused() {
        let x: Vec<Vec<f64>> = (0..10).map(|_| vec![1.0, 1.0]).collect();
        assert!(lstsq(&x, &[1.0; 10], &[false; 10]).is_none());
    }

    #[test]
    fn correlated_residuals_inflate_the_variance() {
        let r: Vec<f64> = (0..100).map(|i| ((i / 10) as f64).sin()).collect();
        assert!(ar1_inflation(&r, &[false; 100]) > 5.0);
        let mut g = crate::rng::Rng::new(1);
        let w: Vec<f64> = (0..1000).map(|_| g.normal()).collect();
        assert!(ar1_inflation(&w, &[false; 1000]) < 1.2);
    }

    #[test]
    fn difference_noise_sees_white_noise_through_a_trend() {
        let mut g = crate::rng::Rng::new(5);
        let v: Vec<f64> = (0..2000).map(|i| 1e-3 * i as f64 + 0.01 * g.normal()).collect();
        assert!((difference_noise(&v) / 0.01 - 1.0).abs() < 0.1);
        assert!((local_line_noise(&v, 20) / 0.01 - 1.0).abs() < 0.1);
    }
}
