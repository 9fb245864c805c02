//! Dormand–Prince 5(4), the method of MATLAB's `ode45`: an embedded explicit
//! Runge–Kutta pair with error control on the 4th-order estimate, local
//! extrapolation (the 5th-order solution is propagated), FSAL, and the
//! 4th-order continuous extension of Hairer, Nørsett & Wanner (Solving
//! ODEs I, §II.6, code `dopri5`) for dense output.
//!
//! The state has at most [`MAX_STATE`] entries so that no step allocates.

/// Largest state dimension.
pub const MAX_STATE: usize = 2 * crate::model::MAX_DOF + 4;

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step (s); `f64::INFINITY` for none.
    pub h_max: f64,
    /// Give up after this many steps.
    pub max_steps: usize,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            rtol: 1e-8,
            atol: 1e-10,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub evals: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

/// Errors of an integration.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum IntegrationError {
    /// The step size fell below what floating point can resolve.
    #[error("step size underflow at t = {t} s (h = {h:e}): the equations are too stiff or singular here")]
    StepUnderflow {
        /// Time.
        t: f64,
        /// Step.
        h: f64,
    },
    /// Too many steps.
    #[error("more than {max} steps before t = {t} s")]
    TooManySteps {
        /// The limit.
        max: usize,
        /// Where it stopped.
        t: f64,
    },
    /// The right-hand side produced NaN or infinity.
    #[error("the state became non-finite at t = {t} s")]
    NonFinite {
        /// Time.
        t: f64,
    },
}

// Butcher tableau (Dormand & Prince 1980).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th minus 4th order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's dopri5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

type V = [f64; MAX_STATE];

/// An accepted step with its continuous extension.
#[derive(Debug, Clone)]
pub struct Step {
    n: usize,
    /// Start of the step.
    pub t0: f64,
    /// Step size.
    pub h: f64,
    r1: V,
    r2: V,
    r3: V,
    r4: V,
    r5: V,
}

impl Step {
    /// End of the step.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// The 4th-order interpolant at `t` ∈ [t0, t0 + h], written into `out`.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let s = (t - self.t0) / self.h;
        let s1 = 1.0 - s;
        for i in 0..self.n {
            out[i] = self.r1[i] + s * (self.r2[i] + s1 * (self.r3[i] + s * (self.r4[i] + s1 * self.r5[i])));
        }
    }
}

fn norm(n: usize, e: &V, y0: &V, y1: &V, tol: &Tolerances) -> f64 {
    let mut s = 0.0;
    for i in 0..n {
        let sc = tol.atol + tol.rtol * y0[i].abs().max(y1[i].abs());
        let r = e[i] / sc;
        s += r * r;
    }
    (s / n as f64).sqrt()
}

/// Integrate y' = f(t, y) from `t0` to `t_end` with `y0` (updated in place
/// to y(t_end)). `on_step` sees every accepted step, with its interpolant,
/// in order; use it for dense output at arbitrary times.
///
/// `f(t, y, dy)` writes dy; its slices have the state's length.
pub fn integrate<F, S>(
    f: F,
    t0: f64,
    y: &mut [f64],
    t_end: f64,
    tol: &Tolerances,
    on_step: S,
) -> Result<Stats, IntegrationError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    S: FnMut(&Step),
{
    integrate_from(f, t0, y, t_end, tol, None, on_step).map(|(s, _)| s)
}

/// The seven stages of a Dormand–Prince step, the trial solution and its
/// error estimate, on the stack.
struct Stages {
    k1: V,
    k2: V,
    k3: V,
    k4: V,
    k5: V,
    k6: V,
    k7: V,
    ytmp: V,
    y1: V,
    err: V,
}

impl Stages {
    fn new() -> Stages {
        Stages {
            k1: [0.0; MAX_STATE],
            k2: [0.0; MAX_STATE],
            k3: [0.0; MAX_STATE],
            k4: [0.0; MAX_STATE],
            k5: [0.0; MAX_STATE],
            k6: [0.0; MAX_STATE],
            k7: [0.0; MAX_STATE],
            ytmp: [0.0; MAX_STATE],
            y1: [0.0; MAX_STATE],
            err: [0.0; MAX_STATE],
        }
    }

    /// A trial step of size `h` from (t, y0) with k1 = f(t, y0): the stages,
    /// the 5th-order solution `y1`, k7 = f(t + h, y1) and the error.
    #[inline(always)]
    fn attempt<F>(&mut self, f: &mut F, n: usize, t: f64, h: f64, y0: &V)
    where
        F: FnMut(f64, &[f64], &mut [f64]),
    {
        let Stages {
            k1,
            k2,
            k3,
            k4,
            k5,
            k6,
            k7,
            ytmp,
            y1,
            err,
        } = self;
        macro_rules! stage {
            ($k:ident, $c:expr, $($a:expr, $kk:ident),+) => {{
                for i in 0..n {
                    ytmp[i] = y0[i] + h * (0.0 $(+ $a * $kk[i])+);
                }
                f(t + $c * h, &ytmp[..n], &mut $k[..n]);
            }};
        }
        stage!(k2, C2, A21, k1);
        stage!(k3, C3, A31, k1, A32, k2);
        stage!(k4, C4, A41, k1, A42, k2, A43, k3);
        stage!(k5, C5, A51, k1, A52, k2, A53, k3, A54, k4);
        stage!(k6, 1.0, A61, k1, A62, k2, A63, k3, A64, k4, A65, k5);
        for i in 0..n {
            y1[i] = y0[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        f(t + h, &y1[..n], &mut k7[..n]);
        for i in 0..n {
            err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
    }

    /// The continuous extension of the accepted step (t, h) from `y0`.
    #[inline(always)]
    fn interpolant(&self, n: usize, t: f64, h: f64, y0: &V) -> Step {
        let Stages {
            k1,
            k3,
            k4,
            k5,
            k6,
            k7,
            y1,
            ..
        } = self;
        let mut step = Step {
            n,
            t0: t,
            h,
            r1: [0.0; MAX_STATE],
            r2: [0.0; MAX_STATE],
            r3: [0.0; MAX_STATE],
            r4: [0.0; MAX_STATE],
            r5: [0.0; MAX_STATE],
        };
        for i in 0..n {
            let dy = y1[i] - y0[i];
            let bspl = h * k1[i] - dy;
            step.r1[i] = y0[i];
            step.r2[i] = dy;
            step.r3[i] = bspl;
            step.r4[i] = dy - h * k7[i] - bspl;
            step.r5[i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        step
    }
}

/// Hairer's initial step (hinit) from (t0, y0) with k1 = f(t0, y0) over
/// `span`; uses `ytmp` and `k2` as scratch and counts its evaluation.
#[allow(clippy::too_many_arguments)]
fn initial_step<F>(
    f: &mut F,
    n: usize,
    t0: f64,
    y0: &V,
    span: f64,
    tol: &Tolerances,
    st: &mut Stages,
    stats: &mut Stats,
) -> f64
where
    F: FnMut(f64, &[f64], &mut [f64]),
{
    let Stages { k1, k2, ytmp, .. } = st;
    let sc = |i: usize| tol.atol + tol.rtol * y0[i].abs();
    let d0 = (0..n).map(|i| (y0[i] / sc(i)).powi(2)).sum::<f64>().sqrt() / (n as f64).sqrt();
    let d1 = (0..n).map(|i| (k1[i] / sc(i)).powi(2)).sum::<f64>().sqrt() / (n as f64).sqrt();
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    let h0 = h0.min(span).min(tol.h_max);
    for i in 0..n {
        ytmp[i] = y0[i] + h0 * k1[i];
    }
    f(t0 + h0, &ytmp[..n], &mut k2[..n]);
    stats.evals += 1;
    let d2 = (0..n).map(|i| ((k2[i] - k1[i]) / sc(i)).powi(2)).sum::<f64>().sqrt() / (n as f64).sqrt() / h0;
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(0.2)
    };
    (100.0 * h0).min(h1).min(span).min(tol.h_max)
}

/// As [`integrate`], starting with step `h0` when given (for a sequence of
/// short segments, each continuing with the step the previous one ended
/// with); also returns the step size it would take next.
pub fn integrate_from<F, S>(
    mut f: F,
    t0: f64,
    y: &mut [f64],
    t_end: f64,
    tol: &Tolerances,
    h0: Option<f64>,
    mut on_step: S,
) -> Result<(Stats, f64), IntegrationError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    S: FnMut(&Step),
{
    let n = y.len();
    assert!(n <= MAX_STATE, "state of {n} entries exceeds {MAX_STATE}");
    let mut stats = Stats::default();
    if t_end <= t0 {
        return Ok((stats, h0.unwrap_or(0.0)));
    }
    let mut y0: V = [0.0; MAX_STATE];
    y0[..n].copy_from_slice(y);
    let mut st = Stages::new();

    f(t0, &y0[..n], &mut st.k1[..n]);
    stats.evals += 1;

    // Initial step (Hairer's hinit), unless the caller knows one.
    let span = t_end - t0;
    let mut h = if let Some(h0) = h0.filter(|h| *h > 0.0 && h.is_finite()) {
        h0.min(tol.h_max)
    } else {
        initial_step(&mut f, n, t0, &y0, span, tol, &mut st, &mut stats)
    };

    let mut t = t0;
    let mut reject = false;
    #[allow(unused_assignments)] // every path out of the loop accepts a step first
    let mut next_h = h;
    loop {
        if stats.accepted + stats.rejected >= tol.max_steps {
            return Err(IntegrationError::TooManySteps { max: tol.max_steps, t });
        }
        let last = t + h >= t_end - 1e-12 * span.max(1.0);
        if last {
            h = t_end - t;
        }
        if h.abs() <= 10.0 * f64::EPSILON * t.abs().max(1.0) {
            return Err(IntegrationError::StepUnderflow { t, h });
        }
        st.attempt(&mut f, n, t, h, &y0);
        stats.evals += 6;
        let e = norm(n, &st.err, &y0, &st.y1, tol);
        if !e.is_finite() {
            // A non-finite trial is treated as a failed step; shrink hard.
            if !(0..n).all(|i| y0[i].is_finite()) {
                return Err(IntegrationError::NonFinite { t });
            }
            stats.rejected += 1;
            h *= 0.1;
            reject = true;
            continue;
        }
        if e <= 1.0 {
            let mut fac = 0.9 * e.max(1e-10).powf(-0.2);
            fac = fac.clamp(0.2, 10.0);
            if reject {
                fac = fac.min(1.0);
            }
            next_h = (h * fac).min(tol.h_max);
            // Accept; build the continuous extension.
            on_step(&st.interpolant(n, t, h, &y0));
            stats.accepted += 1;
            t = if last { t_end } else { t + h };
            y0[..n].copy_from_slice(&st.y1[..n]);
            st.k1[..n].copy_from_slice(&st.k7[..n]); // FSAL
            if last {
                break;
            }
            reject = false;
            h = next_h;
        } else {
            stats.rejected += 1;
            reject = true;
            h *= (0.9 * e.powf(-0.2)).max(0.2);
        }
    }
    y.copy_from_slice(&y0[..n]);
    Ok((stats, next_h))
}

/// Integrate and sample the solution at the sorted times `at` (all within
/// [t0, t_end]) by dense output; `out(index, t, y)` receives each sample.
pub fn integrate_dense<F, O>(
    f: F,
    t0: f64,
    y: &mut [f64],
    t_end: f64,
    tol: &Tolerances,
    at: &[f64],
    mut out: O,
) -> Result<Stats, IntegrationError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(usize, f64, &[f64]),
{
    let n = y.len();
    let mut next = 0;
    let mut buf: V = [0.0; MAX_STATE];
    // Samples exactly at t0.
    while next < at.len() && at[next] <= t0 {
        out(next, at[next], y);
        next += 1;
    }
    let stats = integrate(f, t0, y, t_end, tol, |step| {
        while next < at.len() && at[next] <= step.t1() {
            step.interpolate(at[next], &mut buf[..n]);
            out(next, at[next], &buf[..n]);
            next += 1;
        }
    })?;
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator: the solution stays on the circle and matches cos/sin.
    #[test]
    fn harmonic_oscillator_is_accurate() {
        let tol = Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        };
        let mut y = [1.0, 0.0];
        let st = integrate(
            |_, y, d| {
                d[0] = y[1];
                d[1] = -y[0];
            },
            0.0,
            &mut y,
            10.0,
            &tol,
            |_| {},
        )
        .unwrap();
        assert!(
            (y[0] - 10f64.cos()).abs() < 1e-8 && (y[1] + 10f64.sin()).abs() < 1e-8,
            "{y:?}"
        );
        assert!(st.evals > 0 && st.accepted > 0);
    }

    #[test]
    fn dense_output_hits_requested_times() {
        let tol = Tolerances::default();
        let at: Vec<f64> = (0..=100).map(|i| i as f64 * 0.05).collect();
        let mut y = [1.0];
        let mut got = vec![f64::NAN; at.len()];
        integrate_dense(
            |_, y, d| d[0] = -y[0],
            0.0,
            &mut y,
            5.0,
            &tol,
            &at,
            |i, _, y| got[i] = y[0],
        )
        .unwrap();
        for (i, &t) in at.iter().enumerate() {
            assert!(
                (got[i] - (-t).exp()).abs() < 1e-8,
                "t={t}: {} vs {}",
                got[i],
                (-t).exp()
            );
        }
    }
}
