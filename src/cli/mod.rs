//! The command-line interface: one file per subcommand, each turning its
//! clap arguments into calls on the library.

mod analyze_cmd;
mod diagnose_cmd;
mod integrate_cmd;
mod params_cmd;
mod progress;
mod reproduce_cmd;
mod runs_args;
mod simulate_cmd;
mod sweep_cmd;

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

/// Check air-bearing space-manipulator recordings against the barycentric
/// dynamics model (Papadopoulos; thesis "An experimental evaluation of space
/// manipulator dynamics", UMD 2012).
#[derive(Debug, Parser)]
#[command(name = "spacearm", version, about, long_about = None, propagate_version = true)]
#[command(
    after_help = "Examples:\n  spacearm params                    chapter-3 tables and the audit of the thesis's numbers\n  spacearm params --json > p.json    the same, machine-readable"
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Derive the chapter-3 tables (μ, barycentric vectors, inertias, H⁺) and audit the thesis's printed tables.
    Params(params_cmd::ParamsArgs),
    /// The main job: regenerate the thesis's chapter-3 tables and chapter-4 figures from the bundled data into out/index.html.
    Reproduce(reproduce_cmd::ReproduceArgs),
    /// Chapter-4 analysis of folders of runs: observed against calculated accelerations, tables and figures.
    Analyze(analyze_cmd::AnalyzeArgs),
    /// The alternate analysis (§4.6): integrate the equations of motion against the recorded positions, with measured, PD or fitted torques.
    Integrate(integrate_cmd::IntegrateArgs),
    /// Batch-compare parameter variants (named, grids, Monte Carlo) on folders of runs.
    Sweep(sweep_cmd::SweepArgs),
    /// Find the missing physics: locate where model and recordings disagree, name the effect, fit it, show the improvement.
    Diagnose(diagnose_cmd::DiagnoseArgs),
    /// Simulate runs of an experiment with realistic sensors and optional unmodelled effects, written as Data.txt files.
    Simulate(simulate_cmd::SimulateArgs),
}

/// A clap parser for a whole-number flag that says what it expects when
/// given `-1`, `2.5` or `ten` (together with `allow_negative_numbers`,
/// which lets `-1` reach it instead of being taken for a flag).
pub fn whole(min: usize, what: &'static str) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |s: &str| match s.trim().parse::<usize>() {
        Ok(n) if n >= min => Ok(n),
        _ => Err(format!("expected a whole number of {what}, at least {min}")),
    }
}

/// [`whole`] with an upper bound too (a count that would exhaust the
/// machine is refused before any work, as the sweep refuses more than
/// `MAX_VARIANTS` variants).
pub fn whole_in(
    min: usize,
    max: usize,
    what: &'static str,
    why: &'static str,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |s: &str| match s.trim().parse::<usize>() {
        Ok(n) if (min..=max).contains(&n) => Ok(n),
        Ok(n) if n > max => Err(format!("{n} {what}: expected at most {max} ({why})")),
        _ => Err(format!("expected a whole number of {what}, from {min} to {max}")),
    }
}

/// An error and its causes on one line, each cause once: the library's
/// messages already quote their source (`file: cannot read: No such file`),
/// so a cause whose text is already shown is left out.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Params(a) => params_cmd::run(a),
        Command::Simulate(a) => simulate_cmd::run(a),
        Command::Analyze(a) => analyze_cmd::run(a),
        Command::Reproduce(a) => reproduce_cmd::run(a),
        Command::Integrate(a) => integrate_cmd::run(a),
        Command::Sweep(a) => sweep_cmd::run(a),
        Command::Diagnose(a) => diagnose_cmd::run(a),
    }
}

/// A default input file (`params/abv.toml`, …): the file of that name in
/// the working folder if there is one, else the copy built into the binary
/// (`bundled:/params/abv.toml`, see [`spacearm::bundled`]). Never the
/// checkout spacearm was built from, which other machines do not have.
pub fn resolve_default(path: &Path) -> PathBuf {
    if path.exists() {
        return path.to_path_buf();
    }
    let built_in = spacearm::bundled::path(path);
    if spacearm::bundled::is_file(&built_in) {
        built_in
    } else {
        path.to_path_buf()
    }
}
