//! Recordings: one run of the logger, in SI units and the conventions' frames.
//!
//! Units and frames are converted at the reading boundary only (thesis table
//! 4.2, conventions.md); everything downstream is SI.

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
