//! The outputs of a sweep, all written into one folder built atomically:
//!
//! | file | content |
//! |---|---|
//! | `results.csv` | every variant × run × level × channel: RMS error, its ratio to the nominal's, correlation, slope, samples |
//! | `variants.csv` | every variant: rank, scores, per-channel mean ratios and correlations, swept values, overrides |
//! | `summary.md`, `summary.html` | the verdict, the ranked named variants, each grid's optimum, the Monte Carlo sensitivities, the best variants overall, the figures |
//! | `summary.json` | the same, machine-readable |
//! | `grid-<k>-<name>.png/svg` | score against the parameter(s) of grid k |
//! | `tornado.png/svg` | the Monte Carlo sensitivities |
//! | `best-vs-nominal.png/svg` | the channel the best variant improves most, nominal and best against the experiment |
//!
//! One file per kind of output: `summary` (the structure every summary
//! renders), `verdict` (its sentences), `markdown` (the tables and the
//! Markdown), `results_csv`, `variants_csv`, `figures`; `format` holds how
//! numbers and channel names are written.

mod figures;
mod format;
mod html;
mod markdown;
mod results_csv;
mod summary;
mod variants_csv;
mod verdict;

pub use figures::figures;
pub use format::{channel_label, f3, fmt_sig, plot_label};
pub use markdown::{grid_channel_table, lead, markdown, mc_table, ranked_table};
pub use results_csv::{RESULTS_HEADER, write_results_csv};
pub use summary::{FigureRef, GridSummary, McSummary, Row, SCORE_DEFINITION, Summary, summarize};
pub use variants_csv::variants_csv;

use super::data::SweepData;
use super::score::Scores;
use super::variants::VariantSet;
use super::{SweepResults, VariantParams};
use crate::plot::Format;
use anyhow::Context;
use std::path::Path;

/// Write every output of a sweep into `out` (replaced atomically).
#[allow(clippy::too_many_arguments)]
pub fn write_all(
    out: &Path,
    set: &VariantSet,
    data: &SweepData,
    params: &VariantParams,
    res: &SweepResults,
    scores: &Scores,
    formats: &[Format],
    with_figures: bool,
) -> anyhow::Result<Summary> {
    let mut summary = summarize(set, data, res, scores);
    crate::io::build_dir_atomically(out, crate::io::Contents::Output, |dir| {
        if with_figures && !formats.is_empty() {
            figures(dir, &mut summary, set, data, params, res, scores, formats)?;
        }
        write_results_csv(&dir.join("results.csv"), set, data, res)?;
        let w = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
            let p = dir.join(name);
            crate::io::atomic_write(&p, bytes).with_context(|| format!("cannot write {}", p.display()))
        };
        w("variants.csv", &variants_csv(set, scores, res)?)?;
        w("summary.md", markdown(&summary).as_bytes())?;
        w(
            "summary.html",
            crate::report::render(&html::page(&summary, formats.contains(&Format::Png))).as_bytes(),
        )?;
        w("summary.json", serde_json::to_string_pretty(&summary)?.as_bytes())?;
        Ok(())
    })
    .with_context(|| format!("cannot write the sweep's outputs to {}", out.display()))?;
    Ok(summary)
}
