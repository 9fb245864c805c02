//! Moving-average filters (thesis §4.2: "a moving average filter using
//! MATLAB's built-in filter function").
//!
//! * [`FilterKind::Thesis`]: causal, y\[n\] = (1/w) Σ_{k<w} x\[n−k\], like MATLAB's
//!   `filter(ones(1,w)/w, 1, x)` with zero initial conditions. It lags by
//!   (w−1)/2 samples, which the thesis noted ("a slight lag").
//! * [`FilterKind::Centered`]: zero-lag, y\[n\] = (1/w) Σ_{|k|≤h} x\[n+k\], w = 2h+1.
//! * [`FilterKind::None`]: no filtering.

/// Which filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum FilterKind {
    /// Causal moving average, as the thesis's MATLAB `filter`.
    Thesis,
    /// Zero-lag centred moving average.
    Centered,
    /// No filter.
    None,
}

/// A filter and its window.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Filter {
    /// Kind.
    pub kind: FilterKind,
    /// Window length w in samples (odd for `Centered`).
    pub window: usize,
}

impl Filter {
    /// Apply to `x`; NaN where the window is incomplete (`Centered`) or
    /// touches a NaN. For `Thesis`, the series before its first finite value
    /// is treated as MATLAB treats the samples before the start: as zeros.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut y = Vec::new();
        self.apply_into(x, &mut y);
        y
    }

    /// [`apply`](Self::apply) into `y` (resized to `x`'s length), reusing its
    /// allocation: the same sums in the same order. Always inlined, so that a
    /// caller compiled for a wider instruction set (the sweep's batched
    /// path) vectorises it wider.
    #[inline(always)]
    pub fn apply_into(&self, x: &[f64], y: &mut Vec<f64>) {
        let n = x.len();
        let w = self.window.max(1);
        y.clear();
        match self.kind {
            FilterKind::None => y.extend_from_slice(x),
            FilterKind::Thesis => {
                y.resize(n, f64::NAN);
                let Some(first) = x.iter().position(|v| v.is_finite()) else {
                    return;
                };
                for i in first..n {
                    let lo = i.saturating_sub(w - 1).max(first);
                    let mut s = 0.0;
                    for v in &x[lo..=i] {
                        s += v;
                    }
                    y[i] = s / w as f64; // zeros before `first`, as MATLAB's zero initial state
                }
            }
            FilterKind::Centered => {
                let h = w / 2;
                y.resize(n, f64::NAN);
                if n < 2 * h + 1 {
                    return;
                }
                // Each output sums its window from the left, as
                // `0 + x[i−h] + … + x[i+h]`, eight outputs at a time with
                // their sums in registers, so that the loop vectorises.
                let width = (2 * h + 1) as f64;
                let out = &mut y[h..n - h];
                let full = out.len() - out.len() % 8;
                let (blocks, tail) = out.split_at_mut(full);
                for (b, chunk) in blocks.chunks_exact_mut(8).enumerate() {
                    let xs = &x[8 * b..8 * b + 8 + 2 * h];
                    let mut acc = [0.0; 8];
                    for k in 0..=2 * h {
                        let win: &[f64; 8] = xs[k..k + 8].try_into().expect("eight samples");
                        for l in 0..8 {
                            acc[l] += win[l];
                        }
                    }
                    for l in 0..8 {
                        chunk[l] = acc[l] / width;
                    }
                }
                for (j, o) in tail.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for v in &x[full + j..=full + j + 2 * h] {
                        s += v;
                    }
                    *o = s / width;
                }
            }
        }
    }

    /// Delay of the filter in samples (its group delay).
    pub fn lag(&self) -> f64 {
        match self.kind {
            FilterKind::Thesis => (self.window.max(1) - 1) as f64 / 2.0,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both filters preserve constants (away from the causal start-up).
    #[test]
    fn filters_preserve_constants() {
        let x = vec![2.5; 30];
        for kind in [FilterKind::Thesis, FilterKind::Centered] {
            let y = Filter { kind, window: 5 }.apply(&x);
            for i in 4..26 {
                assert!((y[i] - 2.5).abs() < 1e-15, "{kind:?} {i}");
            }
        }
    }

    /// The centred filter preserves straight lines; the causal one delays them by (w−1)/2 samples.
    #[test]
    fn centred_keeps_lines_causal_lags() {
        let x: Vec<f64> = (0..30).map(|i| 0.5 * i as f64).collect();
        let c = Filter {
            kind: FilterKind::Centered,
            window: 7,
        }
        .apply(&x);
        let t = Filter {
            kind: FilterKind::Thesis,
            window: 7,
        }
        .apply(&x);
        for i in 6..24 {
            assert!((c[i] - x[i]).abs() < 1e-12);
            assert!((t[i] - 0.5 * (i as f64 - 3.0)).abs() < 1e-12);
        }
    }

    /// MATLAB's zero initial conditions: the first outputs ramp up from zero.
    #[test]
    fn thesis_startup_matches_matlab() {
        let x = vec![1.0; 6];
        let y = Filter {
            kind: FilterKind::Thesis,
            window: 3,
        }
        .apply(&x);
        assert_eq!(&y[..4], &[1.0 / 3.0, 2.0 / 3.0, 1.0, 1.0]);
    }

    /// The centred filter sums each window from its left end, bit for bit
    /// as the direct loop `0 + x[i−h] + … + x[i+h]` does (the sweep's
    /// results and the analysis's must not depend on how it is vectorised).
    #[test]
    fn centred_sums_are_the_direct_loop_bit_for_bit() {
        let mut r = crate::rng::Rng::new(3);
        for (n, w) in [(433, 5), (40, 7), (5, 5), (4, 5), (100, 1), (61, 15)] {
            let mut x: Vec<f64> = (0..n).map(|_| r.range(-1e3, 1e3) * r.range(0.0, 1.0).powi(5)).collect();
            if n > 20 {
                x[n / 3] = f64::NAN;
            }
            let y = Filter {
                kind: FilterKind::Centered,
                window: w,
            }
            .apply(&x);
            let h = w / 2;
            for i in 0..n {
                let direct = if i < h || i + h >= n {
                    f64::NAN
                } else {
                    let mut s = 0.0;
                    for v in &x[i - h..=i + h] {
                        s += v;
                    }
                    s / w as f64
                };
                assert_eq!(y[i].to_bits(), direct.to_bits(), "n {n}, w {w}, i {i}");
            }
        }
    }

    #[test]
    fn nan_spreads_over_the_window_only() {
        let mut x = vec![1.0; 20];
        x[10] = f64::NAN;
        let y = Filter {
            kind: FilterKind::Centered,
            window: 5,
        }
        .apply(&x);
        for i in 0..20 {
            assert_eq!(y[i].is_nan(), !(2..=17).contains(&i) || (8..=12).contains(&i), "{i}");
        }
    }
}
