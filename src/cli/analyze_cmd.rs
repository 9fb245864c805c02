//! `spacearm analyze`.

use super::runs_args::{FigureArgs, FolderFailures, RunsArgs};
use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::analysis::folder::{FolderAnalysis, analyze_folder};
use spacearm::analysis::{AnalysisOptions, DEFAULT_WINDOW, FilterStage, output};
use spacearm::plot::{self, Format};
use spacearm::signal::{Differencing, FilterKind};
use std::path::{Path, PathBuf};

/// Arguments of `spacearm analyze`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm analyze data/2dof\n  spacearm analyze data/1dof data/2dof data/thruster --out out/ch4\n  spacearm analyze my-runs/ --experiment 2dof --params params/abv.toml --thrusters 3\n  spacearm analyze data/2dof --thesis            the thesis's own method, for comparison\n\nFor each run: time realigned on line 101; q̇ from the encoders, q̈ from the\nunfiltered q̇ and θ̈ from the gyro by five-point central differences; the\nobserved system-CM acceleration is the accelerometer minus the IMU point's\nacceleration about the CM; the calculated accelerations are\nH⁺⁻¹([0; τ] + J_S⁺ᵀ[f; n] − C⁺) from the measured state, k_τ × current and\nthe thrust of field 8.\n\nDefaults, and why: exact differencing (the time stamps jitter by ~7 %, and the\nmean-step formula is then not exact even for a parabola); a centred 5-sample\n(~52 ms) moving average, short enough to keep the drives' saturation switching\nand zero-lag; the same filter on observed and calculated so that a residual\nmeans physics, not filtering. --thesis switches to the thesis's choices.\n\nOutputs, per folder in OUT/<folder name>/: <run>.csv, summary.csv,\nsummary.md, COLUMNS.md and the figures (PNG and SVG)."
)]
pub struct AnalyzeArgs {
    /// Runs to read.
    #[command(flatten)]
    pub runs: RunsArgs,
    /// Output folder; each input folder gets a subfolder of its name.
    #[arg(long, default_value = "out/analysis", value_name = "OUT")]
    pub out: PathBuf,
    /// Differencing: exact weights from the time stamps, or the thesis's mean step [default: exact; thesis with --thesis].
    #[arg(long, value_enum)]
    pub differencing: Option<Differencing>,
    /// Moving-average filter: centered (zero lag), thesis (causal, MATLAB filter), none [default: centered; thesis with --thesis].
    #[arg(long, value_enum)]
    pub filter: Option<FilterKind>,
    /// Filter window in samples, at most the run's length; odd for the centred filter [default: 5, about 52 ms, with either filter].
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = super::whole(1, "samples"))]
    pub window: Option<usize>,
    /// The thesis's method: mean-step differences, causal filter on the derivatives, no IMU lever arm, calculated unfiltered.
    #[arg(long)]
    pub thesis: bool,
    /// Use the base CM instead of the IMU's mounting point for the accelerometer (as the thesis did; --thesis already does).
    #[arg(long, conflicts_with = "thesis")]
    pub no_lever_arm: bool,
    /// Figures.
    #[command(flatten)]
    pub figures: FigureArgs,
}

/// The analysis options the flags select.
pub fn options(a: &AnalyzeArgs) -> anyhow::Result<AnalysisOptions> {
    let window = a.window.unwrap_or(DEFAULT_WINDOW);
    anyhow::ensure!(window >= 1, "--window 0: expected a window of at least 1 sample");
    if let (Some(w), Some(FilterKind::None)) = (a.window, a.filter) {
        anyhow::bail!(
            "--window {w} has no effect with --filter none, which filters nothing; leave out --window, or choose --filter centered or thesis"
        );
    }
    let mut o = if a.thesis {
        AnalysisOptions::thesis(window)
    } else {
        AnalysisOptions::default()
    };
    o.filter.window = window;
    if let Some(d) = a.differencing {
        o.differencing = d;
    }
    if let Some(f) = a.filter {
        o.filter.kind = f;
        if f == FilterKind::Thesis && !a.thesis {
            o.stage = FilterStage::Channels;
        }
    }
    if o.filter.kind == FilterKind::Centered && window.is_multiple_of(2) {
        anyhow::bail!(
            "--window {window}: a centred filter needs an odd window (it averages the same number of samples on each side), e.g. --window {}",
            window + 1
        );
    }
    if a.no_lever_arm {
        o.lever_arm = false;
    }
    Ok(o)
}

/// Analyse each folder and write its outputs; returns the analyses.
pub fn analyze_dirs(
    runs: &RunsArgs,
    out: &Path,
    opt: &AnalysisOptions,
    formats: &[Format],
    figures: bool,
) -> anyhow::Result<(Vec<(FolderAnalysis, PathBuf)>, FolderFailures)> {
    let overrides = runs.overrides()?;
    super::runs_args::check_out_dirs(out, &runs.dirs)?;
    let default_params = resolve_default(Path::new("params/abv.toml"));
    let total = runs.run_count();
    let pb = progress::bar(total as u64, runs.quiet, "analysing");
    let mut done = Vec::new();
    let mut failed = FolderFailures::default();
    let names = super::runs_args::dest_names(&runs.dirs);
    for (dir, name) in runs.dirs.iter().zip(names) {
        let mut fa = match analyze_folder(dir, &overrides, &default_params, opt, runs.strict, &|| pb.inc(1)) {
            Ok(fa) => fa,
            Err(e) => {
                failed.record(dir, e, runs.strict, &pb)?;
                continue;
            }
        };
        if fa.thrust.is_some() {
            set_aside_outliers(&mut fa, dir, &overrides, &default_params, runs.strict, &pb);
        }
        super::runs_args::report_experiment(dir, &fa.experiment, runs.quiet, &pb);
        super::runs_args::report_skipped(&fa.failures, &pb);
        let dest = out.join(name);
        spacearm::io::build_dir_atomically(&dest, spacearm::io::Contents::Output, |tmp| {
            write_outputs(&fa, tmp, formats, figures)
        })?;
        done.push((fa, dest));
    }
    pb.finish_and_clear();
    Ok((done, failed))
}

/// The runs the torque-free diagnosis sets aside (a base that moves with
/// no thrust commanded) are left out of the thrust check's pool, flagged in
/// thrust.json, summary.md and the terminal (issue 20). The folder is read
/// again as the diagnosis reads it; if that fails the pool stays as it is,
/// with a warning saying so.
fn set_aside_outliers(
    fa: &mut spacearm::analysis::folder::FolderAnalysis,
    dir: &Path,
    overrides: &spacearm::recording::ExperimentOverrides,
    default_params: &Path,
    strict: bool,
    pb: &indicatif::ProgressBar,
) {
    let aside = spacearm::diagnose::read_folder(dir, overrides, default_params, strict)
        .map(|f| spacearm::torque_free::moving_without_thrust(&f.runs, &f.params, &f.experiment));
    match (aside, fa.thrust.as_mut()) {
        (Ok(aside), Some(t)) if !aside.is_empty() => {
            for (run, why) in &aside {
                pb.suspend(|| eprintln!("warning: {run}: left out of the thrust pool: {why}"));
            }
            t.set_aside(&aside, &t.options.clone());
        }
        (Err(e), Some(_)) => pb.suspend(|| {
            eprintln!(
                "warning: {}: the runs could not be audited for outliers ({e:#}); the thrust pool is not screened",
                dir.display()
            )
        }),
        _ => {}
    }
}

/// Tables and figures of one folder.
pub fn write_outputs(fa: &FolderAnalysis, dest: &Path, formats: &[Format], figures: bool) -> anyhow::Result<()> {
    output::write_tables_with(
        dest,
        &fa.title(),
        &fa.runs,
        &fa.stats,
        &fa.failures,
        fa.thrust.as_ref(),
        &fa.experiment.glitches,
    )
    .with_context(|| format!("cannot write the tables to {}", dest.display()))?;
    if figures {
        use rayon::prelude::*;
        if !fa.runs.is_empty() {
            plot::chapter4::figures(fa)
                .par_iter()
                .map(|f| plot::render(&f.figure, dest, formats).map(|_| ()))
                .collect::<anyhow::Result<Vec<()>>>()?;
        }
        if let Some(ft) = &fa.thrust {
            plot::thrust::figures(ft)
                .par_iter()
                .map(|f| plot::render_with_x_label(f, dest, formats, plot::thrust::X_LABEL).map(|_| ()))
                .collect::<anyhow::Result<Vec<()>>>()?;
        }
    }
    Ok(())
}

/// A number for the terminal, or "—" where there is none (as the HTML
/// and Markdown tables show it).
pub fn cell(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "—".into()
    }
}

/// Print the per-channel medians of a folder.
pub fn print_summary(fa: &FolderAnalysis, dest: &Path) {
    let thrust = fa.thrust.as_ref().map_or(0, |t| t.runs.len());
    println!(
        "{}: {} run(s) analysed, {} skipped → {}",
        fa.title(),
        fa.runs.len() + thrust,
        fa.failures.len(),
        dest.display()
    );
    if let Some(ft) = &fa.thrust {
        println!(
            "  thrust check of {} run(s) without currents (delivered/commanded: observed system-CM acceleration from local quadratics over {} s of fresh PhaseSpace stamps against commanded F/M; σ from a block bootstrap; details in thrust.json):",
            ft.runs.len(),
            ft.options.window
        );
        for l in ft.summary_lines() {
            println!("  {l}");
        }
    }
    if fa.stats.is_empty() {
        return;
    }
    let mut ids: Vec<&str> = Vec::new();
    for s in &fa.stats {
        if !ids.contains(&s.channel.as_str()) {
            ids.push(&s.channel);
        }
    }
    println!(
        "  {:<10} {:>12} {:>12} {:>12} {:>8} {:>8}",
        "channel", "RMS obs", "RMS calc", "RMS diff", "corr", "slope"
    );
    for id in ids {
        let rows: Vec<_> = fa.stats.iter().filter(|s| s.channel == id).collect();
        let med = |f: &dyn Fn(&&spacearm::analysis::stats::ChannelStats) -> f64| {
            spacearm::stats::robust::upper_median(rows.iter().map(f).collect())
        };
        println!(
            "  {:<10} {:>12} {:>12} {:>12} {:>8} {:>8}  [{}] (medians over runs)",
            id,
            cell(med(&|s| s.rms_observed), 4),
            cell(med(&|s| s.rms_calculated), 4),
            cell(med(&|s| s.rms_difference), 4),
            cell(med(&|s| s.correlation), 3),
            cell(med(&|s| s.slope), 3),
            rows[0].unit
        );
    }
}

/// Run it.
pub fn run(a: AnalyzeArgs) -> anyhow::Result<()> {
    let opt = options(&a)?;
    let (done, failed) = analyze_dirs(&a.runs, &a.out, &opt, &a.figures.format, !a.figures.no_figures)?;
    if !a.runs.quiet {
        for (fa, dest) in &done {
            print_summary(fa, dest);
        }
    }
    failed.finish(a.runs.dirs.len(), "analysed")
}
