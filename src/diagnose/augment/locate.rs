//! Locating a mismatch: where observed and calculated disagree beyond the
//! noise, in which channel, when, by how much, and with what it correlates.
//!
//! The noise level of each chapter-4 channel is measured over the quiet span
//! before the maneuver (t < −0.05 s), plus what the encoders' quantisation
//! adds once the joints move ([`quantization_noise`]). The maneuver is cut
//! into 0.2-s windows; a window whose residual RMS, pooled over the runs,
//! exceeds [`LOCATE_RATIO`] times the noise level is a mismatch. On clean
//! runs no window reaches it (tests/suite/diagnose.rs checks this).

use crate::analysis::RunAnalysis;
use serde::Serialize;

/// Window length (s).
pub const WINDOW_S: f64 = 0.2;
/// Residual RMS over the noise level that marks a mismatch.
pub const LOCATE_RATIO: f64 = 4.0;

/// A located mismatch.
#[derive(Debug, Clone, Serialize)]
pub struct Span {
    /// Channel id.
    pub channel: String,
    /// Channel description.
    pub label: String,
    /// Unit.
    pub unit: String,
    /// Start (s from line 101).
    #[serde(rename = "t0_s")]
    pub t0: f64,
    /// End (s).
    #[serde(rename = "t1_s")]
    pub t1: f64,
    /// Residual RMS in the span, pooled over runs.
    pub rms: f64,
    /// Noise level (quiet RMS).
    pub noise: f64,
    /// rms / noise.
    pub ratio: f64,
    /// Signals the residual correlates with most, with the Pearson correlation.
    pub correlates: Vec<(String, f64)>,
}

fn corr(a: &[f64], b: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    if pts.len() < 5 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let (ma, mb) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut c, mut va, mut vb) = (0.0, 0.0, 0.0);
    for (x, y) in &pts {
        c += (x - ma) * (y - mb);
        va += (x - ma).powi(2);
        vb += (y - mb).powi(2);
    }
    if va <= 0.0 || vb <= 0.0 {
        f64::NAN
    } else {
        c / (va * vb).sqrt()
    }
}

/// The largest smallest-step taken for an encoder's resolution (rad): a
/// coarser step is motion between lines, not quantisation (ABV's encoders
/// resolve about 1e-3 rad; a design bound, not a measured one).
const MAX_ENCODER_STEP: f64 = 0.05;

/// The quiet lines end this long (s) before the command line: the drives
/// are off and the arm at rest there, and the five-point stencil and the
/// default filter, ±2 lines each at the logger's ~10 ms cycle, do not
/// reach across the switch-on.
pub const QUIET_BEFORE: f64 = -0.05;

/// Noise that the quiet span cannot show, per channel: what re-quantising
/// the encoders (a fresh ±½-count error, the size of their quantisation)
/// changes in the analysed channel during the maneuver. At rest the encoders
/// sit on one count and their quantisation is invisible; in motion it is
/// most of the noise of q̈ and, through the IMU's lever arm, of the CM
/// acceleration.
pub fn quantization_noise(
    model: &crate::model::Model,
    locks: &[(usize, f64)],
    thrusters: &[u32],
    rec: &crate::recording::Recording,
) -> Vec<f64> {
    let opt = crate::analysis::AnalysisOptions::default();
    let Ok(base) = crate::analysis::analyze_run(model, locks, thrusters, rec, &opt) else {
        return vec![];
    };
    let mut r2 = rec.clone();
    let mut rng = crate::rng::Rng::new(0x5eed);
    for q in r2.q.iter_mut() {
        // A step counts above 1e-9 rad (the same floor as the ADC's).
        let step = crate::stats::robust::smallest_step(q, false, |d, _| d > 1e-9).0;
        let Some(step) = step.filter(|s| *s <= MAX_ENCODER_STEP) else {
            continue; // noise-free or not quantised
        };
        for v in q.iter_mut() {
            *v += step * (rng.uniform() - 0.5);
        }
    }
    let Ok(pert) = crate::analysis::analyze_run(model, locks, thrusters, &r2, &opt) else {
        return vec![];
    };
    base.channels
        .iter()
        .zip(&pert.channels)
        .map(|(a, b)| {
            let (mut s, mut n) = (0.0, 0usize);
            for i in 0..a.observed.len() {
                let d = (a.observed[i] - a.calculated[i]) - (b.observed[i] - b.calculated[i]);
                if base.t[i] >= 0.0 && d.is_finite() {
                    s += d * d;
                    n += 1;
                }
            }
            (s / n.max(1) as f64).sqrt()
        })
        .collect()
}

/// Find the spans of every channel; `quant[channel]` is the extra noise in
/// motion ([`quantization_noise`], pooled over runs) and `floor[channel]` a
/// least noise level (for noise-free recordings).
pub fn locate(runs: &[RunAnalysis], quant: &[f64], floor: &[f64]) -> Vec<Span> {
    let Some(first) = runs.first() else { return vec![] };
    let mut out = Vec::new();
    for (ci, ch) in first.channels.iter().enumerate() {
        // Quiet noise level.
        let (mut sq, mut nq) = (0.0, 0usize);
        for r in runs {
            let c = &r.channels[ci];
            for i in 0..r.t.len() {
                let e = c.observed[i] - c.calculated[i];
                if r.t[i] < QUIET_BEFORE && e.is_finite() {
                    sq += e * e;
                    nq += 1;
                }
            }
        }
        if nq < 10 {
            continue;
        }
        let quiet = (sq / nq as f64).sqrt();
        let noise = (quiet * quiet + quant.get(ci).copied().unwrap_or(0.0).powi(2))
            .sqrt()
            .max(floor.get(ci).copied().unwrap_or(0.0))
            .max(1e-300);
        let t_end = runs.iter().filter_map(|r| r.t.last()).fold(0.0f64, |a, b| a.max(*b));
        let mut flagged: Vec<(f64, f64, f64)> = Vec::new(); // (t0, t1, rms)
        let mut w0 = 0.0;
        while w0 < t_end {
            let w1 = w0 + WINDOW_S;
            let (mut s, mut n) = (0.0, 0usize);
            for r in runs {
                let c = &r.channels[ci];
                for i in 0..r.t.len() {
                    let e = c.observed[i] - c.calculated[i];
                    if r.t[i] >= w0 && r.t[i] < w1 && e.is_finite() {
                        s += e * e;
                        n += 1;
                    }
                }
            }
            if n > 5 {
                let rms = (s / n as f64).sqrt();
                if rms > LOCATE_RATIO * noise {
                    flagged.push((w0, w1, rms));
                }
            }
            w0 = w1;
        }
        // Merge adjacent windows.
        let mut spans: Vec<(f64, f64, f64, f64)> = Vec::new(); // t0, t1, sum sq-ish, count
        for (a, b, rms) in flagged {
            match spans.last_mut() {
                Some(last) if (last.1 - a).abs() < 1e-9 => {
                    last.1 = b;
                    last.2 += rms * rms;
                    last.3 += 1.0;
                }
                _ => spans.push((a, b, rms * rms, 1.0)),
            }
        }
        for (t0, t1, ss, cnt) in spans {
            let rms = (ss / cnt).sqrt();
            // What the residual correlates with, pooled over runs in the span.
            let mut res = Vec::new();
            let mut sigs: Vec<(String, Vec<f64>)> = Vec::new();
            let mut names: Vec<String> = Vec::new();
            for (k, j) in first.free_joints.iter().enumerate() {
                names.push(format!("joint {j} rate"));
                names.push(format!("joint {j} torque"));
                let _ = k;
            }
            names.push("base rate".into());
            for n in &names {
                sigs.push((n.clone(), Vec::new()));
            }
            for r in runs {
                let c = &r.channels[ci];
                for i in 0..r.t.len() {
                    if r.t[i] >= t0 && r.t[i] < t1 {
                        res.push(c.observed[i] - c.calculated[i]);
                        let mut s = 0;
                        for k in 0..r.free_joints.len() {
                            sigs[s].1.push(r.q_dot[k][i]);
                            sigs[s + 1].1.push(r.torque[k][i]);
                            s += 2;
                        }
                        sigs[s].1.push(r.theta_dot[i]);
                    }
                }
            }
            let mut correlates: Vec<(String, f64)> = sigs
                .iter()
                .map(|(n, v)| (n.clone(), corr(&res, v)))
                .filter(|(_, c)| c.is_finite())
                .collect();
            correlates.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            correlates.truncate(2);
            out.push(Span {
                channel: ch.id.clone(),
                label: ch.label.clone(),
                unit: ch.unit.clone(),
                t0,
                t1,
                rms,
                noise,
                ratio: rms / noise,
                correlates,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{Channel, RunAnalysis};
    use crate::rng::Rng;

    /// A run of one joint from t = −1 s to 2 s at 100 Hz: the channel's
    /// residual is noise of σ 0.01 plus `planted(t, torque)`; the torque is
    /// a square wave, the joint rate a sine.
    fn run(seed: u64, planted: &dyn Fn(f64, f64) -> f64) -> RunAnalysis {
        let mut rng = Rng::new(seed);
        let t: Vec<f64> = (0..300).map(|i| -1.0 + 0.01 * i as f64 + 0.001).collect();
        let torque: Vec<f64> = t
            .iter()
            .map(|&s| if (s * 10.0).floor() as i64 % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let rate: Vec<f64> = t.iter().map(|&s| (3.0 * s).sin()).collect();
        let calculated: Vec<f64> = t.iter().map(|&s| (5.0 * s).cos()).collect();
        let observed: Vec<f64> = (0..t.len())
            .map(|i| calculated[i] + 0.01 * rng.normal() + planted(t[i], torque[i]))
            .collect();
        let nan = vec![f64::NAN; t.len()];
        RunAnalysis {
            name: format!("run{seed}"),
            source: String::new(),
            q: vec![vec![0.0; t.len()]],
            free_joints: vec![1],
            locks: Vec::new(),
            q_dot: vec![rate],
            theta_dot: vec![0.0; t.len()],
            torque: vec![torque],
            thrust: vec![0.0; t.len()],
            theta_dot_vision: nan.clone(),
            cm_velocity_vision: [nan.clone(), nan],
            channels: vec![Channel {
                id: "q1_dd".into(),
                label: "joint 1".into(),
                unit: "rad/s²".into(),
                observed,
                calculated,
            }],
            notes: Vec::new(),
            t,
        }
    }

    #[test]
    fn a_mismatch_planted_in_one_window_is_located_there_and_correlates_with_its_cause() {
        // A torque-proportional error of 0.1 (10σ of the noise) in
        // 0.6 s ≤ t < 1.0 s: exactly the two windows there are flagged, as one
        // span at a ratio near 10, correlated with the joint's torque.
        let planted = |t: f64, tau: f64| if (0.6..1.0).contains(&t) { 0.1 * tau } else { 0.0 };
        let runs = [run(1, &planted), run(2, &planted)];
        let spans = locate(&runs, &[0.0], &[0.0]);
        assert_eq!(spans.len(), 1, "{spans:?}");
        let s = &spans[0];
        assert!((s.t0 - 0.6).abs() < 1e-9 && (s.t1 - 1.0).abs() < 1e-9, "{s:?}");
        assert!((s.ratio - 10.0).abs() < 2.0, "{}", s.ratio);
        assert_eq!(s.correlates[0].0, "joint 1 torque");
        assert!(s.correlates[0].1 > 0.9, "{:?}", s.correlates);
    }

    #[test]
    fn noise_alone_is_not_located_and_the_quantisation_raises_the_bar() {
        // Without a planted error no window reaches 4× the quiet noise; an
        // error of 0.05 (5σ) throughout the motion is flagged against the
        // quiet noise alone, but not once the quantisation noise of motion
        // (0.03, so 1.6× in all) is added.
        let none = [run(3, &|_, _| 0.0), run(4, &|_, _| 0.0)];
        assert!(locate(&none, &[0.0], &[0.0]).is_empty());
        let moving = |t: f64, tau: f64| if t >= 0.0 { 0.05 * tau } else { 0.0 };
        let runs = [run(5, &moving), run(6, &moving)];
        assert!(!locate(&runs, &[0.0], &[0.0]).is_empty());
        assert!(locate(&runs, &[0.03], &[0.0]).is_empty());
    }
}
