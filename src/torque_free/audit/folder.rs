//! A folder's two-state audit: which state changes its runs need, every
//! run audited, and the ratio pooled over the runs that are not outliers,
//! with the runs and weights named.

use super::design::{Design, Drift, Form, NoDesign, col, design};
use super::run::{Est, RunAudit, audit_design};
use crate::math::Vec2;
use crate::model::Model;
use crate::momentum::{BasePath, ExternalModel};
use crate::stats::dist::chi2_quantile;
use crate::stats::linfit::lstsq;
use serde::Serialize;

/// Probability level of the tests that add a drift term to a folder's
/// form: a term enters when the runs' summed Δχ² exceeds the χ² quantile
/// at this level for its degrees of freedom.
pub const DRIFT_TEST_LEVEL: f64 = 0.999;

/// One drift term's test over the runs.
#[derive(Debug, Clone, Serialize)]
pub struct DriftTest {
    /// Term (`impulse`, `torque`, `push`, `slope`).
    pub term: String,
    /// Summed Δχ² over the runs (each run's rows scaled by its own residual variance).
    pub delta_chi2: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// The threshold it had to exceed.
    pub threshold: f64,
    /// Runs in which the term alone exceeds its own 99.9 % threshold.
    pub runs_significant: usize,
    /// Whether the folder's form has it.
    pub kept: bool,
}

/// The drift terms a folder's runs need: each term is tested against the
/// form with every term ([`Drift::ALL`]) by the runs' summed Δχ², each
/// run's rows scaled by that run's own residual variance under the full
/// form (so a run whose misfit is the model's, not the camera's, weighs
/// as much as a clean one).
pub fn drift_form(designs: &[&Design]) -> (Drift, Vec<DriftTest>) {
    let terms: [(&str, &[usize]); 4] = [
        ("impulse", &[col::DL]),
        ("torque", &[col::ALPHA]),
        ("push", &[col::DVX, col::DVY]),
        ("slope", &[col::AX, col::AY]),
    ];
    let rss = |d: &Design, drop: &[usize]| -> Option<(f64, usize, usize)> {
        let mut dd = d.clone();
        for &c in drop {
            dd.used[c] = false;
        }
        let (xs, ys) = dd.rows(None, true);
        let f = lstsq(&xs, &ys, &dd.breaks)?;
        let rss: f64 = f.residual.iter().map(|e| e * e).sum();
        Some((rss * f.inflation, ys.len(), xs[0].len()))
    };
    let mut tests = Vec::new();
    let mut form = Drift::default();
    for (name, cols) in terms {
        let (mut sum, mut dof, mut sig) = (0.0, 0usize, 0usize);
        for d in designs {
            let (Some((full, n, k)), Some((without, _, _))) = (rss(d, &[]), rss(d, cols)) else {
                continue;
            };
            let s2 = full / (n - k).max(1) as f64;
            let delta = ((without - full) / s2.max(1e-300)).max(0.0);
            sum += delta;
            dof += cols.len();
            if delta > chi2_quantile(DRIFT_TEST_LEVEL, cols.len() as f64) {
                sig += 1;
            }
        }
        let threshold = chi2_quantile(DRIFT_TEST_LEVEL, dof.max(1) as f64);
        let kept = dof > 0 && sum > threshold;
        match name {
            "impulse" => form.impulse = kept,
            "torque" => form.torque = kept,
            "push" => form.push = kept,
            _ => form.slope = kept,
        }
        tests.push(DriftTest {
            term: name.into(),
            delta_chi2: sum,
            dof,
            threshold,
            runs_significant: sig,
            kept,
        });
    }
    (form, tests)
}

/// The ratio pooled over runs.
#[derive(Debug, Clone, Serialize)]
pub struct Pooled {
    /// Recorded over predicted rotation, random-effects mean.
    pub ratio: f64,
    /// Its σ: the larger of the random-effects σ and the jackknife over
    /// runs, with the model-form floor in quadrature when known.
    pub sigma: f64,
    /// The random-effects σ alone.
    pub sigma_random_effects: f64,
    /// The jackknife σ alone (NaN with fewer than 3 runs).
    pub sigma_jackknife: f64,
    /// The model-form floor (the change with the second form; NaN if not computed).
    pub floor: f64,
    /// Between-run scatter τ (1σ of the runs' own ratios beyond their σ).
    pub tau: f64,
    /// χ²/dof of the runs about the fixed-effect mean.
    pub chi2_dof: f64,
    /// The runs pooled, by name.
    pub runs: Vec<String>,
    /// Their weights (sum 1).
    pub weights: Vec<f64>,
}

/// Pool per-run estimates (value, σ) by a random-effects mean
/// (DerSimonian–Laird τ²), with a jackknife over runs.
pub fn pool(names: &[String], v: &[Est]) -> Option<Pooled> {
    let pts: Vec<(usize, f64, f64)> = v
        .iter()
        .enumerate()
        .filter(|(_, e)| e.value.is_finite() && e.sigma.is_finite() && e.sigma > 0.0)
        .map(|(i, e)| (i, e.value, e.sigma))
        .collect();
    if pts.is_empty() {
        return None;
    }
    let re = |p: &[(usize, f64, f64)]| -> (f64, f64, f64, f64) {
        let w: Vec<f64> = p.iter().map(|x| 1.0 / (x.2 * x.2)).collect();
        let sw: f64 = w.iter().sum();
        let fe = p.iter().zip(&w).map(|(x, w)| w * x.1).sum::<f64>() / sw;
        let q: f64 = p.iter().zip(&w).map(|(x, w)| w * (x.1 - fe).powi(2)).sum();
        let k = p.len() as f64;
        let c = sw - w.iter().map(|w| w * w).sum::<f64>() / sw;
        let tau2 = if k > 1.0 && c > 0.0 {
            ((q - (k - 1.0)) / c).max(0.0)
        } else {
            0.0
        };
        let ws: Vec<f64> = p.iter().map(|x| 1.0 / (x.2 * x.2 + tau2)).collect();
        let sws: f64 = ws.iter().sum();
        let m = p.iter().zip(&ws).map(|(x, w)| w * x.1).sum::<f64>() / sws;
        (
            m,
            1.0 / sws.sqrt(),
            tau2.sqrt(),
            if k > 1.0 { q / (k - 1.0) } else { f64::NAN },
        )
    };
    let (m, s, tau, chi2_dof) = re(&pts);
    let n = pts.len();
    let sigma_jackknife = if n >= 3 {
        let loo: Vec<f64> = (0..n)
            .map(|k| {
                let rest: Vec<_> = pts
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != k)
                    .map(|(_, x)| *x)
                    .collect();
                re(&rest).0
            })
            .collect();
        let mean = loo.iter().sum::<f64>() / n as f64;
        ((n - 1) as f64 / n as f64 * loo.iter().map(|x| (x - mean).powi(2)).sum::<f64>()).sqrt()
    } else {
        f64::NAN
    };
    let ws: Vec<f64> = pts.iter().map(|x| 1.0 / (x.2 * x.2 + tau * tau)).collect();
    let sws: f64 = ws.iter().sum();
    Some(Pooled {
        ratio: m,
        sigma: if sigma_jackknife.is_finite() {
            s.max(sigma_jackknife)
        } else {
            s
        },
        sigma_random_effects: s,
        sigma_jackknife,
        floor: f64::NAN,
        tau,
        chi2_dof,
        runs: pts.iter().map(|x| names[x.0].clone()).collect(),
        weights: ws.iter().map(|w| w / sws).collect(),
    })
}

/// A folder's two-state audit.
#[derive(Debug, Clone, Serialize)]
pub struct FolderAudit {
    /// Every run, audited or with its reason.
    pub runs: Vec<RunAudit>,
    /// The drift terms the folder's runs need, and their tests.
    pub drift: Drift,
    /// The tests.
    pub drift_tests: Vec<DriftTest>,
    /// The rotation ratio pooled over the runs not set aside.
    pub pooled: Option<Pooled>,
    /// The translation ratio pooled likewise.
    pub pooled_translation: Option<Pooled>,
}

/// One run's design with every drift term (for the form's tests).
pub fn full_design(model: &Model, ext: &ExternalModel, p: &BasePath, tracked: Vec2) -> Result<Design, NoDesign> {
    design(model, ext, p, &Form::primary(Drift::ALL), tracked)
}

/// Audit a folder's runs (`paths` with their models) with the external
/// forces `ext`; `keep` says which runs enter the pooled ratios (the
/// outliers do not); `drift` fixes the form (`None`: decided on the runs).
pub fn audit_folder(
    runs: &[(&Model, &BasePath)],
    ext: &ExternalModel,
    tracked: Vec2,
    keep: &[bool],
    drift: Option<Drift>,
    form_of: fn(Drift) -> Form,
) -> FolderAudit {
    use rayon::prelude::*;
    let (drift, drift_tests) = match drift {
        Some(d) => (d, Vec::new()),
        None => {
            let full: Vec<Option<Design>> = runs
                .par_iter()
                .map(|(m, p)| full_design(m, ext, p, tracked).ok())
                .collect();
            let kept: Vec<&Design> = full
                .iter()
                .zip(keep)
                .filter_map(|(d, k)| if *k { d.as_ref() } else { None })
                .collect();
            drift_form(&kept)
        }
    };
    let form = form_of(drift);
    let audits: Vec<RunAudit> = runs
        .par_iter()
        .map(|(m, p)| match design(m, ext, p, &form, tracked) {
            Ok(d) => audit_design(&p.name, &d),
            Err(e) => RunAudit::nothing(&p.name, e.reason(), e.span()),
        })
        .collect();
    let names: Vec<String> = audits.iter().map(|a| a.run.clone()).collect();
    let pick = |f: &dyn Fn(&RunAudit) -> Est| -> Vec<Est> {
        audits
            .iter()
            .zip(keep)
            .map(|(a, k)| if *k && a.audited() { f(a) } else { Est::NONE })
            .collect()
    };
    let pooled = pool(&names, &pick(&|a| a.ratio));
    let pooled_translation = pool(&names, &pick(&|a| a.translation_ratio));
    FolderAudit {
        runs: audits,
        drift,
        drift_tests,
        pooled,
        pooled_translation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs that agree within their σ: τ = 0, and the pooled mean is the
    /// inverse-variance mean with σ = 1/√Σw.
    #[test]
    fn pooling_runs_that_agree_gives_the_weighted_mean() {
        let names: Vec<String> = (0..4).map(|i| format!("r{i}")).collect();
        let v = [0.9, 0.92, 0.91, 0.905].map(|x| Est { value: x, sigma: 0.05 });
        let p = pool(&names, &v).unwrap();
        assert!((p.ratio - 0.90875).abs() < 1e-12);
        assert!(p.tau == 0.0);
        assert!((p.sigma_random_effects - 0.025).abs() < 1e-12);
        assert_eq!(p.runs.len(), 4);
        assert!((p.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    /// Runs that scatter far beyond their σ: τ near their spread, the
    /// weights even, and the σ of the mean near spread/√n, not σ_i/√n.
    #[test]
    fn pooling_runs_that_disagree_widens_the_sigma_by_their_scatter() {
        let names: Vec<String> = (0..6).map(|i| format!("r{i}")).collect();
        let vals = [0.8, 1.0, 0.85, 0.95, 0.9, 0.9];
        let v: Vec<Est> = vals.iter().map(|&x| Est { value: x, sigma: 0.005 }).collect();
        let p = pool(&names, &v).unwrap();
        let sd = (vals.iter().map(|x| (x - 0.9f64).powi(2)).sum::<f64>() / 5.0).sqrt();
        assert!((p.tau / sd - 1.0).abs() < 0.1, "tau {} sd {}", p.tau, sd);
        assert!(p.sigma > 0.8 * sd / 6f64.sqrt(), "{}", p.sigma);
        assert!(p.chi2_dof > 100.0);
    }
}
