//! `spacearm sweep`: batch-compare parameter variants on folders of runs.

use super::runs_args::{FigureArgs, RunsArgs};
use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::analysis::AnalysisOptions;
use spacearm::integrate::IntegrateOptions;
use spacearm::integrate::folder::Choice;
use spacearm::sweep::variants::VariantsFile;
use spacearm::sweep::{self, Level, SweepOptions, data, output, score};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `spacearm sweep`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm sweep data/2dof --variants params/variants-thesis.toml\n  spacearm sweep data/1dof data/2dof data/thruster --variants params/variants-grid-example.toml --out out/grid\n  spacearm sweep data/* --variants params/variants-mc-10k.toml --level accel --threads 2\n  spacearm sweep my-runs/ --experiment 2dof --variants my-variants.toml --torque measured\n\nEach variant (named overrides, grid points, Monte Carlo draws; the file's format\nis in params/variants-thesis.toml and params/variants-grid-example.toml) is\napplied to each folder's parameter file through the same override and\nvalidation as a parameter file, then scored on every run:\n\n  accel     the chapter-4 analysis (default options): per channel (CM x, y, θ̈, q̈)\n            the RMS difference of observed and calculated, correlation, slope\n  position  the alternate analysis (§4.6): the equations of motion integrated\n            from line 101 with the torque law fixed per run under the nominal\n            parameters (--torque, default fitted PD gains), RMS errors of base\n            x, y, attitude and joint angles\n\n--level auto (default) runs both levels up to 500 variants and the\nacceleration level alone above (the position level costs ~0.5 ms per run and\nvariant).\n\nScore: per run and channel, the variant's RMS error over the nominal's; per run\nthe mean over channels ((1 - w)·accel + w·position, w = --position-weight);\nthe variant's score is the mean over runs. Nominal = 1, lower is better.\n\nOutputs in OUT (replaced atomically): results.csv (every variant × run ×\nchannel), variants.csv, summary.md, summary.html, summary.json, and figures\n(PNG and SVG): grid-<k>-<name> (score against the grid's parameter), tornado\n(Monte Carlo sensitivities), best-vs-nominal (thesis style)."
)]
pub struct SweepArgs {
    /// Runs to read.
    #[command(flatten)]
    pub runs: RunsArgs,
    /// The variants file (TOML: [[variant]], [[grid]], [monte_carlo]).
    #[arg(long, value_name = "FILE")]
    pub variants: PathBuf,
    /// Output folder (replaced).
    #[arg(long, default_value = "out/sweep", value_name = "OUT")]
    pub out: PathBuf,
    /// Levels to score: auto, accel, position, both.
    #[arg(long, value_enum, default_value_t = Level::Auto)]
    pub level: Level,
    /// Torque law of the position level, fixed per run under the nominal parameters [default: fitted]: fitted (PD gains fitted by least squares; robust to unmodelled friction, but it pulls the optimum toward the nominal), pd (the thesis's PD law), measured (recorded currents × k_τ; unbiased when the torques are right).
    #[arg(long, value_enum)]
    pub torque: Option<Choice>,
    /// Weight w of the position level in the score when both levels run (0..1) [default: 0.5].
    #[arg(long, value_name = "W")]
    pub position_weight: Option<f64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = super::whole(1, "threads"))]
    pub threads: Option<usize>,
    /// Figures.
    #[command(flatten)]
    pub figures: FigureArgs,
}

/// Run it.
pub fn run(a: SweepArgs) -> anyhow::Result<()> {
    if let Some(w) = a.position_weight {
        anyhow::ensure!(
            (0.0..=1.0).contains(&w),
            "--position-weight {w}: expected a number from 0 to 1"
        );
    }
    let given = |flag: &str, on: bool, why: &str| -> anyhow::Result<()> {
        anyhow::ensure!(
            !on,
            "{flag} has no effect with --level {}: {why}",
            format!("{:?}", a.level).to_lowercase()
        );
        Ok(())
    };
    match a.level {
        Level::Accel => {
            given(
                "--torque",
                a.torque.is_some(),
                "only the position level integrates with a torque law",
            )?;
            given(
                "--position-weight",
                a.position_weight.is_some(),
                "the score is the acceleration level alone",
            )?;
        }
        Level::Position => {
            given(
                "--position-weight",
                a.position_weight.is_some(),
                "the score is the position level alone",
            )?;
        }
        _ => {}
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = a.threads {
        anyhow::ensure!(n >= 1, "--threads must be at least 1");
        builder = builder.num_threads(n);
    }
    let pool = builder.build().context("cannot start the worker threads")?;
    pool.install(|| sweep_dirs(&a))
}

fn sweep_dirs(a: &SweepArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let quiet = a.runs.quiet;
    // Syntax first, so that a typo in the variants file is reported before any reading.
    let file = VariantsFile::load(&a.variants)?;
    let overrides = a.runs.overrides()?;
    spacearm::io::check_output_dir(&a.out)?;
    spacearm::io::check_replaceable(&a.out)?;
    let default_params = resolve_default(Path::new("params/abv.toml"));
    let total = a.runs.run_count();
    let pb = progress::bar(total as u64, quiet, "reading");
    let mut data = data::load(
        &a.runs.dirs,
        &overrides,
        &default_params,
        &AnalysisOptions::default(),
        a.runs.strict,
        &|| pb.inc(1),
    )?;
    pb.finish_and_clear();
    for (_, e) in &data.skipped_folders {
        eprintln!("error: {e}\n  (this folder is skipped; the others are compared)");
    }
    for f in &data.folders {
        super::runs_args::report_experiment(&f.dir, &f.experiment, quiet, &indicatif::ProgressBar::hidden());
        super::runs_args::report_skipped(&f.failures, &indicatif::ProgressBar::hidden());
    }
    let reference = &data.params[0];
    let set = file.expand(&reference.table, &reference.path)?;
    let (accel, position) = a.level.resolve(set.variants.len());
    if !position && (a.torque.is_some() || a.position_weight.is_some()) {
        anyhow::bail!(
            "{} has no effect: with {} variants --level auto leaves the position level out (above {}); give --level both to include it",
            if a.torque.is_some() {
                "--torque"
            } else {
                "--position-weight"
            },
            set.variants.len(),
            sweep::AUTO_POSITION_LIMIT
        );
    }
    let torque = a.torque.unwrap_or(Choice::Fitted);
    if a.level == Level::Auto && !position && !quiet {
        eprintln!(
            "note: {} variants: the position level is left out above {} (give --level both to include it)",
            set.variants.len(),
            sweep::AUTO_POSITION_LIMIT
        );
    }
    let pb = progress::bar(set.variants.len() as u64, quiet, "validating");
    let params = sweep::validate(&set, &data, &|| pb.inc(1))?;
    pb.finish_and_clear();
    if position {
        let pb = progress::bar(data.runs.len() as u64, quiet, "torque law");
        let failures = data.prepare_position(torque, &IntegrateOptions::default(), &|| pb.inc(1));
        pb.finish_and_clear();
        for (run, e) in failures {
            eprintln!("warning: {run}: no position level: {e}");
        }
    }
    let opts = SweepOptions {
        accel,
        position,
        torque,
        position_weight: a.position_weight.unwrap_or(0.5),
        integrate: IntegrateOptions::default(),
    };
    let pb = progress::bar(set.variants.len() as u64, quiet, "sweeping");
    let res = sweep::run(&set, &params, &data, &opts, &|| pb.inc(1));
    pb.finish_and_clear();
    let scores = score::score(&set, &data, &res);
    let summary = output::write_all(
        &a.out,
        &set,
        &data,
        &params,
        &res,
        &scores,
        &a.figures.format,
        !a.figures.no_figures,
    )?;
    if !quiet {
        println!(
            "{} variants × {} runs ({}) in {:.2} s → {}",
            summary.n_variants,
            summary.runs,
            summary.levels,
            start.elapsed().as_secs_f64(),
            a.out.display()
        );
        for v in &summary.verdict {
            println!("  {v}");
        }
    }
    if !data.skipped_folders.is_empty() {
        anyhow::bail!(
            "{} of {} folder(s) could not be swept (errors above): {}",
            data.skipped_folders.len(),
            a.runs.dirs.len(),
            data.skipped_folders
                .iter()
                .map(|(p, _)| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}
