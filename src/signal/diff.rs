//! Five-point central differences (thesis §4.2, reference \[27\]).
//!
//! * [`Differencing::Thesis`]: f′ ≈ (−f₊₂ + 8f₊₁ − 8f₋₁ + f₋₂)/(12h) with h the
//!   mean step of the stencil, as the thesis did on its irregular time stamps.
//! * [`Differencing::Exact`]: weights computed from the actual time stamps
//!   (Fornberg's algorithm), exact for polynomials of degree ≤ 4 on any grid.
//!
//! On a uniform grid both are the same formula.

/// How to differentiate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Differencing {
    /// The thesis's formula with the stencil's mean step.
    Thesis,
    /// Exact finite-difference weights from the time stamps.
    Exact,
}

/// First-derivative weights of the 5-point stencil centred on each sample.
/// The first and last two samples have no stencil.
#[derive(Debug, Clone)]
pub struct Stencil {
    w: Vec<[f64; 5]>,
}

/// Fornberg (1988): weights for the first derivative at `z` from the nodes `x`.
fn fornberg_first(z: f64, x: &[f64; 5]) -> [f64; 5] {
    // c[j][k]: weight of node j for derivative k (k = 0, 1).
    let mut c = [[0.0f64; 2]; 5];
    let mut c1 = 1.0;
    let mut c4 = x[0] - z;
    c[0][0] = 1.0;
    for i in 1..5 {
        let mn = i.min(1);
        let mut c2 = 1.0;
        let c5 = c4;
        c4 = x[i] - z;
        for j in 0..i {
            let c3 = x[i] - x[j];
            c2 *= c3;
            if j == i - 1 {
                for k in (1..=mn).rev() {
                    c[i][k] = c1 * (k as f64 * c[i - 1][k - 1] - c5 * c[i - 1][k]) / c2;
                }
                c[i][0] = -c1 * c5 * c[i - 1][0] / c2;
            }
            for k in (1..=mn).rev() {
                c[j][k] = (c4 * c[j][k] - k as f64 * c[j][k - 1]) / c3;
            }
            c[j][0] = c4 * c[j][0] / c3;
        }
        c1 = c2;
    }
    [c[0][1], c[1][1], c[2][1], c[3][1], c[4][1]]
}

impl Stencil {
    /// Weights for time stamps `t` (strictly increasing).
    pub fn new(t: &[f64], method: Differencing) -> Stencil {
        let n = t.len();
        let mut w = vec![[f64::NAN; 5]; n];
        for i in 2..n.saturating_sub(2) {
            let x = [t[i - 2], t[i - 1], t[i], t[i + 1], t[i + 2]];
            w[i] = match method {
                Differencing::Thesis => {
                    let h = (x[4] - x[0]) / 4.0;
                    let k = 1.0 / (12.0 * h);
                    [k, -8.0 * k, 0.0, 8.0 * k, -k]
                }
                Differencing::Exact => fornberg_first(x[2], &x),
            };
        }
        Stencil { w }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// True for an empty series.
    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// The derivative of `f` at every sample; NaN where the stencil leaves
    /// the series or touches a NaN.
    pub fn apply(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; f.len()];
        self.apply_into(f, &mut out);
        out
    }

    /// As [`apply`](Self::apply), into a buffer.
    pub fn apply_into(&self, f: &[f64], out: &mut [f64]) {
        assert_eq!(f.len(), self.w.len(), "series and stencil lengths differ");
        let n = f.len();
        for o in out.iter_mut() {
            *o = f64::NAN;
        }
        for i in 2..n.saturating_sub(2) {
            let w = &self.w[i];
            // NaN propagates through the sum by itself.
            out[i] = w[0] * f[i - 2] + w[1] * f[i - 1] + w[2] * f[i] + w[3] * f[i + 1] + w[4] * f[i + 2];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn jittered(n: usize, seed: u64) -> Vec<f64> {
        let mut r = Rng::new(seed);
        let mut t = 0.0;
        (0..n)
            .map(|_| {
                let v = t;
                t += 0.0095 + 0.003 * r.uniform();
                v
            })
            .collect()
    }

    /// Exact weights differentiate every polynomial of degree ≤ 4 exactly on
    /// an irregular grid.
    #[test]
    fn exact_is_exact_on_quartics() {
        let t = jittered(60, 3);
        let s = Stencil::new(&t, Differencing::Exact);
        for deg in 0..=4 {
            let f: Vec<f64> = t.iter().map(|&x| (x - 0.2).powi(deg)).collect();
            let d = s.apply(&f);
            for i in 2..58 {
                let expect = if deg == 0 {
                    0.0
                } else {
                    deg as f64 * (t[i] - 0.2).powi(deg - 1)
                };
                assert!(
                    (d[i] - expect).abs() < 1e-8 * (1.0 + expect.abs()),
                    "deg {deg} i {i}: {} vs {expect}",
                    d[i]
                );
            }
        }
    }

    /// The thesis formula is exact for quartics on a uniform grid only.
    #[test]
    fn thesis_is_exact_on_uniform_grids() {
        let t: Vec<f64> = (0..40).map(|i| i as f64 * 0.01).collect();
        let s = Stencil::new(&t, Differencing::Thesis);
        let f: Vec<f64> = t.iter().map(|&x| x.powi(4) - 3.0 * x).collect();
        let d = s.apply(&f);
        for i in 2..38 {
            let e = 4.0 * t[i].powi(3) - 3.0;
            assert!((d[i] - e).abs() < 1e-9, "{i}");
        }
        // On a jittered grid it is not exact for a quadratic.
        let t = jittered(40, 5);
        let s = Stencil::new(&t, Differencing::Thesis);
        let f: Vec<f64> = t.iter().map(|&x| x * x).collect();
        let d = s.apply(&f);
        let worst = (2..38).map(|i| (d[i] - 2.0 * t[i]).abs()).fold(0.0, f64::max);
        assert!(worst > 1e-6, "{worst}");
    }

    #[test]
    fn nan_and_ends_give_nan() {
        let t: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let s = Stencil::new(&t, Differencing::Exact);
        let mut f: Vec<f64> = t.clone();
        f[10] = f64::NAN;
        let d = s.apply(&f);
        for i in 0..20 {
            let bad = !(2..=17).contains(&i) || (8..=12).contains(&i);
            assert_eq!(d[i].is_nan(), bad, "{i}");
        }
    }
}
