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
        let n = x.len();
        let w = self.window.max(1);
        match self.kind {
            FilterKind::None => x.to_vec(),
            FilterKind::Thesis => {
                let mut y = vec![f64::NAN; n];
                let Some(first) = x.iter().position(|v| v.is_finite()) else {
                    return y;
                };
                for i in first..n {
                    let lo = i.saturating_sub(w - 1).max(first);
                    let mut s = 0.0;
                    for v in &x[lo..=i] {
                        s += v;
                    }
                    y[i] = s / w as f64; // zeros before `first`, as MATLAB's zero initial state
                }
                y
            }
            FilterKind::Centered => {
                let h = w / 2;
                let mut y = vec![f64::NAN; n];
                if n < 2 * h + 1 {
                    return y;
                }
                for i in h..n - h {
                    let mut s = 0.0;
                    for v in &x[i - h..=i + h] {
                        s += v;
                    }
                    y[i] = s / (2 * h + 1) as f64;
                }
                y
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
