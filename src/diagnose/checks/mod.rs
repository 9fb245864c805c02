//! The physics checks, in absolute terms: every row group's residual
//! against the noise its sensors put into it ([`crate::diagnose::checks::noise`]), before the
//! maneuver and during it, separately. A check that compared the residual
//! in motion with the residual at rest would pass an effect that acts all
//! the time (a tether, a tilt, a wrong thrust), because it is present in
//! both; against the sensors' noise it cannot hide.

pub mod noise;

use crate::diagnose::checks::noise::SensorNoise;
use crate::diagnose::rows::{Group, RunRows, RunSignals};
use crate::diagnose::select::{NoiseKey, row_residual};
use crate::rng::Rng;
use serde::Serialize;
use std::collections::BTreeMap;

/// A physics check of one row group.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// What is checked.
    pub what: String,
    /// Residual RMS of the rows during and after the maneuver.
    pub moving: f64,
    /// Residual RMS of the rows before it.
    pub rest: f64,
    /// The noise the sensors put into the rows during and after the maneuver.
    pub noise_moving: f64,
    /// The noise the sensors put into the rows before it.
    pub noise_rest: f64,
    /// The least level the noise is taken as: a relative precision of the
    /// balance's terms (matters only for recordings without sensor noise).
    pub floor: f64,
    /// The larger of moving/noise and rest/noise.
    pub ratio: f64,
    /// The ratio above which the check fails.
    pub limit: f64,
    /// Whether it holds.
    pub pass: bool,
    /// Unit.
    pub unit: String,
    /// The verdict in words.
    pub verdict: String,
}

/// Residual over predicted noise above which a check fails, for a group
/// of `n` rows. The noise is predicted, not fitted, so with the model right
/// the ratio scatters about 1 by about 1/√(2n) (the RMS of n Gaussian rows);
/// the limit is a base per row group plus three times that. The base leaves
/// room for what the noise model does not hold: the windowed rows' heavier
/// tails where the drives switch, and the camera's few percent.
pub fn adequacy_limit(g: Group, n: usize) -> f64 {
    let base = match g {
        Group::Vision(_) | Group::Attitude => CAMERA_BASE_LIMIT,
        Group::Accel(_) => ACCEL_BASE_LIMIT,
        Group::Momentum(_) => MOMENTUM_BASE_LIMIT,
    };
    base + ADEQUACY_SIGMAS / (2.0 * n.max(1) as f64).sqrt()
}

// The bases, against the largest ratios measured on clean folders
// (2026-12-21, `spacearm diagnose` of data/clean/*, ../shared/samples
// clean-* and noisefree-2dof, ../shared/samples2 clean-*: 10 folders, 27
// momentum, 20 accelerometer, 30 camera checks; BENCHMARKS.md, "The
// adequacy limits").

/// Camera rows' base: largest clean ratio 1.09 (samples clean-thruster).
pub const CAMERA_BASE_LIMIT: f64 = 1.10;
/// Accelerometer rows' base: largest clean ratio 1.07 (samples clean-2dof).
pub const ACCEL_BASE_LIMIT: f64 = 1.20;
/// Momentum rows' base: largest clean ratio 1.19 (samples clean-2dof), the
/// heavier tails where the drives switch.
pub const MOMENTUM_BASE_LIMIT: f64 = 1.30;
/// Standard deviations of the ratio's own scatter, 1/√(2n), above the base.
pub const ADEQUACY_SIGMAS: f64 = 3.0;

/// Relative precision of a balance's terms below which a residual is not
/// told from quadrature and differencing error (recordings without sensor
/// noise): on the independent simulator's noise-free runs the residuals in
/// motion are 2e-5 (momentum), 4e-4 (accelerometer) and 5e-5 (attitude) of
/// the terms' size, against 0 at rest.
pub fn relative_floor(g: Group) -> f64 {
    match g {
        Group::Momentum(_) | Group::Attitude => 2e-4,
        Group::Accel(_) => 1e-3,
        Group::Vision(_) => 0.0,
    }
}

/// Replicas of the sensor noise drawn to predict each row's noise.
pub const NOISE_REPLICAS: usize = 3;

/// The noise the sensors put into each row group (RMS per key): the rows
/// rebuilt from the signals with fresh noise of each channel's measured
/// level, minus the rows themselves. `build` turns signals into rows.
pub fn predicted_noise(
    signals: &[RunSignals],
    noise: &[SensorNoise],
    build: &(dyn Fn(usize, &RunSignals) -> RunRows + Sync),
    base: &[RunRows],
    seed: u64,
) -> BTreeMap<NoiseKey, f64> {
    use rayon::prelude::*;
    let per_run: Vec<BTreeMap<NoiseKey, (f64, usize)>> = (0..signals.len())
        .into_par_iter()
        .map(|r| {
            let mut acc: BTreeMap<NoiseKey, (f64, usize)> = BTreeMap::new();
            let mut rng = Rng::derive(seed, r as u64);
            for _ in 0..NOISE_REPLICAS {
                let s = noise[r].perturb(&signals[r], &mut rng);
                let rows = build(r, &s);
                // Rows line up one for one unless a perturbed value crosses a
                // validity edge; match them by group and time.
                let mut by: BTreeMap<(Group, u64, u64), f64> = BTreeMap::new();
                for row in &base[r].rows {
                    by.insert((row.group, row.t.0.to_bits(), row.t.1.to_bits()), row.y);
                }
                for row in &rows.rows {
                    if let Some(y0) = by.get(&(row.group, row.t.0.to_bits(), row.t.1.to_bits())) {
                        let a = acc.entry((row.group, row.t.1 < 0.0)).or_default();
                        a.0 += (row.y - y0).powi(2);
                        a.1 += 1;
                    }
                }
            }
            acc
        })
        .collect();
    let mut total: BTreeMap<NoiseKey, (f64, usize)> = BTreeMap::new();
    for m in per_run {
        for (k, (s, n)) in m {
            let a = total.entry(k).or_default();
            a.0 += s;
            a.1 += n;
        }
    }
    total
        .into_iter()
        .map(|(k, (s, n))| (k, (s / n.max(1) as f64).sqrt()))
        .collect()
}

/// Conservation and consistency checks of the rows under parameters
/// `betas` (zero: the nominal model), one for every run or one per run
/// (where an effect's value differs between runs), against the predicted
/// noise. `after`: the checks with the effects fitted.
pub fn group_checks(
    runs: &[RunRows],
    betas: &[&[f64]],
    noise: &BTreeMap<NoiseKey, f64>,
    free: &[usize],
    any_thrust: bool,
    after: bool,
) -> Vec<Check> {
    #[derive(Default)]
    struct Acc {
        moving: Vec<(f64, f64)>,
        rest: Vec<(f64, f64)>,
        scale: Vec<f64>,
    }
    // Each row's residual, its unknown part (friction in its band) profiled
    // out, with the extra variance a censored current gives it.
    let mut groups: BTreeMap<Group, Acc> = BTreeMap::new();
    for (ri, r) in runs.iter().enumerate() {
        let beta = if betas.len() == runs.len() { betas[ri] } else { betas[0] };
        for row in &r.rows {
            let e = row_residual(row, beta);
            // (the unknown part is profiled out: only the censored current's
            // variance remains)
            let extra = row.extra_var;
            let g = groups.entry(row.group).or_default();
            if row.t.1 < 0.0 {
                g.rest.push((e, extra));
            } else {
                g.moving.push((e, extra));
                g.scale.push(row.scale);
            }
        }
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    // RMS of the residuals standardised by each row's noise.
    let standardised = |v: &[(f64, f64)], n: f64| -> f64 {
        (v.iter().map(|(e, x)| e * e / (n * n + x).max(1e-300)).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    let mut out = Vec::new();
    for (g, acc) in groups {
        if acc.rest.len() < 3 || acc.moving.len() < 3 {
            continue;
        }
        let floor = relative_floor(g) * rms(&acc.scale);
        let n_m = noise.get(&(g, false)).copied().unwrap_or(0.0).max(floor).max(1e-300);
        let n_r = noise.get(&(g, true)).copied().unwrap_or(0.0).max(floor).max(1e-300);
        let em: Vec<f64> = acc.moving.iter().map(|p| p.0).collect();
        let er: Vec<f64> = acc.rest.iter().map(|p| p.0).collect();
        let (m, r) = (rms(&em), rms(&er));
        let (zm, zr) = (standardised(&acc.moving, n_m), standardised(&acc.rest, n_r));
        let (lim_m, lim_r) = (adequacy_limit(g, acc.moving.len()), adequacy_limit(g, acc.rest.len()));
        // The ratio reported is the worse of the two, scaled to the moving limit.
        let ratio = zm.max(zr * lim_m / lim_r);
        let limit = lim_m;
        let bad = zm > lim_m || zr > lim_r;
        let always = zr > lim_r;
        let mut verdict: String = match g {
            Group::Momentum(0) if bad => format!(
                "the angular momentum about the CM is not conserved{}: an external torque acts (drag, a thruster, a tether), or the base's inertia or rate is off; joint friction cannot do this",
                if any_thrust { " beyond the thrusters" } else { "" }
            ),
            Group::Momentum(0) => "the angular momentum about the CM is conserved within the noise".into(),
            Group::Momentum(_) if bad => "the joint's momentum balance fails: a torque on the joint is missing or misread (friction, torque constant, current readings) or a link inertia is off".into(),
            Group::Momentum(_) => "the joint's momentum balance holds within the noise".into(),
            Group::Accel(_) if bad => "the accelerometer sees a force on the CM that the model lacks (drag, a thrust error), or the IMU is not where the parameters put it, or it reads wrong".into(),
            Group::Accel(_) => "the accelerometer agrees with the model's forces on the CM".into(),
            Group::Vision(_) if bad => "the CM seen by the camera does not move as the model's forces say: an external force acts (drag, a tilted table, a tether, a thrust error)".into(),
            Group::Vision(_) => "the CM seen by the camera moves as the model's forces say".into(),
            Group::Attitude if bad => "the camera's attitude and the integrated gyro drift apart: a gyro bias, or a gyro that reads wrong".into(),
            Group::Attitude => "the camera's attitude and the integrated gyro agree".into(),
        };
        if bad && always {
            verdict.push_str(" (already before the maneuver: it acts all the time)");
        }
        if after {
            verdict = if bad {
                format!("still fails with the effects fitted: {verdict}")
            } else {
                "holds with the effects fitted".into()
            };
        }
        out.push(Check {
            what: g.name(free),
            moving: m,
            rest: r,
            noise_moving: n_m,
            noise_rest: n_r,
            floor,
            ratio,
            limit,
            pass: !bad,
            unit: g.unit().into(),
            verdict,
        });
    }
    out
}

/// The momentum audit's z above which the base's rotation is said not to
/// follow conservation (with the pooled ratio's honest σ: the larger of the
/// runs' weighted error and the jackknife over runs).
pub const AUDIT_Z: f64 = 3.0;

/// The momentum audit of a folder as a physics check: the pooled ratio of
/// recorded to predicted base rotation within AUDIT_Z σ of 1, and the
/// drift before and after the motion what conservation predicts in most
/// runs. `None` when no run could be audited.
pub fn audit_check(a: &crate::momentum::FolderAudit, after: bool) -> Option<Check> {
    if a.audited == 0 || !a.ratio.is_finite() {
        return None;
    }
    let z = (a.ratio - 1.0).abs() / a.ratio_sigma.max(1e-300);
    let drift_bad = a.runs.iter().filter(|r| r.audited() && r.drift_mismatch).count();
    let pass = z <= AUDIT_Z && 2 * drift_bad <= a.audited;
    let mut verdict = if pass {
        format!(
            "the base turns as conservation of angular momentum predicts along the recorded joint path: recorded/predicted = {:.4} ± {:.4}",
            a.ratio, a.ratio_sigma
        )
    } else if z > AUDIT_Z {
        format!(
            "the base turns {:.1} % {} than conservation predicts along the recorded joint path (recorded/predicted = {:.4} ± {:.4}, {:.0}σ): an external torque, or the base's inertia, a mass or a joint position is off",
            100.0 * (a.ratio - 1.0).abs(),
            if a.ratio < 1.0 { "less" } else { "more" },
            a.ratio,
            a.ratio_sigma,
            z
        )
    } else {
        format!(
            "the base's drift before and after the motion is not what conservation predicts in {drift_bad} of {} runs: an external force or torque acts while the arm is still",
            a.audited
        )
    };
    if after {
        verdict = if pass {
            "holds with the effects fitted".into()
        } else {
            format!("still fails with the effects fitted: {verdict}")
        };
    }
    Some(Check {
        what: "momentum audit (base rotation along the joint path)".into(),
        moving: (a.ratio - 1.0).abs(),
        rest: 0.0,
        noise_moving: a.ratio_sigma,
        noise_rest: 0.0,
        floor: 0.0,
        ratio: z,
        limit: AUDIT_Z,
        pass,
        unit: "".into(),
        verdict,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::rows::Row;

    /// Rows of one group: `n` before the maneuver (t < 0) and `n` during it,
    /// one column x = u, a joint's rate (zero at rest, a sine in motion),
    /// and y = `signal(u, t)` + noise of σ `sd`.
    fn rows(g: Group, n: usize, sd: f64, signal: &dyn Fn(f64, f64) -> f64) -> RunRows {
        let mut rng = Rng::new(11);
        let mut out = Vec::new();
        for moving in [false, true] {
            for i in 0..n {
                let t = if moving {
                    0.01 * i as f64
                } else {
                    -1.0 + 0.005 * i as f64
                };
                let u = if moving { (7.0 * t).sin() } else { 0.0 };
                out.push(Row {
                    group: g,
                    t: (t, t + 0.01),
                    y: signal(u, t) + sd * rng.normal(),
                    x: vec![u],
                    scale: 0.0,
                    imputed: false,
                    extra_var: 0.0,
                    unknown: Vec::new(),
                });
            }
        }
        RunRows {
            run: "r".into(),
            rows: out,
        }
    }

    fn noise(g: Group, sd: f64) -> BTreeMap<NoiseKey, f64> {
        BTreeMap::from([((g, false), sd), ((g, true), sd)])
    }

    #[test]
    fn a_consistent_fit_passes_and_an_unfitted_force_fails() {
        // The residual against the sensors' noise: with the planted 0.05 of
        // the rate fitted it is white at the stated σ (passes); without it,
        // the force is 3.5σ in motion and the check fails, in motion only.
        let g = Group::Vision(0);
        let r = rows(g, 200, 0.01, &|u, _| 0.05 * u);
        let n = noise(g, 0.01);
        let fitted = group_checks(std::slice::from_ref(&r), &[&[0.05]], &n, &[1], false, true);
        assert_eq!(fitted.len(), 1);
        assert!(fitted[0].pass, "{:?}", fitted[0]);
        assert!((fitted[0].ratio - 1.0).abs() < 0.15, "{}", fitted[0].ratio);
        let nominal = group_checks(std::slice::from_ref(&r), &[&[0.0]], &n, &[1], false, false);
        assert!(!nominal[0].pass, "{:?}", nominal[0]);
        assert!(nominal[0].ratio > 3.0, "{}", nominal[0].ratio);
        assert!(!nominal[0].verdict.contains("already before the maneuver"));
    }

    #[test]
    fn a_force_present_at_rest_too_is_said_to_act_all_the_time() {
        // A constant force (a tilt, a tether) of 5σ acts before the maneuver
        // as much as during it: against the sensors' noise the rest rows fail
        // as well, and the verdict says so.
        let g = Group::Vision(1);
        let r = rows(g, 200, 0.01, &|_, _| 0.05);
        let c = group_checks(&[r], &[&[0.0]], &noise(g, 0.01), &[1], false, false);
        assert!(!c[0].pass);
        assert!(c[0].verdict.contains("already before the maneuver"), "{}", c[0].verdict);
    }

    #[test]
    fn a_check_against_an_understated_noise_fails() {
        // The same consistent residual fails when the sensors are said to be
        // twice as quiet as they are: the check is absolute, not relative.
        let g = Group::Accel(0);
        let r = rows(g, 200, 0.02, &|u, _| 0.1 * u);
        let c = group_checks(&[r], &[&[0.1]], &noise(g, 0.01), &[1], false, true);
        assert!(!c[0].pass);
        assert!((c[0].ratio - 2.0).abs() < 0.3, "{}", c[0].ratio);
    }
    fn folder_audit(ratio: f64, sigma: f64) -> crate::momentum::FolderAudit {
        crate::momentum::FolderAudit {
            runs: Vec::new(),
            ratio,
            ratio_sigma: sigma,
            translation_ratio: f64::NAN,
            translation_sigma: f64::NAN,
            audited: 5,
        }
    }

    #[test]
    fn the_momentum_audit_fails_a_ratio_beyond_its_sigma() {
        // Recorded/predicted rotation 1.01 ± 0.01 is 1σ from conservation
        // (holds); 1.05 ± 0.01 is 5σ (fails, "more" than predicted).
        let ok = audit_check(&folder_audit(1.01, 0.01), false).expect("audited");
        assert!(ok.pass && (ok.ratio - 1.0).abs() < 1e-9);
        let bad = audit_check(&folder_audit(1.05, 0.01), false).expect("audited");
        assert!(!bad.pass && (bad.ratio - 5.0).abs() < 1e-9);
        assert!(
            bad.verdict.contains("more than conservation predicts"),
            "{}",
            bad.verdict
        );
        assert!(audit_check(&folder_audit(f64::NAN, 0.01), false).is_none());
    }
}
