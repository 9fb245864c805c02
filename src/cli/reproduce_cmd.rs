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
use spacearm::report::{self, Page};
use std::path::PathBuf;

/// Arguments of `spacearm reproduce`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  spacearm reproduce                 everything into out/, then open out/index.html\n  spacearm reproduce --out /tmp/r\n\nFrom the recordings built into spacearm (bundled:/data/1dof, 2dof and thruster,\nthe repository's data/ when spacearm was built) and the built-in\nparams/abv.toml it regenerates the thesis's chapter-3 tables (the same\ncode as `spacearm params`) chapter-4 figures 4.3-4.14 (the same code as\n`spacearm analyze`) and the alternate analysis of §4.6 with figures 4.15-4.20\n(the same code as `spacearm integrate`), the diagnosis of the missing\nphysics (the same code as `spacearm diagnose`), and writes index.html with every table and figure,\ncaptioned with the thesis number it stands for and the key numbers.\nIt reads nothing from disk unless --data, --params or --published say so,\nso it works from any folder. A run that cannot be used is reported and\nskipped. The output folder is replaced as a whole, only once everything\nsucceeded."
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
    let mut total = 0;
    for e in EXPERIMENTS {
        let what = if a.data.is_some() {
            "the folder of"
        } else {
            "the built-in"
        };
        total += spacearm::recording::list_runs(&data.join(e))
            .with_context(|| format!("{what} {e} recordings ({}) cannot be read", data.join(e).display()))?
            .len();
    }
    let data_words = match &a.data {
        None => "the bundled recordings (built in)".to_string(),
        Some(d) => format!("the recordings in {}", d.display()),
    };
    let params_words = match &a.params {
        None => "the bundled vehicle parameters (params/abv.toml, built in)".to_string(),
        Some(p) => p.display().to_string(),
    };
    let pb = progress::bar(3 * total as u64, a.quiet, "reproducing");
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
            title: "spacearm: the thesis's chapter 3 and 4 regenerated".into(),
            lead: format!(
                "\"An experimental evaluation of space manipulator dynamics\" (Univ. of Maryland, 2012), chapters 3 and 4, regenerated by spacearm {} from {data_words} and {params_words}. Each table and figure is captioned with the thesis's number.",
                env!("CARGO_PKG_VERSION"),
            ),
            sections: Vec::new(),
        };
        // Chapter 3.
        let ch3 = tmp.join("chapter3");
        spacearm::io::create_dir_all(&ch3)?;
        let r = audit::report(&params, &published)?;
        atomic_write(&ch3.join("params.txt"), audit::render_text(&r).as_bytes())?;
        atomic_write(&ch3.join("params.md"), audit::render_markdown(&r).as_bytes())?;
        atomic_write(&ch3.join("params.json"), (serde_json::to_string_pretty(&r)? + "\n").as_bytes())?;
        let bad = r.findings.iter().filter(|f| !f.consistent).count();
        lines.push(format!("chapter 3: tables 3.2-3.6 and H⁺; audit: {bad} of {} checks find the printed tables inconsistent", r.findings.len()));
        page.sections.push(report::chapter3::section(
            &r,
            &params,
            vec![("text".into(), "chapter3/params.txt".into()), ("Markdown".into(), "chapter3/params.md".into()), ("JSON".into(), "chapter3/params.json".into())],
        ));
        page.sections.push(report::chapter3::recording_section(&spacearm::recording::ColumnMap::data_txt()));
        // Chapter 4.
        let overrides = ExperimentOverrides { params: Some(params_path.clone()), ..Default::default() };
        for e in EXPERIMENTS {
            let dir = data.join(e);
            let fa = analyze_folder(&dir, &overrides, &params_path, &opt, false, &|| pb.inc(1))?;
            for w in &fa.experiment.warnings {
                warn(format!("{}: {w}", dir.display()));
            }
            skipped(&fa.failures, "chapter-4 analysis");
            let dest = tmp.join("chapter4").join(e);
            analyze_cmd::write_outputs(&fa, &dest, &formats, true)?;
            let figs = chapter4::figures(&fa);
            page.sections.push(report::chapter4::section(&fa, &figs, &format!("chapter4/{e}"), e));
            lines.push(format!("chapter 4, {}: {} runs, {} figures", fa.title(), fa.runs.len(), figs.len()));
        }
        // §4.6, the alternate analysis.
        let settings = Settings::default();
        for e in EXPERIMENTS {
            let dir = data.join(e);
            let fi = integrate_folder(&dir, &overrides, &params_path, &settings, false, &|| pb.inc(1))?;
            skipped(&fi.failures, "§4.6 integration");
            let dest = tmp.join("alternate").join(e);
            integrate_cmd::write_outputs(&fi, &dest, &formats, true)?;
            let figs = spacearm::plot::alternate::figures(&fi);
            let heading = format!("§4.6 alternate analysis: {}", spacearm::analysis::folder::experiment_label(&fi.experiment));
            page.sections.push(report::alternate::section(&fi, &figs, &format!("alternate/{e}"), &format!("alternate-{e}"), &heading));
            let v = spacearm::integrate::output::verdict(&fi);
            lines.push(format!("§4.6, {}: {}", fi.dir.display(), v.first().cloned().unwrap_or_default()));
        }
        // Beyond the thesis: the missing physics, named and fitted.
        for e in EXPERIMENTS {
            let dir = data.join(e);
            let d = spacearm::diagnose::diagnose_folder(&dir, &overrides, &params_path, &Default::default(), false, &|| pb.inc(1))?;
            skipped(&d.failures, "diagnosis");
            let dest = tmp.join("diagnose").join(e);
            let (_, figs) = diagnose_cmd::write_outputs(&d, &dest, &formats, true)?;
            let label = spacearm::analysis::folder::experiment_label(&d.experiment);
            page.sections.push(report::diagnose::section(&d, &figs, &format!("diagnose/{e}"), &format!("diagnose-{e}"), &format!("Beyond the thesis: the missing physics, {label}")));
            let named: Vec<String> = d.identification.found.iter().map(|f| f.label.clone()).collect();
            lines.push(format!(
                "missing physics, {}: {}",
                d.dir.display(),
                if named.is_empty() { "no effect named".to_string() } else { named.join(", ") }
            ));
        }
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
