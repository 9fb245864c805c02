//! Robust summaries, one of each for every caller: medians (the upper
//! middle of an even count, or the mean of the two middles), the MAD's
//! normal-consistent σ, a nearest-rank quantile, the jackknife σ over
//! leave-one-out estimates, and the smallest step between readings (a quantised sensor's resolution).
//! Each caller keeps its own convention and threshold, stated where it
//! calls: these functions only do the arithmetic, the same way everywhere.

/// The MAD of a normal distribution times this is its σ (1/Φ⁻¹(3/4),
/// rounded as the callers have always used it).
pub const MAD_TO_SIGMA: f64 = 1.4826;

/// Φ⁻¹(3/4) as the difference-based noise estimators use it: the median of
/// |x| of a zero-mean normal is 0.6745 σ.
pub const NORMAL_Q3: f64 = 0.6745;

/// The upper median of `v` (the element of rank ⌊n/2⌋ in `f64::total_cmp`
/// order, so NaN sorts last), reordering `v`; NaN when `v` is empty.
pub fn upper_median_in_place(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The upper median of the finite values of `v` (of an even count, the
/// upper of the two middles); NaN when none is finite.
pub fn upper_median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    upper_median_in_place(&mut v)
}

/// The median of the finite values of `v` (of an even count, the mean of
/// the two middles); NaN when none is finite.
pub fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_unstable_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

/// [`MAD_TO_SIGMA`] × the median absolute deviation from the median (both
/// upper medians), reordering `v`; NaN when `v` is empty.
pub fn mad_sigma(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let med = upper_median_in_place(v);
    let mut d: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
    MAD_TO_SIGMA * upper_median_in_place(&mut d)
}

/// The jackknife σ from leave-one-out estimates θ₍ᵢ₎, i = 1..m:
/// √((m − 1)/m · Σ (θ₍ᵢ₎ − θ̄)²). The caller decides how few are too few.
pub fn jackknife_sigma(loo: &[f64]) -> f64 {
    let m = loo.len() as f64;
    let mean = loo.iter().sum::<f64>() / m;
    ((m - 1.0) / m * loo.iter().map(|x| (x - mean).powi(2)).sum::<f64>()).sqrt()
}

/// The `p` quantile of `v` by nearest rank (the element of rank
/// ⌈p n⌉, counted from 1 and clamped to 1..n, in `f64::total_cmp` order),
/// reordering `v`; NaN when `v` is empty.
pub fn nearest_rank_quantile_in_place(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The smallest step |xᵢ₊₁ − xᵢ| between consecutive readings that
/// `is_step(step, xᵢ₊₁)` accepts, and how many steps it accepted; `None`
/// when it accepted none (or only infinite ones). With `skip_gaps`,
/// readings that are not finite are left out (a step joins the finite
/// readings on either side of a gap); without, a step touching one is a
/// NaN or an infinity, which the caller's test sees.
pub fn smallest_step(v: &[f64], skip_gaps: bool, is_step: impl Fn(f64, f64) -> bool) -> (Option<f64>, usize) {
    let mut s = f64::INFINITY;
    let mut steps = 0;
    let mut prev: Option<f64> = None;
    for &x in v.iter().filter(|x| !skip_gaps || x.is_finite()) {
        if let Some(p) = prev {
            let d = (x - p).abs();
            if is_step(d, x) {
                steps += 1;
                if d < s {
                    s = d;
                }
            }
        }
        prev = Some(x);
    }
    (s.is_finite().then_some(s), steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_take_the_stated_middle() {
        // Odd: the middle; even: the upper middle, or the mean of both.
        assert_eq!(upper_median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(upper_median(vec![4.0, 1.0, 3.0, 2.0]), 3.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[5.0, f64::NAN, 1.0]), 3.0);
        assert_eq!(upper_median(vec![f64::NAN, 7.0]), 7.0);
        assert!(upper_median(vec![f64::NAN]).is_nan() && median(&[]).is_nan());
        assert!(upper_median_in_place(&mut []).is_nan());
        // The in-place median sees NaN as the largest value.
        assert_eq!(upper_median_in_place(&mut [f64::NAN, 1.0, 2.0]), 2.0);
    }

    #[test]
    fn nearest_rank_quantiles_of_a_known_sample() {
        // 1..=10: the 0.99 quantile is the 10th value, 0.5 the 5th, 0.05 the 1st.
        let mut v: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        assert_eq!(nearest_rank_quantile_in_place(&mut v, 0.99), 10.0);
        assert_eq!(nearest_rank_quantile_in_place(&mut v, 0.5), 5.0);
        assert_eq!(nearest_rank_quantile_in_place(&mut v, 0.05), 1.0);
        assert_eq!(nearest_rank_quantile_in_place(&mut v, 0.0), 1.0);
        assert!(nearest_rank_quantile_in_place(&mut [], 0.5).is_nan());
    }

    #[test]
    fn mad_sigma_of_a_known_sample() {
        // Median 3, deviations {2, 1, 0, 1, 97}: MAD 1.
        let mut v = [1.0, 2.0, 3.0, 4.0, 100.0];
        assert!((mad_sigma(&mut v) - MAD_TO_SIGMA).abs() < 1e-15);
        assert!(mad_sigma(&mut []).is_nan());
        // On a large normal sample it estimates σ (Box–Muller from the house generator).
        let mut r = crate::rng::Rng::new(7);
        let mut x: Vec<f64> = (0..20_000).map(|_| 2.5 * r.normal()).collect();
        let s = mad_sigma(&mut x);
        assert!((s - 2.5).abs() < 0.06, "{s}");
    }

    #[test]
    fn jackknife_of_the_mean_is_the_standard_error() {
        // For the mean, the leave-one-out estimates give exactly s/√n.
        let x = [1.0, 4.0, 2.0, 8.0, 5.0];
        let n = x.len() as f64;
        let total: f64 = x.iter().sum();
        let loo: Vec<f64> = x.iter().map(|xi| (total - xi) / (n - 1.0)).collect();
        let mean = total / n;
        let s2 = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert!((jackknife_sigma(&loo) - (s2 / n).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn smallest_step_is_the_resolution() {
        // A 0.25-count signal with a repeat and a gap.
        let v = [0.0, 0.25, 0.25, 1.0, f64::NAN, 1.5, 0.75];
        let (s, n) = smallest_step(&v, false, |d, _| d > 1e-9);
        assert_eq!((s, n), (Some(0.25), 3));
        let (s, n) = smallest_step(&v, true, |d, _| d > 1e-9);
        assert_eq!((s, n), (Some(0.25), 4));
        assert_eq!(smallest_step(&[1.0, 1.0], false, |d, _| d > 0.0), (None, 0));
    }
}
