//! `spacearm diagnose`.

use super::runs_args::{FigureArgs, FolderFailures, RunsArgs, dest_names};
use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::diagnose::{Diagnosis, Options, diagnose_folder, report};
use spacearm::io::atomic_write;
use spacearm::plot::{self, Format};
use spacearm::report::{Block, Page};
use std::path::{Path, PathBuf};

/// Arguments of `spacearm diagnose`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm diagnose data/2dof\n  spacearm diagnose runs/ --experiment 2dof --json runs-diagnosis.json\n  spacearm diagnose data/1dof data/2dof --out out/diag\n  spacearm diagnose data/2dof --output-error   # also refit by integration\n\nFinds where the nominal model and the recordings disagree, names the\nmissing physics from the vocabulary of conventions.md (joint viscous and\nCoulomb friction, puck drag, table tilt, torque-constant error, clipped\ncurrent readings, IMU offset, gyro bias, inertia error, encoder delay), fits\nits parameters with uncertainties, and shows the fit improve on runs held\nout of the fit. It fits Lagrange's equations in momentum form, the\nintegrated accelerometer and ARToolkit's CM and attitude (no twice-\ndifferenced angles), and keeps an effect only when it is significant,\nphysical, beats an information criterion and helps on held-out runs. When\nno effect explains a mismatch it says so, as an unexplained finding.\n\nOutputs, per folder in OUT/<folder name>/: report.md, report.html,\ndiagnosis.json and before/after figures (PNG, SVG). --json FILE writes the\nmachine-readable report too: {\"effects\": [...], \"unexplained\": [...],\n\"fit\": {...}} (an array of those for several folders)."
)]
pub struct DiagnoseArgs {
    /// Runs to read.
    #[command(flatten)]
    pub runs: RunsArgs,
    /// Output folder; each input folder gets a subfolder of its name.
    #[arg(long, default_value = "out/diagnose", value_name = "OUT")]
    pub out: PathBuf,
    /// Also write the machine-readable report here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also refit the motion effects (friction, drag, tilt, torque constants,
    /// inertias) by output error: integrate the augmented model against the
    /// recorded angles and pose (thesis §4.6). The result replaces the
    /// equation-error estimates only if it predicts held-out runs at least
    /// 10 % better. Slower: seconds per folder.
    #[arg(long)]
    pub output_error: bool,
    /// Figures.
    #[command(flatten)]
    pub figures: FigureArgs,
}

/// The HTML page of a diagnosis (figures relative to it).
pub fn page(d: &Diagnosis, figures: &[plot::chapter4::Numbered]) -> Page {
    let mut section = spacearm::report::diagnose::section(d, figures, ".", "findings", "Findings");
    section.blocks.push(Block::Pre(report::markdown(d)));
    Page {
        title: format!("spacearm diagnose: {}", d.dir.display()),
        lead: format!(
            "{} runs of {}; the nominal model is {}.",
            d.runs.len(),
            spacearm::analysis::folder::experiment_label(&d.experiment),
            d.params.source.display()
        ),
        sections: vec![section],
    }
}

/// Write a diagnosis's files into `dest`; returns the JSON report and the figures.
pub fn write_outputs(
    d: &Diagnosis,
    dest: &Path,
    formats: &[Format],
    figures: bool,
) -> anyhow::Result<(serde_json::Value, Vec<plot::chapter4::Numbered>)> {
    spacearm::io::create_dir_all(dest)?;
    let json = report::json(d);
    atomic_write(
        &dest.join("diagnosis.json"),
        (serde_json::to_string_pretty(&json)? + "\n").as_bytes(),
    )?;
    atomic_write(&dest.join("report.md"), report::markdown(d).as_bytes())?;
    let figs = if figures { plot::diagnose::figures(d) } else { vec![] };
    for f in &figs {
        plot::render(&f.figure, dest, formats)?;
    }
    atomic_write(
        &dest.join("report.html"),
        spacearm::report::render(&page(d, &figs)).as_bytes(),
    )?;
    Ok((json, figs))
}

/// Run it.
pub fn run(a: DiagnoseArgs) -> anyhow::Result<()> {
    let overrides = a.runs.overrides()?;
    super::runs_args::check_out_dirs(&a.out, &a.runs.dirs)?;
    if let Some(p) = &a.json {
        spacearm::io::check_user_json(p)?;
    }
    let default_params = resolve_default(Path::new("params/abv.toml"));
    let total = a.runs.run_count();
    let pb = progress::bar(total as u64, a.runs.quiet, "diagnosing");
    let mut jsons = Vec::new();
    let mut failed = FolderFailures::default();
    for (dir, name) in a.runs.dirs.iter().zip(dest_names(&a.runs.dirs)) {
        let d = match diagnose_folder(
            dir,
            &overrides,
            &default_params,
            &Options {
                output_error: a.output_error,
                ..Options::default()
            },
            a.runs.strict,
            &|| pb.inc(1),
        ) {
            Ok(d) => d,
            Err(e) => {
                failed.record(dir, e, a.runs.strict, &pb)?;
                continue;
            }
        };
        super::runs_args::report_experiment(dir, &d.experiment, a.runs.quiet, &pb);
        for w in &d.warnings {
            pb.suspend(|| eprintln!("warning: {}: {w}", d.dir.display()));
        }
        super::runs_args::report_skipped(&d.failures, &pb);
        let dest = a.out.join(name);
        let mut json = serde_json::Value::Null;
        spacearm::io::build_dir_atomically(&dest, spacearm::io::Contents::Output, |tmp| {
            json = write_outputs(&d, tmp, &a.figures.format, !a.figures.no_figures)?.0;
            Ok(())
        })
        .with_context(|| format!("cannot write the diagnosis to {}", dest.display()))?;
        pb.suspend(|| {
            if a.runs.quiet {
                return;
            }
            println!("{} ({} runs) → {}", d.dir.display(), d.runs.len(), dest.display());
            for line in report::findings(&d) {
                println!("  {line}");
            }
        });
        jsons.push(json);
    }
    pb.finish_and_clear();
    if let Some(path) = &a.json {
        let v = if jsons.len() == 1 {
            jsons.pop().expect("one")
        } else {
            serde_json::Value::Array(jsons)
        };
        spacearm::io::write_user_json(path, &v)?;
    }
    failed.finish(a.runs.dirs.len(), "diagnosed")
}
