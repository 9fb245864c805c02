//! Output-error fits by Levenberg–Marquardt: the parameters of a torque law
//! are chosen so that the *integrated* joint angles match the recorded ones
//! (thesis §4.6 derived its PD law by hand; this does it by least squares).
//!
//! Parameters are fitted in log space, which keeps gains and limits
//! positive. The Jacobian is by forward differences of whole integrations.
//! Uncertainties are s²(JᵀJ)⁻¹, inflated by (1+ρ)/(1−ρ) for the lag-1
//! autocorrelation ρ of the residuals: output errors are strongly
//! correlated in time, and the naive formula would be several times too
//! optimistic.

use super::{PdLaw, Prepared, TorqueLaw, integrate_run};
use crate::model::Model;
use crate::ode::Tolerances;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A fitted parameter.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Fitted {
    /// Name, e.g. `kp1`.
    pub name: String,
    /// Value.
    pub value: f64,
    /// One standard deviation.
    pub sigma: f64,
    /// Unit.
    pub unit: String,
}

/// The result of a fit.
#[derive(Debug, Clone, Serialize)]
pub struct FitResult {
    /// The fitted parameters.
    pub params: Vec<Fitted>,
    /// RMS of the joint-angle residuals (rad).
    pub rms: f64,
    /// Bayesian information criterion n ln(RSS/n) + k ln n.
    pub bic: f64,
    /// Residuals used.
    pub n: usize,
    /// Lag-1 autocorrelation of the residuals.
    pub autocorrelation: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Integrations done.
    pub integrations: usize,
    /// Correlation matrix of the parameters (row-major, k×k).
    pub correlation: Vec<Vec<f64>>,
}

/// Joint-angle residuals of the integrated run against the recording.
pub fn residuals(model: &Model, p: &Prepared, law: &TorqueLaw, tol: &Tolerances) -> Option<Vec<f64>> {
    let traj = integrate_run(model, p, law, tol).ok()?;
    let mut r = Vec::with_capacity(traj.q.len() * traj.q[0].len());
    for (k, qk) in traj.q.iter().enumerate() {
        for (m, v) in qk.iter().enumerate() {
            let rec = p.q[k][traj.first + m];
            if rec.is_finite() {
                r.push(v - rec);
            }
        }
    }
    if r.iter().all(|x| x.is_finite()) { Some(r) } else { None }
}

/// Levenberg–Marquardt over `u` with forward-difference Jacobians (step
/// 1e-4 in `u`, so `u` should be scaled to order one) and steps clamped to
/// ±2 per coordinate. Returns (u, residuals, Jacobian, iterations, calls).
pub(crate) fn levenberg_marquardt(
    u0: Vec<f64>,
    eval: &dyn Fn(&[f64]) -> Option<Vec<f64>>,
) -> (Vec<f64>, Vec<f64>, DMatrix<f64>, usize, usize) {
    levenberg_marquardt_until(u0, eval, 40, 1e-10)
}

/// [`levenberg_marquardt`] with at most `max_iterations`, stopping when a
/// step lowers the cost by less than `rel` of it.
pub(crate) fn levenberg_marquardt_until(
    u0: Vec<f64>,
    eval: &dyn Fn(&[f64]) -> Option<Vec<f64>>,
    max_iterations: usize,
    rel_tol: f64,
) -> (Vec<f64>, Vec<f64>, DMatrix<f64>, usize, usize) {
    let k = u0.len();
    let mut calls = 0;
    let mut u = u0;
    let mut r = eval(&u).unwrap_or_default();
    calls += 1;
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let mut c = if r.is_empty() { f64::INFINITY } else { cost(&r) };
    let mut lambda = 1e-2;
    let mut jac = DMatrix::zeros(r.len().max(1), k);
    let mut iters = 0;
    for _ in 0..max_iterations {
        iters += 1;
        if !c.is_finite() {
            break;
        }
        // Forward-difference Jacobian.
        let h = 1e-4;
        jac = DMatrix::zeros(r.len(), k);
        let mut ok = true;
        for j in 0..k {
            let mut up = u.clone();
            up[j] += h;
            calls += 1;
            match eval(&up) {
                Some(rp) if rp.len() == r.len() => {
                    for i in 0..r.len() {
                        jac[(i, j)] = (rp[i] - r[i]) / h;
                    }
                }
                _ => ok = false,
            }
        }
        if !ok {
            break;
        }
        let a = jac.transpose() * &jac;
        let g = jac.transpose() * DVector::from_column_slice(&r);
        let mut improved = false;
        while lambda < 1e10 {
            let mut m = a.clone();
            for j in 0..k {
                m[(j, j)] += lambda * a[(j, j)].max(1e-12);
            }
            let Some(delta) = m.clone().cholesky().map(|ch| ch.solve(&(-&g))) else {
                lambda *= 10.0;
                continue;
            };
            let un: Vec<f64> = u
                .iter()
                .zip(delta.iter())
                .map(|(a, d)| a + d.clamp(-2.0, 2.0))
                .collect();
            calls += 1;
            if let Some(rn) = eval(&un).filter(|rn| rn.len() == r.len()) {
                let cn = cost(&rn);
                if cn < c {
                    let rel = (c - cn) / c.max(1e-300);
                    u = un;
                    r = rn;
                    c = cn;
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = true;
                    if rel < rel_tol || delta.norm() < 1e-9 {
                        return (u, r, jac, iters, calls);
                    }
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    (u, r, jac, iters, calls)
}

/// `res` of positive parameters as a function of their logarithms.
fn in_log_space<'a>(res: &'a dyn Fn(&[f64]) -> Option<Vec<f64>>) -> impl Fn(&[f64]) -> Option<Vec<f64>> + 'a {
    move |u: &[f64]| res(&u.iter().map(|x| x.exp()).collect::<Vec<_>>())
}

/// Lag-1 autocorrelation of residuals, clamped to ±0.99.
pub(crate) fn lag1_autocorrelation(r: &[f64]) -> f64 {
    let rss: f64 = r.iter().map(|x| x * x).sum();
    if r.len() > 2 {
        let num: f64 = r.windows(2).map(|w| w[0] * w[1]).sum();
        (num / rss.max(1e-300)).clamp(-0.99, 0.99)
    } else {
        0.0
    }
}

/// The parameter covariance of a least-squares fit, s²(JᵀJ)⁻¹ inflated by
/// (1+ρ)/(1−ρ) for the lag-1 autocorrelation ρ of the residuals `r`, its
/// correlation matrix, and ρ.
pub(crate) fn covariance(r: &[f64], jac: &DMatrix<f64>) -> (DMatrix<f64>, Vec<Vec<f64>>, f64) {
    let (n, k) = (r.len(), jac.ncols());
    let rss: f64 = r.iter().map(|x| x * x).sum();
    let rho = lag1_autocorrelation(r);
    let inflate = ((1.0 + rho) / (1.0 - rho)).max(1.0);
    let s2 = rss / (n.saturating_sub(k)).max(1) as f64;
    let cov = (jac.transpose() * jac)
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(k, k, f64::NAN))
        * (s2 * inflate);
    let correlation = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt())
                .collect()
        })
        .collect();
    (cov, correlation, rho)
}

fn summarize(
    names: &[(String, String)],
    u: &[f64],
    r: &[f64],
    jac: &DMatrix<f64>,
    iterations: usize,
    integrations: usize,
) -> FitResult {
    let n = r.len();
    let k = u.len();
    let rss: f64 = r.iter().map(|x| x * x).sum();
    let (cov, correlation, rho) = covariance(r, jac);
    let params = (0..k)
        .map(|j| {
            let v = u[j].exp();
            Fitted {
                name: names[j].0.clone(),
                value: v,
                sigma: v * cov[(j, j)].max(0.0).sqrt(),
                unit: names[j].1.clone(),
            }
        })
        .collect();
    FitResult {
        params,
        rms: (rss / n.max(1) as f64).sqrt(),
        bic: n as f64 * (rss / n.max(1) as f64).max(1e-300).ln() + k as f64 * (n as f64).ln(),
        n,
        autocorrelation: rho,
        iterations,
        integrations,
        correlation,
    }
}

/// Fit PD gains per free joint, with a torque limit per joint when
/// `with_limit`, to the recorded joint angles. The law includes the motor's
/// voltage limit when the parameter file gives the stall current and the
/// no-load speed. Returns the law and the fit.
pub fn fit_pd(model: &Model, p: &Prepared, tol: &Tolerances, with_limit: bool) -> (PdLaw, FitResult) {
    let n = p.q.len();
    // The drive's voltage limit is a property of the vehicle (parameter file),
    // not of the controller: when the parameters give it, the fitted law has it.
    let motor: Vec<Option<(f64, f64)>> = model
        .drives()
        .iter()
        .map(|d| match (d.stall_current, d.no_load_speed) {
            (Some(i), Some(w)) => Some((i * d.torque_constant, w)),
            _ => None,
        })
        .collect();
    let peak: Vec<f64> = p
        .torque
        .iter()
        .map(|t| t.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(0.5))
        .collect();
    let build = |x: &[f64]| -> PdLaw {
        let per = if with_limit { 3 } else { 2 };
        PdLaw {
            kp: (0..n).map(|j| x[per * j]).collect(),
            kd: (0..n).map(|j| x[per * j + 1]).collect(),
            q_ss: p.q_ss.clone(),
            rate_of: (0..n).collect(),
            limit: (0..n)
                .map(|j| if with_limit { x[per * j + 2] } else { f64::INFINITY })
                .collect(),
            motor: motor.clone(),
        }
    };
    let mut u0 = Vec::new();
    let mut names = Vec::new();
    for j in 0..n {
        u0.push(20f64.ln());
        u0.push(1.5f64.ln());
        names.push((format!("kp{}", model.free_joints()[j]), "N m/rad".to_string()));
        names.push((format!("kd{}", model.free_joints()[j]), "N m s/rad".to_string()));
        if with_limit {
            u0.push(peak[j].ln());
            names.push((format!("tau_max{}", model.free_joints()[j]), "N m".to_string()));
        }
    }
    let res = |x: &[f64]| residuals(model, p, &TorqueLaw::Pd(build(x)), tol);
    let (u, r, jac, it, calls) = levenberg_marquardt(u0, &in_log_space(&res));
    let x: Vec<f64> = u.iter().map(|v| v.exp()).collect();
    (build(&x), summarize(&names, &u, &r, &jac, it, calls))
}

/// Fit PD gains with and without torque limits and keep the one the BIC
/// prefers: a limit is included only when the data shows saturation.
pub fn fit_pd_auto(model: &Model, p: &Prepared, tol: &Tolerances) -> (PdLaw, FitResult, bool) {
    let (law0, fit0) = fit_pd(model, p, tol, false);
    let (law1, fit1) = fit_pd(model, p, tol, true);
    if fit1.bic < fit0.bic - 10.0 {
        (law1, fit1, true)
    } else {
        (law0, fit0, false)
    }
}

/// Fit one factor s on the recorded torques (τ = s k_τ i): s > 1 means the
/// recorded torques read low.
pub fn fit_torque_scale(model: &Model, p: &Prepared, tol: &Tolerances) -> FitResult {
    let res = |x: &[f64]| residuals(model, p, &TorqueLaw::Measured { scale: x[0] }, tol);
    let (u, r, jac, it, calls) = levenberg_marquardt(vec![0.0], &in_log_space(&res));
    summarize(&[("torque_scale".into(), "-".into())], &u, &r, &jac, it, calls)
}

/// How much joint-angle error the current sensors' own noise explains when
/// the recorded torques drive the integration open-loop: the noise of the
/// readings is measured before the maneuver (its spread includes the ADC's
/// quantisation), `trials` copies of it are added to the recorded currents,
/// and the RMS joint-angle change of the integration is averaged (rad).
/// An error well above this is not noise: the torques are wrong.
pub fn current_noise_envelope(model: &Model, p: &Prepared, tol: &Tolerances, trials: usize, seed: u64) -> f64 {
    let env = current_noise_envelopes(model, p, tol, trials, seed);
    let joints = &env[env.len().min(3)..];
    (joints.iter().map(|e| e * e).sum::<f64>() / joints.len().max(1) as f64).sqrt()
}

/// [`current_noise_envelope`] per channel: base x, y (m), attitude (rad)
/// and each free joint's angle (rad); NaN when the run cannot be integrated.
pub fn current_noise_envelopes(model: &Model, p: &Prepared, tol: &Tolerances, trials: usize, seed: u64) -> Vec<f64> {
    let n = p.q.len();
    let sigma: Vec<f64> = (0..n)
        .map(|k| {
            let v: Vec<f64> =
                p.t.iter()
                    .zip(&p.torque[k])
                    .filter(|(t, v)| **t < -0.05 && v.is_finite())
                    .map(|(_, v)| *v)
                    .collect();
            let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len().max(2) - 1) as f64).sqrt()
        })
        .collect();
    let Ok(base) = integrate_run(model, p, &TorqueLaw::Measured { scale: 1.0 }, tol) else {
        return vec![f64::NAN; 3 + n];
    };
    let channels =
        |tr: &super::Trajectory| -> Vec<Vec<f64>> { tr.base.iter().cloned().chain(tr.q.iter().cloned()).collect() };
    let reference = channels(&base);
    let mut rng = crate::rng::Rng::new(seed);
    let mut acc = vec![0.0; 3 + n];
    let mut count = 0;
    for _ in 0..trials {
        let mut pp = p.clone();
        for k in 0..n {
            for v in pp.torque[k].iter_mut() {
                *v += sigma[k] * rng.normal();
            }
        }
        if let Ok(tr) = integrate_run(model, &pp, &TorqueLaw::Measured { scale: 1.0 }, tol) {
            for (c, (a, b)) in channels(&tr).iter().zip(&reference).enumerate() {
                let m = a.len().min(b.len()).max(1);
                acc[c] += a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / m as f64;
            }
            count += 1;
        }
    }
    acc.iter().map(|s| (s / count.max(1) as f64).sqrt()).collect()
}
