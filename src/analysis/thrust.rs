//! The thruster-controlled phase (issue 11): does the thrust delivered
//! match the thrust commanded?
//!
//! A log that records the commanded wrench on the base (SPOT's
//! `RED_Fx_Sat_N`, `RED_Fy_Sat_N`, Table frame, [`BaseWrench`]) but no motor
//! current cannot be given the chapter-4 analysis; it can be given chapter
//! 4's thruster experiment instead. The only external force on the vehicle
//! is the thrust, so the **system** CM accelerates at F/M whatever the arm
//! does. This module compares the system-CM acceleration observed by the
//! position system with the commanded force divided by the total mass M
//! ([`Model::total_mass`]), both in the Table frame, and fits the ratio
//! delivered / commanded.
//!
//! Per run ([`analyze_run_thrust`]):
//!
//! 1. **The controlled phase** ([`controlled_phase`]): the longest stretch
//!    of lines with a non-zero commanded force, zero gaps of at most
//!    [`ThrustOptions::max_zero_gap`] inside it (a thruster deadband; those
//!    lines command zero and are kept), from the first line with known joint
//!    angles on.
//! 2. **The system CM** ([`system_cm`]): r_cm = r₀ − R(θ)·ρ₀(q), with ρ₀
//!    the base origin relative to the system CM in link 0 components (as
//!    [`super::analyze_run`] computes it), from the pose on every line with
//!    a fresh stamp and the joint angles of that line (the last known angles
//!    where a joint reads NaN).
//! 3. **The observed acceleration**: at each fresh pose of the phase, the
//!    curvature of a least-squares quadratic in real time, over the fresh
//!    poses within ± W/2 ([`ThrustOptions::window`], 1 s: about 16 poses),
//!    with at least [`ThrustOptions::min_window_poses`] poses and 3 on each
//!    side; poses more than [`ThrustOptions::outlier_sigmas`] robust σ from
//!    their own window's fit are position-system glitches and are left out
//!    (one pass). The slope of the same fit gives the velocity.
//! 4. **The commanded acceleration, smoothed the same way**: F/M held over
//!    each line (from its time to the next line's), integrated twice
//!    exactly into a "commanded position", sampled at the *same* stamps
//!    shifted by a delay d and passed through the *same* fits. Both sides
//!    then have the same smoothing kernel and the same time base.
//! 5. **The ratio**: the least-squares slope of observed on commanded
//!    acceleration, x and y pooled, with an intercept per axis and per
//!    block of [`ThrustOptions::block`] seconds: a steady acceleration the
//!    command does not explain (the table's tilt under the vehicle's slowly
//!    changing position, drag of the air pads) is not the thrust's, and the
//!    controller, which fights it, would otherwise bias the slope.
//! 6. **The delay**: the position system lags (the pose trails the encoders
//!    by ~0.4 s at a motion's start on SPOT) and thrusters take time to act:
//!    d is searched over 0 to [`ThrustOptions::max_delay`] in steps of
//!    [`ThrustOptions::delay_step`] and the one with the least residual is
//!    kept; the ratio is reported at that delay (and at d = 0).
//! 7. **The velocity change**: the same comparison on v(t + D) − v(t) for
//!    D = [`ThrustOptions::velocity_span`] (2 s) against ∫ F/M dt over the
//!    same interval (through the same fits), at the acceleration's delay:
//!    less noisy than the curvature, and sensitive to slower content.
//! 8. **Uncertainty**: the samples overlap (each window holds ~16 poses)
//!    and the residuals are correlated over seconds, so the line count says
//!    nothing about the error. σ comes from a block bootstrap
//!    ([`ThrustOptions::bootstrap`] resamplings of the blocks, delay
//!    re-searched each time). Across runs, the pooled ratio (a common slope
//!    at a common delay, each run keeping its own intercepts) has its σ from
//!    a jackknife over runs ([`pool`]).
//!
//! **Too short to measure.** A run needs at least
//! [`ThrustOptions::min_blocks`] blocks of [`ThrustOptions::block`] s, each
//! with [`ThrustOptions::min_windows_per_block`] fitted windows: with the
//! defaults a controlled phase of at least 1 s (the longest delay tried:
//! the windows start that far into the phase, so that every delay is tried
//! on the same windows) + W + 4 × 5 s = 22 s (about 350 fresh poses). Below that a ratio could be printed but its σ could not be
//! trusted, so the run says "too short to measure" instead ([`ThrustStatus`]).
//!
//! **Time stamps** ([`TIME_BASE`]): only poses with a fresh stamp enter the
//! fits, each at its own stamp; the fits are in real time, never by line
//! index; a constant offset between the stamps and the command is the
//! fitted delay.

use crate::math::{Vec2, rotate, unwrap_angles};
use crate::model::{MAX_JOINTS, Model, Workspace};
use crate::recording::{BaseWrench, Recording};
use crate::rng::Rng;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// How the time stamps were handled, in words (written into `thrust.json`
/// as `"time_base"` and into the summary).
pub const TIME_BASE: &str = "PhaseSpace stamps its poses at about 16 Hz while the logger writes lines at 20 Hz: a line that repeats the previous stamp holds the pose of the line before (the reader reads that pose as a dropout) and the lines between two stamps are spread evenly in time. Only poses with a fresh stamp enter the position fits, each at its own stamp (the time of the pose itself); the stamps are never replaced by line indices. The observed CM acceleration at a fresh pose is the curvature of a least-squares quadratic in time over the fresh poses within the window centred on it (poses more than the outlier threshold from their window's fit are left out). The commanded force is held over each line from its time to the next line's, integrated twice exactly, sampled at the same fresh stamps shifted back by a delay and passed through the same fits, so that both sides share the smoothing and the time base; a constant offset between the stamps and the command (the position system's latency, the valves', and the age of the pose at its line, 0 to one PhaseSpace step) is the fitted delay, searched on a grid, on windows that start the longest delay into the controlled phase so that every delay sees the same windows. Over a whole run the stamps advance by the mean line step reported per run (0.05 s for SPOT's 20-Hz logger), so the time scale itself is not in doubt; line-to-line jitter is averaged over the window.";

/// Default fit window W (s): about 16 fresh poses at PhaseSpace's 16 Hz.
pub const DEFAULT_WINDOW: f64 = 1.0;

/// The analysis choices of the thrust check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThrustOptions {
    /// Duration of each local quadratic fit, centred on its pose (s).
    pub window: f64,
    /// Other windows the ratio is also given for, to show how much it
    /// depends on the smoothing (s).
    pub sensitivity_windows: Vec<f64>,
    /// Block length (s): one intercept per axis and block, and the unit the
    /// bootstrap resamples.
    pub block: f64,
    /// Least number of usable blocks for a measured ratio.
    pub min_blocks: usize,
    /// Least number of fitted windows for a block to be usable.
    pub min_windows_per_block: usize,
    /// Least number of fresh poses in one window.
    pub min_window_poses: usize,
    /// Longest run of zero-force lines inside the controlled phase (s).
    pub max_zero_gap: f64,
    /// Largest delay of the observed acceleration behind the command tried
    /// (s). The fitted windows start this long into the controlled phase, so
    /// that every delay is tried on the same windows and commands.
    pub max_delay: f64,
    /// Step of the delay grid (s).
    pub delay_step: f64,
    /// A pose further than this many robust σ from its window's fit is a
    /// glitch and is left out.
    pub outlier_sigmas: f64,
    /// A window whose observed acceleration is further than this many
    /// robust σ from the fitted line (a jump of the position system, which
    /// no single-pose test catches) is left out, and the fit is made again.
    pub residual_sigmas: f64,
    /// Span D of the velocity-change comparison (s).
    pub velocity_span: f64,
    /// Number of bootstrap resamplings.
    pub bootstrap: usize,
    /// Seed of the bootstrap (each run derives its own stream from its name).
    pub seed: u64,
}

impl Default for ThrustOptions {
    fn default() -> Self {
        ThrustOptions {
            window: DEFAULT_WINDOW,
            sensitivity_windows: vec![0.5, 2.0],
            block: 5.0,
            min_blocks: 4,
            min_windows_per_block: 20,
            min_window_poses: 8,
            max_zero_gap: 2.0,
            max_delay: 1.0,
            delay_step: 0.025,
            outlier_sigmas: 6.0,
            residual_sigmas: 5.0,
            velocity_span: 2.0,
            bootstrap: 1000,
            seed: 0x7468_7275_7374,
        }
    }
}

impl ThrustOptions {
    /// The shortest controlled phase that can be measured (s):
    /// max_delay + W + min_blocks × block (the windows start `max_delay`
    /// into the phase, see [`ThrustOptions::max_delay`]).
    pub fn min_phase(&self) -> f64 {
        self.max_delay + self.window + self.min_blocks as f64 * self.block
    }

    /// The delay grid (s).
    pub fn delays(&self) -> Vec<f64> {
        let n = (self.max_delay / self.delay_step).round().max(0.0) as usize;
        (0..=n).map(|k| k as f64 * self.delay_step).collect()
    }

    /// The minimum in words.
    pub fn minimum_text(&self) -> String {
        format!(
            "a controlled phase of at least {:.0} s (the {} s of the longest delay tried, the {} s fit window and {} blocks of {} s, each with at least {} fitted windows of at least {} fresh poses): fewer blocks leave the block bootstrap's σ untrustworthy",
            self.min_phase(),
            self.max_delay,
            self.window,
            self.min_blocks,
            self.block,
            self.min_windows_per_block,
            self.min_window_poses
        )
    }
}

/// What came of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrustStatus {
    /// A ratio was measured.
    Measured,
    /// There is a controlled phase, too short to measure.
    TooShort,
    /// The controlled phase is long enough, but the commanded force does
    /// not vary within the blocks (a constant force cannot be told from a
    /// steady disturbance such as the table's tilt).
    NotMeasurable,
    /// No line commands a force (or the log has no wrench).
    NoControlledPhase,
}

impl ThrustStatus {
    /// In words, as the terminal and the summary say it.
    pub fn text(self) -> &'static str {
        match self {
            ThrustStatus::Measured => "measured",
            ThrustStatus::TooShort => "too short to measure",
            ThrustStatus::NotMeasurable => "not measurable",
            ThrustStatus::NoControlledPhase => "no controlled phase",
        }
    }
}

/// The controlled phase of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Phase {
    /// 0-based index of its first line in the recording.
    pub first: usize,
    /// 0-based index of its last line.
    pub last: usize,
    /// Its start, s from the alignment line (the arm's power-on for SPOT).
    pub t_start: f64,
    /// Its end, s from the alignment line.
    pub t_end: f64,
    /// Its duration (s).
    pub duration: f64,
    /// Lines in it.
    pub lines: usize,
    /// Lines in it that command zero force (the deadband).
    pub zero_lines: usize,
    /// Lines in it with a fresh pose.
    pub fresh_poses: usize,
}

/// One comparison (acceleration, or velocity change) of one run, or pooled.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RatioFit {
    /// Unit of the compared values (`m/s²` or `m/s`).
    pub unit: String,
    /// Delivered / commanded: the slope of observed on commanded, x and y
    /// pooled, at the delay below.
    pub ratio: f64,
    /// Its standard error (block bootstrap within a run; jackknife over
    /// runs when pooled).
    pub ratio_sigma: f64,
    /// The delay of observed behind commanded the ratio is taken at (s).
    pub delay_s: f64,
    /// Its standard error (s); NaN where the delay was not searched.
    pub delay_sigma_s: f64,
    /// The ratio at zero delay.
    pub ratio_at_zero_delay: f64,
    /// RMS of observed − (ratio × commanded + intercepts).
    pub residual_rms: f64,
    /// RMS of the observed values about their block means.
    pub observed_rms: f64,
    /// RMS of the commanded values about their block means.
    pub commanded_rms: f64,
    /// Share of the observed variance (about the block means) the command explains.
    pub explained: f64,
    /// RMS of the per-block intercepts: the steady part the command does not explain.
    pub intercept_rms: f64,
    /// Values compared (x and y counted apart).
    pub values: usize,
    /// Blocks (or runs, when pooled) they fall in.
    pub units: usize,
}

/// The ratio for another fit window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// Fit window (s).
    pub window_s: f64,
    /// Ratio at its best delay.
    pub ratio: f64,
    /// That delay (s).
    pub delay_s: f64,
}

/// The series of a run for its figure and CSV: at every fitted window.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ThrustSeries {
    /// Time of the window's centre, s from the alignment line.
    pub t: Vec<f64>,
    /// Observed system-CM acceleration, Table x and y (m/s²).
    pub observed: [Vec<f64>; 2],
    /// Commanded F/M through the same fits, at the fitted delay (m/s²).
    pub commanded: [Vec<f64>; 2],
    /// The block each window is in.
    pub block: Vec<usize>,
    /// Whether the window entered the comparison (false: an outlier).
    pub used: Vec<bool>,
}

/// Sums of one block and axis at one delay.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Sums {
    n: f64,
    o: f64,
    c: f64,
    oo: f64,
    oc: f64,
    cc: f64,
}

impl Sums {
    fn add(&mut self, o: f64, c: f64) {
        self.n += 1.0;
        self.o += o;
        self.c += c;
        self.oo += o * o;
        self.oc += o * c;
        self.cc += c * c;
    }

    /// Centred on the block's means.
    fn centred(&self) -> Centred {
        if self.n < 2.0 {
            return Centred::default();
        }
        Centred {
            n: self.n,
            sxy: self.oc - self.o * self.c / self.n,
            sxx: self.cc - self.c * self.c / self.n,
            syy: self.oo - self.o * self.o / self.n,
        }
    }
}

/// Centred cross-products, to be summed over blocks, axes and runs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Centred {
    n: f64,
    sxy: f64,
    sxx: f64,
    syy: f64,
}

impl std::ops::AddAssign for Centred {
    fn add_assign(&mut self, o: Centred) {
        self.n += o.n;
        self.sxy += o.sxy;
        self.sxx += o.sxx;
        self.syy += o.syy;
    }
}

impl Centred {
    fn slope(&self) -> f64 {
        if self.sxx > 0.0 { self.sxy / self.sxx } else { f64::NAN }
    }

    fn rss(&self) -> f64 {
        if self.sxx > 0.0 {
            (self.syy - self.sxy * self.sxy / self.sxx).max(0.0)
        } else {
            self.syy
        }
    }
}

/// A comparison's sums: `raw[unit][delay][axis]`, a unit being a block of
/// one run.
#[derive(Debug, Clone, Default, PartialEq)]
struct Comparison {
    raw: Vec<Vec<[Sums; 2]>>,
}

impl Comparison {
    /// Centred sums per unit and delay (the two axes centred apart, then added).
    fn centred(&self) -> Vec<Vec<Centred>> {
        self.raw
            .iter()
            .map(|b| {
                b.iter()
                    .map(|ax| {
                        let mut c = ax[0].centred();
                        c += ax[1].centred();
                        c
                    })
                    .collect()
            })
            .collect()
    }

    /// RMS of the per-unit, per-axis intercepts at delay `d` and slope `k`.
    fn intercept_rms(&self, d: usize, k: f64) -> f64 {
        let (mut s, mut n) = (0.0, 0.0);
        for b in &self.raw {
            for ax in &b[d] {
                if ax.n >= 2.0 {
                    let i = (ax.o - k * ax.c) / ax.n;
                    s += i * i;
                    n += 1.0;
                }
            }
        }
        if n > 0.0 { (s / n).sqrt() } else { f64::NAN }
    }
}

/// The best delay of summed units (least residual), or the `fixed` one.
fn best(
    units: &[Vec<Centred>],
    pick: impl Iterator<Item = usize>,
    n_delays: usize,
    fixed: Option<usize>,
) -> (usize, Vec<Centred>) {
    let mut tot = vec![Centred::default(); n_delays];
    for u in pick {
        for (t, c) in tot.iter_mut().zip(&units[u]) {
            *t += *c;
        }
    }
    let d = fixed.unwrap_or_else(|| {
        (0..n_delays)
            .filter(|&d| tot[d].sxx > 0.0)
            .min_by(|&a, &b| tot[a].rss().total_cmp(&tot[b].rss()))
            .unwrap_or(0)
    });
    (d, tot)
}

fn std_dev(v: &[f64]) -> f64 {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// How σ is found from the units.
#[derive(Debug, Clone, Copy)]
enum Spread {
    /// Bootstrap of the units (blocks), `n` resamplings.
    Bootstrap(usize, u64),
    /// Jackknife over the units (runs).
    Jackknife,
}

/// Below this RMS about the block means (m/s², or m/s for the velocity
/// change) the command does not vary: rounding, not a signal to fit.
const MIN_COMMANDED_RMS: f64 = 1e-7;

/// Fit a comparison: ratio, delay, their σ and the residual statistics.
fn fit(
    cmp: &Comparison,
    units: &[Vec<Centred>],
    delays: &[f64],
    fixed: Option<usize>,
    spread: Spread,
    unit: &str,
) -> Option<(RatioFit, usize)> {
    let nu = units.len();
    let nd = delays.len();
    if nu == 0 || nd == 0 {
        return None;
    }
    let (d, tot) = best(units, 0..nu, nd, fixed);
    let c = tot[d];
    if c.sxx.is_nan() || c.sxx <= c.n * MIN_COMMANDED_RMS * MIN_COMMANDED_RMS || c.n < 3.0 {
        return None;
    }
    let k = c.slope();
    let (ks, ds): (Vec<f64>, Vec<f64>) = match spread {
        Spread::Bootstrap(n, seed) => {
            let mut rng = Rng::new(seed);
            (0..n)
                .map(|_| {
                    let pick: Vec<usize> = (0..nu)
                        .map(|_| ((rng.uniform() * nu as f64) as usize).min(nu - 1))
                        .collect();
                    let (bd, bt) = best(units, pick.into_iter(), nd, fixed);
                    (bt[bd].slope(), delays[bd])
                })
                .unzip()
        }
        Spread::Jackknife => (0..nu)
            .map(|leave| {
                let (bd, bt) = best(units, (0..nu).filter(|&u| u != leave), nd, fixed);
                (bt[bd].slope(), delays[bd])
            })
            .unzip(),
    };
    let scale = match spread {
        Spread::Bootstrap(..) => 1.0,
        Spread::Jackknife => (nu as f64 - 1.0) / (nu as f64).sqrt().max(1.0),
    };
    // The jackknife's σ is √((n−1)/n Σ(θ₋ᵢ − θ̄)²) = (n−1)/√n × sd(θ₋ᵢ).
    let sigma = |v: &[f64]| {
        if nu < 2 { f64::NAN } else { scale * std_dev(v) }
    };
    let zero = best(units, 0..nu, nd, Some(0)).1[0];
    Some((
        RatioFit {
            unit: unit.into(),
            ratio: k,
            ratio_sigma: sigma(&ks),
            delay_s: delays[d],
            delay_sigma_s: if fixed.is_some() { f64::NAN } else { sigma(&ds) },
            ratio_at_zero_delay: zero.slope(),
            residual_rms: (c.rss() / c.n).sqrt(),
            observed_rms: (c.syy / c.n).sqrt(),
            commanded_rms: (c.sxx / c.n).sqrt(),
            explained: if c.syy > 0.0 { 1.0 - c.rss() / c.syy } else { f64::NAN },
            intercept_rms: cmp.intercept_rms(d, k),
            values: c.n as usize,
            units: nu,
        },
        d,
    ))
}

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
    /// The series for the figure and CSV (not in the JSON).
    #[serde(skip)]
    pub series: Option<ThrustSeries>,
    #[serde(skip)]
    parts: Parts,
}

/// A run's sums, kept for pooling.
#[derive(Debug, Clone, Default)]
struct Parts {
    acceleration: Comparison,
    velocity: Comparison,
    sensitivity: Vec<Comparison>,
}

impl RunThrust {
    fn empty(rec: &Recording, mass: f64, status: ThrustStatus, note: String) -> RunThrust {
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
            series: None,
            parts: Parts::default(),
        }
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

fn longer(a: Option<(usize, usize)>, b: (usize, usize), t: &[f64]) -> Option<(usize, usize)> {
    match a {
        Some(a) if t[a.1] - t[a.0] >= t[b.1] - t[b.0] => Some(a),
        _ => Some(b),
    }
}

/// The joint angles of the model's free joints (1-based in `free`), each
/// held at its last known value where it reads NaN (NaN before the first).
fn held_joints(rec: &Recording, free: &[usize]) -> Vec<Vec<f64>> {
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

/// The commanded acceleration F/M held over each line, integrated exactly.
struct CommandPath {
    t: Vec<f64>,
    a: [Vec<f64>; 2],
    v: [Vec<f64>; 2],
    x: [Vec<f64>; 2],
}

impl CommandPath {
    fn new(t: &[f64], w: &BaseWrench, mass: f64) -> CommandPath {
        let n = t.len();
        let f = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| if x.is_finite() { x / mass } else { 0.0 }).collect() };
        let a = [f(&w.fx), f(&w.fy)];
        let mut v = [vec![0.0; n], vec![0.0; n]];
        let mut x = [vec![0.0; n], vec![0.0; n]];
        for ax in 0..2 {
            for i in 0..n.saturating_sub(1) {
                let dt = t[i + 1] - t[i];
                x[ax][i + 1] = x[ax][i] + v[ax][i] * dt + 0.5 * a[ax][i] * dt * dt;
                v[ax][i + 1] = v[ax][i] + a[ax][i] * dt;
            }
        }
        CommandPath { t: t.to_vec(), a, v, x }
    }

    /// The commanded position at time `tau`.
    fn at(&self, ax: usize, tau: f64) -> f64 {
        let k = self.t.partition_point(|&t| t <= tau);
        if k == 0 {
            return self.x[ax][0] + self.v[ax][0] * (tau - self.t[0]);
        }
        let k = k - 1;
        let h = tau - self.t[k];
        self.x[ax][k] + self.v[ax][k] * h + 0.5 * self.a[ax][k] * h * h
    }
}

/// One local quadratic fit: the poses it uses (indices into the fresh
/// list) and the weights that give the value, the velocity and the
/// acceleration at its centre.
struct Window {
    centre: usize,
    idx: Vec<usize>,
    w0: Vec<f64>,
    wv: Vec<f64>,
    wa: Vec<f64>,
}

/// The local quadratic fit centred at `tc` over the poses `idx` (times `t`).
fn window_weights(t: &[f64], idx: &[usize], tc: f64, width: f64) -> Option<[Vec<f64>; 3]> {
    let mut nm = nalgebra::Matrix3::<f64>::zeros();
    let rows: Vec<nalgebra::Vector3<f64>> = idx
        .iter()
        .map(|&i| {
            let u = (t[i] - tc) / width;
            nalgebra::Vector3::new(1.0, u, 0.5 * u * u)
        })
        .collect();
    for r in &rows {
        nm += r * r.transpose();
    }
    let inv = nm.try_inverse()?;
    let mut out = [
        Vec::with_capacity(idx.len()),
        Vec::with_capacity(idx.len()),
        Vec::with_capacity(idx.len()),
    ];
    for r in &rows {
        let c = inv * r;
        out[0].push(c[0]);
        out[1].push(c[1] / width);
        out[2].push(c[2] / (width * width));
    }
    Some(out)
}

/// The windows centred on each usable fresh pose: the window lies inside
/// the phase `[t0, t1]`, holds at least `min_poses` poses and 3 each side.
fn windows(t: &[f64], keep: &[bool], t0: f64, t1: f64, width: f64, min_poses: usize) -> Vec<Window> {
    let half = width / 2.0;
    let n = t.len();
    let mut out = Vec::new();
    let (mut lo, mut hi) = (0usize, 0usize);
    for c in 0..n {
        if !keep[c] || t[c] - half < t0 - 1e-9 || t[c] + half > t1 + 1e-9 {
            continue;
        }
        while lo < n && t[lo] < t[c] - half - 1e-9 {
            lo += 1;
        }
        hi = hi.max(lo);
        while hi < n && t[hi] <= t[c] + half + 1e-9 {
            hi += 1;
        }
        let idx: Vec<usize> = (lo..hi).filter(|&i| keep[i]).collect();
        let before = idx.iter().filter(|&&i| t[i] < t[c]).count();
        let after = idx.iter().filter(|&&i| t[i] > t[c]).count();
        if idx.len() < min_poses || before < 3 || after < 3 {
            continue;
        }
        if let Some([w0, wv, wa]) = window_weights(t, &idx, t[c], width) {
            out.push(Window {
                centre: c,
                idx,
                w0,
                wv,
                wa,
            });
        }
    }
    out
}

fn dot(w: &[f64], idx: &[usize], x: &[f64]) -> f64 {
    w.iter().zip(idx).map(|(w, &i)| w * x[i]).sum()
}

/// Median absolute deviation × 1.4826 (a robust σ).
fn robust_sigma(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let med = *v.select_nth_unstable_by(mid, f64::total_cmp).1;
    let mut d: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
    let m = *d.select_nth_unstable_by(mid, f64::total_cmp).1;
    1.4826 * m
}

/// The `p` quantile of `v` (nearest rank; NaN when empty).
fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The position floor of the robust σ (m): SPOT's logs give positions to
/// 10 µm, and a still vehicle has a MAD of 0.
const POSITION_FLOOR: f64 = 1e-5;

/// A run prepared for the fits: the fresh poses of the phase, their system
/// CM, and the commanded positions at their stamps for every delay.
struct Prepared {
    /// Fresh stamps (s, the recording's time).
    t: Vec<f64>,
    /// System CM at them.
    cm: [Vec<f64>; 2],
    /// Not a glitch.
    keep: Vec<bool>,
    /// Phase bounds (s).
    t0: f64,
    t1: f64,
    /// Commanded position at each delay, `x[delay][axis][pose]`.
    cmd: Vec<[Vec<f64>; 2]>,
}

/// The fitted windows of one window width: per window, the observed and
/// the commanded (per delay) acceleration and velocity, and the pairs of
/// windows the velocity change is taken over.
struct Fitted {
    /// Window centres' times (s, the recording's time).
    t: Vec<f64>,
    /// The block of each window (usable blocks only, renumbered from 0).
    block: Vec<usize>,
    /// Observed acceleration, `obs[axis][window]`.
    obs: [Vec<f64>; 2],
    /// Commanded acceleration through the same fit, `cmd[delay][axis][window]`.
    cmd: Vec<[Vec<f64>; 2]>,
    /// Observed velocity, `v_obs[axis][window]`.
    v_obs: [Vec<f64>; 2],
    /// Commanded velocity, `v_cmd[delay][axis][window]` (up to a constant).
    v_cmd: Vec<[Vec<f64>; 2]>,
    /// Pairs (j, k) of windows `velocity_span` apart, in j's block.
    pairs: Vec<(usize, usize)>,
    /// Usable blocks.
    blocks: usize,
}

impl Fitted {
    /// The acceleration and velocity-change sums over the windows `use_w`.
    fn sums(&self, use_w: &[bool]) -> (Comparison, Comparison) {
        let nd = self.cmd.len();
        let mut acc = Comparison {
            raw: vec![vec![[Sums::default(); 2]; nd]; self.blocks],
        };
        let mut vel = acc.clone();
        for (i, &b) in self.block.iter().enumerate() {
            if !use_w[i] {
                continue;
            }
            for ax in 0..2 {
                for d in 0..nd {
                    acc.raw[b][d][ax].add(self.obs[ax][i], self.cmd[d][ax][i]);
                }
            }
        }
        for &(j, k) in &self.pairs {
            if !(use_w[j] && use_w[k]) {
                continue;
            }
            let b = self.block[j];
            for ax in 0..2 {
                let o = self.v_obs[ax][k] - self.v_obs[ax][j];
                for d in 0..nd {
                    vel.raw[b][d][ax].add(o, self.v_cmd[d][ax][k] - self.v_cmd[d][ax][j]);
                }
            }
        }
        (acc, vel)
    }

    /// Windows whose residual from the fit (`k` × commanded at delay `d`
    /// plus the block intercepts of `cmp`) is within `sigmas` robust σ.
    fn trim(&self, cmp: &Comparison, d: usize, k: f64, sigmas: f64) -> Vec<bool> {
        let n = self.t.len();
        let res: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                [0, 1].map(|ax| {
                    let s = &cmp.raw[self.block[i]][d][ax];
                    let b = if s.n > 0.0 { (s.o - k * s.c) / s.n } else { 0.0 };
                    self.obs[ax][i] - k * self.cmd[d][ax][i] - b
                })
            })
            .collect();
        let sig: [f64; 2] = [0, 1].map(|ax| {
            let mut v: Vec<f64> = res.iter().map(|r| r[ax]).collect();
            robust_sigma(&mut v)
        });
        res.iter()
            .map(|r| (0..2).all(|ax| r[ax].abs().partial_cmp(&(sigmas * sig[ax])) != Some(std::cmp::Ordering::Greater)))
            .collect()
    }
}

fn fit_windows(p: &Prepared, width: f64, opt: &ThrustOptions, n_delays: usize) -> Fitted {
    // The windows start `max_delay` into the phase, so that at every delay
    // tried the same windows see commands of the phase only: the delay
    // search compares like with like, and the switch-on step of the
    // thrusters cannot pass for a varying command.
    let start = p.t0 + opt.max_delay;
    let ws = windows(&p.t, &p.keep, start, p.t1, width, opt.min_window_poses);
    // Blocks from the first possible centre; only blocks with enough windows.
    let origin = start + width / 2.0;
    let raw_block: Vec<usize> = ws
        .iter()
        .map(|w| ((p.t[w.centre] - origin) / opt.block).floor().max(0.0) as usize)
        .collect();
    let nb = raw_block.iter().max().map_or(0, |b| b + 1);
    let mut count = vec![0usize; nb];
    for &b in &raw_block {
        count[b] += 1;
    }
    let mut renumber = vec![None; nb];
    let mut blocks = 0;
    for (b, &c) in count.iter().enumerate() {
        if c >= opt.min_windows_per_block {
            renumber[b] = Some(blocks);
            blocks += 1;
        }
    }
    let mut f = Fitted {
        t: Vec::new(),
        block: Vec::new(),
        obs: [Vec::new(), Vec::new()],
        cmd: vec![[Vec::new(), Vec::new()]; n_delays],
        v_obs: [Vec::new(), Vec::new()],
        v_cmd: vec![[Vec::new(), Vec::new()]; n_delays],
        pairs: Vec::new(),
        blocks,
    };
    for (k, w) in ws.iter().enumerate() {
        let Some(b) = renumber[raw_block[k]] else { continue };
        f.t.push(p.t[w.centre]);
        f.block.push(b);
        for ax in 0..2 {
            f.obs[ax].push(dot(&w.wa, &w.idx, &p.cm[ax]));
            f.v_obs[ax].push(dot(&w.wv, &w.idx, &p.cm[ax]));
            for d in 0..n_delays {
                // Relative to the window's centre value: the large integral
                // of the command cancels, and no fitted velocity or
                // acceleration changes (their weights sum to 0).
                let x = &p.cmd[d][ax];
                let x_ref = x[w.centre];
                let (mut a, mut v) = (0.0, 0.0);
                for ((wa, wv), &i) in w.wa.iter().zip(&w.wv).zip(&w.idx) {
                    a += wa * (x[i] - x_ref);
                    v += wv * (x[i] - x_ref);
                }
                f.cmd[d][ax].push(a);
                f.v_cmd[d][ax].push(v);
            }
        }
    }
    // Velocity change over the span: pairs of windows D apart (within 0.3
    // of the position system's step).
    let tol = 0.3 * median_step(&p.t).unwrap_or(0.0625);
    for j in 0..f.t.len() {
        let target = f.t[j] + opt.velocity_span;
        let k = f.t.partition_point(|&t| t < target);
        let cand = [k.wrapping_sub(1), k]
            .into_iter()
            .filter(|&i| i < f.t.len())
            .min_by(|&a, &b| (f.t[a] - target).abs().total_cmp(&(f.t[b] - target).abs()));
        if let Some(k) = cand
            && (f.t[k] - target).abs() <= tol
        {
            f.pairs.push((j, k));
        }
    }
    f
}

fn median_step(t: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).collect();
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    Some(*d.select_nth_unstable_by(mid, f64::total_cmp).1)
}

/// A stream of the bootstrap for the run named `name`.
fn run_seed(seed: u64, name: &str) -> u64 {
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
    for &wd in &opt.sensitivity_windows {
        let f = fit_windows(&prep, wd, opt, delays.len());
        let r = if f.blocks >= opt.min_blocks {
            fit_trimmed(&f, &delays, opt, Spread::Jackknife)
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
    out.parts = parts;
    out
}

/// A fit and the sums it was made from.
type FitParts = (RatioFit, Comparison);

/// Fit the acceleration comparison of `f`, leave out the windows more than
/// [`ThrustOptions::residual_sigmas`] robust σ from the fitted line and fit
/// again (delay re-searched); then the velocity change at that delay.
/// Returns the two fits, the delay's index and the windows kept.
#[allow(clippy::type_complexity)]
fn fit_trimmed(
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

/// The ratio over all measured runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledThrust {
    /// Measured runs pooled.
    pub runs: usize,
    /// A common slope at a common delay, each run with its own block
    /// intercepts; σ from a jackknife over runs.
    pub acceleration: RatioFit,
    /// The velocity change, pooled the same way at the pooled delay.
    pub velocity_change: Option<RatioFit>,
    /// The mean of the runs' ratios.
    pub mean_of_runs: f64,
    /// Its standard error, sd / √runs.
    pub mean_of_runs_sigma: f64,
    /// The runs' scatter about the pooled ratio in units of their own σ:
    /// Σ((ratioᵣ − pooled)/σᵣ)² / (runs − 1). About 1 when the runs agree
    /// within their σ; far above 1 when the thrust delivered differs from
    /// run to run by more than each run's error (then the jackknife σ, which
    /// sees that scatter, is the one to use).
    pub scatter_chi2_per_dof: f64,
    /// The pooled ratio with other fit windows.
    pub window_sensitivity: Vec<Sensitivity>,
}

/// The delay with its σ as text; a σ below the grid step says so.
pub fn delay_text(a: &RatioFit, step: f64) -> String {
    if a.delay_sigma_s.is_finite() && a.delay_sigma_s < step {
        format!("{:.3} ± <{step} s", a.delay_s)
    } else if a.delay_sigma_s.is_finite() {
        format!("{:.3} ± {:.3} s", a.delay_s, a.delay_sigma_s)
    } else {
        format!("{:.3} s", a.delay_s)
    }
}

/// Pool the measured runs: the runs' summed sums are the units of a common
/// fit, and of the jackknife over runs (None with fewer than 2 measured runs).
pub fn pool(runs: &[RunThrust], opt: &ThrustOptions) -> Option<PooledThrust> {
    let measured: Vec<&RunThrust> = runs.iter().filter(|r| r.ratio().is_some()).collect();
    if measured.len() < 2 {
        return None;
    }
    let delays = opt.delays();
    let per_run = |c: &dyn Fn(&RunThrust) -> Option<&Comparison>| -> (Comparison, Vec<Vec<Centred>>) {
        // One unit per run: its blocks' centred sums added.
        let mut units = Vec::new();
        let mut raw = Vec::new();
        for r in &measured {
            let Some(cmp) = c(r) else { continue };
            let cen = cmp.centred();
            let mut u = vec![Centred::default(); delays.len()];
            for b in &cen {
                for (t, x) in u.iter_mut().zip(b) {
                    *t += *x;
                }
            }
            units.push(u);
            raw.extend(cmp.raw.iter().cloned());
        }
        (Comparison { raw }, units)
    };
    let (acmp, aunits) = per_run(&|r| Some(&r.parts.acceleration));
    let (acc, d) = fit(&acmp, &aunits, &delays, None, Spread::Jackknife, "m/s²")?;
    let (vcmp, vunits) = per_run(&|r| Some(&r.parts.velocity));
    let velocity_change = fit(&vcmp, &vunits, &delays, Some(d), Spread::Jackknife, "m/s").map(|x| x.0);
    let ratios: Vec<f64> = measured.iter().filter_map(|r| r.ratio().map(|f| f.ratio)).collect();
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let chi2: f64 = measured
        .iter()
        .filter_map(|r| r.ratio())
        .map(|f| ((f.ratio - acc.ratio) / f.ratio_sigma).powi(2))
        .sum::<f64>()
        / (ratios.len() as f64 - 1.0);
    let window_sensitivity = opt
        .sensitivity_windows
        .iter()
        .enumerate()
        .map(|(k, &wd)| {
            let (c, u) = per_run(&|r| r.parts.sensitivity.get(k));
            let f = fit(&c, &u, &delays, None, Spread::Jackknife, "m/s²").map(|x| x.0);
            Sensitivity {
                window_s: wd,
                ratio: f.as_ref().map_or(f64::NAN, |f| f.ratio),
                delay_s: f.as_ref().map_or(f64::NAN, |f| f.delay_s),
            }
        })
        .collect();
    Some(PooledThrust {
        runs: measured.len(),
        acceleration: acc,
        velocity_change,
        mean_of_runs: mean,
        mean_of_runs_sigma: std_dev(&ratios) / (ratios.len() as f64).sqrt(),
        scatter_chi2_per_dof: chi2,
        window_sensitivity,
    })
}

/// The thrust check of a folder.
#[derive(Debug, Clone, Serialize)]
pub struct FolderThrust {
    /// How the time stamps were handled ([`TIME_BASE`]).
    pub time_base: String,
    /// The method, in words.
    pub method: String,
    /// The minimum for a measured ratio, in words.
    pub minimum: String,
    /// The choices.
    pub options: ThrustOptions,
    /// Every run that went through the check, in file order.
    pub runs: Vec<RunThrust>,
    /// The pooled ratio (at least 2 measured runs).
    pub pooled: Option<PooledThrust>,
}

/// The method in words.
pub fn method_text(opt: &ThrustOptions) -> String {
    format!(
        "The system CM from the position system's base pose and the joint angles; its acceleration from local quadratics in time over {} s windows of fresh poses; the commanded force over the total mass M through the same fits; the ratio delivered/commanded is the least-squares slope of observed on commanded, x and y pooled, with an intercept per axis and {} s block (a steady disturbance such as the table's tilt); the delay of the observed behind the command searched over 0-{} s in {} s steps; σ from a block bootstrap of the {} s blocks ({} resamplings) within a run, and from a jackknife over runs for the pooled ratio. The velocity change over {} s against the integral of F/M is compared the same way at the acceleration's delay.",
        opt.window, opt.block, opt.max_delay, opt.delay_step, opt.block, opt.bootstrap, opt.velocity_span
    )
}

impl FolderThrust {
    /// Put the runs together and pool them.
    pub fn new(runs: Vec<RunThrust>, opt: &ThrustOptions) -> FolderThrust {
        let pooled = pool(&runs, opt);
        FolderThrust {
            time_base: TIME_BASE.into(),
            method: method_text(opt),
            minimum: opt.minimum_text(),
            options: opt.clone(),
            runs,
            pooled,
        }
    }

    /// `thrust.json`.
    pub fn json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let Some(o) = v.as_object_mut() {
            o.insert(
                crate::io::WRITTEN_BY.into(),
                serde_json::Value::String(crate::io::written_by("analyze")),
            );
        }
        v
    }

    /// One terminal line per run, then the pooled ratio.
    pub fn summary_lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let width = self.runs.iter().map(|r| r.name.chars().count()).max().unwrap_or(0);
        for r in &self.runs {
            let line = match r.ratio() {
                Some(a) => format!(
                    "ratio {:.3} ± {:.3}, delay {}; Δv over {} s: {}",
                    a.ratio,
                    a.ratio_sigma,
                    delay_text(a, self.options.delay_step),
                    self.options.velocity_span,
                    r.velocity_change
                        .as_ref()
                        .map_or("—".into(), |v| format!("{:.3} ± {:.3}", v.ratio, v.ratio_sigma))
                ),
                None => match &r.phase {
                    Some(p) => format!("{} ({:.1} s of controlled phase)", r.status.text(), p.duration),
                    None => format!("{}: {}", r.status.text(), r.note),
                },
            };
            out.push(format!("{:<width$}  {line}", r.name));
        }
        match &self.pooled {
            Some(p) => out.push(format!(
                "pooled over {} runs: ratio {:.3} ± {:.3} (jackknife over runs), delay {}; mean of runs {:.3} ± {:.3}; scatter of the runs {:.1} × their own σ² (χ²/dof)",
                p.runs,
                p.acceleration.ratio,
                p.acceleration.ratio_sigma,
                delay_text(&p.acceleration, self.options.delay_step),
                p.mean_of_runs,
                p.mean_of_runs_sigma,
                p.scatter_chi2_per_dof
            )),
            None => out.push(format!(
                "no pooled ratio: {} run(s) measured (at least 2 are pooled)",
                self.runs.iter().filter(|r| r.ratio().is_some()).count()
            )),
        }
        out
    }

    /// The Markdown section of `summary.md`.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "## The thruster-controlled phase: thrust delivered against thrust commanded\n"
        );
        let _ = writeln!(
            s,
            "These runs record no motor current but the commanded thruster wrench: the system CM acceleration observed by the position system is compared with the commanded force divided by the total mass M (Table frame). {}\n",
            self.method
        );
        let _ = writeln!(s, "**Time stamps.** {}\n", self.time_base);
        let _ = writeln!(s, "**Minimum.** A ratio is given for {}.\n", self.minimum);
        let _ = writeln!(
            s,
            "| run | status | phase (s) | fresh poses | glitches | windows (outliers) | ratio ± σ | delay ± σ | ratio at 0 s | residual RMS (m/s²) | explained | Δv ratio ± σ | p99 force obs / cmd (N) | mean line step (s) |"
        );
        let _ = writeln!(
            s,
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        let f = |v: f64, p: usize| {
            if v.is_finite() {
                format!("{v:.p$}")
            } else {
                "—".into()
            }
        };
        for r in &self.runs {
            let (ph, fp) = r.phase.as_ref().map_or(("—".into(), "—".into()), |p| {
                (f(p.duration, 1), p.fresh_poses.to_string())
            });
            let a = r.ratio();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.name,
                r.status.text(),
                ph,
                fp,
                r.rejected_poses,
                r.windows,
                r.trimmed_windows,
                a.map_or("—".into(), |a| format!("{} ± {}", f(a.ratio, 3), f(a.ratio_sigma, 3))),
                a.map_or("—".into(), |a| delay_text(a, self.options.delay_step)),
                a.map_or("—".into(), |a| f(a.ratio_at_zero_delay, 3)),
                a.map_or("—".into(), |a| f(a.residual_rms, 4)),
                a.map_or("—".into(), |a| f(a.explained, 2)),
                r.velocity_change
                    .as_ref()
                    .filter(|_| a.is_some())
                    .map_or("—".into(), |v| format!("{} ± {}", f(v.ratio, 3), f(v.ratio_sigma, 3))),
                r.force_p99_n.filter(|_| a.is_some()).map_or("—".into(), |p| format!(
                    "{} / {}",
                    f(p[0], 3),
                    f(p[1], 3)
                )),
                f(r.line_step_mean_s, 4),
            );
        }
        let _ = writeln!(s);
        match &self.pooled {
            Some(p) => {
                let _ = writeln!(
                    s,
                    "**Pooled** over {} measured runs (a common ratio at a common delay, each run with its own intercepts; σ from a jackknife over runs): ratio **{} ± {}** at a delay of {}; the mean of the runs' ratios is {} ± {}; the runs scatter about the pooled ratio by {} times their own σ² (χ²/dof; 1 if they agreed within their errors); the velocity change gives {}.",
                    p.runs,
                    f(p.acceleration.ratio, 3),
                    f(p.acceleration.ratio_sigma, 3),
                    delay_text(&p.acceleration, self.options.delay_step),
                    f(p.mean_of_runs, 3),
                    f(p.mean_of_runs_sigma, 3),
                    f(p.scatter_chi2_per_dof, 1),
                    p.velocity_change.as_ref().map_or("—".into(), |v| format!(
                        "{} ± {}",
                        f(v.ratio, 3),
                        f(v.ratio_sigma, 3)
                    ))
                );
                let sens: Vec<String> = p
                    .window_sensitivity
                    .iter()
                    .map(|w| format!("{} with a {} s window", f(w.ratio, 3), w.window_s))
                    .collect();
                if !sens.is_empty() {
                    let _ = writeln!(
                        s,
                        "With other fit windows the pooled ratio is {} ({} with the {} s window above).",
                        sens.join(", "),
                        f(p.acceleration.ratio, 3),
                        self.options.window
                    );
                }
            }
            None => {
                let _ = writeln!(
                    s,
                    "No pooled ratio: {} run(s) measured (at least 2 are pooled).",
                    self.runs.iter().filter(|r| r.ratio().is_some()).count()
                );
            }
        }
        let notes: Vec<&RunThrust> = self.runs.iter().filter(|r| r.ratio().is_none()).collect();
        if !notes.is_empty() {
            let _ = writeln!(s, "\nRuns not measured:\n");
            for r in notes {
                let _ = writeln!(s, "- `{}`: {}", r.name, r.note);
            }
        }
        s
    }
}

/// The per-run CSV of the series (`thrust_<run>.csv`).
pub fn series_csv(r: &RunThrust) -> anyhow::Result<Option<Vec<u8>>> {
    let Some(s) = &r.series else { return Ok(None) };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "t_s",
        "block",
        "used",
        "cm_ax_observed_m_s2",
        "cm_ay_observed_m_s2",
        "cm_ax_commanded_m_s2",
        "cm_ay_commanded_m_s2",
    ])?;
    for i in 0..s.t.len() {
        w.write_record([
            format!("{}", s.t[i]),
            s.block[i].to_string(),
            u8::from(s.used[i]).to_string(),
            format!("{}", s.observed[0][i]),
            format!("{}", s.observed[1][i]),
            format!("{}", s.commanded[0][i]),
            format!("{}", s.commanded[1][i]),
        ])?;
    }
    Ok(Some(w.into_inner()?))
}

/// The file stem of a run's thrust figure and CSV.
pub fn run_stem(name: &str) -> String {
    format!("thrust_{}", crate::recording::file_safe_name(name))
}

/// What the thrust files hold, for COLUMNS.md.
pub const COLUMNS_MD: &str = "
## The thrust check (`thrust.json`, `thrust_<run>.csv`)

For logs with a commanded base wrench and no motor current. `thrust.json`
holds, per run, the controlled phase, the fitted ratio delivered/commanded
with its block-bootstrap σ, the delay, the residuals and the velocity-change
comparison, and the pooled ratio with its jackknife σ; `\"time_base\"` says
how the time stamps were handled.

| column of `thrust_<run>.csv` | meaning |
|---|---|
| `t_s` | the window's centre (a fresh pose), s from the alignment line |
| `block` | the block of the intercepts and of the bootstrap |
| `used` | 1 if the window entered the comparison, 0 if it was left out as an outlier (> 5 robust σ from the fitted line) |
| `cm_ax_observed_m_s2`, `cm_ay_…` | system CM acceleration, Table frame: the curvature of the local quadratic fit of the positions |
| `cm_ax_commanded_m_s2`, `cm_ay_…` | the commanded F/M through the same fit, at the fitted delay |
";

/// Write `thrust.json` and the per-run CSVs into `dir` (atomically).
pub fn write_files(dir: &Path, ft: &FolderThrust) -> anyhow::Result<()> {
    use anyhow::Context;
    let p = dir.join("thrust.json");
    let text = serde_json::to_string_pretty(&ft.json())? + "\n";
    crate::io::atomic_write(&p, text.as_bytes()).with_context(|| format!("cannot write {}", p.display()))?;
    for r in &ft.runs {
        if let Some(b) = series_csv(r)? {
            let p = dir.join(format!("{}.csv", run_stem(&r.name)));
            crate::io::atomic_write(&p, &b).with_context(|| format!("cannot write {}", p.display()))?;
        }
    }
    Ok(())
}
