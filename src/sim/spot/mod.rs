//! The SPOT simulator: Carleton's RED platform with its 3-link arm, flown
//! through the Combined Experiment's phases and logged as the lab's logger
//! does (`ExpLog*`, 81 comma-separated fields of ApplyDataDictionaryCE.m).
//!
//! A run: draw its clocks and plan from its seed ([`timeline`]); rest on
//! the table until the power-on, when the air bearings float the base and
//! the servos drive the arm to its start pose ([`plant`]: spacearm's model
//! with the servos prescribing the joints); float freely, the thrusters
//! commanded to exactly 0, until the controlled phase, where the lab's PD
//! ([`controller`]) holds the base on its setpoints through the thrusters'
//! allocation and PWM ([`crate::thrusters`]) while the arm moves; integrate
//! with DOPRI5 piece by piece between the instants where the forces change
//! (lines, PWM periods, valve closings), sampling PhaseSpace's frames by
//! dense output `lag` s before their stamps; then write the fields
//! ([`sensors`], [`writer`]) and the truth ([`truth`]).

pub mod controller;
mod flight;
pub mod plant;
pub mod scenario;
pub mod sensors;
pub mod timeline;
pub mod truth;
pub mod writer;

use crate::effects::{Effect, Spread};
use crate::math::{Vec2, rotate, v2};
use crate::model::{Assembly, MAX_JOINTS, Model, Workspace};
use crate::ode::{self, Stats, Tolerances};
use crate::params::Params;
use crate::rng::Rng;
use crate::sim::extras::Extra;
use crate::thrusters::allocation::Layout as ThrusterLayout;
use crate::thrusters::pwm::Valves;
use anyhow::{Context, bail};
use flight::Flight;
use plant::{Drive, SpotPlant};
use scenario::{ArmForm, SpotForms, SpotScenario};
use sensors::{FrameLog, LineLog, SensorSetup, stream};
use std::path::Path;
use timeline::{Plan, Timeline};
use truth::{SpotRunTruth, SpotTruth};
use writer::Layout;

/// Everything a SPOT simulation needs.
#[derive(Debug, Clone)]
pub struct SpotConfig {
    /// The nominal vehicle (params/spot/red.toml).
    pub params: Params,
    /// The scenario with the forms applied.
    pub scenario: SpotScenario,
    /// The forms set.
    pub forms: SpotForms,
    /// Effects (mean values).
    pub effects: Vec<Effect>,
    /// Their run-to-run spread ([`crate::effects::resolve_for_run`]).
    pub spread: Vec<Spread>,
    /// Physics outside the vocabulary.
    pub extras: Vec<Extra>,
    /// Base seed.
    pub seed: u64,
    /// Perfect sensors: no noise, biases, quantisation or lost frames.
    pub noise_free: bool,
    /// Integrator tolerances.
    pub tol: Tolerances,
    /// Fields per line.
    pub layout: Layout,
}

/// One simulated run.
#[derive(Debug, Clone)]
pub struct SpotRun {
    /// The log's text.
    pub text: String,
    /// The fields of every line.
    pub rows: Vec<[f64; writer::FIELDS]>,
    /// The true state on every line, and what the software did.
    pub lines: Vec<LineLog>,
    /// The run's clocks.
    pub timeline: Timeline,
    /// The true plant.
    pub plant: SpotPlant,
    /// The run's effects.
    pub effects: Vec<Effect>,
    /// What went into it.
    pub truth: SpotRunTruth,
}

/// Why an effect of the vocabulary cannot be simulated on SPOT, if it cannot.
pub fn not_for_spot(e: &Effect, params: &Params) -> Option<String> {
    match e {
        Effect::TorqueConstant { .. } | Effect::CurrentClip { .. } => Some(format!(
            "{} acts on the motor current, which the SPOT logs do not record (the servos' currents are not in ApplyDataDictionaryCE.m's fields)",
            e.id()
        )),
        Effect::JointViscous { .. } | Effect::JointCoulomb { .. } => Some(format!(
            "{} is a torque in a joint that SPOT's position-controlled servos hold on its command: it changes no logged channel (no current is logged to show the torque)",
            e.id()
        )),
        Effect::PuckDrag { .. } if params.file.pucks.is_empty() => Some(format!(
            "puck_drag acts at the air pads, and {} places none ([[puck]]); give their positions to simulate it",
            params.source.display()
        )),
        Effect::ThrusterScale { thruster, .. } if !params.file.thrusters.iter().any(|t| t.id == *thruster) => {
            Some(format!(
                "thruster_scale names thruster {thruster}, which {} does not define (thrusters {})",
                params.source.display(),
                params
                    .file
                    .thrusters
                    .iter()
                    .map(|t| t.id.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        }
        _ => None,
    }
}

impl SpotConfig {
    /// Check the effects and extras against SPOT: an error naming the first
    /// that cannot apply, and why.
    pub fn check(&self) -> anyhow::Result<()> {
        for (i, e) in self.effects.iter().enumerate() {
            if let Some(why) = not_for_spot(e, &self.params) {
                bail!("effect[{i}] ({}) cannot be simulated on SPOT: {why}", e.id());
            }
        }
        for (i, x) in self.extras.iter().enumerate() {
            if let Extra::JointSpring { .. } = x {
                bail!(
                    "extra[{i}] ({}) cannot be simulated on SPOT: a joint torque that the position-controlled servos override, seen in no logged channel",
                    x.id()
                );
            }
        }
        if self.params.n_joints() != self.scenario.servos.start_pose.len() {
            bail!(
                "{} has {} joints, the SPOT scenario {}",
                self.params.source.display(),
                self.params.n_joints(),
                self.scenario.servos.start_pose.len()
            );
        }
        self.scenario
            .check(self.params.n_joints())
            .map_err(anyhow::Error::msg)?;
        ThrusterLayout::from_params(&self.params).map_err(anyhow::Error::msg)?;
        Ok(())
    }

    /// The effects of run `index` (0-based).
    pub fn effects_for_run(&self, index: usize) -> anyhow::Result<Vec<Effect>> {
        crate::effects::resolve_for_run(&self.effects, &self.spread, index, self.seed).map_err(anyhow::Error::msg)
    }

    /// The arm's form.
    pub fn arm(&self) -> ArmForm {
        self.forms.arm.unwrap_or_default()
    }
}

/// The session folder's name: `ExperimentData_RED_<date>` with a date drawn
/// from the seed (year 2099, so that it is never a real session's).
pub fn session_name(seed: u64) -> String {
    format!(
        "ExperimentData_RED_2099_{}_{}_{}_{}",
        1 + seed % 12,
        1 + (seed / 12) % 28,
        (seed / 336) % 24,
        (seed / 8064) % 60
    )
}

/// A run's log name: `ExpLog`, `ExpLog1`, … as the lab numbers them.
pub fn log_name(index: usize) -> String {
    if index == 0 {
        "ExpLog".into()
    } else {
        format!("ExpLog{index}")
    }
}

/// The true vehicle of a run: the nominal one with the mass, inertia and
/// joint position effects.
fn true_params(params: &Params, effects: &[Effect]) -> Params {
    let mut p = params.clone();
    for e in effects {
        match *e {
            Effect::InertiaError { link, inertia } => p.file.links[link].inertia = inertia,
            Effect::MassError { link, mass } => p.file.links[link].mass = mass,
            Effect::JointPosition { joint, x, y } => p.file.links[joint - 1].next = [x, y],
            _ => {}
        }
    }
    p
}

/// The valves' physics: each thruster's delivered/nominal force from the
/// thrust effects, the shared supply, the shortest opening.
fn valves(sc: &SpotScenario, layout: &ThrusterLayout, effects: &[Effect]) -> Valves {
    let mut v = Valves::nominal(sc.thrusters.pwm_period);
    v.min_pulse = sc.thrusters.min_pulse;
    v.min_pulse_rule = sc.thrusters.min_pulse_rule;
    for e in effects {
        for i in 0..layout.len() {
            let axis = crate::thrusters::axis_of(layout.direction[i]);
            match *e {
                Effect::ThrustScale { k } => v.scale[i] *= k,
                Effect::ThrusterScale { thruster, k } if thruster == layout.ids[i] => v.scale[i] *= k,
                Effect::ThrustAxisScale { axis: a, k } if a == axis => v.scale[i] *= k,
                _ => {}
            }
        }
        if let Effect::ThrustValveDecay { m, n0 } = *e {
            v.decay = Some((m, n0));
        }
    }
    v
}

/// The PhaseSpace frames as they are sampled: the true pose of the tracked
/// point `lag` s before each stamp, measured.
struct Frames {
    at: Vec<f64>,
    logs: Vec<FrameLog>,
    next: usize,
    rng: Rng,
    tracked: crate::model::BodyPoint,
    black: ([f64; 3], [f64; 3]),
    t_on: f64,
    sd: (f64, f64),
    noisy: bool,
    ws: Workspace,
}

impl Frames {
    /// The camera's frames of a run: the timeline's frames less the camera
    /// lag, the tracked point, the black target's drift drawn from
    /// `rngs[0]` and the camera's noise from `rngs[1]`.
    fn new(
        sc: &SpotScenario,
        tl: &Timeline,
        lag: f64,
        tracked: crate::model::BodyPoint,
        rngs: [Rng; 2],
        noisy: bool,
    ) -> Frames {
        let [mut other, camera] = rngs;
        let bs = &sc.black;
        let black0 = [
            other.range(bs.x[0], bs.x[1]),
            other.range(bs.y[0], bs.y[1]),
            other.range(bs.attitude[0], bs.attitude[1]),
        ];
        let black_v = [
            other.normal() * 5e-4,
            other.normal() * 5e-4,
            other.range(-bs.rate, bs.rate),
        ];
        Frames {
            at: tl.frames.iter().map(|s| s - lag).collect(),
            logs: Vec::with_capacity(tl.frames.len()),
            next: 0,
            rng: camera,
            tracked,
            black: (black0, black_v),
            t_on: tl.t[tl.k_on],
            sd: (sc.camera.position_noise, sc.camera.attitude_noise),
            noisy,
            ws: Workspace::new(),
        }
    }

    fn sample(&mut self, model: &Model, t: f64, y: &[f64]) {
        let n = model.n_joints();
        let d = n + 3;
        self.ws.set_configuration(model, &y[3..d]);
        let p = Vec2::new(y[0], y[1]) + rotate(y[2], self.ws.position(model, &self.tracked));
        let red = sensors::measure([p.x, p.y, y[2]], self.sd.0, self.sd.1, &mut self.rng, self.noisy);
        let (b0, bv) = self.black;
        let dt = (t - self.t_on).max(0.0);
        let black = sensors::measure(
            [b0[0] + bv[0] * dt, b0[1] + bv[1] * dt, b0[2] + bv[2] * dt],
            self.sd.0,
            self.sd.1,
            &mut self.rng,
            self.noisy,
        );
        self.logs.push(FrameLog { red, black });
        self.next += 1;
    }
}

/// Integrate from `t0` to `t1` under `drive`, sampling the frames whose
/// times fall in it.
#[allow(clippy::too_many_arguments)]
fn advance(
    plant: &SpotPlant,
    ws: &mut Workspace,
    drive: &Drive,
    y: &mut [f64],
    t0: f64,
    t1: f64,
    h: &mut Option<f64>,
    tol: &Tolerances,
    frames: &mut Frames,
    stats: &mut Stats,
) -> Result<(), ode::IntegrationError> {
    if t1 <= t0 {
        return Ok(());
    }
    let mut buf = [0.0; ode::MAX_STATE];
    let n = y.len();
    let (st, next_h) = ode::integrate_from(
        |_, yy, dy| plant.rhs(ws, yy, drive, dy),
        t0,
        y,
        t1,
        tol,
        *h,
        |step| {
            while frames.next < frames.at.len() && frames.at[frames.next] <= step.t1() {
                let t = frames.at[frames.next];
                step.interpolate(t, &mut buf[..n]);
                frames.sample(&plant.model, t, &buf[..n]);
            }
        },
    )?;
    *h = Some(next_h);
    stats.evals += st.evals;
    stats.accepted += st.accepted;
    stats.rejected += st.rejected;
    Ok(())
}

/// The power-on impulse of the extras, drawn: (angular impulse, duration).
fn power_on_impulse(extras: &[Extra], r: &mut Rng) -> Option<(f64, f64)> {
    extras.iter().find_map(|x| match *x {
        Extra::PowerOnImpulse {
            impulse,
            spread,
            duration,
            random_sign,
        } => {
            let mut j = impulse + spread * r.normal();
            if random_sign && r.chance(0.5) {
                j = -j;
            }
            Some((j, duration))
        }
        _ => None,
    })
}

/// The true plant: the true vehicle's model with the layout's thrusters,
/// the extras and the effects.
fn true_plant(cfg: &SpotConfig, model: Model, layout: &ThrusterLayout, effects: &[Effect]) -> SpotPlant {
    let sc = &cfg.scenario;
    let thrusters = layout
        .ids
        .iter()
        .map(|id| {
            let t = model.thruster(*id).expect("a thruster of the layout");
            (t.point, t.direction)
        })
        .collect();
    let mut plant = SpotPlant {
        extras: cfg.extras.iter().filter_map(|x| x.resolve(&model)).collect(),
        model,
        thrusters,
        servos: sc.servos.clone(),
        joint_offset: [0.0; MAX_JOINTS],
        tilt: Vec2::zeros(),
        slope: [[0.0; 2]; 2],
        base_friction: (0.0, 0.0),
        puck_drag: 0.0,
    };
    plant.apply_effects(effects);
    plant
}

/// The state at rest: the base CM where the plan's pose puts it (`cm0` the
/// base link's CM in link 0), the joints at the rest pose, no velocity.
fn rest_state(model: &Model, ws: &mut Workspace, plan: &Plan, cm0: Vec2, d: usize) -> Vec<f64> {
    ws.set_configuration(model, &plan.rest);
    let base_cm = ws.position(model, &model.point_on_link(0, cm0));
    let theta0 = plan.base[2];
    let r_cm = Vec2::new(plan.base[0], plan.base[1]) - rotate(theta0, base_cm);
    let mut y = vec![0.0; 2 * d];
    y[0] = r_cm.x;
    y[1] = r_cm.y;
    y[2] = theta0;
    y[3..d].copy_from_slice(&plan.rest);
    y
}

/// The point the camera tracks, from the base CM, when an effect moves it.
fn tracked_point(effects: &[Effect]) -> Option<Vec2> {
    effects.iter().find_map(|e| match *e {
        Effect::TrackedPoint { x, y } => Some(Vec2::new(x, y)),
        _ => None,
    })
}

/// What the logger writes a run from.
struct Log<'a> {
    cfg: &'a SpotConfig,
    plant: &'a SpotPlant,
    effects: &'a [Effect],
    arm: ArmForm,
    noisy: bool,
    tl: &'a Timeline,
    lines: &'a [LineLog],
    frames: &'a [FrameLog],
}

impl Log<'_> {
    /// The log's rows and its text in the configured layout.
    fn write(&self, rng: &dyn Fn(u64) -> Rng) -> (String, Vec<[f64; writer::FIELDS]>) {
        let (cfg, effects, arm, noisy, tl, lines) = (self.cfg, self.effects, self.arm, self.noisy, self.tl, self.lines);
        let sc = &cfg.scenario;
        let model = &self.plant.model;
        let plant = self.plant;
        let fx = sensor_effects(effects, &cfg.extras);
        let imu_at = fx.imu.unwrap_or_else(|| v2(cfg.params.file.imu.at));
        let setup = SensorSetup {
            sc,
            model,
            imu: model.point_on_link(0, imu_at),
            arm,
            noisy,
            gyro_bias: fx.gyro_bias,
            accel_scale: fx.accel_scale,
            encoder_delay: fx.encoder_delay,
            joint_offset: plant.joint_offset,
        };
        let rows = sensors::rows(&setup, tl, lines, self.frames, sc.controller.command_lag_lines, rng);

        let mut text = String::with_capacity(rows.len() * 700);
        for r in &rows {
            writer::format_line(r, cfg.layout, &mut text);
        }
        (text, rows)
    }
}

/// Simulate run `index` (0-based).
pub fn simulate_run(cfg: &SpotConfig, index: usize) -> anyhow::Result<SpotRun> {
    cfg.check()?;
    let sc = &cfg.scenario;
    let arm = cfg.arm();
    let noisy = !cfg.noise_free;
    let effects = cfg.effects_for_run(index)?;
    let seed = crate::sim::run_seed(cfg.seed, index);
    let rng = |s: u64| Rng::derive(seed, s);
    let tl = Timeline::draw(sc, &mut rng(stream::TIMING), noisy).map_err(anyhow::Error::msg)?;
    let n = cfg.params.n_joints();
    let plan = Plan::draw(sc, arm, n, &mut rng(stream::PLAN));
    let lag = rng(stream::LAG).range(sc.camera.lag[0], sc.camera.lag[1]);
    let impulse = power_on_impulse(&cfg.extras, &mut rng(stream::IMPULSE));

    // The true plant.
    let truep = true_params(&cfg.params, &effects);
    let model = Model::new(&truep, &Assembly::default())?;
    let layout = ThrusterLayout::from_params(&cfg.params).map_err(anyhow::Error::msg)?;
    let valves = valves(sc, &layout, &effects);
    let plant = true_plant(cfg, model, &layout, &effects);
    let model = &plant.model;
    let d = n + 3;

    // At rest: the base CM at the plan's pose, the joints at rest.
    let mut ws = Workspace::new();
    let cm0 = v2(truep.file.links[0].cm);
    let mut y = rest_state(model, &mut ws, &plan, cm0, d);

    let t_on = tl.t[tl.k_on];
    let mut frames = Frames::new(
        sc,
        &tl,
        lag,
        model.point_on_link(0, cm0 + tracked_point(&effects).unwrap_or_else(Vec2::zeros)),
        [rng(stream::OTHERS), rng(stream::CAMERA)],
        noisy,
    );

    // Lines before the power-on: resting.
    let rest = Drive::resting();
    let mut lines: Vec<LineLog> = Vec::with_capacity(tl.len());
    let mut arm_cmd = [0.0; MAX_JOINTS];
    arm_cmd[..n].copy_from_slice(&sc.servos.start_pose);
    let resting = plant.evaluate(&mut ws, &y, &rest);
    for _ in 0..tl.k_on {
        lines.push(LineLog {
            inst: resting,
            command: None,
            arm_command: arm_cmd,
        });
    }
    while frames.next < frames.at.len() && frames.at[frames.next] <= t_on {
        let t = frames.at[frames.next];
        frames.sample(model, t, &y);
    }

    // Afloat.
    let flight = Flight {
        cfg,
        plant: &plant,
        layout: &layout,
        valves: &valves,
        tl: &tl,
        plan: &plan,
        arm,
        index,
    };
    let (edges, stats) = flight.fly(&mut ws, &mut y, &mut frames, &mut lines, arm_cmd, impulse)?;
    let t_ctrl = tl.t[tl.k_ctrl];

    // The log.
    let log = Log {
        cfg,
        plant: &plant,
        effects: &effects,
        arm,
        noisy,
        tl: &tl,
        lines: &lines,
        frames: &frames.logs,
    };
    let (text, rows) = log.write(&rng);
    let truth = SpotRunTruth {
        file: format!("{}/{}", session_name(cfg.seed), log_name(index)),
        seed,
        camera_lag: lag,
        rest_pose: plan.rest.clone(),
        base_rest: plan.base,
        air_kick: plan.kick,
        setpoints: plan.setpoints.clone(),
        arm_moves: plan.arm_moves.clone(),
        power_on_impulse: impulse.map(|(j, _)| j),
        pwm_periods: edges.periods,
        pwm_saturated: edges.saturated,
        rhs_evaluations: stats.evals,
        steps_accepted: stats.accepted,
        steps_rejected: stats.rejected,
        lines: tl.len(),
        lead_lines: tl.lead,
        unstamped_lines: tl.frame_of_line.iter().take_while(|f| f.is_none()).count(),
        first_frame: tl.frames.first().copied().unwrap_or(f64::NAN),
        power_on_line: tl.k_on + 1,
        power_on_time: t_on,
        control_start_line: tl.k_ctrl + 1,
        control_start_time: t_ctrl,
    };
    Ok(SpotRun {
        text,
        rows,
        lines,
        timeline: tl,
        plant,
        effects,
        truth,
    })
}

/// The sensor side of the effects and extras.
struct SensorFx {
    imu: Option<Vec2>,
    gyro_bias: f64,
    accel_scale: f64,
    encoder_delay: usize,
}

fn sensor_effects(effects: &[Effect], extras: &[Extra]) -> SensorFx {
    let mut s = SensorFx {
        imu: None,
        gyro_bias: 0.0,
        accel_scale: 1.0,
        encoder_delay: 0,
    };
    for e in effects {
        match *e {
            Effect::ImuOffset { x, y } => s.imu = Some(Vec2::new(x, y)),
            Effect::GyroBias { bias } => s.gyro_bias += bias.to_radians(),
            Effect::EncoderDelay { samples } => s.encoder_delay = samples as usize,
            _ => {}
        }
    }
    for x in extras {
        if let Extra::AccelScale { k } = *x {
            s.accel_scale *= k;
        }
    }
    s
}

/// Simulate `runs` runs in parallel.
pub fn simulate(cfg: &SpotConfig, runs: usize) -> anyhow::Result<Vec<SpotRun>> {
    use rayon::prelude::*;
    (0..runs).into_par_iter().map(|i| simulate_run(cfg, i)).collect()
}

/// The folder's truth.
pub fn folder_truth(cfg: &SpotConfig, runs: &[SpotRun], params_path: &str, scenario_path: &str) -> SpotTruth {
    let names: Vec<String> = runs.iter().map(|r| r.truth.file.clone()).collect();
    let per_run: Vec<Vec<Effect>> = runs.iter().map(|r| r.effects.clone()).collect();
    SpotTruth {
        experiment: "spot".into(),
        effects: crate::effects::EffectTruth::list(&cfg.effects, &cfg.spread, &names, &per_run),
        extras: cfg.extras.iter().map(|x| x.truth(&[1, 2, 3])).collect(),
        forms: cfg.forms.clone(),
        layout: cfg.layout,
        runs: runs.iter().map(|r| r.truth.clone()).collect(),
        sensor_noise: !cfg.noise_free,
        controller: truth::CONTROLLER.into(),
        scenario: cfg.scenario.clone(),
        scenario_file: scenario_path.into(),
        seed: cfg.seed,
        tolerances: [cfg.tol.rtol, cfg.tol.atol],
        params: params_path.into(),
        vehicle: cfg.params.file.clone(),
        note: format!(
            "made by spacearm {} simulate --experiment spot, following conventions.md and the lab's log format",
            env!("CARGO_PKG_VERSION")
        ),
    }
}

/// Write the runs (`DIR/ExperimentData_RED_<date>/ExpLog…`), `truth.json`
/// and an `experiment.toml` naming the vehicle and the column map into
/// `out`, which must be new or empty; the folder appears whole or not at all.
pub fn write_folder(
    out: &Path,
    cfg: &SpotConfig,
    runs: &[SpotRun],
    params_path: &Path,
    scenario_path: &Path,
    columns_path: &Path,
) -> anyhow::Result<()> {
    crate::sim::output::check_new_folder(out)?;
    crate::io::build_dir_atomically(out, crate::io::Contents::Recordings, |tmp| {
        let session = tmp.join(session_name(cfg.seed));
        std::fs::create_dir_all(&session).with_context(|| format!("cannot create {}", session.display()))?;
        for r in runs {
            let p = tmp.join(&r.truth.file);
            crate::io::atomic_write(&p, r.text.as_bytes()).with_context(|| format!("cannot write {}", p.display()))?;
        }
        let rel = |p: &Path| {
            if crate::bundled::is_bundled(p) {
                p.to_path_buf()
            } else {
                crate::sim::output::relative_path(out, p)
            }
        };
        let (pr, sr, cr) = (rel(params_path), rel(scenario_path), rel(columns_path));
        let show = |p: &Path| p.display().to_string().replace('\\', "/");
        let t = folder_truth(cfg, runs, &show(&pr), &show(&sr));
        let json = serde_json::to_string_pretty(&t)? + "\n";
        crate::io::atomic_write(&tmp.join("truth.json"), json.as_bytes())?;
        let exp = format!(
            "# Written by `spacearm simulate --experiment spot`: how to read the logs in this folder.\nexperiment = \"custom\"\nparams = \"{}\"\ncolumns = \"{}\"\n",
            show(&pr),
            show(&cr)
        );
        crate::io::atomic_write(&tmp.join("experiment.toml"), exp.as_bytes())?;
        Ok(())
    })
}
