//! `spacearm diagnose`.

use super::runs_args::{FigureArgs, FolderFailures, RunsArgs, dest_names};
use super::{progress, resolve_default};
use anyhow::Context;
use clap::Args;
use spacearm::diagnose::{Diagnosis, Options, Outcome, diagnose_any, report};
use spacearm::io::atomic_write;
use spacearm::plot::{self, Format};
use spacearm::report::{Block, Page};
use spacearm::torque_free::report as tfr;
use spacearm::torque_free::{CheckOn, TorqueFree};
use std::path::{Path, PathBuf};

/// Arguments of `spacearm diagnose`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm diagnose data/2dof\n  spacearm diagnose runs/ --experiment 2dof --json runs-diagnosis.json\n  spacearm diagnose data/1dof data/2dof --out out/diag\n  spacearm diagnose data/2dof --output-error   # also refit by integration\n\nFinds where the nominal model and the recordings disagree, names the\nmissing physics from the vocabulary of conventions.md (joint viscous and\nCoulomb friction, puck drag, table tilt, torque-constant error, clipped\ncurrent readings, IMU offset, gyro bias, inertia error, encoder delay), fits\nits parameters with uncertainties, and shows the fit improve on runs held\nout of the fit. It fits Lagrange's equations in momentum form, the\nintegrated accelerometer and ARToolkit's CM and attitude (no twice-\ndifferenced angles), and keeps an effect only when it is significant,\nphysical, beats an information criterion and helps on held-out runs. When\nno effect explains a mismatch it says so, as an unexplained finding.\n\nOutputs, per folder in OUT/<folder name>/: report.md, report.html,\ndiagnosis.json and before/after figures (PNG, SVG). --json FILE writes the\nmachine-readable report too: {\"effects\": [...], \"unexplained\": [...],\n\"fit\": {...}} (an array of those for several folders).\n\nRecordings with no motor current (Carleton's SPOT logs) are diagnosed by\nthe momentum audit alone: the base inertia, the arm's masses, the\nshoulder's position, base friction and a table tilt are fitted to the\nbase's rotation and translation before and after the arm's motion and\nchosen by evidence over runs (jackknife, held-out runs, a second model\nform, a paired comparison); with fewer than 5 runs nothing is named.\n  spacearm diagnose data/spot --params params/spot/red.toml --columns params/columns/spot-red.toml\n  spacearm diagnose DAY1 --check-on DAY2 --params params/spot/red.toml --columns params/columns/spot-red.toml"
)]
pub struct DiagnoseArgs {
    /// Runs to read.
    #[command(flatten)]
    pub runs: RunsArgs,
    /// Output folder; each input folder gets a subfolder of its name.
    #[arg(long, default_value = "out/diagnose", value_name = "OUT")]
    pub out: PathBuf,
    /// Also write the machine-readable report here; `-` writes it to standard output (which then holds nothing else: the summary lines are left out, as with -q).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also refit the motion effects (friction, drag, tilt, torque constants,
    /// inertias) by output error: integrate the augmented model against the
    /// recorded angles and pose (thesis §4.6). The result replaces the
    /// equation-error estimates only if it predicts held-out runs at least
    /// 10 % better. Slower: seconds per folder.
    #[arg(long)]
    pub output_error: bool,
    /// Check on other days: evaluate the effects found in each DIR,
    /// unchanged, on the runs of this folder (the momentum audit with the
    /// nominal model and with the effects, and the quiet-line residual
    /// before and after, per run). Read with the same --params/--columns.
    #[arg(long, value_name = "DIR")]
    pub check_on: Option<PathBuf>,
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
    check: Option<&CheckOn>,
    dest: &Path,
    formats: &[Format],
    figures: bool,
) -> anyhow::Result<(serde_json::Value, Vec<plot::chapter4::Numbered>)> {
    spacearm::io::create_dir_all(dest)?;
    let mut json = report::json(d);
    let mut md = report::markdown(d);
    if let Some(c) = check {
        json.as_object_mut()
            .expect("object")
            .insert("check".into(), tfr::check_json(c));
        md = md + "\n" + &tfr::check_markdown(c);
    }
    atomic_write(
        &dest.join("diagnosis.json"),
        (serde_json::to_string_pretty(&json)? + "\n").as_bytes(),
    )?;
    atomic_write(&dest.join("report.md"), md.as_bytes())?;
    let figs = if figures {
        spacearm::diagnose::report::figures::figures(d)
    } else {
        vec![]
    };
    for f in &figs {
        plot::render(&f.figure, dest, formats)?;
    }
    let check_fig = match check {
        Some(c) if figures => check_figure(c, &tfr::effects_label(&c.effects, true)),
        _ => None,
    };
    if let Some(f) = &check_fig {
        plot::render(&f.figure, dest, formats)?;
    }
    let mut page = page(d, &figs);
    if let Some(c) = check {
        let mut blocks: Vec<Block> = check_fig
            .iter()
            .map(|f| Block::Figure {
                src: format!("{}.png", f.figure.stem),
                caption: f.caption.clone(),
                links: vec![("SVG".into(), format!("{}.svg", f.figure.stem))],
            })
            .collect();
        blocks.push(Block::Pre(tfr::check_markdown(c)));
        page.sections.push(spacearm::report::Section {
            id: "check".into(),
            heading: format!("Check on {}", c.dir.display()),
            blocks,
        });
    }
    atomic_write(&dest.join("report.html"), spacearm::report::render(&page).as_bytes())?;
    Ok((json, figs))
}

/// The HTML page of a torque-free diagnosis.
pub fn torque_free_page(d: &TorqueFree, check: Option<&CheckOn>, figures: &[plot::chapter4::Numbered]) -> Page {
    let mut blocks = vec![Block::List(tfr::findings(d))];
    for f in figures {
        blocks.push(Block::Figure {
            src: format!("{}.png", f.figure.stem),
            caption: f.caption.clone(),
            links: vec![("SVG".into(), format!("{}.svg", f.figure.stem))],
        });
    }
    blocks.push(Block::Pre(tfr::markdown(d, check)));
    Page {
        title: format!("spacearm diagnose: {}", d.dir.display()),
        lead: format!(
            "{} runs; no motor current is recorded, so the diagnosis is the momentum audit's; the nominal model is {}.",
            d.runs.len(),
            d.params.source.display()
        ),
        sections: vec![spacearm::report::Section {
            id: "findings".into(),
            heading: "Findings".into(),
            blocks,
        }],
    }
}

/// The audit figures of a torque-free diagnosis and of a check.
pub fn torque_free_figures(d: &TorqueFree, check: Option<&CheckOn>) -> Vec<plot::chapter4::Numbered> {
    let best = d.best_supported();
    let label = tfr::effects_label(&best, !d.selection.found.is_empty());
    let mut v: Vec<plot::chapter4::Numbered> = plot::audit::figure(
        "momentum_audit",
        "Momentum audit: recorded against predicted base rotation",
        &tfr::audit_points(d),
        &label,
    )
    .into_iter()
    .collect();
    if let Some(c) = check {
        v.extend(check_figure(c, &label));
    }
    // The thrust model's figures (issue 18): delivered against commanded, the table's slope, the check.
    v.extend(spacearm::plot::thrust_fit::figures(
        d.thrust.as_ref(),
        check.and_then(|c| c.thrust.as_ref()),
    ));
    v
}

fn check_figure(c: &CheckOn, label: &str) -> Option<plot::chapter4::Numbered> {
    plot::audit::figure(
        "check_momentum_audit",
        &format!("Check on {}: recorded against predicted base rotation", c.dir.display()),
        &tfr::check_points(&c.momentum_audit),
        label,
    )
}

/// Write a torque-free diagnosis's files into `dest`.
pub fn write_torque_free(
    d: &TorqueFree,
    check: Option<&CheckOn>,
    dest: &Path,
    formats: &[Format],
    figures: bool,
) -> anyhow::Result<serde_json::Value> {
    spacearm::io::create_dir_all(dest)?;
    let mut json = tfr::json(d, check);
    // The physically impossible samples taken out of the runs (issue 20).
    if let Some(o) = json.as_object_mut() {
        o.insert("glitches".into(), serde_json::to_value(&d.experiment.glitches)?);
    }
    atomic_write(
        &dest.join("diagnosis.json"),
        (serde_json::to_string_pretty(&json)? + "\n").as_bytes(),
    )?;
    let md = tfr::markdown(d, check) + &spacearm::analysis::output::glitches_section(&d.experiment.glitches);
    atomic_write(&dest.join("report.md"), md.as_bytes())?;
    let figs = if figures { torque_free_figures(d, check) } else { vec![] };
    for f in &figs {
        plot::render(&f.figure, dest, formats)?;
    }
    atomic_write(
        &dest.join("report.html"),
        spacearm::report::render(&torque_free_page(d, check, &figs)).as_bytes(),
    )?;
    Ok(json)
}

/// The check on another folder of the effects of a diagnosis.
fn check_other(
    dir: &Path,
    overrides: &spacearm::recording::ExperimentOverrides,
    default_params: &Path,
    strict: bool,
    effects: &[spacearm::effects::Effect],
    basis: Option<String>,
    thrust: Option<&spacearm::thrusters::fit::ThrustFit>,
) -> anyhow::Result<CheckOn> {
    let f = spacearm::diagnose::read_folder(dir, overrides, default_params, strict)
        .with_context(|| format!("--check-on {}", dir.display()))?;
    let thrust = thrust.and_then(|t| spacearm::thrusters::fit::check(t, &f.runs, &f.params));
    let mut c = spacearm::torque_free::check_on(dir, &f.experiment, &f.params, &f.runs, &f.failures, effects, basis);
    c.thrust = thrust;
    Ok(c)
}

/// A check on other days must be on other runs: `--check-on` the folder
/// diagnosed, or a folder that holds any of its runs (the same bytes under
/// any name), is refused, for the full and the torque-free diagnosis alike.
fn refuse_same_runs(
    dirs: &[PathBuf],
    check: &Path,
    overrides: &spacearm::recording::ExperimentOverrides,
) -> anyhow::Result<()> {
    let canon = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let default_params = resolve_default(Path::new("params/abv.toml"));
    let runs_of = |d: &Path| -> Vec<PathBuf> {
        let map = spacearm::recording::resolve(d, overrides, &default_params)
            .map(|e| e.columns)
            .unwrap_or_else(|_| spacearm::recording::ColumnMap::data_txt());
        spacearm::recording::list_runs_for(d, &map).unwrap_or_default()
    };
    let checked = runs_of(check);
    for d in dirs {
        anyhow::ensure!(
            canon(d) != canon(check),
            "--check-on {}: is the folder diagnosed; a check on other days needs other runs (a fit evaluated on the runs it was fitted to checks nothing)",
            check.display()
        );
        let shared = spacearm::recording::folder::shared_runs(&runs_of(d), &checked);
        if !shared.is_empty() {
            anyhow::bail!(
                "--check-on {}: {} of its {} run(s) are runs of {} (the same bytes): {}; a check on other days needs other runs (a fit evaluated on the runs it was fitted to checks nothing)",
                check.display(),
                shared.len(),
                checked.len(),
                d.display(),
                shared
                    .iter()
                    .take(5)
                    .map(|(x, y)| format!("{} = {}", y.display(), x.display()))
                    .collect::<Vec<_>>()
                    .join(", ")
                    + if shared.len() > 5 { ", …" } else { "" }
            );
        }
    }
    Ok(())
}

/// Run it.
pub fn run(a: DiagnoseArgs) -> anyhow::Result<()> {
    let overrides = a.runs.overrides()?;
    if let Some(b) = &a.check_on {
        anyhow::ensure!(
            spacearm::bundled::is_dir(b),
            "--check-on {}: {}; it names a folder of runs to check the effects on{}",
            b.display(),
            if spacearm::bundled::exists(b) {
                "not a folder"
            } else {
                "no such folder"
            },
            spacearm::bundled::twin_hint(b)
        );
        spacearm::io::register_input(b);
        refuse_same_runs(&a.runs.dirs, b, &overrides)?;
    }
    // `--json -`: the report on standard output, and nothing else there.
    let json_stdout = a.json.as_deref() == Some(Path::new("-"));
    let quiet = a.runs.quiet || json_stdout;
    super::runs_args::check_out_dirs(&a.out, &a.runs.dirs)?;
    if let Some(p) = a.json.as_ref().filter(|_| !json_stdout) {
        spacearm::io::check_user_json(p)?;
    }
    let default_params = resolve_default(Path::new("params/abv.toml"));
    let total = a.runs.run_count();
    let pb = progress::bar(total as u64, a.runs.quiet, "diagnosing");
    let mut jsons = Vec::new();
    let mut failed = FolderFailures::default();
    for (dir, name) in a.runs.dirs.iter().zip(dest_names(&a.runs.dirs)) {
        let o = match diagnose_any(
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
        super::runs_args::report_experiment(dir, o.experiment(), a.runs.quiet, &pb);
        super::runs_args::report_skipped(o.failures(), &pb);
        let check = match &a.check_on {
            Some(b) => {
                let (effects, basis) = match &o {
                    Outcome::Full(d) => (d.identification.found.iter().map(|f| f.effect).collect(), None),
                    Outcome::TorqueFree(d) => d.to_check(),
                };
                let thrust = match &o {
                    Outcome::TorqueFree(d) => d.thrust.as_ref(),
                    Outcome::Full(_) => None,
                };
                Some(check_other(
                    b,
                    &overrides,
                    &default_params,
                    a.runs.strict,
                    &effects,
                    basis,
                    thrust,
                )?)
            }
            None => None,
        };
        let dest = a.out.join(name);
        let mut json = serde_json::Value::Null;
        let mut lines: Vec<String> = match &o {
            Outcome::Full(d) => {
                for w in &d.warnings {
                    pb.suspend(|| eprintln!("warning: {}: {w}", d.dir.display()));
                }
                spacearm::io::build_dir_atomically(&dest, spacearm::io::Contents::Output, |tmp| {
                    let (j, _) = write_outputs(d, check.as_ref(), tmp, &a.figures.format, !a.figures.no_figures)?;
                    json = j;
                    Ok(())
                })
                .with_context(|| format!("cannot write the diagnosis to {}", dest.display()))?;
                report::findings(d)
            }
            Outcome::TorqueFree(d) => {
                for w in d.thrust.iter().flat_map(|t| &t.warnings) {
                    pb.suspend(|| eprintln!("warning: {}: thrusters: {w}", d.dir.display()));
                }
                spacearm::io::build_dir_atomically(&dest, spacearm::io::Contents::Output, |tmp| {
                    json = write_torque_free(d, check.as_ref(), tmp, &a.figures.format, !a.figures.no_figures)?;
                    Ok(())
                })
                .with_context(|| format!("cannot write the diagnosis to {}", dest.display()))?;
                tfr::findings(d)
            }
        };
        if let Some(c) = &check {
            lines.push(tfr::check_sentence(c));
        }
        pb.suspend(|| {
            if quiet {
                return;
            }
            println!("{} ({} runs) → {}", o.dir().display(), o.run_count(), dest.display());
            for line in &lines {
                println!("  {line}");
            }
        });
        jsons.push(json);
    }
    pb.finish_and_clear();
    // No folder diagnosed: no report (an empty array would be no one's).
    if let Some(path) = a.json.as_ref().filter(|_| !jsons.is_empty()) {
        let v = if jsons.len() == 1 {
            jsons.pop().expect("one")
        } else {
            serde_json::Value::Array(jsons)
        };
        if json_stdout {
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        } else {
            spacearm::io::write_user_json(path, &v)?;
        }
    }
    failed.finish(a.runs.dirs.len(), "diagnosed")
}
