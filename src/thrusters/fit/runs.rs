//! Each run's preparation for the thrust model and its per-run measures:
//! the delay searched on the run's own fit, the runs prepared with their
//! delays, the mean CM, the windows' acceleration residual and the run's
//! thrust multiplier. Used by the fit ([`super::select`]), the check on
//! other runs ([`super::check`]) and the wrench map's sanity test
//! ([`super::sanity`]).

use super::joint::{Form, Map, jackknife_sigma, thrust_multiplier};
use super::series::{Design, NP, RunSeries, design, prepare};
use super::*;
use crate::model::Model;
use crate::recording::Recording;
use crate::thrusters::allocation::Layout;
use nalgebra::DVector;
use rayon::prelude::*;

/// The decay of grid point `mi` as the pwm model takes it.
pub(super) fn decay(mi: usize) -> Option<(f64, f64)> {
    (M_GRID[mi] > 0.0).then_some((M_GRID[mi], N0))
}

/// Delays tried (s).
pub(super) fn delays() -> Vec<f64> {
    let n = ((series::MAX_DELAY_S - series::MIN_DELAY_S) / DELAY_STEP_S).round() as usize;
    (0..=n).map(|i| series::MIN_DELAY_S + i as f64 * DELAY_STEP_S).collect()
}

/// The run's delay: the one whose own fit (every thruster, its own slope,
/// no decay) leaves the least residual.
pub(super) fn run_delay(run: &RunSeries, layout: &Layout, reference: [f64; 2]) -> f64 {
    let map = Map::new(Form::Thruster, layout, 1);
    let mut best = (f64::INFINITY, 0.0);
    for d in delays() {
        let des = design(run, layout, None, d, SEGMENT_S, reference);
        let one = [(&des.total, 0usize)];
        if let Some(th) = map.fit(&one, &|_| true) {
            let sse = des.total.sse(&map.local(&th, 0));
            if sse < best.0 {
                best = (sse, d);
            }
        }
    }
    best.1
}

/// Prepare runs, each with its delay: the system CM with a first camera
/// lag, the run's delay behind the command searched, and the CM again with
/// the joints lagged by that delay (the pose's lag is the camera's). The
/// series with their delays and the reason of each run left out.
#[allow(clippy::type_complexity)]
pub(super) fn prepare_all(
    runs: &[(Recording, Model)],
    layout: &Layout,
) -> (Vec<(RunSeries, f64)>, Vec<(String, String)>) {
    let gap = crate::thrusters::measure::ThrustOptions::default().max_zero_gap;
    let out: Vec<Result<(RunSeries, f64), (String, String)>> = runs
        .par_iter()
        .map(|(rec, model)| {
            let first =
                prepare(model, rec, layout, gap, series::FIRST_CAMERA_LAG).map_err(|e| (rec.name.clone(), e))?;
            let d = run_delay(&first, layout, centre(&first));
            let lag = d.clamp(0.0, series::MAX_DELAY_S);
            match prepare(model, rec, layout, gap, lag) {
                Ok(s) => Ok((s, d)),
                Err(_) => Ok((first, d)),
            }
        })
        .collect();
    let mut ok = Vec::new();
    let mut bad = Vec::new();
    for r in out {
        match r {
            Ok(s) => ok.push(s),
            Err(e) => bad.push(e),
        }
    }
    (ok, bad)
}

/// The mean CM of a run's samples.
pub(super) fn centre(s: &RunSeries) -> [f64; 2] {
    let n = s.s.len() as f64;
    [s.cm[0].iter().sum::<f64>() / n, s.cm[1].iter().sum::<f64>() / n]
}

/// The RMS of the windows' acceleration residual, overall and per axis.
pub(super) fn window_rms(des: &Design, th: &[f64; NP]) -> (f64, [f64; 2]) {
    let mut s = [0.0; 2];
    for w in &des.windows {
        for ax in 0..2 {
            let m: f64 = (0..NP).map(|p| w.col[ax][p] * th[p]).sum();
            s[ax] += (w.obs[ax] - m).powi(2);
        }
    }
    let n = des.windows.len().max(1) as f64;
    (
        ((s[0] + s[1]) / (2.0 * n)).sqrt(),
        [(s[0] / n).sqrt(), (s[1] / n).sqrt()],
    )
}

/// The thrust multiplier of a run and its σ (jackknife over segments).
pub(super) fn run_ratio(des: &Design, th: &[f64; NP], nt: usize) -> (f64, f64) {
    let Some(k) = thrust_multiplier(&des.total, th, nt) else {
        return (f64::NAN, f64::NAN);
    };
    let ns = des.segments.len();
    let mut ks = Vec::new();
    for s in 0..ns {
        let mut n = des.total;
        for i in 0..NP {
            for j in 0..NP {
                n.n[i][j] -= des.segments[s].n[i][j];
            }
            n.b[i] -= des.segments[s].b[i];
        }
        if let Some(v) = thrust_multiplier(&n, th, nt) {
            ks.push(DVector::from_vec(vec![v]));
        }
    }
    (k, jackknife_sigma(&ks).first().copied().unwrap_or(f64::NAN))
}
