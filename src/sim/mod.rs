//! The simulator: the ABV on its air-bearing table, flying the thesis's
//! maneuvers under Black-Jaguar-like joint control, recorded by a logger
//! with realistic sensors, with any effect of the vocabulary switched on.
//!
//! One run: draw the maneuver and the initial drift from the run's seed,
//! build the true plant (effects applied), integrate the full equations of
//! motion with Dormand–Prince 5(4) in two segments (before and after the
//! command at line 101), sample the state by dense output at the logger's
//! time stamps, and pass the samples through the sensor models.
//!
//! The scenario's model forms ([`forms`]: drive, friction smoothing, pucks,
//! sensor details, initial attitude) and the extras of the effects file
//! ([`extras`]: physics outside the vocabulary) change the plant and the
//! sensors; left unset they are today's simulator, bit for bit.

pub mod extras;
pub mod forms;
pub mod output;
pub mod plant;
pub mod scenario;
pub mod sensors;
pub mod settings;
pub mod spot;
mod truth;

pub use truth::{RunTruth, Truth};

use crate::effects::Effect;
use crate::math::{Vec2, v2};
use crate::model::{Assembly, Lock, Model, Workspace};
use crate::ode::{self, Stats, Tolerances};
use crate::params::Params;
use crate::params::PointSpec;
use crate::recording::{COMMAND_LINE, Recording};
use crate::rng::Rng;
use anyhow::Context;
use extras::Extra;
use forms::{AttitudeRule, ControllerForm, PuckLayout};
use plant::{DriveSim, Instant, MotorLimit, Plant};
use scenario::{Maneuver, Scenario};
use sensors::{JointSource, SensorEffects, stream};
use std::path::PathBuf;

/// Everything a simulation needs.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Experiment name (a key of the scenario's `[experiment.*]`).
    pub experiment: String,
    /// Nominal vehicle parameters.
    pub params: Params,
    /// The scenario, with its model forms (`scenario.forms`).
    pub scenario: Scenario,
    /// Effects switched on (their mean parameters when they vary).
    pub effects: Vec<Effect>,
    /// The run-to-run spread of each effect (parallel to `effects`; empty,
    /// or empty maps: the same in every run), resolved per run by
    /// [`crate::effects::resolve_for_run`].
    pub spread: Vec<crate::effects::Spread>,
    /// Physics outside the vocabulary (`[[extra]]` of the effects file).
    pub extras: Vec<Extra>,
    /// Base seed.
    pub seed: u64,
    /// Perfect sensors: no noise, quantisation, dropouts or stalls (time
    /// stamps still jitter).
    pub noise_free: bool,
    /// Integrator tolerances.
    pub tol: Tolerances,
}

/// One simulated run.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// The recording (SI).
    pub recording: Recording,
    /// What went into it.
    pub truth: RunTruth,
    /// The true state at every line.
    pub samples: Vec<Instant>,
    /// The plant that produced it.
    pub plant: Plant,
    /// The run's effects ([`SimConfig::effects_for_run`]).
    pub effects: Vec<Effect>,
}

impl SimConfig {
    /// The effects of run `index` (0-based), with any spread drawn from the
    /// run's seed ([`crate::effects::resolve_for_run`]).
    pub fn effects_for_run(&self, index: usize) -> anyhow::Result<Vec<Effect>> {
        crate::effects::resolve_for_run(&self.effects, &self.spread, index, self.seed).map_err(anyhow::Error::msg)
    }
}

pub use crate::rng::run_seed;

fn spread(r: &mut Rng, centre: f64, half: f64) -> f64 {
    centre + r.range(-half, half)
}

/// The `pucks = "link_cms"` layout: one puck under the CM of every link
/// of `params`.
pub fn pucks_at_link_cms(params: &Params) -> Vec<PointSpec> {
    (params.file.links.iter().enumerate())
        .map(|(link, l)| PointSpec {
            name: Some(format!("under the CM of link {link}")),
            link,
            at: l.cm,
        })
        .collect()
}

/// The true parameters of a run: the nominal ones with the inertia and
/// mass errors (of `effects`, the run's) and the puck layout of the forms
/// applied.
fn true_params(cfg: &SimConfig, effects: &[Effect]) -> anyhow::Result<Params> {
    let mut truep = cfg.params.clone();
    for e in effects {
        match *e {
            Effect::InertiaError { link, inertia } => truep.file.links[link].inertia = inertia,
            Effect::MassError { link, mass } => truep.file.links[link].mass = mass,
            Effect::JointPosition { joint, x, y } => truep.file.links[joint - 1].next = [x, y],
            _ => {}
        }
    }
    let forms = &cfg.scenario.forms;
    match forms.pucks.unwrap_or(PuckLayout::Params) {
        PuckLayout::Params => {}
        PuckLayout::LinkCms => truep.file.pucks = pucks_at_link_cms(&truep),
        PuckLayout::None => truep.file.pucks.clear(),
    }
    let n_links = truep.file.links.len();
    for (i, p) in forms.extra_pucks.iter().flatten().enumerate() {
        if p.link >= n_links {
            anyhow::bail!(
                "forms.extra_pucks[{i}].link = {}: {} has links 0..={}",
                p.link,
                cfg.params.source.display(),
                n_links - 1
            );
        }
        truep.file.pucks.push(PointSpec {
            name: Some(format!("extra puck {}", i + 1)),
            link: p.link,
            at: p.at,
        });
    }
    Ok(truep)
}

/// Build the true plant of a run: true inertias and masses, locks, brace,
/// pucks, drives, effects (their mean values) and extras.
pub fn build_plant(cfg: &SimConfig, m: &Maneuver, locks: &[(usize, f64, Option<String>)]) -> anyhow::Result<Plant> {
    build_plant_with(cfg, &cfg.effects, m, locks)
}

/// [`build_plant`] with the effects of one run.
fn build_plant_with(
    cfg: &SimConfig,
    effects: &[Effect],
    m: &Maneuver,
    locks: &[(usize, f64, Option<String>)],
) -> anyhow::Result<Plant> {
    let truep = true_params(cfg, effects)?;
    let assembly = Assembly {
        locks: locks.iter().map(|&(joint, angle, _)| Lock { joint, angle }).collect(),
        braces: locks.iter().filter_map(|(_, _, b)| b.clone()).collect(),
    };
    let model = Model::new(&truep, &assembly)?;
    let free = model.free_joints().to_vec();
    if free != m.joints_moving {
        anyhow::bail!(
            "experiment `{}`: joints_moving = {:?} but the locks leave joints {:?} free",
            cfg.experiment,
            m.joints_moving,
            free
        );
    }
    let forms = cfg.scenario.forms.resolved();
    let drives = model
        .drives()
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let motor = match forms.controller.unwrap_or(ControllerForm::MotorCurve) {
                ControllerForm::MotorCurve => MotorLimit::Curve {
                    stall_current: d.stall_current.with_context(|| {
                        format!(
                            "{}: joint[{}].stall_current is needed to simulate the motor",
                            cfg.params.source.display(),
                            d.joint - 1
                        )
                    })?,
                    no_load_speed: d.no_load_speed.with_context(|| {
                        format!(
                            "{}: joint[{}].no_load_speed is needed to simulate the motor",
                            cfg.params.source.display(),
                            d.joint - 1
                        )
                    })?,
                },
                ControllerForm::BackEmf => MotorLimit::BackEmf {
                    supply_voltage: forms.supply_voltage.unwrap_or(forms::SUPPLY_VOLTAGE),
                    resistance: forms.armature_resistance.unwrap_or(forms::ARMATURE_RESISTANCE),
                },
            };
            Ok(DriveSim {
                kp: m.kp[k],
                kd: m.kd[k],
                k_nominal: d.torque_constant,
                k_true: d.torque_constant,
                current_limit: d.current_limit,
                motor,
                zero_offset: 0.0,
                viscous: 0.0,
                coulomb: 0.0,
                coulomb_width: forms.coulomb_width(),
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    for id in &m.thrusters {
        if model.thruster(*id).is_none() {
            anyhow::bail!(
                "experiment `{}` fires thruster {id}, which {} does not define",
                cfg.experiment,
                cfg.params.source.display()
            );
        }
    }
    if let Some(x) = cfg.extras.iter().find(|x| matches!(x, Extra::PowerOnImpulse { .. })) {
        anyhow::bail!(
            "extra {}: only --experiment spot has a power-on (the arm's servos switching on); the {} maneuver commands its joints at line 101 instead",
            x.id(),
            cfg.experiment
        );
    }
    let extras = cfg.extras.iter().filter_map(|x| x.resolve(&model)).collect();
    let mut plant = Plant {
        model,
        drives,
        thrusters: m.thrusters.clone(),
        puck_drag: 0.0,
        tilt: Vec2::zeros(),
        thrust_scale: 1.0,
        thruster_factor: vec![1.0; m.thrusters.len()],
        slope: [[0.0; 2]; 2],
        base_friction: (0.0, 0.0),
        extras,
    };
    for e in effects {
        if let Effect::ThrusterScale { thruster, .. } = e
            && model_thruster_missing(&plant.model, *thruster)
        {
            anyhow::bail!(
                "effect thruster_scale names thruster {thruster}, which {} does not define",
                cfg.params.source.display()
            );
        }
    }
    plant.apply_effects(effects);
    Ok(plant)
}

fn model_thruster_missing(model: &Model, id: u32) -> bool {
    model.thruster(id).is_none()
}

/// Simulate run `index` (0-based) of the configuration.
pub fn simulate_run(cfg: &SimConfig, index: usize) -> anyhow::Result<SimRun> {
    let m = cfg.scenario.maneuver(&cfg.experiment)?;
    let effects = cfg.effects_for_run(index)?;
    let seed = run_seed(cfg.seed, index);
    let rng = |s: u64| Rng::derive(seed, s);
    let mut mr = rng(stream::MANEUVER);
    let q_start: Vec<f64> = (0..m.q_start.len())
        .map(|k| spread(&mut mr, m.q_start[k], m.q_start_spread[k]))
        .collect();
    let q_end: Vec<f64> = (0..m.q_end.len())
        .map(|k| spread(&mut mr, m.q_end[k], m.q_end_spread[k]))
        .collect();
    let locks: Vec<(usize, f64, Option<String>)> = m
        .lock
        .iter()
        .map(|l| (l.joint, spread(&mut mr, l.angle, l.spread), l.brace.clone()))
        .collect();
    let plant = build_plant_with(cfg, &effects, m, &locks)?;
    let n = plant.n();
    let d = n + 3;

    // Logger time stamps; line 101 is the command.
    let mut tr = rng(stream::TIMING);
    let t = sensors::time_stamps(&cfg.scenario.timing, &mut tr, !cfg.noise_free);
    let clock0 = tr.range(cfg.scenario.timing.clock_start[0], cfg.scenario.timing.clock_start[1]);
    let t_cmd = t[COMMAND_LINE];
    let t_end = *t.last().expect("timing.lines > 0");

    // Initial state: at rest at q_start (in the drives' terms: the true
    // angle is q_start plus a joint offset), drifting slowly.
    let mut ir = rng(stream::INITIAL);
    let init = &cfg.scenario.initial;
    let forms = cfg.scenario.forms.resolved();
    let true_angle = |cmd: &[f64]| -> Vec<f64> { (0..n).map(|k| cmd[k] + plant.drives[k].zero_offset).collect() };
    let (q_true_start, q_true_end) = (true_angle(&q_start), true_angle(&q_end));
    let spread_theta = forms.attitude_spread.unwrap_or(forms::ATTITUDE_SPREAD);
    let mut swing = None;
    let mut y = vec![0.0; 2 * d];
    y[0] = ir.range(-init.position_spread, init.position_spread);
    y[1] = ir.range(-init.position_spread, init.position_spread);
    y[2] = match forms.initial_attitude.unwrap_or(AttitudeRule::Uniform) {
        AttitudeRule::Uniform => ir.range(-std::f64::consts::PI, std::f64::consts::PI),
        AttitudeRule::Around => forms.attitude_centre.unwrap_or(0.0) + ir.range(-spread_theta, spread_theta),
        AttitudeRule::HalfSwing => {
            let s = forms::attitude_swing(&plant.model, &q_true_start, &q_true_end);
            swing = Some(s);
            -0.5 * s + ir.range(-spread_theta, spread_theta)
        }
    };
    y[3..d].copy_from_slice(&q_true_start);
    y[d] = ir.normal() * init.velocity_sd;
    y[d + 1] = ir.normal() * init.velocity_sd;
    y[d + 2] = (ir.normal() * init.rate_sd).to_radians();
    let initial = y.clone();

    let mut samples: Vec<Option<Instant>> = vec![None; t.len()];
    let mut ws = Workspace::new();
    let mut ws_out = Workspace::new();
    let mut stats = Stats::default();
    for (seg, (t0, t1, cmd)) in [(0.0, t_cmd, &q_start), (t_cmd, t_end, &q_end)].into_iter().enumerate() {
        // Samples of this segment: before the command in the first, from it on in the second.
        let idx: Vec<usize> = (0..t.len())
            .filter(|&i| if seg == 0 { t[i] < t_cmd } else { t[i] >= t_cmd })
            .collect();
        let at: Vec<f64> = idx.iter().map(|&i| t[i]).collect();
        let st = ode::integrate_dense(
            |_, y, dy| plant.rhs(&mut ws, y, cmd, dy),
            t0,
            &mut y,
            t1,
            &cfg.tol,
            &at,
            |k, _, ys| samples[idx[k]] = Some(plant.evaluate(&mut ws_out, ys, cmd)),
        )
        .with_context(|| format!("run {}: integration failed", index + 1))?;
        stats.evals += st.evals;
        stats.accepted += st.accepted;
        stats.rejected += st.rejected;
    }
    let samples: Vec<Instant> = samples.into_iter().map(|s| s.expect("every line sampled")).collect();

    // The full vehicle's joints: free ones from the state, locked ones fixed.
    let n_full = cfg.params.n_joints();
    let joints: Vec<JointSource> = (1..=n_full)
        .map(|j| match plant.model.free_joints().iter().position(|&f| f == j) {
            Some(k) => JointSource::Free(k),
            None => JointSource::Locked(locks.iter().find(|l| l.0 == j).map(|l| l.1).unwrap_or(0.0)),
        })
        .collect();
    let thrust: f64 = m
        .thrusters
        .iter()
        .filter_map(|id| plant.model.thruster(*id))
        .fold(0.0, |a, t| a + t.force);
    let fx =
        SensorEffects::new(&effects, &cfg.extras, &cfg.scenario.forms).with_base_cm(v2(cfg.params.file.links[0].cm));
    let sensor_settings = cfg.scenario.forms.sensors(&cfg.scenario.sensors);
    let mut recording = sensors::record(
        &plant.model,
        &samples,
        &t,
        clock0,
        &joints,
        thrust,
        &sensor_settings,
        &fx,
        !cfg.noise_free,
        rng,
    );
    let file = format!("run{:02}.txt", index + 1);
    recording.source = PathBuf::from(&file);
    let truth = RunTruth {
        file,
        seed,
        q_start,
        q_end,
        kp: m.kp.clone(),
        kd: m.kd.clone(),
        q2_locked: locks.iter().find(|l| l.0 == 2).map(|l| l.1),
        locks: locks
            .iter()
            .map(|l| truth::LockTruth {
                joint: l.0,
                angle: l.1,
                brace: l.2.clone(),
            })
            .collect(),
        thrusters: m.thrusters.clone(),
        initial_state: initial,
        clock_start: clock0,
        attitude_swing: swing,
        rhs_evaluations: stats.evals,
        steps_accepted: stats.accepted,
        steps_rejected: stats.rejected,
    };
    Ok(SimRun {
        recording,
        truth,
        samples,
        plant,
        effects,
    })
}

/// Simulate `runs` runs in parallel (deterministic: each run has its own seed).
pub fn simulate(cfg: &SimConfig, runs: usize) -> anyhow::Result<Vec<SimRun>> {
    use rayon::prelude::*;
    (0..runs).into_par_iter().map(|i| simulate_run(cfg, i)).collect()
}

/// The nominal position of the IMU (for reports).
pub fn nominal_imu(params: &Params) -> Vec2 {
    v2(params.file.imu.at)
}
