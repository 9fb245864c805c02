//! `spacearm simulate`.

use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::effects;
use spacearm::ode::Tolerances;
use spacearm::params::Params;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{self, SimConfig};
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "Examples:
  spacearm simulate --experiment 2dof --runs 10 --seed 1 --out runs/2dof
  spacearm simulate --experiment 1dof --runs 3 --seed 7 --effects params/effects/thesis-suspected.toml --out runs/1dof-friction
  spacearm simulate --experiment thruster --runs 2 --seed 3 --noise-free --out runs/ideal
  spacearm simulate --experiment 2dof --runs 6 --seed 5 --form controller=back_emf --form initial_attitude=half_swing \\
      --form coulomb_smoothing=0.005 --form current_noise_before=0.012 --form current_noise_after=0.004 --out runs/samples2-like
  spacearm simulate --experiment 2dof --runs 6 --seed 5 --effects params/effects/extras-example.toml --out runs/tethered
  spacearm simulate --experiment spot --params params/spot/red.toml --runs 6 --seed 1 --out runs/spot
  spacearm simulate --experiment spot --runs 4 --seed 2 --form arm=unpowered --form camera_lag=[0.25,0.4] --out runs/spot-thrusters

Each run flies the scenario's maneuver (params/scenario.toml), with the joint
motion commanded at line 101, and is written in the Data.txt format of
conventions.md as runNN.txt. truth.json records the effects, extras, forms,
seeds, maneuvers and sensor settings; experiment.toml lets `spacearm analyze`
read the folder with no flags. The same arguments always give byte-identical
files.

Effects file: the vocabulary of conventions.md as [[effect]] tables, and
physics outside it as [[extra]] tables (truth.json lists those under
\"extras\", each with the coordinates it acts on, never under \"effects\"):
  [[effect]]
  id = \"joint_offset\"   # also mass_error {link, mass}, thrust_scale {k}, ...
  joint = 1
  angle = 0.02          # rad: the encoder reads the true angle minus this

  [[effect]]
  id = \"puck_drag\"
  c = 0.3
  spread = 0.06         # the 1σ of c between runs: each run draws its own
                        # from its seed (truth.json: spread, per_run); for an
                        # effect of several parameters, spread = { gx = 0.002 }

  [[extra]]
  id = \"tether\"         # a linear spring from a table anchor to a base point
  anchor = [0.0, 0.0]   # m, Table frame
  at = [-0.121, 0.0]    # m, link 0
  k = 0.5               # N/m
  rest_length = 0.0     # m

Extras: tether {anchor, at, k, rest_length}; base_force {at, force} (a
constant force fixed in link 0: a leaking thruster); joint_spring {joint, k,
q0} (a cable harness, -k (q - q0)); accel_scale {k} (fields 6-7 read k times
the specific force).

Model forms (--form KEY=VALUE, repeatable, over the scenario's [forms];
absent = today's simulator):
  current_noise_before=A    current noise before the clip (default [sensors] current_noise)
  current_noise_after=A     current noise after the clip, before the ADC (default 0)
  initial_attitude=uniform|around|half_swing
                            theta0 ~ U(-pi, pi) (default); attitude_centre + U(-s, s);
                            or -(half the swing the joint motion causes) + U(-s, s)
  attitude_centre=RAD       centre of `around` (default 0)
  attitude_spread=RAD       half-width s of `around` and `half_swing` (default 0.5)
  coulomb_smoothing=RAD/S   eps of -f tanh(qd/eps) (default 0.01)
  pucks=params|link_cms|none  the parameters' pucks (default), one under each link's CM, or none
  extra_pucks=[{link=0,at=[X,Y]},...]  pucks added to the layout
  encoder_counts=N          encoder counts/rev (default [sensors] encoder_counts, 4096)
  controller=motor_curve|back_emf
                            today's DC-motor curve (stall current, no-load speed), or an
                            H-bridge: |R i + K_b qd| <= V with K_b = the true k_tau
  supply_voltage=V, armature_resistance=OHM   of back_emf (default 18 V, 2.5 ohm)

--experiment spot: Carleton's SPOT RED and its arm (params/spot/red.toml,
params/spot/scenario.toml), logged as the lab's logger does in
DIR/ExperimentData_RED_<date>/ExpLog, ExpLog1, ... (81 comma-separated fields
of ApplyDataDictionaryCE.m, or --layout 80), with truth.json and an
experiment.toml naming the vehicle and params/columns/spot-red.toml. Effects
on SPOT: mass_error, inertia_error, joint_position, tracked_point,
thrust_scale, thruster_scale, thrust_axis_scale, thrust_valve_decay,
table_tilt, table_slope, base_friction, joint_offset, encoder_delay,
gyro_bias, imu_offset; current_clip, torque_constant, joint friction and puck
drag without air pads are refused. Extra: power_on_impulse {impulse (N m s),
spread, duration (s, default 0.5), random_sign}. Its forms:
  camera_lag=S or [LOW,HIGH]  the camera's lag behind the servos (default 0.02-0.12 s per run)
  min_pulse=S                 a shortest valve opening (default none)
  min_pulse_rule=drop|stretch a shorter pulse stays shut, or opens min_pulse
  arm=powered|unpowered|off   unpowered: angles exactly 0, mode 1 from power-on; off: mode 0
  duration=S                  experiment time of a run (default 240 s, at least 45 s)
  command_lag_lines=N         lines between computing a command and logging it (default 1)";

/// The most runs one `simulate` makes (about 0.6 GB in memory).
pub const MAX_RUNS: usize = 10_000;

/// Arguments of `spacearm simulate`.
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP)]
pub struct SimulateArgs {
    /// Experiment: a maneuver of the scenario file (1dof, 2dof, thruster, or your own), or spot (Carleton's SPOT logs).
    #[arg(long, value_name = "NAME")]
    pub experiment: String,
    /// Number of runs, at most 10000 (every run is held in memory until the folder is written: about 60 kB a run).
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = super::whole_in(1, MAX_RUNS, "runs", "the runs are held in memory, about 60 kB each, until the folder is written; simulate several folders for more"))]
    pub runs: usize,
    /// Seed; each run draws its own stream from it (a whole number from 0 to 18446744073709551615).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: u64,
    /// Effects to switch on (TOML: [[effect]] tables of the conventions' vocabulary, [[extra]] tables outside it).
    #[arg(long, value_name = "FILE")]
    pub effects: Option<PathBuf>,
    /// A model form, KEY=VALUE (repeatable; overrides the scenario's [forms]; listed below).
    #[arg(long = "form", value_name = "KEY=VALUE")]
    pub forms: Vec<String>,
    /// Nominal vehicle parameters [default: params/abv.toml in the working folder if it is there, else the copy built into spacearm, bundled:/params/abv.toml].
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Timing, sensors and maneuvers [default: params/scenario.toml in the working folder if it is there, else the built-in copy].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Perfect sensors: no noise, quantisation, dropouts or stalls (time stamps still jitter).
    #[arg(long)]
    pub noise_free: bool,
    /// Integrator relative tolerance.
    #[arg(long, default_value_t = 1e-8)]
    pub rtol: f64,
    /// Integrator absolute tolerance.
    #[arg(long, default_value_t = 1e-10)]
    pub atol: f64,
    /// Fields per line of a SPOT log: 81 (ApplyDataDictionaryCE.m) or 80 (the 2023-03-25 11:00 session's, without the control mode). Only with --experiment spot.
    #[arg(long, value_name = "FIELDS")]
    pub layout: Option<u32>,
    /// Output folder: new or empty (a folder of recordings is never replaced).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

fn parse_seed(s: &str) -> Result<u64, String> {
    s.trim()
        .parse()
        .map_err(|_| format!("expected a whole number from 0 to {}", u64::MAX))
}

/// Run it.
pub fn run(a: SimulateArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.rtol > 0.0 && a.atol > 0.0, "--rtol and --atol must be positive");
    if a.experiment == "spot" {
        return run_spot(a);
    }
    if let Some(l) = a.layout {
        anyhow::bail!(
            "--layout {l}: only --experiment spot writes the lab's ExpLog layouts; the {} runs are Data.txt files",
            a.experiment
        );
    }
    let params_path = a
        .params
        .clone()
        .unwrap_or_else(|| resolve_default(Path::new("params/abv.toml")));
    let scenario_path = a
        .scenario
        .clone()
        .unwrap_or_else(|| resolve_default(Path::new("params/scenario.toml")));
    let params = Params::load(&params_path)?;
    let mut scenario = Scenario::load(&scenario_path)?;
    scenario.maneuver(&a.experiment)?;
    if !a.forms.is_empty() {
        scenario.forms = scenario.forms.with_overrides(&a.forms).map_err(anyhow::Error::msg)?;
    }
    let spec = match &a.effects {
        Some(p) => effects::load_with_extras_for_run(p, params.n_joints(), Some(scenario.timing.lines))?,
        None => Default::default(),
    };
    spacearm::io::check_output_dir(&a.out)?;
    sim::output::check_new_folder(&a.out)?;
    let cfg = SimConfig {
        experiment: a.experiment.clone(),
        params,
        scenario,
        effects: spec.effects,
        spread: spec.spread,
        extras: spec.extras,
        seed: a.seed,
        noise_free: a.noise_free,
        tol: Tolerances {
            rtol: a.rtol,
            atol: a.atol,
            ..Default::default()
        },
    };
    let pb = progress::bar(a.runs as u64, a.quiet, "simulating");
    let runs: Vec<_> = {
        use rayon::prelude::*;
        (0..a.runs)
            .into_par_iter()
            .map(|i| {
                let r = sim::simulate_run(&cfg, i);
                pb.inc(1);
                r
            })
            .collect::<anyhow::Result<Vec<_>>>()?
    };
    pb.finish_and_clear();
    sim::output::write_folder(&a.out, &cfg, &runs, &params_path, &scenario_path)
        .with_context(|| format!("cannot write the runs to {}", a.out.display()))?;
    if !a.quiet {
        eprintln!(
            "wrote {} {} run(s), truth.json and experiment.toml to {}",
            a.runs,
            a.experiment,
            a.out.display()
        );
    }
    Ok(())
}

/// `simulate --experiment spot`: Carleton's SPOT logs.
fn run_spot(a: SimulateArgs) -> anyhow::Result<()> {
    use spacearm::sim::spot::{self, SpotConfig, scenario::SpotForms, scenario::SpotScenario, writer::Layout};
    let params_path = a
        .params
        .clone()
        .unwrap_or_else(|| resolve_default(Path::new("params/spot/red.toml")));
    let scenario_path = a
        .scenario
        .clone()
        .unwrap_or_else(|| resolve_default(Path::new("params/spot/scenario.toml")));
    let columns_path = resolve_default(Path::new("params/columns/spot-red.toml"));
    let layout = match a.layout {
        None | Some(81) => Layout::Fields81,
        Some(80) => Layout::Fields80,
        Some(l) => anyhow::bail!(
            "--layout {l}: the lab's logs have 81 fields (ApplyDataDictionaryCE.m) or 80 (the 2023-03-25 11:00 session); expected 81 or 80"
        ),
    };
    let params = Params::load(&params_path)?;
    let base = SpotScenario::load(&scenario_path)?;
    let forms = SpotForms::parse(&a.forms).map_err(anyhow::Error::msg)?;
    let spec = match &a.effects {
        Some(p) => effects::load_with_extras(p, params.n_joints())?,
        None => Default::default(),
    };
    spacearm::io::check_output_dir(&a.out)?;
    sim::output::check_new_folder(&a.out)?;
    let cfg = SpotConfig {
        scenario: forms.apply(&base),
        forms,
        params,
        effects: spec.effects,
        spread: spec.spread,
        extras: spec.extras,
        seed: a.seed,
        noise_free: a.noise_free,
        tol: Tolerances {
            rtol: a.rtol,
            atol: a.atol,
            ..Default::default()
        },
        layout,
    };
    cfg.check().with_context(|| {
        format!(
            "cannot simulate SPOT with {}",
            a.effects
                .as_deref()
                .map_or("these settings".into(), |p| p.display().to_string())
        )
    })?;
    let pb = progress::bar(a.runs as u64, a.quiet, "simulating");
    let runs: Vec<_> = {
        use rayon::prelude::*;
        (0..a.runs)
            .into_par_iter()
            .map(|i| {
                let r = spot::simulate_run(&cfg, i);
                pb.inc(1);
                r
            })
            .collect::<anyhow::Result<Vec<_>>>()?
    };
    pb.finish_and_clear();
    spot::write_folder(&a.out, &cfg, &runs, &params_path, &scenario_path, &columns_path)
        .with_context(|| format!("cannot write the logs to {}", a.out.display()))?;
    if !a.quiet {
        eprintln!(
            "wrote {} SPOT log(s) in {}/, truth.json and experiment.toml to {}",
            a.runs,
            spot::session_name(a.seed),
            a.out.display()
        );
    }
    Ok(())
}
