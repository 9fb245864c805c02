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

/// Resolve a default data path: relative to the working directory if it
/// exists there, else relative to the source tree spacearm was built from
/// (so that `spacearm params` works from any directory of a checkout).
pub fn resolve_default(path: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_path_buf();
    }
    let alt = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    if alt.exists() { alt } else { path.to_path_buf() }
}
