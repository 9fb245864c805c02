//! `spacearm integrate`.

use super::runs_args::{FigureArgs, FolderFailures, RunsArgs};
use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::integrate::folder::{Choice, FolderIntegration, Settings, integrate_folder};
use spacearm::integrate::{IntegrateOptions, PdVariant, output};
use spacearm::plot::{self, Format};
use std::path::{Path, PathBuf};

/// Arguments of `spacearm integrate`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm integrate data/2dof\n  spacearm integrate data/1dof --torque pd --pd-variant printed\n  spacearm integrate my-runs/ --experiment 2dof --torque measured,fitted --span 0.5\n\nThe thesis's alternate analysis (§4.6): integrate the equations of motion from\nthe state just before the maneuver (a least-squares line over --span seconds\nbefore line 101, evaluated at t = 0) with Dormand-Prince 5(4), and compare the\nintegrated base position, attitude and joint angles with the recorded ones.\n\nTorques (--torque, default all three):\n  measured  recorded current × k_τ, linearly interpolated between lines; the\n            report also fits one scale factor on them (> 1: they read low)\n  pd        the thesis's law τ1 = -7 q̇1 - 125 (q1 - q1ss), τ2 = -8 q̇2 - 80 (q2 - q2ss),\n            q_ss the recording's steady state. The thesis prints q̇1 in τ2,\n            probably a typo: --pd-variant printed uses it; the default\n            (corrected) damps joint 2 with its own rate, as a joint PD does\n  fitted    PD gains per joint fitted by least squares on the recorded joint\n            angles, with a torque limit when the BIC says the data saturates,\n            each with its one-sigma uncertainty\n\nVision dropouts are filled by linear interpolation for the plots and the\ncomparison only (CSV column vision_filled marks them).\nOutputs, per folder in OUT/<folder name>/: <run>.csv, summary.csv,\nsummary.md, summary.json, figures base_position_<torque>,\nbase_orientation_<torque>, joint_position_<torque> (PNG and SVG)."
)]
pub struct IntegrateArgs {
    /// Runs to read.
    #[command(flatten)]
    pub runs: RunsArgs,
    /// Output folder; each input folder gets a subfolder of its name.
    #[arg(long, default_value = "out/integrate", value_name = "OUT")]
    pub out: PathBuf,
    /// Torque choices.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Choice::Measured, Choice::Pd, Choice::Fitted])]
    pub torque: Vec<Choice>,
    /// Span before line 101 fitted for the initial state (s); at most the time each run records before line 101 (about 1 s in the bundled runs).
    #[arg(long, default_value_t = 0.3)]
    pub span: f64,
    /// The thesis PD gains as kd1,kp1,kd2,kp2[,…], for --torque pd [default: 7,125,8,80].
    #[arg(long, value_delimiter = ',', value_name = "GAINS")]
    pub pd_gains: Option<Vec<f64>>,
    /// Which printed τ₂, for --torque pd: corrected (q̇₂) or printed (q̇₁) [default: corrected].
    #[arg(long, value_enum)]
    pub pd_variant: Option<PdVariant>,
    /// Integrator relative tolerance.
    #[arg(long, default_value_t = 1e-8)]
    pub rtol: f64,
    /// Integrator absolute tolerance.
    #[arg(long, default_value_t = 1e-10)]
    pub atol: f64,
    /// Figures.
    #[command(flatten)]
    pub figures: FigureArgs,
}

/// The settings the flags select.
pub fn settings(a: &IntegrateArgs) -> anyhow::Result<Settings> {
    anyhow::ensure!(
        a.span.is_finite() && a.span > 0.0,
        "--span {}: expected a positive number of seconds",
        a.span
    );
    if !a.torque.contains(&Choice::Pd) {
        for (given, flag) in [
            (a.pd_gains.is_some(), "--pd-gains"),
            (a.pd_variant.is_some(), "--pd-variant"),
        ] {
            anyhow::ensure!(
                !given,
                "{flag} has no effect without the pd torques (--torque {}); add pd to --torque, or leave out {flag}",
                a.torque.iter().map(|c| c.name()).collect::<Vec<_>>().join(",")
            );
        }
    }
    let pd_gains = a.pd_gains.clone().unwrap_or_else(|| {
        spacearm::integrate::THESIS_GAINS
            .iter()
            .flat_map(|&(d, p)| [d, p])
            .collect()
    });
    anyhow::ensure!(
        pd_gains.len() >= 2 && pd_gains.len().is_multiple_of(2) && pd_gains.iter().all(|g| g.is_finite()),
        "--pd-gains takes pairs kd,kp per joint (finite numbers)"
    );
    anyhow::ensure!(a.rtol > 0.0 && a.atol > 0.0, "--rtol and --atol must be positive");
    Ok(Settings {
        options: IntegrateOptions {
            span: a.span,
            rtol: a.rtol,
            atol: a.atol,
            ..Default::default()
        },
        choices: a.torque.clone(),
        pd_gains: pd_gains.chunks(2).map(|c| (c[0], c[1])).collect(),
        pd_variant: a.pd_variant.unwrap_or(PdVariant::Corrected),
    })
}

/// Integrate each folder and write its outputs.
pub fn integrate_dirs(
    runs: &RunsArgs,
    out: &Path,
    s: &Settings,
    formats: &[Format],
    figures: bool,
) -> anyhow::Result<(Vec<(FolderIntegration, PathBuf)>, FolderFailures)> {
    let overrides = runs.overrides()?;
    super::runs_args::check_out_dirs(out, &runs.dirs)?;
    let default_params = resolve_default(Path::new("params/abv.toml"));
    let total = runs.run_count();
    let pb = progress::bar(total as u64, runs.quiet, "integrating");
    let mut done = Vec::new();
    let mut failed = FolderFailures::default();
    let names = super::runs_args::dest_names(&runs.dirs);
    for (dir, name) in runs.dirs.iter().zip(names) {
        let fi = match integrate_folder(dir, &overrides, &default_params, s, runs.strict, &|| pb.inc(1)) {
            Ok(fi) => fi,
            Err(e) => {
                failed.record(dir, e, runs.strict, &pb)?;
                continue;
            }
        };
        super::runs_args::report_experiment(dir, &fi.experiment, runs.quiet, &pb);
        super::runs_args::report_skipped(&fi.failures, &pb);
        let dest = out.join(name);
        spacearm::io::build_dir_atomically(&dest, spacearm::io::Contents::Output, |tmp| {
            write_outputs(&fi, tmp, formats, figures)
        })?;
        done.push((fi, dest));
    }
    pb.finish_and_clear();
    Ok((done, failed))
}

/// Tables and figures of one folder.
pub fn write_outputs(fi: &FolderIntegration, dest: &Path, formats: &[Format], figures: bool) -> anyhow::Result<()> {
    let title = spacearm::analysis::folder::experiment_label(&fi.experiment);
    output::write_tables(dest, &format!("{title} ({})", fi.dir.display()), fi)
        .with_context(|| format!("cannot write the tables to {}", dest.display()))?;
    if figures {
        use rayon::prelude::*;
        plot::alternate::figures(fi)
            .par_iter()
            .map(|f| plot::render(&f.figure, dest, formats).map(|_| ()))
            .collect::<anyhow::Result<Vec<()>>>()?;
    }
    Ok(())
}

/// `--pd-gains` gives one (k_d, k_p) pair per free joint of every folder:
/// a shorter list would silently repeat its last pair (issue 20).
fn check_pd_gains(a: &IntegrateArgs) -> anyhow::Result<()> {
    let Some(g) = &a.pd_gains else { return Ok(()) };
    let overrides = a.runs.overrides()?;
    let default_params = resolve_default(Path::new("params/abv.toml"));
    for dir in &a.runs.dirs {
        // A folder that cannot be resolved fails later with its own error.
        let Ok(e) = spacearm::recording::resolve(dir, &overrides, &default_params) else {
            continue;
        };
        let Ok(p) = e.load_params(dir) else { continue };
        let free = p.n_joints() - e.locks.len().min(p.n_joints());
        anyhow::ensure!(
            g.len() == 2 * free,
            "--pd-gains {}: {} value(s) for the {free} free joint(s) of {}; expected {} values, kd,kp for each free joint in turn ({})",
            g.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","),
            g.len(),
            dir.display(),
            2 * free,
            (1..=free).map(|j| format!("kd{j},kp{j}")).collect::<Vec<_>>().join(",")
        );
    }
    Ok(())
}

/// Run it.
pub fn run(a: IntegrateArgs) -> anyhow::Result<()> {
    let s = settings(&a)?;
    check_pd_gains(&a)?;
    let (done, failed) = integrate_dirs(&a.runs, &a.out, &s, &a.figures.format, !a.figures.no_figures)?;
    for (fi, dest) in done.iter().filter(|_| !a.runs.quiet) {
        println!(
            "{} ({}): {} run(s) integrated, {} skipped → {}",
            spacearm::analysis::folder::experiment_label(&fi.experiment),
            fi.dir.display(),
            fi.runs.len(),
            fi.failures.len(),
            dest.display()
        );
        for v in output::verdict(fi) {
            println!("  {v}");
        }
    }
    failed.finish(a.runs.dirs.len(), "integrated")
}
