//! Recordings: one run of the logger, in SI units and the conventions' frames.
//!
//! Units and frames are converted at the reading boundary only (thesis table
//! 4.2, conventions.md); everything downstream is SI.
//!
//! * [`columns`]: [`ColumnMap`], the text layout of a logger (the
//!   conventions' `Data.txt` built in, others from TOML);
//! * [`quantity`]: what a column holds, and its frame;
//! * [`units`]: the unit conversions, in one place;
//! * [`limits`]: the plausible range of each quantity and of the time
//!   steps, checked as a run is read;
//! * [`reader`]: [`read_run`] / [`parse_run`], text → [`Recording`], with
//!   the time base and the alignment of the map (`reader::timebase`);
//! * [`writer`]: [`write_run`] / [`format_data_txt`], [`Recording`] → text;
//! * [`folder`]: [`list_runs`] / [`read_runs`], a folder of runs, and
//!   the runs that are copies of another ([`folder::distinct_runs`]);
//! * [`glitch`]: the physically impossible samples of a run (an encoder
//!   that jumps farther in one line than its drive can turn it), found,
//!   listed and taken out, or the run refused;
//! * [`experiment`]: `experiment.toml`, presets and flags → [`Experiment`];
//! * [`consistency`]: the experiment inferred from its runs, and checked
//!   against them.

pub mod columns;
pub mod consistency;
pub mod experiment;
pub mod folder;
pub mod glitch;
pub mod limits;
pub mod quantity;
pub mod reader;
pub mod units;
pub mod writer;

pub use columns::{AlignRule, Column, ColumnMap, ColumnMapError, CommandKind, Delimiter, Frame, Quantity};
pub use consistency::{RunMismatch, resolve};
pub use experiment::{Experiment, ExperimentError, ExperimentKind, ExperimentOverrides, LockAngle, LockSpec};
pub use folder::{
    FolderError, FolderRuns, check_run_failures, list_runs, list_runs_for, read_paths, read_run_in, read_runs,
    run_error, run_name_in,
};
pub use reader::{RecordingError, parse_run, read_run};
pub use units::Unit;
pub use writer::{WriteError, format_data_txt, format_run, write_run, write_run_with};

use std::path::PathBuf;

/// 0-based index of the line on which joint motion is commanded in the
/// thesis's `Data.txt` runs (line 101): the default alignment line
/// ([`Recording::align`]) and the line the simulator commands on. Code
/// that works on a recording uses the recording's own `align`.
pub const COMMAND_LINE: usize = 100;

/// The joint commands of a run and what they hold, line by line.
#[derive(Debug, Clone, PartialEq)]
pub struct JointCommands {
    /// `value[joint][sample]` (0-based joint), in the SI unit of the line's
    /// kind (rad, rad/s, A, N m); NaN where nothing is commanded; as
    /// written for [`CommandKind::Raw`] and [`CommandKind::Unknown`].
    pub value: Vec<Vec<f64>>,
    /// What the commands of each line hold.
    pub kind: Vec<CommandKind>,
}

/// A wrench on the base, line by line: a force acting at the link 0 origin
/// (the base CM for SPOT), in the **Table frame**, and a torque about +z.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseWrench {
    /// Force along the Table frame's x (N).
    pub fx: Vec<f64>,
    /// Force along the Table frame's y (N).
    pub fy: Vec<f64>,
    /// Torque about +z (N m).
    pub tz: Vec<f64>,
}

/// The default name of a run at `path`: the file stem, or the folder's name
/// for `…/Data.txt` (a run discovered by a `[runs] pattern` is named by its
/// path relative to the folder instead, see [`folder`]).
pub fn default_run_name(path: &std::path::Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    if stem.eq_ignore_ascii_case("data")
        && let Some(p) = path.parent().and_then(|p| p.file_name())
    {
        return p.to_string_lossy().to_string();
    }
    stem
}

/// A run's name made safe as a file name: every path separator becomes
/// `__` (`ExperimentData_RED_2023_3_25_11_0__ExpLog3`).
pub fn file_safe_name(name: &str) -> String {
    name.replace(['/', '\\'], "__")
}

/// One run, SI units. Channels are column vectors of equal length; the
/// vision channels hold NaN during a dropout.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The file it came from (or will be written to).
    pub source: PathBuf,
    /// The run's name in tables and figures: the file stem (or the folder of
    /// a `Data.txt`), or the path relative to the folder for runs found by
    /// a `[runs] pattern`.
    pub name: String,
    /// 0-based index of the alignment line, t = 0 of [`Recording::realigned_time`]
    /// (the column map's `[align]`: line 101 of `Data.txt` by default, or a
    /// time, or the arm's power-on).
    pub align: usize,
    /// Time (s), strictly increasing, not realigned: the OS stamps, or the
    /// time base the column map's `[time]` makes of the logger's stamps.
    pub t: Vec<f64>,
    /// Link 0 frame origin in the Table frame, x (m); NaN in a dropout.
    pub base_x: Vec<f64>,
    /// Same, y (m).
    pub base_y: Vec<f64>,
    /// Base attitude θ (rad); NaN in a dropout.
    pub theta: Vec<f64>,
    /// Base angular rate θ̇ about +z (up), from the gyro (rad/s).
    pub gyro_rate: Vec<f64>,
    /// Accelerometer specific force along link 0's x axis (m/s²).
    pub accel_x: Vec<f64>,
    /// Accelerometer specific force along link 0's y axis (m/s²).
    pub accel_y: Vec<f64>,
    /// Total force of the thrusters commanded on (N).
    pub thrust: Vec<f64>,
    /// Joint angles q_k (rad), `q[joint][sample]`, joints 1..N in order.
    pub q: Vec<Vec<f64>>,
    /// Joint rates as reported by the motor controllers (rad/s); unreliable.
    pub q_rate_reported: Vec<Vec<f64>>,
    /// Motor currents (A), signed; torque = k_τ × current. Only a
    /// measurement when [`Recording::current_recorded`]; NaN otherwise.
    pub current: Vec<Vec<f64>>,
    /// True when the log records the motor currents; false when the column
    /// map maps none (then `current` is NaN, and no torque can be taken
    /// from it).
    pub current_recorded: bool,
    /// The joint commands and their meaning per line, when the log has them.
    pub command: Option<JointCommands>,
    /// A logged wrench on the base (SPOT's commanded thruster wrench), in
    /// the Table frame, when the log has one.
    pub wrench: Option<BaseWrench>,
    /// What the reader did to the lines, in words (dropped lines, held
    /// poses read as dropouts, the alignment event, a cut at a gap).
    pub notes: Vec<String>,
    /// The 1-based line of the file each sample was read from (counting
    /// header lines), for messages; empty for a recording not read from a
    /// file (then sample `i` is line `i + 1`).
    pub line_no: Vec<usize>,
    /// The physically impossible samples found and taken out of the run
    /// ([`glitch`]): each names its line, channel and size.
    pub glitches: Vec<glitch::Glitch>,
}

impl Recording {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Number of joints N.
    pub fn n_joints(&self) -> usize {
        self.q.len()
    }

    /// Time realigned so that the alignment line ([`Recording::align`]) is
    /// t = 0 (s).
    pub fn realigned_time(&self) -> Vec<f64> {
        let t0 = self.t[self.align.min(self.t.len() - 1)];
        self.t.iter().map(|t| t - t0).collect()
    }

    /// The torque commanded on `joint` (0-based) at sample `i`: `Some` only
    /// where the line's command is a torque ([`CommandKind::Torque`]), so
    /// that an angle, rate or current command is never taken for one.
    pub fn commanded_torque(&self, joint: usize, i: usize) -> Option<f64> {
        let c = self.command.as_ref()?;
        (c.kind.get(i) == Some(&CommandKind::Torque))
            .then(|| c.value.get(joint).and_then(|v| v.get(i)).copied())
            .flatten()
    }

    /// Keep the samples in `range` only, in every channel (the alignment
    /// line is left to the caller).
    pub fn retain_range(&mut self, range: std::ops::Range<usize>) {
        fn keep(v: &mut Vec<f64>, r: &std::ops::Range<usize>) {
            v.truncate(r.end);
            v.drain(..r.start);
        }
        for v in [
            &mut self.t,
            &mut self.base_x,
            &mut self.base_y,
            &mut self.theta,
            &mut self.gyro_rate,
            &mut self.accel_x,
            &mut self.accel_y,
            &mut self.thrust,
        ] {
            keep(v, &range);
        }
        for v in self
            .q
            .iter_mut()
            .chain(&mut self.q_rate_reported)
            .chain(&mut self.current)
        {
            keep(v, &range);
        }
        if let Some(c) = &mut self.command {
            for v in &mut c.value {
                keep(v, &range);
            }
            c.kind.truncate(range.end);
            c.kind.drain(..range.start);
        }
        if let Some(w) = &mut self.wrench {
            for v in [&mut w.fx, &mut w.fy, &mut w.tz] {
                keep(v, &range);
            }
        }
        if !self.line_no.is_empty() {
            self.line_no.truncate(range.end);
            self.line_no.drain(..range.start);
        }
    }

    /// The 1-based file line of sample `i` ([`Recording::line_no`]).
    pub fn line_of(&self, i: usize) -> usize {
        self.line_no.get(i).copied().unwrap_or(i + 1)
    }

    /// True when ARToolkit reported a pose at sample `i`.
    pub fn vision_ok(&self, i: usize) -> bool {
        self.base_x[i].is_finite() && self.base_y[i].is_finite() && self.theta[i].is_finite()
    }

    /// An empty recording with `n_joints` joints and room for `cap` samples.
    pub fn with_capacity(source: PathBuf, n_joints: usize, cap: usize) -> Recording {
        let v = || Vec::with_capacity(cap);
        Recording {
            name: default_run_name(&source),
            source,
            align: COMMAND_LINE,
            t: v(),
            base_x: v(),
            base_y: v(),
            theta: v(),
            gyro_rate: v(),
            accel_x: v(),
            accel_y: v(),
            thrust: v(),
            q: (0..n_joints).map(|_| v()).collect(),
            q_rate_reported: (0..n_joints).map(|_| v()).collect(),
            current: (0..n_joints).map(|_| v()).collect(),
            current_recorded: true,
            command: None,
            wrench: None,
            notes: Vec::new(),
            line_no: Vec::new(),
            glitches: Vec::new(),
        }
    }
}

impl Recording {
    /// Number of samples with a vision dropout (NaN pose).
    pub fn vision_dropouts(&self) -> usize {
        (0..self.base_x.len().min(self.base_y.len()).min(self.theta.len()))
            .filter(|&i| !self.vision_ok(i))
            .count()
    }

    /// True when every channel has one value per time stamp and every
    /// per-joint channel has one column per joint.
    pub fn channels_consistent(&self) -> bool {
        let n = self.t.len();
        let nj = self.q.len();
        [
            &self.base_x,
            &self.base_y,
            &self.theta,
            &self.gyro_rate,
            &self.accel_x,
            &self.accel_y,
            &self.thrust,
        ]
        .iter()
        .all(|v| v.len() == n)
            && self.q_rate_reported.len() == nj
            && self.current.len() == nj
            && self
                .q
                .iter()
                .chain(&self.q_rate_reported)
                .chain(&self.current)
                .all(|v| v.len() == n)
            && self
                .command
                .as_ref()
                .is_none_or(|c| c.kind.len() == n && c.value.len() == nj && c.value.iter().all(|v| v.len() == n))
            && self
                .wrench
                .as_ref()
                .is_none_or(|w| w.fx.len() == n && w.fy.len() == n && w.tz.len() == n)
    }
}
