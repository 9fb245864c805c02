//! `spacearm simulate`.

use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::effects;
use spacearm::params::Params;
use spacearm::sim::integrator::Tolerances;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{self, SimConfig};
use std::path::{Path, PathBuf};

/// Arguments of `spacearm simulate`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm simulate --experiment 2dof --runs 10 --seed 1 --out runs/2dof\n  spacearm simulate --experiment 1dof --runs 3 --seed 7 --effects params/effects/thesis-suspected.toml --out runs/1dof-friction\n  spacearm simulate --experiment thruster --runs 2 --seed 3 --noise-free --out runs/ideal\n\nEach run flies the scenario's maneuver (params/scenario.toml), with the joint\nmotion commanded at line 101, and is written in the Data.txt format of\nconventions.md as runNN.txt. truth.json records the effects, seeds, maneuvers\nand sensor settings; experiment.toml lets `spacearm analyze` read the folder\nwith no flags. The same arguments always give byte-identical files.\n\nEffects file (the vocabulary of conventions.md):\n  [[effect]]\n  id = \"joint_viscous\"\n  joint = 1\n  b = 0.1"
)]
pub struct SimulateArgs {
    /// Experiment: a maneuver of the scenario file (1dof, 2dof, thruster, or your own).
    #[arg(long, value_name = "NAME")]
    pub experiment: String,
    /// Number of runs.
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = super::whole(1, "runs"))]
    pub runs: usize,
    /// Seed; each run draws its own stream from it (a whole number from 0 to 18446744073709551615).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: u64,
    /// Effects to switch on (TOML, conventions' vocabulary).
    #[arg(long, value_name = "FILE")]
    pub effects: Option<PathBuf>,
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
    let params_path = a
        .params
        .clone()
        .unwrap_or_else(|| resolve_default(Path::new("params/abv.toml")));
    let scenario_path = a
        .scenario
        .clone()
        .unwrap_or_else(|| resolve_default(Path::new("params/scenario.toml")));
    let params = Params::load(&params_path)?;
    let scenario = Scenario::load(&scenario_path)?;
    scenario.maneuver(&a.experiment)?;
    let effects = match &a.effects {
        Some(p) => effects::load_for_run(p, params.n_joints(), Some(scenario.timing.lines))?,
        None => Vec::new(),
    };
    spacearm::io::check_output_dir(&a.out)?;
    sim::output::check_new_folder(&a.out)?;
    let cfg = SimConfig {
        experiment: a.experiment.clone(),
        params,
        scenario,
        effects,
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
