//! The thrust check's options, statuses and the series it keeps.

use serde::Serialize;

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
