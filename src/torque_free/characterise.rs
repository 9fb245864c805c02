//! What the two-state audit leaves to each run, read across the runs.
//!
//! Every audited run carries its own state changes across the arm's motion
//! and its accelerations after it ([`super::audit::RunAudit`]). Some of
//! these are physics of the vocabulary, recognisable by how they vary from
//! run to run:
//!
//! - a **table tilt** pulls every floating base the same way: the CM
//!   accelerations after the motion share one mean (Table frame);
//! - a **slope that varies over the table** makes that acceleration depend
//!   on where the base floats (a gradient in the runs' positions);
//! - **friction of the base on the table** decelerates it in proportion to
//!   its own velocity and rate, so the accelerations follow −(c/M) v and
//!   −(c_rot/H) ω across the runs.
//!
//! Each is a regression over runs of the per-run estimates, with a
//! random-effects σ, a jackknife over runs, and each run predicted from the
//! others (held out); the same rules as any other finding decide whether it
//! is named. What no such form explains is characterised: which coordinate
//! it acts on, what it follows, and in a sentence.

use super::audit::{Drift, Est, FolderAudit, RunAudit};
use super::fit::{MIN_IMPROVED, MIN_RUNS_TO_NAME};
use crate::effects::Effect;
use crate::stats::dist::chi2_quantile;
use crate::stats::rules::MIN_Z_HONEST;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A regression over runs: y_i = X_i β, each run weighted by 1/(σ_i² + τ²).
#[derive(Debug, Clone, Serialize)]
pub struct RunRegression {
    /// Coefficients.
    pub beta: Vec<f64>,
    /// Their σ: the larger of the random-effects σ and the jackknife over runs.
    pub sigma: Vec<f64>,
    /// Between-run scatter beyond the runs' own σ.
    pub tau: f64,
    /// χ²/dof at τ = 0.
    pub chi2_dof: f64,
    /// Runs used.
    pub runs: usize,
    /// Runs whose value the fit without them predicts better than zero does.
    pub improved: usize,
}

/// Least runs for a regression over runs.
const MIN_REGRESSION_RUNS: usize = 3;

fn wls(x: &[Vec<f64>], y: &[f64], w: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)> {
    let k = x.first()?.len();
    let mut a = DMatrix::<f64>::zeros(k, k);
    let mut b = DVector::<f64>::zeros(k);
    for ((r, yy), ww) in x.iter().zip(y).zip(w) {
        for i in 0..k {
            b[i] += ww * r[i] * yy;
            for j in 0..k {
                a[(i, j)] += ww * r[i] * r[j];
            }
        }
    }
    let inv = a.try_inverse()?;
    let beta = &inv * b;
    Some((beta.iter().copied().collect(), inv))
}

/// Fit y on x over runs with per-run σ: τ² by the method of moments (so that
/// χ²/dof is 1 when the runs scatter more than their σ), a jackknife over
/// runs, and each run held out.
pub fn regress(x: &[Vec<f64>], y: &[f64], sigma: &[f64]) -> Option<RunRegression> {
    let n = y.len();
    let k = x.first()?.len();
    if n < MIN_REGRESSION_RUNS.max(k + 1) {
        return None;
    }
    let chi2_at = |tau2: f64| -> Option<(Vec<f64>, DMatrix<f64>, f64)> {
        let w: Vec<f64> = sigma.iter().map(|s| 1.0 / (s * s + tau2)).collect();
        let (b, cov) = wls(x, y, &w)?;
        let c: f64 = (0..n)
            .map(|i| w[i] * (y[i] - (0..k).map(|j| x[i][j] * b[j]).sum::<f64>()).powi(2))
            .sum();
        Some((b, cov, c))
    };
    let dof = (n - k) as f64;
    let (_, _, c0) = chi2_at(0.0)?;
    let mut tau2 = 0.0;
    if c0 > dof {
        // χ²(τ²) falls monotonically: bisect for χ² = dof.
        let spread = {
            let m = y.iter().sum::<f64>() / n as f64;
            y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n as f64
        };
        let (mut lo, mut hi) = (0.0, spread.max(1e-300) * 4.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            let (_, _, c) = chi2_at(mid)?;
            if c > dof { lo = mid } else { hi = mid }
        }
        tau2 = 0.5 * (lo + hi);
    }
    let (beta, cov, _) = chi2_at(tau2)?;
    let w: Vec<f64> = sigma.iter().map(|s| 1.0 / (s * s + tau2)).collect();
    let loo: Vec<Vec<f64>> = (0..n)
        .filter_map(|i| {
            let keep = |v: &[f64]| {
                v.iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, x)| *x)
                    .collect::<Vec<f64>>()
            };
            let xs: Vec<Vec<f64>> = x
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, r)| r.clone())
                .collect();
            wls(&xs, &keep(y), &keep(&w)).map(|(b, _)| b)
        })
        .collect();
    let jack: Vec<f64> = (0..k)
        .map(|j| {
            if loo.len() < n {
                return f64::NAN;
            }
            let m = loo.iter().map(|b| b[j]).sum::<f64>() / n as f64;
            ((n - 1) as f64 / n as f64 * loo.iter().map(|b| (b[j] - m).powi(2)).sum::<f64>()).sqrt()
        })
        .collect();
    let improved = (0..n.min(loo.len()))
        .filter(|&i| {
            let pred: f64 = (0..k).map(|j| x[i][j] * loo[i][j]).sum();
            (y[i] - pred).abs() < y[i].abs()
        })
        .count();
    Some(RunRegression {
        sigma: (0..k)
            .map(|j| {
                let re = cov[(j, j)].max(0.0).sqrt();
                if jack[j].is_finite() { re.max(jack[j]) } else { re }
            })
            .collect(),
        beta,
        tau: tau2.sqrt(),
        chi2_dof: c0 / dof.max(1.0),
        runs: n,
        improved,
    })
}

/// A physics of the vocabulary read from the runs' drift.
#[derive(Debug, Clone, Serialize)]
pub struct DriftEffect {
    /// The effect.
    pub effect: Effect,
    /// Distance from none, in honest σ (Mahalanobis over its parameters).
    pub z: f64,
    /// Its parameters' σ, in the effect's parameter order.
    pub sigma: Vec<f64>,
    /// The regression.
    pub fit: RunRegression,
    /// Named, or why not.
    pub rejected: Option<String>,
    /// In a sentence.
    pub sentence: String,
}

/// A mismatch no effect of the vocabulary explains, in the conventions'
/// terms.
#[derive(Debug, Clone, Serialize)]
pub struct Unexplained {
    /// A short label.
    pub label: String,
    /// Generalized coordinates it acts on.
    pub acts_on: Vec<String>,
    /// What it follows.
    pub depends_on: Vec<String>,
    /// In a sentence.
    pub sentence: String,
    /// Per run: (run, value, σ), in the unit the sentence names.
    pub per_run: Vec<(String, f64, f64)>,
}

/// What the runs' drift shows.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Characterised {
    /// Candidates of the vocabulary, named or with the reason not.
    pub effects: Vec<DriftEffect>,
    /// What is left, characterised.
    pub unexplained: Vec<Unexplained>,
}

fn est_rows<'a>(runs: &[&'a RunAudit], f: &dyn Fn(&RunAudit) -> Est) -> Vec<(&'a RunAudit, Est)> {
    runs.iter()
        .map(|r| (*r, f(r)))
        .filter(|(_, e)| e.value.is_finite() && e.sigma.is_finite() && e.sigma > 0.0)
        .collect()
}

fn judge(z: f64, fit: &RunRegression) -> Option<String> {
    let need = (MIN_IMPROVED * fit.runs as f64).ceil() as usize;
    if fit.runs < MIN_RUNS_TO_NAME {
        Some(format!(
            "only {} runs, too few to name it (at least {MIN_RUNS_TO_NAME})",
            fit.runs
        ))
    } else if z < MIN_Z_HONEST {
        Some(format!(
            "{z:.1}σ from none, below {MIN_Z_HONEST:.0}σ (honest σ: the larger of the random-effects σ and the jackknife over runs)"
        ))
    } else if fit.improved < need {
        Some(format!(
            "it predicts {} of {} held-out runs better than none does (at least {need})",
            fit.improved, fit.runs
        ))
    } else {
        None
    }
}

/// The table's tilt: the runs' CM accelerations after the motion, one mean
/// per axis (Table frame).
fn tilt(runs: &[&RunAudit]) -> Option<DriftEffect> {
    let ax = est_rows(runs, &|r| r.acceleration[0]);
    let ay = est_rows(runs, &|r| r.acceleration[1]);
    if ax.len() != ay.len() {
        return None;
    }
    let fx = regress(
        &vec![vec![1.0]; ax.len()],
        &ax.iter().map(|e| e.1.value).collect::<Vec<_>>(),
        &ax.iter().map(|e| e.1.sigma).collect::<Vec<_>>(),
    )?;
    let fy = regress(
        &vec![vec![1.0]; ay.len()],
        &ay.iter().map(|e| e.1.value).collect::<Vec<_>>(),
        &ay.iter().map(|e| e.1.sigma).collect::<Vec<_>>(),
    )?;
    let (gx, gy) = (fx.beta[0], fy.beta[0]);
    let z = ((gx / fx.sigma[0]).powi(2) + (gy / fy.sigma[0]).powi(2)).sqrt();
    let fit = RunRegression {
        beta: vec![gx, gy],
        sigma: vec![fx.sigma[0], fy.sigma[0]],
        tau: fx.tau.hypot(fy.tau),
        chi2_dof: 0.5 * (fx.chi2_dof + fy.chi2_dof),
        runs: fx.runs,
        improved: fx.improved.min(fy.improved),
    };
    let rejected = judge(z, &fit);
    Some(DriftEffect {
        effect: Effect::TableTilt { gx, gy },
        z,
        sigma: fit.sigma.clone(),
        sentence: format!(
            "every floating base accelerates the same way after the arm's motion: {} m/s² along x and {} along y (Table frame), a tilt of {:.3} mrad; over {} runs, scattering by {:.1e} m/s² beyond their σ",
            super::report::value_pm(gx, fx.sigma[0]),
            super::report::value_pm(gy, fy.sigma[0]),
            1e3 * gx.hypot(gy) / 9.80665,
            fit.runs,
            fit.tau
        ),
        fit,
        rejected,
    })
}

/// Friction of the base: the runs' angular accelerations after the motion
/// against their rates, −(c_rot / H) ω.
fn friction(runs: &[&RunAudit]) -> Option<DriftEffect> {
    let rows: Vec<(&RunAudit, Est)> = est_rows(runs, &|r| r.angular_acceleration)
        .into_iter()
        .filter(|(r, _)| r.rate_after.is_some())
        .collect();
    let x: Vec<Vec<f64>> = rows.iter().map(|(r, _)| vec![r.rate_after.value]).collect();
    let fit = regress(
        &x,
        &rows.iter().map(|e| e.1.value).collect::<Vec<_>>(),
        &rows.iter().map(|e| e.1.sigma).collect::<Vec<_>>(),
    )?;
    // α = −(c_rot/H) ω, H_θθ of each run's final pose (they barely differ).
    let h = rows.iter().map(|(r, _)| r.h).sum::<f64>() / rows.len() as f64;
    let k = -fit.beta[0];
    let z = k / fit.sigma[0];
    let mut rejected = judge(z.abs(), &fit);
    if k <= 0.0 {
        rejected = Some(format!(
            "the runs' angular accelerations grow with their rates ({} per s), the opposite of friction",
            super::report::value_pm(-k, fit.sigma[0])
        ));
    }
    Some(DriftEffect {
        effect: Effect::BaseFriction {
            c: 0.0,
            c_rot: (k * h).max(0.0),
        },
        z,
        sigma: vec![0.0, fit.sigma[0] * h],
        sentence: format!(
            "after the arm's motion the runs' angular accelerations follow their rates as {} ω (rad/s² per rad/s), over {} runs",
            super::report::value_pm(-k, fit.sigma[0]),
            fit.runs
        ),
        fit,
        rejected,
    })
}

fn per_run(rows: &[(&RunAudit, Est)], scale: f64) -> Vec<(String, f64, f64)> {
    rows.iter()
        .map(|(r, e)| (r.run.clone(), e.value * scale, e.sigma * scale))
        .collect()
}

/// A per-run quantity that the folder's form needs and no vocabulary
/// effect takes: its mean, its spread, and what it follows.
fn drift_term(
    rows: &[(&RunAudit, Est)],
    label: &str,
    acts_on: &[&str],
    what: &str,
    unit: &str,
    scale: f64,
) -> Option<Unexplained> {
    let f = regress(
        &vec![vec![1.0]; rows.len()],
        &rows.iter().map(|e| e.1.value).collect::<Vec<_>>(),
        &rows.iter().map(|e| e.1.sigma).collect::<Vec<_>>(),
    )?;
    let beyond = rows.iter().filter(|(_, e)| e.z_from(0.0) > 3.0).count();
    // Does it follow the arm's motion (the predicted rotation, signed)?
    let x: Vec<Vec<f64>> = rows.iter().map(|(r, _)| vec![1.0, r.predicted_rotation]).collect();
    let follows = regress(
        &x,
        &rows.iter().map(|e| e.1.value).collect::<Vec<_>>(),
        &rows.iter().map(|e| e.1.sigma).collect::<Vec<_>>(),
    )
    .filter(|g| (g.beta[1] / g.sigma[1]).abs() >= 3.0);
    let mut depends_on = vec!["the arm's power-on".to_string()];
    let tail = match &follows {
        Some(g) => {
            depends_on.push("the arm's swing (the rotation it predicts)".into());
            format!(
                "; it follows the arm's swing, {} {unit} per mrad of predicted rotation",
                super::report::value_pm(g.beta[1] * scale * 1e-3, g.sigma[1] * scale * 1e-3)
            )
        }
        None => "; it does not follow the direction or size of the arm's swing (below 3σ)".into(),
    };
    Some(Unexplained {
        label: label.into(),
        acts_on: acts_on.iter().map(|s| s.to_string()).collect(),
        depends_on,
        sentence: format!(
            "{what}: {} {unit} on average, varying by {:.2e} {unit} (1σ) from run to run, beyond 3σ in {beyond} of {} runs{tail}",
            super::report::value_pm(f.beta[0] * scale, f.sigma[0] * scale),
            f.tau * scale,
            rows.len()
        ),
        per_run: per_run(rows, scale),
    })
}

/// The rotation ratios' scatter between runs, and whether it follows a
/// direction of the arm's motion: the runs' recorded rotation deficits
/// regressed on each joint's travel, signed.
fn ratio_scatter(
    a: &FolderAudit,
    runs: &[&RunAudit],
    travel: &dyn Fn(&str) -> Option<Vec<f64>>,
) -> Option<Unexplained> {
    let p = a.pooled.as_ref()?;
    let n = p.runs.len();
    if n < MIN_RUNS_TO_NAME || !(p.chi2_dof * (n - 1) as f64 > chi2_quantile(0.999, (n - 1) as f64)) {
        return None;
    }
    let rows: Vec<(&RunAudit, Est, Vec<f64>)> = runs
        .iter()
        .filter(|r| p.runs.contains(&r.run))
        .filter_map(|r| {
            let tr = travel(&r.run)?;
            Some((*r, r.ratio, tr))
        })
        .collect();
    let joints = rows.first().map_or(0, |r| r.2.len());
    let y: Vec<f64> = rows.iter().map(|r| r.1.value).collect();
    let s: Vec<f64> = rows.iter().map(|r| r.1.sigma).collect();
    let mut best: Option<(usize, RunRegression)> = None;
    for j in 0..joints {
        let x: Vec<Vec<f64>> = rows.iter().map(|r| vec![1.0, r.2[j].signum()]).collect();
        if let Some(f) = regress(&x, &y, &s) {
            let t = (f.beta[1] / f.sigma[1]).abs();
            if t >= 3.0 && best.as_ref().is_none_or(|b| t > (b.1.beta[1] / b.1.sigma[1]).abs()) {
                best = Some((j, f));
            }
        }
    }
    let mut depends_on = Vec::new();
    let follows = match &best {
        Some((j, f)) => {
            depends_on.push(format!("q{}", j + 1));
            format!(
                ": it follows the direction of joint {}'s motion (runs where it turns up: {:.3}, down: {:.3}, each ± {:.3})",
                j + 1,
                f.beta[0] + f.beta[1],
                f.beta[0] - f.beta[1],
                f.sigma[0].hypot(f.sigma[1])
            )
        }
        None => {
            depends_on.push("the run".into());
            ": it follows neither the size of the predicted rotation nor the direction of any joint's motion (below 3σ)"
                .into()
        }
    };
    Some(Unexplained {
        label: "the rotation ratio's scatter between runs".into(),
        acts_on: vec!["theta"].into_iter().map(String::from).collect(),
        depends_on,
        sentence: format!(
            "the base's rotation over the arm's motion differs from run to run beyond the runs' own σ (recorded/predicted scatters by {:.3}, χ²/dof {:.1}), which no single parameter of the vehicle can do{follows}",
            p.tau, p.chi2_dof
        ),
        per_run: rows.iter().map(|r| (r.0.run.clone(), r.1.value, r.1.sigma)).collect(),
    })
}

/// Characterise the drift of the runs `pooled` (by name) of an audit with
/// form `drift`; `travel(run)` gives each joint's travel over the motion.
pub fn characterise(a: &FolderAudit, travel: &dyn Fn(&str) -> Option<Vec<f64>>) -> Characterised {
    let Some(p) = &a.pooled else {
        return Characterised::default();
    };
    let runs: Vec<&RunAudit> = a.runs.iter().filter(|r| p.runs.contains(&r.run)).collect();
    let Drift {
        impulse,
        torque,
        push,
        slope,
    } = a.drift;
    let mut out = Characterised::default();
    let mut slope_explained = false;
    let mut torque_explained = false;
    if slope {
        if let Some(t) = tilt(&runs) {
            slope_explained = t.rejected.is_none() && t.fit.chi2_dof < 3.0;
            out.effects.push(t);
        }
    }
    if torque {
        if let Some(f) = friction(&runs) {
            torque_explained = f.rejected.is_none();
            out.effects.push(f);
        }
    }
    if impulse {
        let rows = est_rows(&runs, &|r| r.impulse);
        out.unexplained.extend(drift_term(
            &rows,
            "an angular momentum step across the power-on",
            &["theta"],
            "the angular momentum about the system CM changes across the arm's power-on motion",
            "N m s",
            1.0,
        ));
    }
    if torque && !torque_explained {
        let rows = est_rows(&runs, &|r| r.angular_acceleration);
        out.unexplained.extend(drift_term(
            &rows,
            "a torque on the floating base after it",
            &["theta"],
            "after the motion the floating base's attitude accelerates, as under a torque",
            "rad/s²",
            1.0,
        ));
    }
    if push {
        for (c, axis) in [(0, "x"), (1, "y")] {
            let rows = est_rows(&runs, &|r| r.velocity_step[c]);
            out.unexplained.extend(drift_term(
                &rows,
                &format!("a CM velocity step along {axis}"),
                &["x_cm", "y_cm"],
                &format!("the system CM's velocity along the Table's {axis} changes across the arm's power-on motion (linear momentum is not conserved)"),
                "m/s",
                1.0,
            ));
        }
    }
    if slope && !slope_explained {
        let g = out
            .effects
            .iter()
            .find(|e| e.rejected.is_none() && matches!(e.effect, Effect::TableTilt { .. }))
            .map(|e| e.fit.beta.clone());
        for (c, axis) in [(0, "x"), (1, "y")] {
            let about = g.as_ref().map_or(0.0, |g| g[c]);
            let rows: Vec<(&RunAudit, Est)> = est_rows(&runs, &|r| r.acceleration[c])
                .into_iter()
                .map(|(r, e)| {
                    (
                        r,
                        Est {
                            value: e.value - about,
                            sigma: e.sigma,
                        },
                    )
                })
                .collect();
            let (label, what) = if g.is_some() {
                (
                    format!("a CM acceleration along {axis} beyond the tilt, varying between runs"),
                    format!(
                        "after the motion the floating base's CM acceleration along the Table's {axis} departs from the tilt's, differently from run to run"
                    ),
                )
            } else {
                (
                    format!("a CM acceleration along {axis} that varies between runs"),
                    format!(
                        "after the motion the floating base's CM accelerates along the Table's {axis}, differently from run to run"
                    ),
                )
            };
            out.unexplained
                .extend(drift_term(&rows, &label, &["x_cm", "y_cm"], &what, "m/s²", 1.0));
        }
    }
    out.unexplained.extend(ratio_scatter(a, &runs, travel));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant measured by runs with equal σ: the mean, σ/√n, τ = 0.
    #[test]
    fn a_regression_on_a_constant_is_the_weighted_mean() {
        let y = [1.0, 1.2, 0.8, 1.1, 0.9];
        let f = regress(&vec![vec![1.0]; 5], &y, &[0.5; 5]).unwrap();
        assert!((f.beta[0] - 1.0).abs() < 1e-12);
        assert_eq!(f.tau, 0.0);
        assert!(f.sigma[0] >= 0.5 / 5f64.sqrt() - 1e-12);
    }

    /// Runs that scatter far beyond their σ: τ recovers the scatter, and the
    /// σ of a slope is set by the scatter, not by the runs' tiny σ.
    #[test]
    fn scatter_beyond_the_runs_sigma_is_tau() {
        let x: Vec<Vec<f64>> = (0..8).map(|i| vec![1.0, i as f64]).collect();
        let noise = [0.3, -0.2, 0.1, -0.4, 0.2, 0.0, -0.1, 0.3];
        let y: Vec<f64> = (0..8).map(|i| 2.0 + 0.5 * i as f64 + noise[i]).collect();
        let f = regress(&x, &y, &[1e-3; 8]).unwrap();
        assert!((f.beta[1] - 0.5).abs() < 0.1, "{:?}", f.beta);
        assert!(f.tau > 0.1 && f.tau < 0.5, "{}", f.tau);
        assert!(f.sigma[1] > 0.01, "{:?}", f.sigma);
        assert!(f.chi2_dof > 1e3);
    }
}
