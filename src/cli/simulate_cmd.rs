//! `spacearm simulate`.

use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::effects;
use spacearm::params::Params;
use spacearm::sim::integrator::Tolerances;
use spacearm::sim::scenario::Scenario;
use spacearm::sim::{self, SimConfig};
use std::path::PathBuf;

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
    #[arg(long, default_value_t = 10)]
    pub runs: usize,
    /// Seed; each run draws its own stream from it.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Effects to switch on (TOML, conventions' vocabulary).
    #[arg(long, value_name = "FILE")]
    pub effects: Option<PathBuf>,
    /// Nominal vehicle parameters.
    #[arg(long, default_value = "params/abv.toml", value_name = "FILE")]
    pub params: PathBuf,
    /// Timing, sensors and maneuvers.
    #[arg(long, default_value = "params/scenario.toml", value_name = "FILE")]
    pub scenario: PathBuf,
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

/// Run it.
pub fn run(a: SimulateArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.runs >= 1, "--runs must be at least 1");
    anyhow::ensure!(a.rtol > 0.0 && a.atol > 0.0, "--rtol and --atol must be positive");
    let params_path = resolve_default(&a.params);
    let scenario_path = resolve_default(&a.scenario);
    let params = Params::load(&params_path)?;
    let scenario = Scenario::load(&scenario_path)?;
    scenario.maneuver(&a.experiment)?;
    let effects = match &a.effects {
        Some(p) => effects::load(p, params.n_joints())?,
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
