//! The chapter-4 analysis (thesis §4.2): for every sample of a run, the
//! observed accelerations (differenced from the sensors) beside those the
//! model calculates from the measured state and inputs,
//! ü = H⁺⁻¹([0; τ] + J_S⁺ᵀ[f; n] − C⁺).
//!
//! Per run:
//!
//! 1. time realigned on line 101 (§4.2.1);
//! 2. q̇ from the encoder angles, q̈ from the *unfiltered* q̇, θ̈ from the gyro
//!    rate, all by the five-point central difference ([`Differencing`]);
//! 3. observed system-CM acceleration ⁰ẍ_cm = a_IMU − ⁰ρ̈_IMU: the
//!    accelerometer's specific force minus the IMU point's acceleration
//!    relative to the system CM (the thesis used the base CM, ignoring the
//!    IMU's lever arm; [`AnalysisOptions::lever_arm`] = false does the same);
//! 4. calculated accelerations from q, θ̇ (gyro), q̇, τ = k_τ·i and the
//!    thruster force of field 8 at the experiment's thrusters;
//! 5. the moving-average filter.
//!
//! **Where the filter goes.** The thesis filtered the three differenced
//! signals and compared them with unfiltered calculated values, so the two
//! curves had different bandwidths and a lag ([`AnalysisOptions::thesis`]).
//! By default spacearm applies the *same* zero-lag filter to each observed
//! channel and to the calculated channel after combining, so that a
//! residual is a property of the physics, not of the filter.
//!
//! **Runs without currents.** A log with no motor current but a commanded
//! base wrench (SPOT's thrusters) gets the thruster check of [`thrust`]
//! instead: the system CM acceleration seen by the position system against
//! the commanded force over the total mass ([`folder::analyze_folder`]
//! sends each such run there).

pub mod folder;
pub mod output;
pub mod prepared;
pub mod stats;

use crate::math::{Vec2, unwrap_angles};
use crate::model::{Assembly, Lock, Model, Workspace};
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use crate::signal::{Differencing, Filter, FilterKind, Stencil};
use serde::Serialize;

/// Default moving-average window (samples): about 52 ms at the logger's
/// ~10.4 ms cycle, short enough to keep the fastest features of the
/// maneuver (the drives switching in and out of saturation take ~50 ms)
/// while cutting the double-differenced encoder noise by about 4×
/// (measured on the independent simulator's clean runs; BENCHMARKS.md,
/// "Analysis defaults"). With the same filter on both sides the residual
/// keeps falling with a longer window, at the cost of time resolution.
pub const DEFAULT_WINDOW: usize = 5;

/// Where the filter is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FilterStage {
    /// To q̇, q̈, θ̈ before they are used (the thesis); calculated unfiltered.
    Derivatives,
    /// To every observed and calculated channel after it is formed (default).
    Channels,
}

/// Analysis choices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AnalysisOptions {
    /// Differencing method.
    pub differencing: Differencing,
    /// Filter.
    pub filter: Filter,
    /// Where the filter goes.
    pub stage: FilterStage,
    /// Account for the IMU's lever arm (true) or use the base CM as the thesis did.
    pub lever_arm: bool,
    /// Give no observed acceleration where the stencil straddles the command
    /// at line 101: there q̈ and θ̈ jump (the drives switch on), and no
    /// finite-difference stencil across a jump gives a right value.
    pub mask_command_step: bool,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            differencing: Differencing::Exact,
            filter: Filter {
                kind: FilterKind::Centered,
                window: DEFAULT_WINDOW,
            },
            stage: FilterStage::Channels,
            lever_arm: true,
            mask_command_step: true,
        }
    }
}

impl AnalysisOptions {
    /// The thesis's analysis: mean-step differences, causal moving average
    /// on the derivatives, no lever arm, calculated values unfiltered.
    pub fn thesis(window: usize) -> Self {
        AnalysisOptions {
            differencing: Differencing::Thesis,
            filter: Filter {
                kind: FilterKind::Thesis,
                window,
            },
            stage: FilterStage::Derivatives,
            lever_arm: false,
            mask_command_step: false,
        }
    }
}

/// One compared channel.
#[derive(Debug, Clone, Serialize)]
pub struct Channel {
    /// Identifier: `cm_x`, `cm_y`, `theta_dd`, `q1_dd`, …
    pub id: String,
    /// Human name.
    pub label: String,
    /// Unit.
    pub unit: String,
    /// Observed (NaN where unavailable).
    pub observed: Vec<f64>,
    /// Calculated (NaN where unavailable).
    pub calculated: Vec<f64>,
}

/// The analysis of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunAnalysis {
    /// Run name (file stem, or folder name for `Data.txt` folders).
    pub name: String,
    /// Source file.
    pub source: String,
    /// Time from line 101 (s).
    pub t: Vec<f64>,
    /// All joint angles (rad), `q[joint][sample]`.
    pub q: Vec<Vec<f64>>,
    /// 1-based indices of the free joints.
    pub free_joints: Vec<usize>,
    /// Locked joints and their angles (rad).
    pub locks: Vec<(usize, f64)>,
    /// q̇ of the free joints, differenced (and filtered as the options say) (rad/s).
    pub q_dot: Vec<Vec<f64>>,
    /// θ̇ from the gyro (rad/s).
    pub theta_dot: Vec<f64>,
    /// Joint torques k_τ·i of the free joints (N m).
    pub torque: Vec<Vec<f64>>,
    /// Thrust (N).
    pub thrust: Vec<f64>,
    /// θ̇ differenced from ARToolkit's attitude (rad/s); NaN near dropouts.
    pub theta_dot_vision: Vec<f64>,
    /// System CM velocity from ARToolkit, Table frame (m/s); NaN near dropouts.
    pub cm_velocity_vision: [Vec<f64>; 2],
    /// The compared channels.
    pub channels: Vec<Channel>,
    /// Problems worth telling the user (e.g. thrust recorded but no thruster configured).
    pub notes: Vec<String>,
}

/// Errors of the analysis of one run.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The recording and the vehicle disagree on the number of joints.
    #[error("{path}: the recording has {found} joints, the parameter file {expected}")]
    JointCount {
        /// File.
        path: String,
        /// From the parameters.
        expected: usize,
        /// In the recording.
        found: usize,
    },
    /// The experiment names a thruster the parameters lack.
    #[error("thruster {id} is not defined in the parameter file")]
    NoSuchThruster {
        /// Thruster id.
        id: u32,
    },
    /// Model assembly failed.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// The filter window is longer than the run: every filtered value would
    /// be blank (or, for the thesis's causal filter, mostly its start-up).
    #[error(
        "{path}: the filter window of {window} samples is longer than the run's {lines} lines, so no filtered value would be left to compare; expected a window of at most {lines} samples (the default is {DEFAULT_WINDOW}, about 52 ms)"
    )]
    WindowTooLong {
        /// File.
        path: String,
        /// The window (samples).
        window: usize,
        /// Lines in the run.
        lines: usize,
    },
    /// A channel has no sample where both the observed and the calculated
    /// value exist: its statistics would be made up.
    #[error(
        "{path}: no line of the run has both an observed and a calculated value of {channel} (after differencing and the {filter} filter of {window} samples); nothing can be compared"
    )]
    NothingCompared {
        /// File.
        path: String,
        /// Channel id.
        channel: String,
        /// Filter kind.
        filter: String,
        /// Filter window.
        window: usize,
    },
    /// The run records no motor current: the calculated accelerations need
    /// the joint torques k_τ × current.
    #[error(
        "{path}: the log records no motor current (the column map maps no current column), and the chapter-4 analysis calculates the accelerations from the joint torques k_τ × current; this run cannot be compared this way"
    )]
    NoCurrent {
        /// File.
        path: String,
    },
    /// The run does not fit its experiment (a locked joint moves, or no
    /// thrust is recorded in a thruster experiment).
    #[error(transparent)]
    Experiment(#[from] crate::recording::RunMismatch),
}

/// The model of one run: the experiment's locks at this run's angles,
/// once the run is checked against its experiment ([`Experiment::check_run`]).
pub fn run_model(
    params: &Params,
    experiment: &Experiment,
    rec: &Recording,
) -> Result<(Model, Vec<(usize, f64)>), AnalysisError> {
    experiment.check_run(rec)?;
    let locks = experiment.lock_angles(rec);
    let assembly = Assembly {
        locks: locks.iter().map(|&(joint, angle, _)| Lock { joint, angle }).collect(),
        braces: locks.iter().filter_map(|(_, _, b)| b.clone()).collect(),
    };
    let model = Model::new(params, &assembly)?;
    Ok((model, locks.iter().map(|l| (l.0, l.1)).collect()))
}

/// [`run_model`] for a run whose physically impossible samples are taken
/// out first ([`crate::recording::glitch`]): the joints, currents, gyro and
/// attitude before the model is built (a locked joint's angle comes from
/// the recording), the pose through the model after. Every reader of a
/// folder of runs goes through it; the error names the run.
pub fn run_model_repaired(
    params: &Params,
    experiment: &Experiment,
    rec: &mut Recording,
) -> Result<(Model, Vec<(usize, f64)>), String> {
    use crate::recording::glitch;
    glitch::repair_channels(rec, params, &experiment.columns).map_err(|e| e.to_string())?;
    let (model, locks) = run_model(params, experiment, rec).map_err(|e| crate::recording::run_error(&rec.source, e))?;
    glitch::repair_pose(rec, &model, params, &experiment.columns).map_err(|e| e.to_string())?;
    Ok((model, locks))
}

/// Analyse one run with a prepared model.
pub fn analyze_run(
    model: &Model,
    locks: &[(usize, f64)],
    thrusters: &[u32],
    rec: &Recording,
    opt: &AnalysisOptions,
) -> Result<RunAnalysis, AnalysisError> {
    analyze_run_with(model, locks, thrusters, rec, opt, None)
}

/// Generalized forces beyond the nominal model, added to the calculated
/// accelerations at each sample: `(model, workspace at the sample's state,
/// sample index, force to add to)`. The diagnosis uses it for the effects it
/// has found (friction, drag).
pub type ExtraForces<'a> = &'a (dyn Fn(&Model, &Workspace, usize, &mut crate::model::GenForce) + Sync);

/// Check that a run fits its model: the joints the recording has are the
/// model's free ones plus the `n_locks` locked ones, every thruster fired
/// exists, and the run records the currents the joint torques come from.
pub(crate) fn check_run(
    model: &Model,
    n_locks: usize,
    thrusters: &[u32],
    rec: &Recording,
) -> Result<(), AnalysisError> {
    let expected = model.free_joints().len() + n_locks;
    if expected != rec.n_joints() {
        return Err(AnalysisError::JointCount {
            path: rec.source.display().to_string(),
            expected,
            found: rec.n_joints(),
        });
    }
    for id in thrusters {
        if model.thruster(*id).is_none() {
            return Err(AnalysisError::NoSuchThruster { id: *id });
        }
    }
    if !rec.current_recorded {
        return Err(AnalysisError::NoCurrent {
            path: rec.source.display().to_string(),
        });
    }
    Ok(())
}

/// A run's differenced signals: q̇ and q̈ of the free joints (q̈ from the
/// unfiltered q̇) and θ̈ from the gyro rate, with the command step masked
/// when the options say so, and filtered when the options filter the
/// derivatives (`qd`, `qdd`, `thdd`; `qd_raw` is q̇ unfiltered).
pub(crate) struct Derivatives {
    pub(crate) qd_raw: Vec<Vec<f64>>,
    pub(crate) qd: Vec<Vec<f64>>,
    pub(crate) qdd: Vec<Vec<f64>>,
    pub(crate) thdd: Vec<f64>,
}

/// [`Derivatives`] of `rec` for the free joints `free` (1-based), with the
/// run's stencil `st` (built once per run: it is the costly part).
pub(crate) fn derivatives(rec: &Recording, st: &Stencil, free: &[usize], opt: &AnalysisOptions) -> Derivatives {
    let len = rec.len();
    let qd_raw: Vec<Vec<f64>> = free.iter().map(|&j| st.apply(&rec.q[j - 1])).collect();
    let mut qdd: Vec<Vec<f64>> = qd_raw.iter().map(|v| st.apply(v)).collect();
    let mut thdd = st.apply(&rec.gyro_rate);
    if opt.mask_command_step {
        // q̈ jumps at the command line c: q̇ estimates at c−1..c+1 straddle it,
        // and q̈ estimates use q̇ two lines either side; θ̈ uses the gyro rate directly.
        let c = rec.align;
        for v in qdd.iter_mut() {
            for x in v.iter_mut().take((c + 4).min(len)).skip(c.saturating_sub(3)) {
                *x = f64::NAN;
            }
        }
        for x in thdd.iter_mut().take((c + 2).min(len)).skip(c.saturating_sub(1)) {
            *x = f64::NAN;
        }
    }
    if opt.stage == FilterStage::Derivatives {
        let filt = |x: &[f64]| opt.filter.apply(x);
        Derivatives {
            qd: qd_raw.iter().map(|v| filt(v)).collect(),
            qdd: qdd.iter().map(|v| filt(v)).collect(),
            thdd: filt(&thdd),
            qd_raw,
        }
    } else {
        Derivatives {
            qd: qd_raw.clone(),
            qdd,
            thdd,
            qd_raw,
        }
    }
}

/// [`analyze_run`] with extra generalized forces in the calculated accelerations.
pub fn analyze_run_with(
    model: &Model,
    locks: &[(usize, f64)],
    thrusters: &[u32],
    rec: &Recording,
    opt: &AnalysisOptions,
    extra: Option<ExtraForces>,
) -> Result<RunAnalysis, AnalysisError> {
    check_run(model, locks.len(), thrusters, rec)?;
    let mut notes = Vec::new();
    let len = rec.len();
    if opt.filter.kind != FilterKind::None && opt.filter.window > len {
        return Err(AnalysisError::WindowTooLong {
            path: rec.source.display().to_string(),
            window: opt.filter.window,
            lines: len,
        });
    }
    let t = rec.realigned_time();
    let st = Stencil::new(&rec.t, opt.differencing);
    let free: Vec<usize> = model.free_joints().to_vec();
    let filt = |x: &[f64]| opt.filter.apply(x);

    let by_derivative = opt.stage == FilterStage::Derivatives;
    let Derivatives {
        qd_raw,
        qd: qd_use,
        qdd: qdd_use,
        thdd: thdd_use,
    } = derivatives(rec, &st, &free, opt);

    let torque: Vec<Vec<f64>> = free
        .iter()
        .enumerate()
        .map(|(k, &j)| {
            let kt = model.drives()[k].torque_constant;
            rec.current[j - 1].iter().map(|i| kt * i).collect()
        })
        .collect();
    if thrusters.is_empty() && rec.thrust.iter().any(|f| *f != 0.0) {
        notes.push("field 8 records thrust but the experiment names no thruster; the thrust was left out of the calculated accelerations (give --thrusters)".into());
    }

    // Per sample: observed CM acceleration and the calculated accelerations.
    let Compared {
        mut obs,
        mut calc,
        origin_rel,
    } = compare(
        model, thrusters, rec, &free, &qd_use, &qdd_use, &thdd_use, &torque, opt, extra,
    );
    if !by_derivative {
        for v in obs.iter_mut().chain(calc.iter_mut()) {
            *v = filt(v);
        }
    }

    // Vision-derived signals (for the CSV and the diagnosis).
    let (theta_dot_vision, cm_velocity_vision) = vision_signals(rec, &st, &origin_rel);
    let channels = channels(&mut obs, &mut calc, &free);
    if let Some(c) = channels.iter().find(|c| {
        !c.observed
            .iter()
            .zip(&c.calculated)
            .any(|(o, k)| o.is_finite() && k.is_finite())
    }) {
        return Err(AnalysisError::NothingCompared {
            path: rec.source.display().to_string(),
            channel: c.id.clone(),
            filter: format!("{:?}", opt.filter.kind).to_lowercase(),
            window: opt.filter.window,
        });
    }
    let q_dot = if by_derivative {
        qd_use
    } else {
        qd_raw.iter().map(|v| filt(v)).collect()
    };
    Ok(RunAnalysis {
        name: rec.name.clone(),
        source: rec.source.display().to_string(),
        t,
        q: rec.q.clone(),
        free_joints: free,
        locks: locks.to_vec(),
        q_dot,
        theta_dot: rec.gyro_rate.clone(),
        torque,
        thrust: rec.thrust.clone(),
        theta_dot_vision,
        cm_velocity_vision,
        channels,
        notes,
    })
}

/// Observed and calculated accelerations per channel (CM x, y, θ̈, then
/// each free joint's q̈; NaN where a sample has no rates), and the base
/// origin relative to the system CM per sample.
struct Compared {
    obs: Vec<Vec<f64>>,
    calc: Vec<Vec<f64>>,
    origin_rel: Vec<Vec2>,
}

/// The forward dynamics per sample with the recorded torques (and thrust,
/// and `extra`), beside the observed accelerations: the differentiated
/// rates and, for the CM, the accelerometer less the rotation's part at its
/// point.
#[allow(clippy::too_many_arguments)]
fn compare(
    model: &Model,
    thrusters: &[u32],
    rec: &Recording,
    free: &[usize],
    qd_use: &[Vec<f64>],
    qdd_use: &[Vec<f64>],
    thdd_use: &[f64],
    torque: &[Vec<f64>],
    opt: &AnalysisOptions,
    extra: Option<ExtraForces>,
) -> Compared {
    let n = model.n_joints();
    let len = rec.len();
    let point = if opt.lever_arm { model.imu() } else { model.body_cm(0) };
    let mut obs = vec![vec![f64::NAN; len]; n + 3];
    let mut calc = vec![vec![f64::NAN; len]; n + 3];
    let mut ws = Workspace::new();
    let mut q = [0.0; crate::model::MAX_JOINTS];
    let mut rates = [0.0; crate::model::MAX_BODIES];
    let mut acc = [0.0; crate::model::MAX_BODIES];
    let mut tau = [0.0; crate::model::MAX_JOINTS];
    let per_thruster = 1.0 / thrusters.len().max(1) as f64;
    let origin = model.base_origin();
    let mut origin_rel = vec![Vec2::zeros(); len];
    for i in 0..len {
        for (k, &j) in free.iter().enumerate() {
            q[k] = rec.q[j - 1][i];
            rates[k + 1] = qd_use[k][i];
            acc[k + 1] = qdd_use[k][i];
            tau[k] = torque[k][i];
        }
        rates[0] = rec.gyro_rate[i];
        acc[0] = thdd_use[i];
        if !rates[..=n].iter().all(|v| v.is_finite()) {
            // No rates (the first and last lines): positions only.
            ws.set_configuration(model, &q[..n]);
            origin_rel[i] = ws.position(model, &origin);
            continue;
        }
        ws.update(model, &q[..n], &rates[..=n]);
        origin_rel[i] = ws.position(model, &origin);
        let mut g = model.zero_force();
        if !thrusters.is_empty() {
            ws.add_thrusters(model, thrusters, rec.thrust[i] * per_thruster, &mut g);
        }
        if let Some(f) = extra {
            f(model, &ws, i, &mut g);
        }
        let a = ws.forward(model, &tau[..n], &g);
        calc[0][i] = a.cm.x;
        calc[1][i] = a.cm.y;
        calc[2..n + 3].iter_mut().zip(a.rot()).for_each(|(c, v)| c[i] = *v);
        // Observed.
        obs[2][i] = acc[0];
        for k in 0..n {
            obs[3 + k][i] = acc[k + 1];
        }
        if acc[..=n].iter().all(|v| v.is_finite()) {
            let rho = ws.acceleration(model, &point, &acc[..=n]);
            let cm = Vec2::new(rec.accel_x[i], rec.accel_y[i]) - rho;
            obs[0][i] = cm.x;
            obs[1][i] = cm.y;
        }
    }
    Compared { obs, calc, origin_rel }
}

/// θ̇ of the camera's attitude and the system CM's velocity from ARToolkit:
/// r_cm = r_O0 − T₀ ⁰ρ_O0(q) (Table frame), differenced by `st`.
fn vision_signals(rec: &Recording, st: &Stencil, origin_rel: &[Vec2]) -> (Vec<f64>, [Vec<f64>; 2]) {
    let len = rec.len();
    let theta_vis = unwrap_angles(&rec.theta);
    let theta_dot_vision = st.apply(&theta_vis);
    let mut cm_pos = [vec![f64::NAN; len], vec![f64::NAN; len]];
    for i in 0..len {
        if rec.vision_ok(i) {
            let rho = crate::math::rotate(theta_vis[i], origin_rel[i]);
            cm_pos[0][i] = rec.base_x[i] - rho.x;
            cm_pos[1][i] = rec.base_y[i] - rho.y;
        }
    }
    let cm_velocity_vision = [st.apply(&cm_pos[0]), st.apply(&cm_pos[1])];

    (theta_dot_vision, cm_velocity_vision)
}

/// The compared channels, taking the series out of `obs` and `calc`.
fn channels(obs: &mut [Vec<f64>], calc: &mut [Vec<f64>], free: &[usize]) -> Vec<Channel> {
    let mut channels = vec![
        Channel {
            id: "cm_x".into(),
            label: "system CM acceleration, x (link 0 frame)".into(),
            unit: "m/s²".into(),
            observed: std::mem::take(&mut obs[0]),
            calculated: std::mem::take(&mut calc[0]),
        },
        Channel {
            id: "cm_y".into(),
            label: "system CM acceleration, y (link 0 frame)".into(),
            unit: "m/s²".into(),
            observed: std::mem::take(&mut obs[1]),
            calculated: std::mem::take(&mut calc[1]),
        },
        Channel {
            id: "theta_dd".into(),
            label: "base angular acceleration θ̈".into(),
            unit: "rad/s²".into(),
            observed: std::mem::take(&mut obs[2]),
            calculated: std::mem::take(&mut calc[2]),
        },
    ];
    for (k, &j) in free.iter().enumerate() {
        channels.push(Channel {
            id: format!("q{j}_dd"),
            label: format!("joint {j} angular acceleration q̈{j}"),
            unit: "rad/s²".into(),
            observed: std::mem::take(&mut obs[3 + k]),
            calculated: std::mem::take(&mut calc[3 + k]),
        });
    }
    channels
}

/// A run's default display name: the file stem, or the folder name for
/// `…/Data.txt` ([`crate::recording::default_run_name`]; a recording's own
/// name is [`Recording::name`]).
pub fn run_name(path: &std::path::Path) -> String {
    crate::recording::default_run_name(path)
}
