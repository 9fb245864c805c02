//! The wrench the thrusters deliver to the base (issue 18), fitted jointly
//! over runs to the system CM's motion.
//!
//! The model: each line's commanded wrench (fields 1-3, after saturation;
//! Table frame, rotated to link 0 with the logged θ) is allocated to the
//! eight valves by the lab's mixer ([`crate::thrusters::allocation`]), each
//! valve opens for its duty cycle of the 5 Hz PWM period with the shared
//! supply's loss when more than n0 = 2 are open ([`crate::thrusters::pwm`],
//! `thrust_valve_decay`), each thruster delivers its scale times its
//! nominal force (grouped by a [`Form`]: `thrust_scale`, `thrust_axis_scale`,
//! per axis and direction, `thruster_scale`), and the table adds an
//! in-plane gravity g(r) = g₀ + G (r − r_day), common to the runs of a day
//! (`table_slope`). The position system lags the command by a delay d,
//! searched per run (the camera's lag is the run's, not the thrusters').
//!
//! The fit ([`series`], [`joint`], [`select`]): the system CM at the fresh
//! PhaseSpace stamps only, cut into 5 s segments each with its own initial
//! position and velocity (multiple shooting: unmodelled drift cannot
//! accumulate), projected out; the scales and slopes enter linearly and are
//! solved by least squares over every run at once; the valve decay m by a
//! grid search. Evidence as the full diagnosis: a jackknife over runs (m
//! re-searched), every run held out of its own fit, a change of model form
//! (10 s segments) as a floor on σ, ≥ 5σ (stats::rules::MIN_Z_HONEST),
//! physical bounds, and the forms that predict held-out runs about as well
//! named as rivals.
//!
//! The attitude channel ([`attitude`]): with the scales the CM fixes, the
//! base's rotation under the thrusters' torque measures the base's inertia
//! ([`ThrustFit::base_inertia`]), which the torque-free diagnosis combines
//! with the vehicle file's prior.

pub mod attitude;
pub mod check;
pub mod figures;
pub mod joint;
pub mod output;
pub mod runs;
pub mod sanity;
pub mod select;
pub mod series;

pub use check::{RunThrustCheck, ThrustCheck, check};
pub use joint::Form;
pub use select::diagnose;

use serde::Serialize;

/// Stem of the delivered-against-commanded figure.
pub const DELIVERED: &str = "thrust_delivered";
/// Stem of the table-slope map.
pub const SLOPE_MAP: &str = "table_slope_map";
/// Stem of the check's figure.
pub const CHECK: &str = "check_thrust";

/// The valves that may be open at once with no loss (the lab's
/// Run_Initializer.m: nominal thrust "with only 2 or less thrusters firing").
pub const N0: f64 = 2.0;
/// Valve decays tried (per valve beyond n0).
pub const M_GRID: [f64; 11] = [0.0, 0.03, 0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24, 0.27, 0.30];
/// Segment length of the multiple shooting (s), and the alternate form's.
pub const SEGMENT_S: f64 = 5.0;
/// The alternate segment length (s), a change of model form.
pub const ALT_SEGMENT_S: f64 = 10.0;
/// Delay grid step (s).
pub const DELAY_STEP_S: f64 = 0.05;
/// Physical bounds of a thruster's delivered/nominal scale.
pub const SCALE_BOUNDS: (f64, f64) = (0.2, 1.5);
/// Largest valve decay a finding may name.
pub const MAX_DECAY: f64 = 0.5;
/// Largest in-plane gravity a level-ish air table can give (m/s²: 0.3°).
pub const MAX_SLOPE: f64 = 0.05;

/// One group of thrusters' scale.
#[derive(Debug, Clone, Serialize)]
pub struct GroupScale {
    /// The group (`all`, `x`, `+x`, `thruster 3`, ...).
    pub group: String,
    /// Its thrusters (the lab's numbers).
    pub thrusters: Vec<u32>,
    /// Delivered / nominal.
    pub k: f64,
    /// Honest σ: the jackknife over runs (scaled by Student's t for few
    /// runs) and the change of form (10 s segments; delays one step later)
    /// together.
    pub sigma: f64,
    /// The jackknife's part.
    pub sigma_jackknife: f64,
    /// The change of form's part (the larger |Δk| of the two changes).
    pub sigma_form: f64,
    /// (k − 1)/σ.
    pub z: f64,
}

/// One day's table slope.
#[derive(Debug, Clone, Serialize)]
pub struct DaySlope {
    /// The day.
    pub day: String,
    /// Its runs fitted.
    pub runs: usize,
    /// The reference point (Table frame, m): the mean CM of its runs.
    pub reference: [f64; 2],
    /// (gx, gy, gxx, gxy, gyx, gyy) about the reference (m/s², 1/s²).
    pub at_reference: [f64; 6],
    /// Their honest σ.
    pub sigma: [f64; 6],
    /// In the vocabulary's form (about the Table frame's origin).
    pub table_slope: [f64; 6],
}

/// A model form tried, and how well it predicts runs it did not see.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// The grouping of the scales.
    pub form: Form,
    /// Valve decay (0: none).
    pub m: f64,
    /// Parameters (scales, decay, slopes).
    pub params: usize,
    /// Position residual over the runs fitted (m²).
    pub sse: f64,
    /// Position residual of each run with the fit made without it, summed (m²).
    pub held_out_sse: f64,
    /// Runs whose held-out residual is below the nominal model's.
    pub held_out_improved: usize,
}

/// One run, before and after.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    /// Run.
    pub run: String,
    /// Day (its table slope).
    pub day: String,
    /// Delay of the pose behind the logged command (s).
    pub delay_s: f64,
    /// Lines whose command the eight thrusters cannot meet.
    pub saturated_lines: usize,
    /// The camera's lag behind the encoders taken for the system CM (s):
    /// the lag, of 0-0.6 s, that leaves the smoothest CM.
    pub camera_lag_s: f64,
    /// Poses left out as position-system glitches.
    pub glitches: usize,
    /// RMS of observed − modelled system-CM acceleration (1 s quadratics),
    /// nominal model (m/s²).
    pub residual_before: f64,
    /// With the model fitted on every run.
    pub residual_after: f64,
    /// With the model fitted without this run.
    pub residual_held_out: f64,
    /// Per Table axis, nominal (m/s²).
    pub residual_axis_before: [f64; 2],
    /// Per Table axis, fitted.
    pub residual_axis_after: [f64; 2],
    /// Delivered over modelled thrust, nominal model (least-squares
    /// multiplier of the modelled thrust on the run alone).
    pub ratio_before: f64,
    /// Its σ (jackknife over the run's segments).
    pub ratio_before_sigma: f64,
    /// With the fitted model.
    pub ratio_after: f64,
    /// Its σ.
    pub ratio_after_sigma: f64,
    /// The held-out position residual is below the nominal one.
    pub held_out_improved: bool,
}

/// What remains after the model.
#[derive(Debug, Clone, Serialize)]
pub struct Leftover {
    /// Where it shows (coordinates).
    pub acts_on: Vec<String>,
    /// What it follows.
    pub depends_on: Vec<String>,
    /// In a sentence.
    pub sentence: String,
}

/// The thrust model found on a folder.
#[derive(Debug, Clone, Serialize)]
pub struct ThrustFit {
    /// Fitted, or why not.
    pub status: String,
    /// The form chosen.
    pub form: Form,
    /// Valve decay m (per valve beyond n0).
    pub m: f64,
    /// Its honest σ.
    pub m_sigma: f64,
    /// n0 (fixed).
    pub n0: f64,
    /// The scales of the chosen form.
    pub groups: Vec<GroupScale>,
    /// Each thruster's scale (layout order) and its number.
    pub thruster_k: Vec<(u32, f64)>,
    /// Each day's slope.
    pub days: Vec<DaySlope>,
    /// The slope of the days averaged, vocabulary form: what the model
    /// takes for a day it was not fitted on.
    pub table_slope: [f64; 6],
    /// Every form tried.
    pub candidates: Vec<Candidate>,
    /// Forms that predict held-out runs within 1 % of the chosen one.
    pub rivals: Vec<String>,
    /// Per run.
    pub runs: Vec<RunRow>,
    /// Runs not fitted, with the reason.
    pub skipped: Vec<(String, String)>,
    /// χ²/dof of the runs' ratios about their weighted mean, nominal model.
    pub chi2_before: f64,
    /// The same with the fitted model.
    pub chi2_after: f64,
    /// Runs whose held-out residual falls, of those fitted.
    pub held_out: (usize, usize),
    /// The effects named (≥ 5σ, within bounds, held-out runs improved).
    pub effects: Vec<crate::effects::Effect>,
    /// What remains.
    pub leftover: Option<Leftover>,
    /// The base's inertia from the attitude under the thrusters' torque.
    pub attitude: Option<attitude::AttitudeFit>,
    /// The answer in sentences.
    pub findings: Vec<String>,
    /// Warnings that the column map names the wrench fields wrongly
    /// ([`sanity`]); no effect is named when there is one.
    pub warnings: Vec<String>,
    /// The report's figures of the fit (file stems, PNG and SVG).
    pub figures: Vec<String>,
    /// What those figures draw, per run (not in the JSON).
    #[serde(skip)]
    pub figure_runs: Vec<RunFigure>,
}

/// What the report's figures draw of one fitted run.
#[derive(Debug, Clone, Default)]
pub struct RunFigure {
    /// Run.
    pub run: String,
    /// Day (its table slope).
    pub day: String,
    /// 1 s windows, 1 s apart: the system CM's observed acceleration, the
    /// nominal model's and the fitted model's, Table x and y (m/s²).
    pub windows: Vec<[[f64; 2]; 3]>,
    /// The system CM's track, Table frame (m), about every 0.5 s.
    pub track: Vec<[f64; 2]>,
}

impl ThrustFit {
    /// The base inertia (kg m², σ) the attitude's response to the delivered
    /// torque measures, when it was measured and can be used
    /// ([`attitude::AttitudeFit::usable`]).
    pub fn base_inertia(&self) -> Option<(f64, f64)> {
        self.attitude.as_ref()?.usable()
    }
}
