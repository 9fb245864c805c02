//! `spacearm reproduce`: the main job.

use super::{analyze_cmd, diagnose_cmd, integrate_cmd, progress};
use anyhow::Context;
use clap::Args;
use spacearm::analysis::AnalysisOptions;
use spacearm::analysis::folder::analyze_folder;
use spacearm::audit::{self, Published};
use spacearm::integrate::folder::{Settings, integrate_folder};
use spacearm::io::atomic_write;
use spacearm::params::Params;
use spacearm::plot::{Format, chapter4};
use spacearm::recording::ExperimentOverrides;
use spacearm::report::{self, Page, reconcile};
use std::path::PathBuf;

/// Arguments of `spacearm reproduce`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm reproduce                 everything into out/, then open out/index.html\n  spacearm reproduce --out /tmp/r\n\nFrom the recordings built into spacearm (bundled:/data/1dof, 2dof and thruster,\nthe repository's data/ when spacearm was built) and the built-in\nparams/abv.toml it regenerates the thesis's chapter-3 tables (the same\ncode as `spacearm params`) chapter-4 figures 4.3-4.14 (the same code as\n`spacearm analyze`) and the alternate analysis of §4.6 with figures 4.15-4.20\n(the same code as `spacearm integrate`), the diagnosis of the missing\nphysics (the same code as `spacearm diagnose`), and writes index.html with every table and figure,\ncaptioned with the thesis number it stands for and the key numbers. The page\nopens with the findings (the missing physics beside each folder's truth.json,\nthe held-out improvement) and reconciles §4.6's torque scale with the\ndiagnosis (the scale fitted on the clean runs and with the diagnosed effects);\nscripts/check-report.sh checks it in a browser.\nIt reads nothing from disk unless --data, --params or --published say so,\nso it works from any folder. A run that cannot be used is reported and\nskipped. The output folder is replaced as a whole, only once everything\nsucceeded."
)]
pub struct ReproduceArgs {
    /// Output folder (replaced).
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Read the recordings from this folder on disk (it holds 1dof, 2dof and thruster) instead of the copy built into spacearm [default: the built-in copy, bundled:/data].
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Vehicle parameter file on disk [default: the built-in copy of params/abv.toml].
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// The thesis's printed tables, on disk [default: the built-in copy of params/thesis-published.toml].
    #[arg(long, value_name = "FILE")]
    pub published: Option<PathBuf>,
    /// Quiet: no progress bar and nothing on stdout; errors and warnings still go to stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

const EXPERIMENTS: [&str; 3] = ["1dof", "2dof", "thruster"];

/// Run it.
pub fn run(a: ReproduceArgs) -> anyhow::Result<()> {
    let data = a.data.clone().unwrap_or_else(|| spacearm::bundled::path("data"));
    let params_path = a
        .params
        .clone()
        .unwrap_or_else(|| spacearm::bundled::path("params/abv.toml"));
    let published_path = a
        .published
        .clone()
        .unwrap_or_else(|| spacearm::bundled::path("params/thesis-published.toml"));
    spacearm::io::register_input(&data);
    spacearm::io::register_input(&params_path);
    spacearm::io::register_input(&published_path);
    spacearm::io::check_output_dir(&a.out)?;
    spacearm::io::check_replaceable(&a.out)?;
    let params = Params::load(&params_path)?;
    let published = Published::load(&published_path)?;
    let opt = AnalysisOptions::default();
    let formats = [Format::Png, Format::Svg];
    let total = count_runs(&data, a.data.is_some())?;
    let (data_words, params_words) = sources_in_words(&a);
    let clean = data.join("clean");
    let clean_total: usize = EXPERIMENTS
        .iter()
        .map(|e| {
            spacearm::recording::list_runs(&clean.join(e))
                .map(|v| v.len())
                .unwrap_or(0)
        })
        .sum();
    let pb = progress::bar((4 * total + clean_total) as u64, a.quiet, "reproducing");
    let mut lines = Vec::new();
    // Skipped runs and the folders' warnings, each said once.
    let warnings = std::sync::Mutex::new(Vec::<String>::new());
    let warn = |w: String| {
        let mut v = warnings.lock().unwrap_or_else(|e| e.into_inner());
        if !v.contains(&w) {
            pb.suspend(|| eprintln!("warning: {w}"));
            v.push(w);
        }
    };
    let skipped = |failures: &[(PathBuf, String)], what: &str| {
        for (p, e) in failures {
            warn(format!("skipped {} in the {what}: {e}", p.display()));
        }
    };
    spacearm::io::build_dir_atomically(&a.out, spacearm::io::Contents::Output, |tmp| {
        let mut page = Page {
            title: "spacearm: the thesis's chapters 3 and 4, regenerated and checked".into(),
            lead: format!(
                "\"An experimental evaluation of space manipulator dynamics\" (Univ. of Maryland, 2012), chapters 3 and 4, regenerated by spacearm {} from {data_words} and {params_words}, and the physics the thesis's model lacks, found and fitted. The findings first; then each table and figure, captioned with the thesis's number.",
                env!("CARGO_PKG_VERSION"),
            ),
            sections: Vec::new(),
        };
        // Chapter 3.
        let mut sections = chapter3(tmp, &params, &published, &mut lines)?;
        // Chapter 4.
        let overrides = ExperimentOverrides { params: Some(params_path.clone()), ..Default::default() };
        let mut analyses = Vec::new();
        for e in EXPERIMENTS {
            let dir = data.join(e);
            let fa = analyze_folder(&dir, &overrides, &params_path, &opt, false, &|| pb.inc(1))?;
            skipped(&fa.failures, "chapter-4 analysis");
            for g in &fa.experiment.glitches {
                warn(format!("physically impossible, taken out: {}", g.describe()));
            }
            let dest = tmp.join("chapter4").join(e);
            analyze_cmd::write_outputs(&fa, &dest, &formats, true)?;
            let figs = chapter4::figures(&fa);
            sections.push(report::chapter4::section(&fa, &figs, &format!("chapter4/{e}"), e));
            lines.push(format!("chapter 4, {}: {} runs, {} figures", fa.title(), fa.runs.len(), figs.len()));
            analyses.push(fa);
        }
        // §4.6, the alternate analysis.
        let settings = Settings::default();
        let mut integrations = Vec::new();
        for e in EXPERIMENTS {
            let fi = integrate_folder(&data.join(e), &overrides, &params_path, &settings, false, &|| pb.inc(1))?;
            skipped(&fi.failures, "§4.6 integration");
            integrate_cmd::write_outputs(&fi, &tmp.join("alternate").join(e), &formats, true)?;
            let v = spacearm::integrate::output::verdict(&fi);
            lines.push(format!("§4.6, {}: {}", fi.dir.display(), v.first().cloned().unwrap_or_default()));
            integrations.push(fi);
        }
        // Beyond the thesis: the missing physics, named and fitted.
        let mut diagnoses = Vec::new();
        for e in EXPERIMENTS {
            let dir = data.join(e);
            let d = spacearm::diagnose::diagnose_folder(&dir, &overrides, &params_path, &Default::default(), false, &|| pb.inc(1))?;
            skipped(&d.failures, "diagnosis");
            let (_, figs) = diagnose_cmd::write_outputs(&d, None, &tmp.join("diagnose").join(e), &formats, true)?;
            let named: Vec<String> = d.identification.found.iter().map(|f| f.label.clone()).collect();
            lines.push(format!(
                "missing physics, {}: {}",
                d.dir.display(),
                if named.is_empty() { "no effect named".to_string() } else { named.join(", ") }
            ));
            diagnoses.push((d, figs));
        }
        // §4.6 against the diagnosis: the torque scale fitted on runs with no
        // effect, and with the diagnosed effects but the torque constants.
        let reconciliations = reconcile_all(&integrations, &diagnoses, &clean, &overrides, &params_path, &|n| pb.inc(n))?;
        for (k, e) in EXPERIMENTS.iter().enumerate() {
            let fi = &integrations[k];
            let figs = spacearm::plot::alternate::figures(fi);
            let heading = format!("§4.6 alternate analysis: {}", spacearm::analysis::folder::experiment_label(&fi.experiment));
            let notes = reconcile::pd_paragraph(&reconciliations[k]).into_iter().collect();
            sections.push(report::alternate::section(fi, &figs, &format!("alternate/{e}"), &format!("alternate-{e}"), &heading, notes));
        }
        for (k, e) in EXPERIMENTS.iter().enumerate() {
            let (d, figs) = &diagnoses[k];
            let label = spacearm::analysis::folder::experiment_label(&d.experiment);
            sections.push(report::diagnose::section(d, figs, &format!("diagnose/{e}"), &format!("diagnose-{e}"), &format!("Beyond the thesis: the missing physics, {label}")));
        }
        // Real recordings: Carleton's SPOT (no currents: the momentum audit).
        let spot = spot_section(&data, &tmp.join("diagnose").join("spot"), &formats, &|| pb.inc(1))?;
        if let Some((line, _)) = &spot {
            lines.push(line.clone());
        }
        // The findings open the page, then the reconciliation, then the rest.
        let experiments: Vec<report::findings::Experiment> = EXPERIMENTS
            .iter()
            .enumerate()
            .map(|(k, e)| report::findings::Experiment {
                key: e,
                analysis: &analyses[k],
                integration: &integrations[k],
                diagnosis: &diagnoses[k].0,
                truth: report::findings::load_truth(&data.join(e)),
                reconciliation: &reconciliations[k],
            })
            .collect();
        finish_page(&mut page, &experiments, &reconciliations, sections, spot, &mut lines);
        atomic_write(&tmp.join("index.html"), report::render(&page).as_bytes())?;
        Ok(())
    })
    .with_context(|| format!("cannot reproduce into {}", a.out.display()))?;
    pb.finish_and_clear();
    if !a.quiet {
        for l in &lines {
            println!("{l}");
        }
        println!("open {}", a.out.join("index.html").display());
    }
    Ok(())
}

/// The page in its order: the findings (with the SPOT line when there is
/// one), the reconciliation of §4.6 with the diagnosis, the chapters'
/// `sections`, the SPOT section; the reconciliation's sentence is also a
/// line of the summary.
fn finish_page(
    page: &mut Page,
    experiments: &[report::findings::Experiment],
    reconciliations: &[reconcile::Reconciliation],
    sections: Vec<report::Section>,
    spot: Option<(String, report::Section)>,
    lines: &mut Vec<String>,
) {
    let sentence = reconcile::sentence(reconciliations);
    if let Some(s) = &sentence {
        lines.push(format!("§4.6 against the diagnosis: {s}"));
    }
    page.sections.push(report::findings::section(
        experiments,
        reconcile::ID,
        reconcile::short_sentence(reconciliations),
    ));
    if let Some((line, _)) = &spot
        && let Some(f) = page.sections.last_mut()
    {
        f.blocks.push(report::Block::Rich(vec![
            report::Inline::Strong("Real recordings (Carleton's SPOT, no truth known): ".into()),
            report::Inline::Text(line.trim_start_matches("SPOT: ").to_string() + " "),
            report::Inline::Link("The SPOT section".into(), "#spot".into()),
        ]));
    }
    page.sections.push(reconcile::section(reconciliations));
    page.sections.extend(sections);
    if let Some((_, section)) = spot {
        page.sections.push(section);
    }
}

/// The runs of the three bundled experiments in `data` (`on_disk`: a
/// folder given with --data, named so in the error).
fn count_runs(data: &std::path::Path, on_disk: bool) -> anyhow::Result<usize> {
    let mut total = 0;
    for e in EXPERIMENTS {
        let what = if on_disk { "the folder of" } else { "the built-in" };
        total += spacearm::recording::list_runs(&data.join(e))
            .with_context(|| format!("{what} {e} recordings ({}) cannot be read", data.join(e).display()))?
            .len();
    }
    Ok(total)
}

/// Where the recordings and the vehicle come from, in words for the page.
fn sources_in_words(a: &ReproduceArgs) -> (String, String) {
    let data_words = match &a.data {
        None => "the bundled recordings (built in)".to_string(),
        Some(d) => format!("the recordings in {}", d.display()),
    };
    let params_words = match &a.params {
        None => "the bundled vehicle parameters (params/abv.toml, built in)".to_string(),
        Some(p) => p.display().to_string(),
    };
    (data_words, params_words)
}

/// Chapter 3: the tables and the audit written into `tmp/chapter3`, its
/// sections and its line of the summary.
fn chapter3(
    tmp: &std::path::Path,
    params: &Params,
    published: &Published,
    lines: &mut Vec<String>,
) -> anyhow::Result<Vec<report::Section>> {
    let ch3 = tmp.join("chapter3");
    spacearm::io::create_dir_all(&ch3)?;
    let r = audit::report(params, published)?;
    atomic_write(&ch3.join("params.txt"), audit::render_text(&r).as_bytes())?;
    atomic_write(&ch3.join("params.md"), audit::render_markdown(&r).as_bytes())?;
    atomic_write(
        &ch3.join("params.json"),
        (serde_json::to_string_pretty(&r)? + "\n").as_bytes(),
    )?;
    let bad = r.findings.iter().filter(|f| !f.consistent).count();
    lines.push(format!(
        "chapter 3: tables 3.2-3.6 and H⁺; audit: {bad} of {} checks find the printed tables inconsistent",
        r.findings.len()
    ));
    Ok(vec![
        report::chapter3::section(
            &r,
            params,
            vec![
                ("text".into(), "chapter3/params.txt".into()),
                ("Markdown".into(), "chapter3/params.md".into()),
                ("JSON".into(), "chapter3/params.json".into()),
            ],
        ),
        report::chapter3::recording_section(&spacearm::recording::ColumnMap::data_txt()),
    ])
}

/// §4.6 against the diagnosis, per experiment: the torque scale fitted on
/// runs with no effect (`clean`), and with the diagnosed effects but the
/// torque constants; `inc` counts the runs read.
fn reconcile_all(
    integrations: &[spacearm::integrate::folder::FolderIntegration],
    diagnoses: &[(spacearm::diagnose::Diagnosis, Vec<spacearm::plot::chapter4::Numbered>)],
    clean: &std::path::Path,
    overrides: &ExperimentOverrides,
    params_path: &std::path::Path,
    inc: &dyn Fn(u64),
) -> anyhow::Result<Vec<reconcile::Reconciliation>> {
    let mut reconciliations = Vec::new();
    for (k, e) in EXPERIMENTS.iter().enumerate() {
        let (fi, d) = (&integrations[k], &diagnoses[k].0);
        let clean_dir = clean.join(e);
        // The built-in data/clean too (bundled::is_dir, not the disk's).
        let clean_fit = if spacearm::bundled::is_dir(&clean_dir) {
            reconcile::scale_on(&clean_dir, overrides, params_path)?
        } else {
            None
        };
        inc(spacearm::recording::list_runs(&clean_dir).map(|v| v.len()).unwrap_or(0) as u64);
        let others = reconcile::effects_but_torque_constants(d);
        let with_effects = if others.is_empty() {
            None
        } else {
            reconcile::scale_with(d, &others)
        };
        inc(d.runs.len() as u64);
        let (pd_timing, pd_rms) = reconcile::pd_timing(fi);
        reconciliations.push(reconcile::Reconciliation {
            label: spacearm::analysis::folder::experiment_label(&fi.experiment),
            alternate_id: format!("alternate-{e}"),
            diagnose_id: format!("diagnose-{e}"),
            data: reconcile::scale_of(fi),
            clean: clean_fit,
            with_effects,
            effects: d
                .identification
                .found
                .iter()
                .filter(|f| !matches!(f.effect, spacearm::effects::Effect::TorqueConstant { .. }))
                .map(|f| f.label.clone())
                .collect(),
            k_tau: reconcile::torque_constant_ratios(d),
            pd_timing,
            pd_rms,
        });
    }
    Ok(reconciliations)
}

/// The SPOT section: the excerpt of real logs in `data/spot`, read with the
/// built-in vehicle and column map, diagnosed by the momentum audit. `None`
/// (with nothing written) when the data folder has no `spot` folder.
fn spot_section(
    data: &std::path::Path,
    dest: &std::path::Path,
    formats: &[Format],
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<Option<(String, report::Section)>> {
    let dir = spacearm::bundled::join(data, std::path::Path::new("spot"));
    if !spacearm::bundled::is_dir(&dir) {
        return Ok(None);
    }
    let overrides = spacearm::recording::ExperimentOverrides {
        params: Some(spacearm::bundled::path("params/spot/red.toml")),
        columns: Some(spacearm::bundled::path("params/columns/spot-red.toml")),
        ..Default::default()
    };
    let o = spacearm::diagnose::diagnose_any(
        &dir,
        &overrides,
        &spacearm::bundled::path("params/spot/red.toml"),
        &Default::default(),
        false,
        progress,
    )
    .with_context(|| format!("the SPOT excerpt ({})", dir.display()))?;
    let spacearm::diagnose::Outcome::TorqueFree(d) = o else {
        anyhow::bail!("{}: the SPOT excerpt records currents; expected none", dir.display());
    };
    let json = diagnose_cmd::write_torque_free(&d, None, dest, formats, true)?;
    let _ = json;
    let findings = spacearm::torque_free::report::findings(&d);
    let headline = findings.get(1).cloned().unwrap_or_else(|| findings[0].clone());
    let figs = diagnose_cmd::torque_free_figures(&d, None);
    let mut blocks = vec![
        report::Block::Paragraph(
            "Three excerpts of real air-bearing logs from Carleton University's SPOT testbed (a base with a 3-link arm; the lab's format unchanged, read through params/spot/red.toml and params/columns/spot-red.toml; data/spot/README.md names the source). No motor current is logged, so the chapter-4 comparison cannot be made; the momentum audit needs no torque and no trustworthy clock. No truth is known: what the audit finds is a finding about the data, and three runs are too few to name an effect.".into(),
        ),
        report::Block::List(findings.clone()),
    ];
    for f in &figs {
        blocks.push(report::Block::Figure {
            src: format!("diagnose/spot/{}.png", f.figure.stem),
            caption: f.caption.clone(),
            links: vec![("SVG".into(), format!("diagnose/spot/{}.svg", f.figure.stem))],
        });
    }
    blocks.push(report::Block::Links(vec![
        ("report".into(), "diagnose/spot/report.html".into()),
        ("JSON".into(), "diagnose/spot/diagnosis.json".into()),
    ]));
    Ok(Some((
        format!("SPOT: {headline}"),
        report::Section {
            id: "spot".into(),
            heading: "Real recordings: Carleton's SPOT testbed (momentum audit)".into(),
            blocks,
        },
    )))
}
