//! The evidence of one effect from constructed rows whose answer is known:
//! a column planted with a known coefficient over runs of white noise.

use super::*;
use crate::diagnose::candidates::{Kind, linear_candidates};
use crate::diagnose::rows::{Group, Row};
use crate::diagnose::select::hypothesis::full_beta;
use crate::model::{Assembly, Model};
use crate::rng::Rng;

/// The bundled 2-dof vehicle, its experiment and its linear candidates.
fn setting() -> (crate::params::Params, Experiment, Vec<Candidate>) {
    let params_path = crate::bundled::path("params/abv.toml");
    let params = crate::params::Params::load(&params_path).expect("bundled parameters");
    let experiment = crate::recording::resolve(&crate::bundled::path("data/2dof"), &Default::default(), &params_path)
        .expect("bundled experiment");
    let model = Model::new(&params, &Assembly::default()).expect("nominal model");
    let inertia: Vec<f64> = params.file.links.iter().map(|l| l.inertia).collect();
    let mass: Vec<f64> = params.file.links.iter().map(|l| l.mass).collect();
    let cands = linear_candidates(&model, &inertia, &mass, false);
    (params, experiment, cands)
}

/// Five runs of 400 rows of σ = 0.01 whose only regressor is candidate
/// `ci`'s column (u ~ N(0, 1)), with y = β_r u in run r; the hypothesis
/// that chose `ci`, fitted.
fn hypothesis(cands: &[Candidate], ci: usize, beta: &[f64]) -> Hypothesis {
    let ncol: usize = cands.iter().map(|c| c.columns()).sum();
    let col = select::columns(cands, &[ci])[0];
    let mut rng = Rng::new(7);
    let rows: Vec<RunRows> = beta
        .iter()
        .enumerate()
        .map(|(r, b)| RunRows {
            run: format!("run{r}"),
            rows: (0..400)
                .map(|i| {
                    let u = rng.normal();
                    let mut x = vec![0.0; ncol];
                    x[col] = u;
                    Row {
                        group: Group::Vision(0),
                        t: (0.01 * i as f64, 0.01 * i as f64 + 0.01),
                        y: b * u + 0.01 * rng.normal(),
                        x,
                        scale: 0.0,
                        imputed: false,
                        extra_var: 0.0,
                        unknown: Vec::new(),
                    }
                })
                .collect(),
        })
        .collect();
    let sigma = BTreeMap::from([((Group::Vision(0), false), 0.01)]);
    let normals = select::normals(&rows, &sigma, ncol, &vec![0.0; ncol]);
    let all: Vec<usize> = (0..rows.len()).collect();
    let fit = select::fit(&normals, &[col], &all).expect("one well-posed column");
    Hypothesis {
        delay: 0,
        clip: None,
        rows,
        chosen: vec![ci],
        beta_full: full_beta(ncol, &[col], &fit.beta),
        fit,
        sigma,
        log: Vec::new(),
        log_var_per_row: 0.0,
        forced: Vec::new(),
    }
}

/// The evidence of the hypothesis's one effect (no other form of the rows).
fn evidence(beta: &[f64]) -> (Evidence, f64) {
    let (params, experiment, cands) = setting();
    let ci = cands
        .iter()
        .position(|c| c.kind == Kind::PuckDrag)
        .expect("a drag candidate");
    let h = hypothesis(&cands, ci, beta);
    let build = |_: &[RunSignals], _: &RowForm| Vec::new();
    let sig_with = |_: usize, _: Option<Clip>, _: &[Option<Vec<Vec2>>]| Vec::new();
    let th = Thresholds::default();
    let ctx = Context {
        runs: &[],
        params: &params,
        experiment: &experiment,
        cands: &cands,
        paths: &[],
        thrusters: &[],
        hypothesis: &h,
        signals: &[],
        build: &build,
        sig_with: &sig_with,
        v_cm: &[],
        thresholds: &th,
    };
    let ev = evidence_for(&ctx, &[]);
    (ev[&ci].clone(), h.fit.beta[0])
}

#[test]
fn a_planted_effect_is_significant_and_a_null_one_is_not() {
    // y = 0.002 u + noise of 0.01 over 2000 rows: σ_β = 0.01/√2000 = 2.2e-4,
    // so z ≈ 9 (named at ≥ 5); with no effect planted z stays below 3.
    let (planted, b) = evidence(&[0.002; 5]);
    assert!((b - 0.002).abs() < 3.0 * 2.3e-4, "{b}");
    assert!(
        (planted.sigma_formal[0] / 2.24e-4 - 1.0).abs() < 0.1,
        "{:?}",
        planted.sigma_formal
    );
    assert!(planted.z_honest > MIN_Z_HONEST, "{}", planted.z_honest);
    let (null, _) = evidence(&[0.0; 5]);
    assert!(null.z_honest < 3.0, "{}", null.z_honest);
}

#[test]
fn the_jackknife_over_runs_sees_a_spread_the_fit_does_not() {
    // The same mean coefficient 0.002, but differing between runs by ±0.004
    // (about twenty times the fit's σ): the jackknife over runs gives the σ
    // of the runs' mean, sd/√5 = 1.8e-3, far above the fit's σ, and the
    // honest significance (about 1σ) drops below the threshold.
    let per_run = [0.006, -0.002, 0.002, 0.006, -0.002];
    let (e, b) = evidence(&per_run);
    assert!((b - 0.002).abs() < 1e-3, "{b}");
    assert!(e.sigma_jackknife[0] > 3.0 * e.sigma_formal[0], "{e:?}");
    let mean: f64 = per_run.iter().sum::<f64>() / 5.0;
    let sd = (per_run.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 4.0).sqrt();
    let expected = sd / 5f64.sqrt();
    assert!(
        (e.sigma_jackknife[0] / expected - 1.0).abs() < 0.25,
        "{} vs {expected}",
        e.sigma_jackknife[0]
    );
    assert!(e.z_honest < MIN_Z_HONEST, "{}", e.z_honest);
}

#[test]
fn mahalanobis_is_the_joint_significance_of_correlated_parameters() {
    // Two parameters at (3σ, 4σ) uncorrelated: 5. At (1σ, −1σ) with a
    // correlation of +0.8 the pair is more significant than either alone:
    // βᵀ C⁻¹ β = 2 / (1 − 0.8) = 10. No inverse: no significance.
    let cov = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
    assert!((mahalanobis(&[3.0, 4.0], &cov) - 5.0).abs() < 1e-12);
    let corr = DMatrix::from_row_slice(2, 2, &[1.0, 0.8, 0.8, 1.0]);
    assert!((mahalanobis(&[1.0, -1.0], &corr) - 10f64.sqrt()).abs() < 1e-12);
    assert_eq!(mahalanobis(&[1.0], &DMatrix::zeros(1, 1)), 0.0);
}
