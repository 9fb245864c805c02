//! One run: the controlled phase, the system CM from the pose and the
//! joints, and the thrust check of the run.

use super::*;
use crate::math::{Vec2, rotate, unwrap_angles};
use crate::model::{MAX_JOINTS, Model, Workspace};
use crate::recording::{BaseWrench, Recording};
use crate::rng::Rng;
use serde::Serialize;

/// The thrust check of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunThrust {
    /// Run name.
    pub name: String,
    /// Source file.
    pub source: String,
    /// What came of it.
    pub status: ThrustStatus,
    /// Why, in words (the reason for a run not measured; what was left out
    /// of a measured one).
    pub note: String,
    /// Total mass M the command is divided by (kg).
    pub mass_kg: f64,
    /// The controlled phase, if any.
    pub phase: Option<Phase>,
    /// Fresh poses left out as glitches.
    pub rejected_poses: usize,
    /// Fitted windows left out of the comparison as outliers.
    pub trimmed_windows: usize,
    /// Fitted windows (each a value of x and of y).
    pub windows: usize,
    /// Mean step of the run's lines over the whole run (s): (t_last − t_first)/(lines − 1).
    pub line_step_mean_s: f64,
    /// Median step between fresh stamps (s).
    pub fresh_step_median_s: f64,
    /// Observed against commanded acceleration.
    pub acceleration: Option<RatioFit>,
    /// Observed velocity change over the span against ∫ F/M dt, at the
    /// acceleration's delay.
    pub velocity_change: Option<RatioFit>,
    /// The ratio with other fit windows.
    pub window_sensitivity: Vec<Sensitivity>,
    /// The 99th percentile of |M × acceleration| over the windows used, x
    /// and y together (N): observed, and commanded (through the same fits,
    /// at the fitted delay). An observed peak well below the commanded one
    /// is a thrust that saturates (SPOT's single thruster gives 0.2196 N
    /// along x and 0.2825 N along y) rather than a constant ratio.
    pub force_p99_n: Option<[f64; 2]>,
    /// Why the run is left out of the pooled ratio although it was measured:
    /// the torque-free diagnosis sets it aside as an outlier (its base moves
    /// with no thrust commanded, far beyond what the joint path can cause),
    /// so its thrust ratio would describe whatever moved it, not the
    /// thrusters (issue 20).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub set_aside: Option<String>,
    /// The series for the figure and CSV (not in the JSON).
    #[serde(skip)]
    pub series: Option<ThrustSeries>,
    #[serde(skip)]
    pub(super) parts: Parts,
}

/// A run's sums, kept for pooling.
#[derive(Debug, Clone, Default)]
pub(super) struct Parts {
    pub(super) acceleration: Comparison,
    pub(super) velocity: Comparison,
    pub(super) sensitivity: Vec<Comparison>,
}

impl RunThrust {
    pub(super) fn empty(rec: &Recording, mass: f64, status: ThrustStatus, note: String) -> RunThrust {
        RunThrust {
            name: rec.name.clone(),
            source: rec.source.display().to_string(),
            status,
            note,
            mass_kg: mass,
            phase: None,
            rejected_poses: 0,
            trimmed_windows: 0,
            windows: 0,
            line_step_mean_s: f64::NAN,
            fresh_step_median_s: f64::NAN,
            acceleration: None,
            velocity_change: None,
            window_sensitivity: Vec::new(),
            force_p99_n: None,
            set_aside: None,
            series: None,
            parts: Parts::default(),
        }
    }

    /// Measured and not set aside: a run of the pooled ratio.
    pub fn pooled(&self) -> bool {
        self.ratio().is_some() && self.set_aside.is_none()
    }

    /// The measured ratio, if any.
    pub fn ratio(&self) -> Option<&RatioFit> {
        match self.status {
            ThrustStatus::Measured => self.acceleration.as_ref(),
            _ => None,
        }
    }
}

/// The controlled phase: the longest stretch (by time) of lines with a
/// non-zero commanded force, zero runs of at most `max_zero_gap` s inside
/// it; its first and last lines (both non-zero), or None when no line
/// commands a force.
pub fn controlled_phase(w: &BaseWrench, t: &[f64], max_zero_gap: f64) -> Option<(usize, usize)> {
    let on = |i: usize| {
        let (x, y) = (w.fx[i], w.fy[i]);
        (x.is_finite() && x != 0.0) || (y.is_finite() && y != 0.0)
    };
    let n = t.len().min(w.fx.len()).min(w.fy.len());
    let mut best: Option<(usize, usize)> = None;
    let mut cur: Option<(usize, usize)> = None;
    for i in (0..n).filter(|&i| on(i)) {
        cur = match cur {
            Some((a, b)) if t[i] - t[b] <= max_zero_gap + 1e-9 => Some((a, i)),
            Some(c) => {
                best = longer(best, c, t);
                Some((i, i))
            }
            None => Some((i, i)),
        };
    }
    if let Some(c) = cur {
        best = longer(best, c, t);
    }
    best
}

pub(super) fn longer(a: Option<(usize, usize)>, b: (usize, usize), t: &[f64]) -> Option<(usize, usize)> {
    match a {
        Some(a) if t[a.1] - t[a.0] >= t[b.1] - t[b.0] => Some(a),
        _ => Some(b),
    }
}

/// The joint angles of the model's free joints (1-based in `free`), each
/// held at its last known value where it reads NaN (NaN before the first).
pub(super) fn held_joints(rec: &Recording, free: &[usize]) -> Vec<Vec<f64>> {
    free.iter()
        .map(|&j| {
            let mut last = f64::NAN;
            rec.q[j - 1]
                .iter()
                .map(|&x| {
                    if x.is_finite() {
                        last = x;
                    }
                    last
                })
                .collect()
        })
        .collect()
}

/// [`held_joints`] for other rooms (the thrust model's lagged system CM).
pub fn held_joints_of(rec: &Recording, free: &[usize]) -> Vec<Vec<f64>> {
    held_joints(rec, free)
}

/// The system CM in the Table frame (m) on every line with a fresh pose
/// (NaN elsewhere): r_cm = r₀ − R(θ)·ρ₀(q), ρ₀ the base origin relative to
/// the system CM in link 0 components, with the free joints' angles held at
/// their last known value where they read NaN.
pub fn system_cm(model: &Model, rec: &Recording) -> [Vec<f64>; 2] {
    let free = model.free_joints().to_vec();
    let q = held_joints(rec, &free);
    let theta = unwrap_angles(&rec.theta);
    let n = rec.len();
    let mut out = [vec![f64::NAN; n], vec![f64::NAN; n]];
    let mut ws = Workspace::new();
    let mut qq = [0.0; MAX_JOINTS];
    let origin = model.base_origin();
    let nj = free.len();
    for i in 0..n {
        if !rec.vision_ok(i) || q.iter().any(|v| !v[i].is_finite()) {
            continue;
        }
        for k in 0..nj {
            qq[k] = q[k][i];
        }
        ws.set_configuration(model, &qq[..nj]);
        let rho: Vec2 = rotate(theta[i], ws.position(model, &origin));
        out[0][i] = rec.base_x[i] - rho.x;
        out[1][i] = rec.base_y[i] - rho.y;
    }
    out
}

pub(super) fn median_step(t: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).collect();
    let m = crate::stats::robust::upper_median_in_place(&mut d);
    (!d.is_empty()).then_some(m)
}

/// A stream of the bootstrap for the run named `name`.
pub(super) fn run_seed(seed: u64, name: &str) -> u64 {
    // FNV-1a of the name: the stream does not depend on the order of runs.
    let h = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    Rng::derive(seed, h).next_u64()
}

/// The thrust check of one run: `model` is the run's model (its total mass
/// and the arm's geometry for the system CM).
pub fn analyze_run_thrust(model: &Model, rec: &Recording, opt: &ThrustOptions) -> RunThrust {
    let mass = model.total_mass();
    let Some(w) = rec.wrench.as_ref() else {
        return RunThrust::empty(
            rec,
            mass,
            ThrustStatus::NoControlledPhase,
            "the log records no base wrench".into(),
        );
    };
    let n = rec.len();
    let mut out = RunThrust::empty(rec, mass, ThrustStatus::NoControlledPhase, String::new());
    if n >= 2 {
        out.line_step_mean_s = (rec.t[n - 1] - rec.t[0]) / (n - 1) as f64;
    }
    let fresh_all: Vec<f64> = (0..n).filter(|&i| rec.vision_ok(i)).map(|i| rec.t[i]).collect();
    out.fresh_step_median_s = median_step(&fresh_all).unwrap_or(f64::NAN);
    let Some((first, last)) = controlled_phase(w, &rec.t, opt.max_zero_gap) else {
        out.note = "no line commands a thruster force".into();
        return out;
    };
    // From the first line with every free joint known (the arm's power-on).
    let free = model.free_joints().to_vec();
    let q = held_joints(rec, &free);
    let known = (first..=last).find(|&i| q.iter().all(|v| v[i].is_finite()));
    let Some(first) = known else {
        out.note = "the joint angles are unknown over the whole controlled phase, so the system CM is too".into();
        return out;
    };
    let t_al = rec.realigned_time();
    let nonzero = |i: usize| (w.fx[i].is_finite() && w.fx[i] != 0.0) || (w.fy[i].is_finite() && w.fy[i] != 0.0);
    let cm = system_cm(model, rec);
    let fresh: Vec<usize> = (first..=last).filter(|&i| cm[0][i].is_finite()).collect();
    let phase = Phase {
        first,
        last,
        t_start: t_al[first],
        t_end: t_al[last],
        duration: rec.t[last] - rec.t[first],
        lines: last - first + 1,
        zero_lines: (first..=last).filter(|&i| !nonzero(i)).count(),
        fresh_poses: fresh.len(),
    };
    out.phase = Some(phase.clone());
    out.status = ThrustStatus::TooShort;
    let too_short = |why: String| format!("{why}; measuring needs {}", opt.minimum_text());
    if phase.duration < opt.min_phase() {
        out.note = too_short(format!(
            "the controlled phase lasts {:.2} s ({} lines, {} fresh poses)",
            phase.duration, phase.lines, phase.fresh_poses
        ));
        return out;
    }
    let cmd_path = CommandPath::new(&rec.t, w, mass);
    let delays = opt.delays();
    let t: Vec<f64> = fresh.iter().map(|&i| rec.t[i]).collect();
    let mut prep = Prepared {
        cm: [
            fresh.iter().map(|&i| cm[0][i]).collect(),
            fresh.iter().map(|&i| cm[1][i]).collect(),
        ],
        keep: vec![true; t.len()],
        t0: rec.t[first],
        t1: rec.t[last],
        cmd: delays
            .iter()
            .map(|d| [0, 1].map(|ax| t.iter().map(|&s| cmd_path.at(ax, s - d)).collect()))
            .collect(),
        t,
    };
    // Glitches: poses far from their own window's fit.
    let flagged = flag_glitches(&mut prep, opt);
    out.rejected_poses = flagged;
    let main = fit_windows(&prep, opt.window, opt, delays.len());
    out.windows = main.t.len();
    if main.blocks < opt.min_blocks {
        out.note = too_short(format!(
            "only {} usable block(s) of {} s in a controlled phase of {:.1} s ({} fitted windows)",
            main.blocks,
            opt.block,
            phase.duration,
            main.t.len()
        ));
        return out;
    }
    let seed = run_seed(opt.seed, &rec.name);
    let Some((acc, vel, d, used)) = fit_trimmed(&main, &delays, opt, Spread::Bootstrap(opt.bootstrap, seed)) else {
        out.status = ThrustStatus::NotMeasurable;
        out.note = format!(
            "the commanded force does not vary within the {} s blocks: a constant force cannot be told from a steady disturbance (the table's tilt), which each block's intercept takes up",
            opt.block
        );
        return out;
    };
    out.trimmed_windows = used.iter().filter(|u| !**u).count();
    out.velocity_change = vel.as_ref().map(|v| v.0.clone());
    out.status = ThrustStatus::Measured;
    out.note = format!(
        "{} fresh poses in {:.1} s of controlled phase ({} lines commanding zero force kept); {} poses left out as glitches (> {} robust σ from their window's fit) and {} of {} windows as outliers of the comparison (> {} robust σ from the fitted line)",
        phase.fresh_poses,
        phase.duration,
        phase.zero_lines,
        flagged,
        opt.outlier_sigmas,
        out.trimmed_windows,
        main.t.len(),
        opt.residual_sigmas
    );
    out.acceleration = Some(acc.0);
    let t_align = rec.t[rec.align.min(n - 1)];
    out.series = Some(ThrustSeries {
        t: main.t.iter().map(|s| s - t_align).collect(),
        observed: main.obs.clone(),
        commanded: main.cmd[d].clone(),
        block: main.block.clone(),
        used,
    });
    out.force_p99_n = out.series.as_ref().map(|ser| {
        [&ser.observed, &ser.commanded].map(|v| {
            let mut f: Vec<f64> = (0..ser.t.len())
                .filter(|&i| ser.used[i])
                .flat_map(|i| [v[0][i], v[1][i]])
                .map(|a| (mass * a).abs())
                .collect();
            percentile(&mut f, 0.99)
        })
    });
    let mut parts = Parts {
        acceleration: acc.1,
        velocity: vel.map(|v| v.1).unwrap_or_default(),
        sensitivity: Vec::new(),
    };
    sensitivity(&mut out, &mut parts, &prep, opt, &delays);
    out.parts = parts;
    out
}

/// Leave out the poses more than [`ThrustOptions::outlier_sigmas`] robust
/// σ from their own window's fit (glitches); returns how many.
fn flag_glitches(prep: &mut Prepared, opt: &ThrustOptions) -> usize {
    let pass = windows(&prep.t, &prep.keep, prep.t0, prep.t1, opt.window, opt.min_window_poses);
    let mut flagged = 0;
    if !pass.is_empty() {
        let res: Vec<[f64; 2]> = pass
            .iter()
            .map(|w| [0, 1].map(|ax| prep.cm[ax][w.centre] - dot(&w.w0, &w.idx, &prep.cm[ax])))
            .collect();
        let sig: [f64; 2] = [0, 1].map(|ax| {
            let mut v: Vec<f64> = res.iter().map(|r| r[ax]).collect();
            robust_sigma(&mut v).max(POSITION_FLOOR)
        });
        for (w, r) in pass.iter().zip(&res) {
            if (0..2).any(|ax| r[ax].abs() > opt.outlier_sigmas * sig[ax]) {
                prep.keep[w.centre] = false;
                flagged += 1;
            }
        }
    }
    flagged
}

/// The ratio and the delay refitted with each of the sensitivity windows.
fn sensitivity(out: &mut RunThrust, parts: &mut Parts, prep: &Prepared, opt: &ThrustOptions, delays: &[f64]) {
    for &wd in &opt.sensitivity_windows {
        let f = fit_windows(prep, wd, opt, delays.len());
        let r = if f.blocks >= opt.min_blocks {
            fit_trimmed(&f, delays, opt, Spread::Jackknife)
        } else {
            None
        };
        out.window_sensitivity.push(Sensitivity {
            window_s: wd,
            ratio: r.as_ref().map_or(f64::NAN, |r| r.0.0.ratio),
            delay_s: r.as_ref().map_or(f64::NAN, |r| r.0.0.delay_s),
        });
        parts.sensitivity.push(r.map(|r| r.0.1).unwrap_or_default());
    }
}

/// A fit and the sums it was made from.
pub(super) type FitParts = (RatioFit, Comparison);

/// Fit the acceleration comparison of `f`, leave out the windows more than
/// [`ThrustOptions::residual_sigmas`] robust σ from the fitted line and fit
/// again (delay re-searched); then the velocity change at that delay.
/// Returns the two fits, the delay's index and the windows kept.
#[allow(clippy::type_complexity)]
pub(super) fn fit_trimmed(
    f: &Fitted,
    delays: &[f64],
    opt: &ThrustOptions,
    spread: Spread,
) -> Option<(FitParts, Option<FitParts>, usize, Vec<bool>)> {
    let all = vec![true; f.t.len()];
    let (acc0, _) = f.sums(&all);
    let (first, d0) = fit(&acc0, &acc0.centred(), delays, None, Spread::Bootstrap(0, 0), "m/s²")?;
    let used = f.trim(&acc0, d0, first.ratio, opt.residual_sigmas);
    let (acc, vel) = f.sums(&used);
    let (a, d) = fit(&acc, &acc.centred(), delays, None, spread, "m/s²")?;
    let vspread = match spread {
        Spread::Bootstrap(n, seed) => Spread::Bootstrap(n, seed ^ 1),
        s => s,
    };
    let v = fit(&vel, &vel.centred(), delays, Some(d), vspread, "m/s").map(|(v, _)| (v, vel));
    Some(((a, acc), v, d, used))
}
