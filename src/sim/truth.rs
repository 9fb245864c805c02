//! `truth.json`: what went into a folder of simulated runs (effects in the
//! conventions' vocabulary, seeds, maneuvers, controller, sensor settings),
//! in the layout of the independent simulator's truth files where they
//! overlap.

use super::extras::ExtraTruth;
use super::forms::Forms;
use crate::effects::EffectTruth;
use serde::{Deserialize, Serialize};

/// A locked joint of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LockTruth {
    /// Joint (1-based).
    pub joint: usize,
    /// Angle (rad).
    pub angle: f64,
    /// Brace attached.
    pub brace: Option<String>,
}

/// One run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunTruth {
    /// File name.
    pub file: String,
    /// The run's own seed.
    pub seed: u64,
    /// Start angles of the free joints (rad).
    pub q_start: Vec<f64>,
    /// Commanded end angles (rad).
    pub q_end: Vec<f64>,
    /// PD gains (N m/rad).
    pub kp: Vec<f64>,
    /// PD gains (N m s/rad).
    pub kd: Vec<f64>,
    /// Braced joint-2 angle (1-DOF), as the independent simulator writes it.
    pub q2_locked: Option<f64>,
    /// All locked joints.
    pub locks: Vec<LockTruth>,
    /// Thrusters fired.
    pub thrusters: Vec<u32>,
    /// Initial state (x_cm, y_cm, θ, q…, ẋ_cm, ẏ_cm, θ̇, q̇…), Table frame, SI.
    pub initial_state: Vec<f64>,
    /// OS clock at line 1 (s).
    pub clock_start: f64,
    /// The expected attitude swing Δθ of the `half_swing` rule (rad), when used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude_swing: Option<f64>,
    /// Integrator right-hand-side evaluations.
    pub rhs_evaluations: usize,
    /// Accepted steps.
    pub steps_accepted: usize,
    /// Rejected steps.
    pub steps_rejected: usize,
}

/// The whole folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Experiment name.
    pub experiment: String,
    /// Effects switched on: their (mean) parameters, and `spread` and
    /// `per_run` when they differ from run to run.
    pub effects: Vec<EffectTruth>,
    /// Physics outside the vocabulary (never under `effects`), each with
    /// the coordinates it acts on and a description; absent when none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extras: Vec<ExtraTruth>,
    /// The model forms that were set, with the defaults they depend on
    /// filled in; absent when none (today's simulator).
    #[serde(default, skip_serializing_if = "Forms::is_default")]
    pub forms: Forms,
    /// Runs.
    pub runs: Vec<RunTruth>,
    /// False for perfect sensors.
    pub sensor_noise: bool,
    /// The controller, in words.
    pub controller: String,
    /// Sensor settings (absent for perfect sensors).
    pub sensors: Option<super::scenario::Sensors>,
    /// Logger timing.
    pub timing: super::scenario::Timing,
    /// Base seed.
    pub seed: u64,
    /// Integrator tolerances (rtol, atol).
    pub tolerances: [f64; 2],
    /// The nominal parameter file used.
    pub params: String,
    /// Its contents as they were when the runs were made (the effects
    /// perturb these), so the truth stays true if the file changes.
    #[serde(default)]
    pub vehicle: Option<crate::params::ParamsFile>,
    /// The scenario file used.
    pub scenario: String,
    /// Who made it.
    pub note: String,
}
