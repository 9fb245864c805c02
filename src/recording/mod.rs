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
//! * [`reader`]: [`read_run`] / [`parse_run`], text → [`Recording`];
//! * [`writer`]: [`write_run`] / [`format_data_txt`], [`Recording`] → text;
//! * [`folder`]: [`list_runs`] / [`read_runs`], a folder of runs;
//! * [`experiment`]: `experiment.toml`, presets and flags → [`Experiment`];
//! * [`consistency`]: the experiment inferred from its runs, and checked
//!   against them.

pub mod columns;
pub mod consistency;
pub mod experiment;
pub mod folder;
pub mod limits;
pub mod quantity;
pub mod reader;
pub mod units;
pub mod writer;

pub use columns::{Column, ColumnMap, ColumnMapError, Delimiter, Frame, Quantity};
pub use consistency::RunMismatch;
pub use experiment::{Experiment, ExperimentError, ExperimentKind, ExperimentOverrides, LockAngle, LockSpec, resolve};
pub use folder::{FolderError, FolderRuns, check_run_failures, list_runs, read_paths, read_runs, run_error};
pub use reader::{RecordingError, parse_run, read_run};
pub use units::Unit;
pub use writer::{WriteError, format_data_txt, format_run, write_run, write_run_with};

use std::path::PathBuf;

/// 0-based index of the line on which joint motion is commanded (line 101):
/// it becomes t = 0 after realignment (thesis §4.2.1).
pub const COMMAND_LINE: usize = 100;

/// One run, SI units. Channels are column vectors of equal length; the
/// vision channels hold NaN during a dropout.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The file it came from (or will be written to).
    pub source: PathBuf,
    /// OS time stamps (s), strictly increasing, not realigned.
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
    /// Motor currents (A), signed; torque = k_τ × current.
    pub current: Vec<Vec<f64>>,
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

    /// Time realigned so that line 101 is t = 0 (s).
    pub fn realigned_time(&self) -> Vec<f64> {
        let t0 = self.t[COMMAND_LINE.min(self.t.len() - 1)];
        self.t.iter().map(|t| t - t0).collect()
    }

    /// True when ARToolkit reported a pose at sample `i`.
    pub fn vision_ok(&self, i: usize) -> bool {
        self.base_x[i].is_finite() && self.base_y[i].is_finite() && self.theta[i].is_finite()
    }

    /// An empty recording with `n_joints` joints and room for `cap` samples.
    pub fn with_capacity(source: PathBuf, n_joints: usize, cap: usize) -> Recording {
        let v = || Vec::with_capacity(cap);
        Recording {
            source,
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
    }
}
