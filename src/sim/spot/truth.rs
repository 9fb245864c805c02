//! `truth.json` of a folder of simulated SPOT logs: the effects (with
//! `spread` and `per_run` where they vary), the extras with what they act
//! on, the forms, and per run its seed, clocks, phases, plan and the
//! camera's lag; plus the `experiment.toml` that lets spacearm read the
//! folder with no flags.

use super::scenario::{SpotForms, SpotScenario};
use super::timeline::{ArmMove, Setpoint};
use super::writer::Layout;
use crate::effects::EffectTruth;
use crate::sim::extras::ExtraTruth;
use serde::{Deserialize, Serialize};

/// One run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpotRunTruth {
    /// The log, relative to the folder (as the column map names runs).
    pub file: String,
    /// The run's own seed.
    pub seed: u64,
    /// Lines in the log.
    pub lines: usize,
    /// Lines logged before the experiment clock starts.
    pub lead_lines: usize,
    /// Lines with `Time_s` = 0 (before the first PhaseSpace frame).
    pub unstamped_lines: usize,
    /// Experiment time of the first frame (s).
    pub first_frame: f64,
    /// PhaseSpace's lag behind the encoders (s).
    pub camera_lag: f64,
    /// The line (1-based) on which the mode turns 1 and the air is on.
    pub power_on_line: usize,
    /// Its time (s).
    pub power_on_time: f64,
    /// The first controlled line (1-based).
    pub control_start_line: usize,
    /// Its time (s).
    pub control_start_time: f64,
    /// The joints' true angles at rest, before power-on (rad).
    pub rest_pose: Vec<f64>,
    /// The base CM's pose at rest (x, y m; θ rad).
    pub base_rest: [f64; 3],
    /// The velocity the air gives it (ẋ_cm, ẏ_cm m/s; θ̇ rad/s).
    pub air_kick: [f64; 3],
    /// The base controller's setpoints.
    pub setpoints: Vec<Setpoint>,
    /// The arm's moves.
    pub arm_moves: Vec<ArmMove>,
    /// The angular impulse given at power-on (N m s; the extra `power_on_impulse`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_on_impulse: Option<f64>,
    /// PWM periods fired.
    pub pwm_periods: usize,
    /// Periods whose command the thrusters could not meet (the mixer saturated).
    pub pwm_saturated: usize,
    /// Integrator right-hand-side evaluations.
    pub rhs_evaluations: usize,
    /// Accepted steps.
    pub steps_accepted: usize,
    /// Rejected steps.
    pub steps_rejected: usize,
}

/// The folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpotTruth {
    /// `spot`.
    pub experiment: String,
    /// Effects switched on.
    pub effects: Vec<EffectTruth>,
    /// Physics outside the vocabulary, with what it acts on.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extras: Vec<ExtraTruth>,
    /// The forms set (`--form`).
    #[serde(default, skip_serializing_if = "SpotForms::is_default")]
    pub forms: SpotForms,
    /// Fields per line (81, or 80 for the 2023-03-25 11:00 layout).
    pub layout: Layout,
    /// Runs.
    pub runs: Vec<SpotRunTruth>,
    /// False for perfect sensors.
    pub sensor_noise: bool,
    /// The controllers, in words.
    pub controller: String,
    /// The scenario as used (forms applied).
    pub scenario: SpotScenario,
    /// The scenario file.
    pub scenario_file: String,
    /// Base seed.
    pub seed: u64,
    /// Integrator tolerances (rtol, atol).
    pub tolerances: [f64; 2],
    /// The vehicle file.
    pub params: String,
    /// Its contents when the runs were made.
    pub vehicle: crate::params::ParamsFile,
    /// Who made it.
    pub note: String,
}

/// The controllers, for `truth.json`.
pub const CONTROLLER: &str = "base: the lab's PD on the PhaseSpace pose (Table frame), u = Kp e + Kd de/dt with de/dt the change of e since the previous line over baseRate (held on a repeated stamp), the attitude error 2 sin(wrap(theta_sp - theta)/2), each component saturated; allocated to the eight thrusters in the body frame (measured attitude) by box-constrained least squares at nominal force, fired by PWM (every valve opens at the period's start, closes after its duty cycle); arm: position-controlled servos, each joint a second-order system on its command (natural frequency, damping, acceleration limit of the scenario), the gearboxes holding the arm while unpowered";
