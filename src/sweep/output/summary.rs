//! The summary of a sweep: the verdict, the ranked named variants, each
//! grid's optimum, the Monte Carlo sensitivities and the best variants, as
//! one structure that the Markdown, HTML and JSON summaries render.

use super::super::SweepResults;
use super::super::data::SweepData;
use super::super::score::{self, Channels, Comparison, GridAnalysis, McAnalysis, Scores};
use super::super::variants::{Group, VariantSet};
use super::f3;
use super::format::pct;
use super::verdict::{grid_sentences, mc_sentences, named_verdict, quoted};
use serde::Serialize;

/// One variant in a table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Rank, 1 = best.
    pub rank: usize,
    /// Variant index.
    pub index: usize,
    /// Name.
    pub name: String,
    /// Note.
    pub note: String,
    /// Overrides as text.
    pub overrides: String,
    /// Total score.
    pub score: f64,
    /// Acceleration-level score.
    pub accel: f64,
    /// Position-level score.
    pub position: f64,
    /// Against the nominal, run by run.
    pub vs_nominal: Comparison,
    /// Mean ratio per acceleration channel.
    pub accel_channels: Vec<f64>,
    /// Mean correlation per acceleration channel.
    pub correlation: Vec<f64>,
    /// Mean ratio per position channel.
    pub position_channels: Vec<f64>,
    /// Leaves every run's model unchanged.
    pub same_as_nominal: bool,
}

/// One grid in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridSummary {
    /// Name.
    pub name: String,
    /// Note.
    pub note: String,
    /// Swept keys.
    pub keys: Vec<String>,
    /// Their nominal values.
    pub nominal: Vec<f64>,
    /// Optima.
    pub analysis: GridAnalysis,
    /// What it shows, in words.
    pub sentences: Vec<String>,
    /// Its points (all for one axis up to 60 points, else the best 10), in grid order or rank order.
    pub points: Vec<Row>,
    /// Figure stem.
    pub figure: Option<String>,
}

/// The Monte Carlo in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McSummary {
    /// Name.
    pub name: String,
    /// Note.
    pub note: String,
    /// Seed.
    pub seed: u64,
    /// Draws.
    pub draws: usize,
    /// Per parameter: key and distribution.
    pub params: Vec<(String, String)>,
    /// Sensitivities.
    pub analysis: McAnalysis,
    /// What it shows, in words.
    pub sentences: Vec<String>,
    /// The best draws (10).
    pub best: Vec<Row>,
    /// Figure stem.
    pub figure: Option<String>,
}

/// A figure of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureRef {
    /// File stem (PNG and SVG beside it).
    pub stem: String,
    /// Caption.
    pub caption: String,
}

/// Everything the Markdown, HTML and JSON summaries say.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The variants file.
    pub variants_file: String,
    /// Its description.
    pub description: String,
    /// Folder titles.
    pub folders: Vec<String>,
    /// Runs scored.
    pub runs: usize,
    /// Runs skipped (with the reason).
    pub skipped: Vec<String>,
    /// Variants.
    pub n_variants: usize,
    /// Which levels ran, in words.
    pub levels: String,
    /// The position level's torque law, if it ran.
    pub torque: Option<String>,
    /// The position weight w.
    pub weight: f64,
    /// Variant × run evaluations done.
    pub evaluated: usize,
    /// Variant × run results reused from the nominal.
    pub reused: usize,
    /// The verdict, in sentences.
    pub verdict: Vec<String>,
    /// The named variants, ranked.
    pub named: Vec<Row>,
    /// The grids.
    pub grids: Vec<GridSummary>,
    /// The Monte Carlo.
    pub monte_carlo: Option<McSummary>,
    /// The best variants overall (20).
    pub top: Vec<Row>,
    /// Problems met (variants that failed on some run).
    pub failures: Vec<String>,
    /// Channel ids of both levels.
    pub channels: Channels,
    /// Figures.
    pub figures: Vec<FigureRef>,
}

fn row(set: &VariantSet, scores: &Scores, i: usize) -> Row {
    let v = &set.variants[i];
    let s = &scores.variants[i];
    Row {
        rank: s.rank,
        index: i,
        name: v.name.clone(),
        note: v.note.clone(),
        overrides: v.overrides_text(),
        score: s.score,
        accel: s.accel,
        position: s.position,
        vs_nominal: score::compare(scores, i, set.nominal),
        accel_channels: s.accel_channels.clone(),
        correlation: s.correlation.clone(),
        position_channels: s.position_channels.clone(),
        same_as_nominal: s.same_as_nominal,
    }
}

/// Build the summary.
pub fn summarize(set: &VariantSet, data: &SweepData, res: &SweepResults, scores: &Scores) -> Summary {
    let grids = score::grids(set, scores);
    let mc = score::monte_carlo(set, scores);
    let mut verdict = named_verdict(set, scores);
    let mut grid_summaries = Vec::new();
    for ga in &grids {
        let g = &set.grids[ga.grid];
        let sentences = grid_sentences(set, scores, ga);
        verdict.push(sentences[0].clone());
        let points: Vec<Row> = if g.keys.len() == 1 && g.variants.len() <= 60 {
            let mut idx = g.variants.clone();
            idx.sort_by(|&a, &b| set.variants[a].coords[0].total_cmp(&set.variants[b].coords[0]));
            idx.iter().map(|&i| row(set, scores, i)).collect()
        } else {
            let mut idx = g.variants.clone();
            idx.sort_by_key(|&i| scores.variants[i].rank);
            idx.iter().take(10).map(|&i| row(set, scores, i)).collect()
        };
        grid_summaries.push(GridSummary {
            name: g.name.clone(),
            note: g.note.clone(),
            keys: g.keys.clone(),
            nominal: g.nominal.clone(),
            analysis: ga.clone(),
            sentences,
            points,
            figure: None,
        });
    }
    let monte_carlo = match (&set.monte_carlo, mc) {
        (Some(spec), Some(a)) => {
            let sentences = mc_sentences(set, scores, &a);
            verdict.extend(sentences.iter().take(2).cloned());
            let mut idx = spec.variants.clone();
            idx.sort_by_key(|&i| scores.variants[i].rank);
            Some(McSummary {
                name: spec.name.clone(),
                note: spec.note.clone(),
                seed: spec.seed,
                draws: spec.draws,
                params: spec
                    .params
                    .iter()
                    .map(|p| (p.key.clone(), p.dist.describe(p.nominal)))
                    .collect(),
                analysis: a,
                sentences,
                best: idx.iter().take(10).map(|&i| row(set, scores, i)).collect(),
                figure: None,
            })
        }
        _ => None,
    };
    let groups = (set
        .variants
        .iter()
        .any(|v| v.group == Group::Named && v.index != set.nominal) as usize)
        + set.grids.len()
        + set.monte_carlo.is_some() as usize;
    if groups > 1 {
        let b = scores.ranking[0];
        verdict.push(format!(
            "Best of all {} variants: {} (score {}, {} against the nominal){}.",
            set.variants.len(),
            quoted(set, b),
            f3(scores.variants[b].score),
            pct(scores.variants[b].score),
            if set.variants[b].group == Group::MonteCarlo {
                "; a Monte Carlo draw, whose lead over the others is partly luck"
            } else {
                ""
            }
        ));
    }
    if verdict.is_empty() {
        verdict.push("Only the nominal was scored: add variants to compare.".into());
    }
    let mut named: Vec<usize> = set
        .variants
        .iter()
        .filter(|v| v.group == Group::Named)
        .map(|v| v.index)
        .collect();
    named.sort_by_key(|&i| scores.variants[i].rank);
    let mut failures = Vec::new();
    for (i, v) in res.variants.iter().enumerate() {
        for f in v.failures.iter().take(3) {
            failures.push(format!("{}: {f}", set.variants[i].name));
        }
        if failures.len() > 50 {
            failures.push("… (more in variants.csv, column failures)".into());
            break;
        }
    }
    let levels = match (res.options.accel, res.options.position) {
        (true, true) => "acceleration (chapter 4) and position (§4.6)",
        (true, false) => "acceleration (chapter 4)",
        (false, true) => "position (§4.6)",
        (false, false) => "none",
    }
    .to_string();
    Summary {
        variants_file: set.path.display().to_string(),
        description: set.description.clone(),
        folders: data.folders.iter().map(|f| f.title.clone()).collect(),
        runs: data.runs.len(),
        skipped: data
            .folders
            .iter()
            .flat_map(|f| f.failures.iter().map(|(p, e)| format!("{}: {e}", p.display())))
            .collect(),
        n_variants: set.variants.len(),
        levels,
        torque: res.options.position.then(|| res.options.torque.name().to_string()),
        weight: scores.weight,
        evaluated: res.variants.iter().map(|v| v.evaluated).sum(),
        reused: res.variants.iter().map(|v| v.reused).sum(),
        verdict,
        named: named.iter().map(|&i| row(set, scores, i)).collect(),
        grids: grid_summaries,
        monte_carlo,
        top: scores.ranking.iter().take(20).map(|&i| row(set, scores, i)).collect(),
        failures,
        channels: scores.channels.clone(),
        figures: Vec::new(),
    }
}

/// The definition of the score, for the summaries.
pub const SCORE_DEFINITION: &str = "Score: for variant v, run r and channel c, the ratio ρ = e_vrc / e_0rc of the variant's RMS error to the nominal's (acceleration level: RMS of observed − calculated; position level: RMS of recorded − integrated). A run's score is (1 − w)·(mean ρ over its acceleration channels) + w·(mean ρ over its scored position channels), w the position weight; with fitted torques the joint angles (to which the PD law was fitted under the nominal parameters) are shown but not scored, as the fit has absorbed the nominal's error in them, and the base channels keep a pull toward the nominal for the same reason (`--torque measured` has none, where the recorded torques can be trusted); the variant's score is the mean over runs. The nominal scores 1; lower is better (0.9: residuals 10 % smaller on average). Comparisons between two variants are the mean of the per-run score differences ± its standard error, and the number of runs each wins.";
