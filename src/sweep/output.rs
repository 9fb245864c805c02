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

use super::data::{SweepData, build_model};
use super::score::{self, Channels, Comparison, GridAnalysis, McAnalysis, Scores};
use super::variants::{Group, VariantSet, fmt_value};
use super::{SweepResults, VariantParams};
use crate::plot::{self, Format};
use anyhow::Context;
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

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

/// A readable label of a channel id.
pub fn channel_label(id: &str) -> String {
    match id {
        "cm_x" => "⁰ẍ_cm".into(),
        "cm_y" => "⁰ÿ_cm".into(),
        "theta_dd" => "θ̈".into(),
        "base_x" => "base x".into(),
        "base_y" => "base y".into(),
        "theta" => "θ".into(),
        _ => {
            if let Some(j) = id.strip_prefix('q').and_then(|r| r.strip_suffix("_dd")) {
                format!("q̈{j}")
            } else {
                id.to_string()
            }
        }
    }
}

/// A channel in words, for figures (the bundled font has no combining
/// diacritics, so the figures avoid θ̈ and q̈ as the thesis figures do).
pub fn plot_label(id: &str) -> String {
    match id {
        "cm_x" => "CM acceleration x".into(),
        "cm_y" => "CM acceleration y".into(),
        "theta_dd" => "base angular acceleration".into(),
        "base_x" => "base x".into(),
        "base_y" => "base y".into(),
        "theta" => "base attitude".into(),
        _ => {
            if let Some(j) = id.strip_prefix('q').and_then(|r| r.strip_suffix("_dd")) {
                format!("joint {j} angular acceleration")
            } else if let Some(j) = id.strip_prefix('q') {
                format!("joint {j} angle")
            } else {
                id.to_string()
            }
        }
    }
}

/// A score or ratio with three decimals, `∞` or `—`.
pub fn f3(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else if x.is_infinite() {
        "∞".into()
    } else {
        format!("{x:.3}")
    }
}

fn pct(score: f64) -> String {
    if !score.is_finite() {
        return "—".into();
    }
    format!("{:+.1} %", 100.0 * (score - 1.0))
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

fn quoted(set: &VariantSet, i: usize) -> String {
    format!("\u{201c}{}\u{201d}", set.variants[i].name)
}

fn separation(c: &Comparison) -> &'static str {
    if !(c.se.is_finite()) || c.runs < 3 {
        ""
    } else if c.diff.abs() < 2.0 * c.se {
        " That difference is within twice its standard error: the recordings do not clearly separate the two."
    } else {
        ""
    }
}

/// The verdict on the named variants.
fn named_verdict(set: &VariantSet, scores: &Scores) -> Vec<String> {
    let mut out = Vec::new();
    let named: Vec<usize> = scores
        .ranking
        .iter()
        .copied()
        .filter(|&i| set.variants[i].group == Group::Named)
        .collect();
    if named.len() < 2 {
        return out;
    }
    let nom = set.nominal;
    let equivalent = |i: usize| i == nom || scores.variants[i].same_as_nominal;
    let best = named[0];
    if equivalent(best) {
        let closest = named.iter().copied().find(|&i| !equivalent(i));
        let mut s = format!(
            "Of the {} named variants, the recordings support the nominal parameters ({}): no other named variant scores lower than 1.",
            named.len(),
            quoted(set, nom)
        );
        if let Some(r) = closest {
            let c = score::compare(scores, r, nom);
            let _ = write!(
                s,
                " The closest, {}, scores {} ({} residual), worse on {} of {} runs.",
                quoted(set, r),
                f3(scores.variants[r].score),
                pct(scores.variants[r].score),
                c.worse,
                c.runs
            );
            s += separation(&c);
        }
        out.push(s);
    } else {
        let sb = scores.variants[best].score;
        let c0 = score::compare(scores, best, nom);
        let mut s = format!(
            "Of the {} named variants, the recordings support {}: score {}, residuals {:.1} % smaller than the nominal's on average (per run {:+.3} ± {:.3}; better on {} of {} runs).",
            named.len(),
            quoted(set, best),
            f3(sb),
            100.0 * (1.0 - sb),
            c0.diff,
            c0.se,
            c0.better,
            c0.runs
        );
        s += separation(&c0);
        out.push(s);
        let runner = named
            .iter()
            .copied()
            .skip(1)
            .find(|&i| scores.variants[i].per_run != scores.variants[best].per_run);
        if let Some(r) = runner {
            let c = score::compare(scores, best, r);
            let mut s = format!(
                "The runner-up is {} (score {}); {} beats it by {:.3} ± {:.3} per run (better on {} of {} runs).",
                quoted(set, r),
                f3(scores.variants[r].score),
                quoted(set, best),
                -c.diff,
                c.se,
                c.better,
                c.runs
            );
            s += separation(&c);
            out.push(s);
        }
    }
    let same: Vec<String> = named
        .iter()
        .copied()
        .filter(|&i| i != nom && scores.variants[i].same_as_nominal)
        .map(|i| quoted(set, i))
        .collect();
    if !same.is_empty() {
        out.push(format!(
            "{} leave{} the model of every run in these folders as the nominal's (same parameters, or a change that does not reach these experiments' models): {} exactly 1.",
            same.join(", "),
            if same.len() == 1 { "s" } else { "" },
            if same.len() == 1 { "it scores" } else { "they score" }
        ));
    }
    out
}

fn grid_sentences(set: &VariantSet, scores: &Scores, ga: &GridAnalysis) -> Vec<String> {
    let g = &set.grids[ga.grid];
    let mut out = Vec::new();
    let Some(o) = &ga.optimum else {
        out.push(format!(
            "Grid \u{201c}{}\u{201d}: no grid point could be scored.",
            g.name
        ));
        return out;
    };
    let at = |vals: &[f64]| {
        g.keys
            .iter()
            .zip(vals)
            .map(|(k, x)| format!("{k} = {}", fmt_sig(*x, 4)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let nominal = g
        .keys
        .iter()
        .zip(&g.nominal)
        .map(|(k, x)| format!("{k} = {}", fmt_value(*x)))
        .collect::<Vec<_>>()
        .join(", ");
    let rel = g
        .keys
        .iter()
        .enumerate()
        .map(|(k, key)| {
            let n = g.nominal[k];
            let d = if n != 0.0 {
                format!("{:+.1} %", 100.0 * (o.at[k] / n - 1.0))
            } else {
                format!("{:+.4}", o.at[k] - n)
            };
            if g.keys.len() == 1 { d } else { format!("{key} {d}") }
        })
        .collect::<Vec<_>>()
        .join(", ");
    if o.at_edge {
        out.push(format!(
            "Grid \u{201c}{}\u{201d}: the best grid point, {} (score {}), is on the edge of the grid, so the optimum lies at or beyond it: widen the grid. The nominal is {}.",
            g.name,
            at(&o.grid_point),
            f3(o.grid_score),
            nominal
        ));
    } else {
        out.push(format!(
            "Grid \u{201c}{}\u{201d}: the recordings are fitted best at {} (score {}{}); the nominal is {}, so the optimum is {} from it.",
            g.name,
            at(&o.at),
            f3(o.score),
            if o.interpolated {
                format!(", interpolated around the best grid point {}", at(&o.grid_point))
            } else {
                String::new()
            },
            nominal,
            rel
        ));
    }
    // The channels that move the most.
    let mut ch: Vec<&score::ChannelOptimum> = ga.channels.iter().filter(|c| c.max.is_finite()).collect();
    ch.sort_by(|a, b| (b.max - b.min).total_cmp(&(a.max - a.min)));
    let parts: Vec<String> = ch
        .iter()
        .take(4)
        .map(|c| {
            let opt = match &c.optimum {
                Some(o) if !o.at_edge => format!("best at {}", at(&o.at)),
                Some(o) => format!("best at the edge, {}", at(&o.grid_point)),
                None => "no optimum".into(),
            };
            format!(
                "{} ({}) ratio {}–{}, {}",
                channel_label(&c.channel),
                c.level,
                f3(c.min),
                f3(c.max),
                opt
            )
        })
        .collect();
    if !parts.is_empty() {
        out.push(format!("Most sensitive channels over the grid: {}.", parts.join("; ")));
    }
    let _ = scores;
    out
}

fn mc_sentences(set: &VariantSet, scores: &Scores, mc: &McAnalysis) -> Vec<String> {
    let spec = set.monte_carlo.as_ref().expect("a Monte Carlo");
    let mut out = Vec::new();
    if let Some(n) = &mc.note {
        out.push(format!(
            "Monte Carlo \u{201c}{}\u{201d}: no sensitivities ({n}).",
            spec.name
        ));
    } else {
        let mut order: Vec<&score::McSensitivity> = mc.params.iter().collect();
        order.sort_by(|a, b| b.total.size().total_cmp(&a.total.size()));
        let parts: Vec<String> = order
            .iter()
            .map(|p| {
                format!(
                    "{} ({:+.4} at −1 sd, {:+.4} at +1 sd; sd {})",
                    p.key,
                    p.total.minus,
                    p.total.plus,
                    fmt_sig(p.sd, 3)
                )
            })
            .collect();
        out.push(format!(
            "Monte Carlo \u{201c}{}\u{201d} ({} usable draws of {} parameter{}): the score is most sensitive to {} (quadratic fit, R² = {:.2}).",
            spec.name,
            mc.used,
            spec.params.len(),
            if spec.params.len() == 1 { "" } else { "s" },
            parts.join(", then "),
            mc.r2
        ));
        let prefs: Vec<String> = order
            .iter()
            .filter_map(|p| {
                p.total.optimum.map(|x| {
                    format!(
                        "{} ≈ {} (nominal {}, {:+.1} %)",
                        p.key,
                        fmt_sig(x, 4),
                        fmt_value(p.nominal),
                        if p.nominal != 0.0 {
                            100.0 * (x / p.nominal - 1.0)
                        } else {
                            f64::NAN
                        }
                    )
                })
            })
            .collect();
        if !prefs.is_empty() {
            out.push(format!(
                "Within the sampled ranges the fit prefers {}.",
                prefs.join(", ")
            ));
        }
    }
    let b = mc.best;
    out.push(format!(
        "The best draw, {}, scores {} ({}); as the best of {} noisy draws its score is optimistic, so read it with the sensitivities.",
        quoted(set, b),
        f3(scores.variants[b].score),
        set.variants[b].overrides_text(),
        spec.draws
    ));
    out
}

/// A number with `sig` significant digits.
pub fn fmt_sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return f3(x);
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = x.abs().log10().floor() as i32;
    let d = (sig as i32 - 1 - e).max(0) as usize;
    format!("{x:.d$}")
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

fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').chars().take(40).collect()
}

fn g7(x: f64) -> String {
    if x.is_nan() {
        return String::new();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = x.abs().log10().floor() as i32;
    if (-5..15).contains(&e) {
        let d = (6 - e).max(0) as usize;
        let s = format!("{x:.d$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.6e}")
    }
}

/// Write `results.csv` (every variant × run × level × channel) to `path`.
pub fn write_results_csv(path: &Path, set: &VariantSet, data: &SweepData, res: &SweepResults) -> anyhow::Result<()> {
    let f = std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
    writeln!(
        w,
        "variant_index,variant,run,level,channel,unit,in_score,samples,rms_error,ratio_to_nominal,correlation,slope"
    )?;
    let nom = &res.variants[set.nominal];
    let ids: Vec<Vec<String>> = data.runs.iter().map(|r| r.accel.channel_ids()).collect();
    let mut name_buf = String::new();
    for (vi, v) in res.variants.iter().enumerate() {
        name_buf.clear();
        csv_field(&mut name_buf, &set.variants[vi].name);
        for (ri, run) in data.runs.iter().enumerate() {
            let (o, n) = res.layout.accel[ri];
            for k in 0..n {
                let f = &v.accel[o + k];
                let e0 = nom.accel[o + k].rms_difference;
                let id = &ids[ri][k];
                writeln!(
                    w,
                    "{vi},{name_buf},{},accel,{id},{},true,{},{},{},{},{}",
                    run.label,
                    crate::analysis::prepared::channel_unit(id),
                    f.samples,
                    g7(f.rms_difference),
                    g7(f.rms_difference / e0),
                    g7(f.correlation),
                    g7(f.slope)
                )?;
            }
            let (o, n) = res.layout.position[ri];
            if let Some(p) = &run.position {
                for k in 0..n {
                    let id = &p.channels[k];
                    writeln!(
                        w,
                        "{vi},{name_buf},{},position,{id},{},{},,{},{},,",
                        run.label,
                        super::position::channel_unit(id),
                        p.scored[k],
                        g7(v.position[o + k]),
                        g7(v.position[o + k] / nom.position[o + k]),
                    )?;
                }
            }
        }
    }
    w.flush().with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

fn csv_field(out: &mut String, s: &str) {
    if s.contains([',', '"', '\n']) {
        out.push('"');
        out.push_str(&s.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(s);
    }
}

/// `variants.csv`: one row per variant.
pub fn variants_csv(set: &VariantSet, scores: &Scores, res: &SweepResults) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut swept: Vec<String> = Vec::new();
    for g in &set.grids {
        for k in &g.keys {
            if !swept.contains(k) {
                swept.push(k.clone());
            }
        }
    }
    if let Some(mc) = &set.monte_carlo {
        for p in &mc.params {
            if !swept.contains(&p.key) {
                swept.push(p.key.clone());
            }
        }
    }
    let mut h: Vec<String> = [
        "index",
        "rank",
        "name",
        "group",
        "score",
        "score_accel",
        "score_position",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(scores.channels.accel.iter().map(|c| format!("ratio_{c}")));
    h.extend(scores.channels.accel.iter().map(|c| format!("corr_{c}")));
    h.extend(scores.channels.position.iter().map(|c| format!("ratio_{c}")));
    h.extend(swept.iter().map(|k| format!("value:{k}")));
    h.extend(
        [
            "same_as_nominal",
            "runs_evaluated",
            "runs_reused",
            "failures",
            "overrides",
            "note",
        ]
        .map(String::from),
    );
    w.write_record(&h)?;
    for v in &set.variants {
        let s = &scores.variants[v.index];
        let r = &res.variants[v.index];
        let group = match v.group {
            Group::Named => "named".to_string(),
            Group::Grid(g) => format!("grid: {}", set.grids[g].name),
            Group::MonteCarlo => "monte_carlo".into(),
        };
        let mut row = vec![
            v.index.to_string(),
            s.rank.to_string(),
            v.name.clone(),
            group,
            g7(s.score),
            g7(s.accel),
            g7(s.position),
        ];
        row.extend(s.accel_channels.iter().map(|x| g7(*x)));
        row.extend(s.correlation.iter().map(|x| g7(*x)));
        row.extend(s.position_channels.iter().map(|x| g7(*x)));
        for k in &swept {
            let val = match v.group {
                Group::Grid(g) => set.grids[g].keys.iter().position(|x| x == k).map(|j| v.coords[j]),
                Group::MonteCarlo => set
                    .monte_carlo
                    .as_ref()
                    .and_then(|mc| mc.params.iter().position(|p| &p.key == k))
                    .map(|j| v.coords[j]),
                Group::Named => None,
            };
            row.push(val.map(g7).unwrap_or_default());
        }
        row.push(s.same_as_nominal.to_string());
        row.push(r.evaluated.to_string());
        row.push(r.reused.to_string());
        row.push(r.failures.join(" | "));
        row.push(v.overrides_text());
        row.push(v.note.clone());
        w.write_record(&row)?;
    }
    Ok(w.into_inner()?)
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

fn table_rows(s: &Summary, rows: &[Row]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header = vec![
        "rank".to_string(),
        "variant".into(),
        "score".into(),
        "vs nominal".into(),
        "better runs".into(),
    ];
    let both = s.levels.contains("and");
    if both {
        header.push("accel".into());
        header.push("position".into());
    }
    header.extend(
        s.channels
            .accel
            .iter()
            .map(|c| format!("{} ratio (corr)", channel_label(c))),
    );
    header.extend(
        s.channels
            .position
            .iter()
            .zip(&s.channels.position_scored)
            .map(|(c, sc)| format!("{} ratio{}", channel_label(c), if *sc { "" } else { " (not scored)" })),
    );
    let body = rows
        .iter()
        .map(|r| {
            let mut v = vec![
                r.rank.to_string(),
                if r.same_as_nominal && r.overrides != "(none)" {
                    format!("{} (= nominal)", r.name)
                } else {
                    r.name.clone()
                },
                f3(r.score),
                pct(r.score),
                format!("{}/{}", r.vs_nominal.better, r.vs_nominal.runs),
            ];
            if both {
                v.push(f3(r.accel));
                v.push(f3(r.position));
            }
            v.extend(
                r.accel_channels
                    .iter()
                    .zip(&r.correlation)
                    .map(|(x, c)| format!("{} ({})", f3(*x), f3(*c))),
            );
            v.extend(r.position_channels.iter().map(|x| f3(*x)));
            v
        })
        .collect();
    (header, body)
}

/// The table blocks of the summary, shared by Markdown and HTML: (heading, header, rows).
pub fn ranked_table(s: &Summary, rows: &[Row]) -> (Vec<String>, Vec<Vec<String>>) {
    table_rows(s, rows)
}

fn md_table(out: &mut String, header: &[String], rows: &[Vec<String>]) {
    let _ = writeln!(
        out,
        "| {} |",
        header.iter().map(|h| md_escape(h)).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
    for r in rows {
        let _ = writeln!(
            out,
            "| {} |",
            r.iter().map(|c| md_escape(c)).collect::<Vec<_>>().join(" | ")
        );
    }
    out.push('\n');
}

/// The per-parameter sensitivity table of the Monte Carlo: (header, rows).
pub fn mc_table(s: &Summary, mc: &McSummary) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header = vec![
        "parameter".to_string(),
        "distribution".into(),
        "total Δ −1 sd / +1 sd".into(),
        "preferred value".into(),
    ];
    header.extend(s.channels.accel.iter().map(|c| channel_label(c)));
    header.extend(s.channels.position.iter().map(|c| channel_label(c)));
    let d = |e: &score::Effect| format!("{:+.4} / {:+.4}", e.minus, e.plus);
    let rows = mc
        .analysis
        .params
        .iter()
        .zip(&mc.params)
        .map(|(p, (_, dist))| {
            let mut r = vec![
                p.key.clone(),
                dist.clone(),
                d(&p.total),
                p.total.optimum.map(|x| fmt_sig(x, 4)).unwrap_or_else(|| "—".into()),
            ];
            r.extend(p.accel.iter().map(d));
            r.extend(p.position.iter().map(d));
            r
        })
        .collect();
    (header, rows)
}

/// The per-channel table of a grid: (header, rows).
pub fn grid_channel_table(g: &GridSummary) -> (Vec<String>, Vec<Vec<String>>) {
    let header = vec![
        "level".to_string(),
        "channel".into(),
        "optimum".into(),
        "lowest ratio".into(),
        "highest ratio".into(),
    ];
    let at = |v: &[f64]| v.iter().map(|x| fmt_sig(*x, 4)).collect::<Vec<_>>().join(", ");
    let rows = g
        .analysis
        .channels
        .iter()
        .map(|c| {
            vec![
                c.level.clone(),
                channel_label(&c.channel),
                match &c.optimum {
                    Some(o) if o.at_edge => format!("edge: {}", at(&o.grid_point)),
                    Some(o) => at(&o.at),
                    None => "—".into(),
                },
                f3(c.min),
                f3(c.max),
            ]
        })
        .collect();
    (header, rows)
}

/// The summary's opening sentence: what was swept over what, at which
/// level, and how many evaluations were reused (Markdown and HTML).
pub fn lead(s: &Summary) -> String {
    format!(
        "{} variants × {} runs ({}), scored at the {} level{}{}. {} variant × run evaluations, {} reused from the nominal (the variant did not change that run's model).",
        s.n_variants,
        s.runs,
        s.folders.join("; "),
        s.levels,
        if s.levels.contains("and") { "s" } else { "" },
        match &s.torque {
            Some(t) => format!(
                " (position level: {t} torques held fixed across variants, weight w = {})",
                s.weight
            ),
            None => String::new(),
        },
        s.evaluated,
        s.reused
    )
}

/// The Markdown summary.
pub fn markdown(s: &Summary) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Parameter sweep: {}\n", s.variants_file);
    if !s.description.is_empty() {
        let _ = writeln!(out, "{}\n", s.description);
    }
    let _ = writeln!(out, "{}\n", lead(s));
    let _ = writeln!(out, "## Verdict\n");
    for v in &s.verdict {
        let _ = writeln!(out, "- {v}");
    }
    out.push('\n');
    if s.named.len() > 1 {
        let _ = writeln!(out, "## Named variants, ranked\n");
        let (h, r) = table_rows(s, &s.named);
        md_table(&mut out, &h, &r);
        let _ = writeln!(
            out,
            "Ratios are the variant's RMS error over the nominal's, averaged over runs (below 1: better); corr is the mean correlation of observed and calculated. Better runs: runs on which the variant scores below the nominal.\n"
        );
        let _ = writeln!(out, "| variant | overrides | note |\n|---|---|---|");
        for r in &s.named {
            let _ = writeln!(
                out,
                "| {} | {} | {} |",
                md_escape(&r.name),
                md_escape(&r.overrides),
                md_escape(&r.note)
            );
        }
        out.push('\n');
    }
    for g in &s.grids {
        let _ = writeln!(out, "## Grid \u{201c}{}\u{201d} ({})\n", g.name, g.keys.join(" × "));
        if !g.note.is_empty() {
            let _ = writeln!(out, "{}\n", g.note);
        }
        for t in &g.sentences {
            let _ = writeln!(out, "{t}\n");
        }
        if let Some(f) = &g.figure {
            let _ = writeln!(out, "![{}]({f}.png)\n", g.name);
        }
        let (h, r) = grid_channel_table(g);
        md_table(&mut out, &h, &r);
        let (h, r) = table_rows(s, &g.points);
        md_table(&mut out, &h, &r);
    }
    if let Some(mc) = &s.monte_carlo {
        let _ = writeln!(
            out,
            "## Monte Carlo \u{201c}{}\u{201d} ({} draws, seed {})\n",
            mc.name, mc.draws, mc.seed
        );
        if !mc.note.is_empty() {
            let _ = writeln!(out, "{}\n", mc.note);
        }
        for t in &mc.sentences {
            let _ = writeln!(out, "{t}\n");
        }
        if let Some(f) = &mc.figure {
            let _ = writeln!(out, "![sensitivities]({f}.png)\n");
        }
        if mc.analysis.note.is_none() {
            let _ = writeln!(
                out,
                "Score change when the parameter is one standard deviation below / above its mean (quadratic fit in each parameter; the channels' columns are their mean ratios):\n"
            );
            let (h, r) = mc_table(s, mc);
            md_table(&mut out, &h, &r);
        }
        let _ = writeln!(out, "Best draws:\n");
        let (h, r) = table_rows(s, &mc.best);
        md_table(&mut out, &h, &r);
    }
    let _ = writeln!(out, "## Best variants overall\n");
    let (h, r) = table_rows(s, &s.top);
    md_table(&mut out, &h, &r);
    for f in &s.figures {
        if !s.grids.iter().any(|g| g.figure.as_deref() == Some(f.stem.as_str()))
            && s.monte_carlo.as_ref().and_then(|m| m.figure.as_deref()) != Some(f.stem.as_str())
        {
            let _ = writeln!(out, "![{}]({}.png)\n\n{}\n", f.stem, f.stem, f.caption);
        }
    }
    let _ = writeln!(out, "## Score\n\n{SCORE_DEFINITION}\n");
    if !s.skipped.is_empty() || !s.failures.is_empty() {
        let _ = writeln!(out, "## Problems\n");
        for p in s.skipped.iter().chain(&s.failures) {
            let _ = writeln!(out, "- {p}");
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "Files: `results.csv` (every variant × run × channel), `variants.csv` (every variant's scores), `summary.json`, `summary.html`."
    );
    out
}

/// The variant shown against the nominal: the best that changes some
/// model (the runner-up when the nominal is best), and the folder and
/// acceleration channel it improves most.
fn best_figure_choice(
    set: &VariantSet,
    data: &SweepData,
    res: &SweepResults,
    scores: &Scores,
) -> Option<(usize, usize, usize)> {
    if !res.options.accel {
        return None;
    }
    let v =
        scores.ranking.iter().copied().find(|&i| {
            i != set.nominal && !scores.variants[i].same_as_nominal && scores.variants[i].score.is_finite()
        })?;
    let nom = &res.variants[set.nominal];
    let var = &res.variants[v];
    let improves = scores.variants[v].score < 1.0;
    let mut best: Option<(f64, usize, usize)> = None;
    for (fi, f) in data.folders.iter().enumerate() {
        let runs: Vec<usize> = f.groups.iter().flat_map(|g| g.runs.iter().copied()).collect();
        let Some(&r0) = runs.first() else { continue };
        for k in 0..data.runs[r0].accel.n_channels() {
            let mut s = 0.0;
            let mut n = 0;
            for &r in &runs {
                let (o, nc) = res.layout.accel[r];
                if k < nc {
                    let (e, e0) = (var.accel[o + k].rms_difference, nom.accel[o + k].rms_difference);
                    if e.is_finite() && e0.is_finite() && e0 > 0.0 {
                        s += e / e0;
                        n += 1;
                    }
                }
            }
            if n == 0 {
                continue;
            }
            let m = s / n as f64;
            // A variant better than the nominal: the channel it improves
            // most; otherwise the channel it changes most.
            let key = if improves { m } else { -(m.ln().abs()) };
            if m != 1.0 && best.is_none_or(|b| key < b.0) {
                best = Some((key, fi, k));
            }
        }
    }
    best.map(|(_, f, k)| (v, f, k))
}

fn best_figure(
    set: &VariantSet,
    data: &SweepData,
    params: &VariantParams,
    res: &SweepResults,
    scores: &Scores,
) -> anyhow::Result<Option<(plot::Figure, String)>> {
    let Some((v, fi, k)) = best_figure_choice(set, data, res, scores) else {
        return Ok(None);
    };
    let f = &data.folders[fi];
    let pv = params.params[v][f.params]
        .as_ref()
        .unwrap_or(&data.params[f.params].nominal);
    let mut runs = Vec::new();
    let mut id = String::new();
    let mut unit = String::new();
    for g in &f.groups {
        let model = build_model(pv, &g.locks)?;
        for &r in &g.runs {
            let run = &data.runs[r];
            let a = run.accel.channels(&g.nominal_model)?;
            let b = run.accel.channels(&model)?;
            id = a[k].id.clone();
            unit = a[k].unit.clone();
            runs.push(plot::sweep::Compared {
                t: run.accel.t.clone(),
                observed_nominal: a[k].observed.clone(),
                calculated_nominal: a[k].calculated.clone(),
                observed_best: b[k].observed.clone(),
                calculated_best: b[k].calculated.clone(),
            });
        }
    }
    let sv = scores.variants[v].score;
    let best_is_better = sv < 1.0;
    let name = &set.variants[v].name;
    let title = format!("{}: {}, nominal against {}", f.title, plot_label(&id), name);
    let fig = plot::sweep::best_vs_nominal(
        "best-vs-nominal",
        &title,
        [
            &format!("nominal parameters ({})", set.variants[set.nominal].name),
            &format!("{name} (score {})", f3(sv)),
        ],
        &format!("{} ({unit})", plot_label(&id)),
        if best_is_better {
            "best variant"
        } else {
            "closest variant"
        },
        &runs,
    );
    let caption = format!(
        "{} of {}, all runs overlaid: experiment (solid blue) against the calculated values with the nominal parameters (dashed red, top) and with {} (solid green, bottom), the {} variant (score {}){}. {} ({}).",
        channel_label(&id),
        f.title,
        quoted(set, v),
        if best_is_better { "best" } else { "closest" },
        f3(sv),
        if best_is_better {
            ""
        } else {
            "; the nominal fits best, so the closest variant is shown"
        },
        if best_is_better {
            "This is the channel it improves most"
        } else {
            "This is the channel it changes most"
        },
        {
            let mut m = 0.0;
            let mut n = 0;
            for g in &f.groups {
                for &r in &g.runs {
                    let (o, _) = res.layout.accel[r];
                    let e0 = res.variants[set.nominal].accel[o + k].rms_difference;
                    let e = res.variants[v].accel[o + k].rms_difference;
                    if e.is_finite() && e0 > 0.0 {
                        m += e / e0;
                        n += 1;
                    }
                }
            }
            format!(
                "mean RMS residual ratio {} over the folder's runs",
                f3(m / n.max(1) as f64)
            )
        }
    );
    Ok(Some((fig, caption)))
}

/// Draw the figures into `dir`; records them in the summary.
#[allow(clippy::too_many_arguments)]
pub fn figures(
    dir: &Path,
    summary: &mut Summary,
    set: &VariantSet,
    data: &SweepData,
    params: &VariantParams,
    res: &SweepResults,
    scores: &Scores,
    formats: &[Format],
) -> anyhow::Result<()> {
    for (gi, gs) in summary.grids.iter_mut().enumerate() {
        let g = &set.grids[gi];
        let stem = format!("grid-{}-{}", gi + 1, slug(&g.name));
        let ga = &gs.analysis;
        let label = |level: &str, id: &str| {
            if level == "position" {
                format!("{} (position)", plot_label(id))
            } else {
                plot_label(id)
            }
        };
        if g.keys.len() == 1 {
            let mut idx = g.variants.clone();
            idx.sort_by(|&a, &b| set.variants[a].coords[0].total_cmp(&set.variants[b].coords[0]));
            let x = |i: usize| set.variants[i].coords[0];
            let mut channels = Vec::new();
            for (level, ids) in [
                ("accel", &scores.channels.accel),
                ("position", &scores.channels.position),
            ] {
                for (c, id) in ids.iter().enumerate() {
                    let in_score = level == "accel" || scores.channels.position_scored[c];
                    channels.push((
                        if in_score {
                            label(level, id)
                        } else {
                            format!("{} (not scored)", plot_label(id))
                        },
                        idx.iter()
                            .map(|&i| {
                                let v = &scores.variants[i];
                                (
                                    x(i),
                                    if level == "accel" {
                                        v.accel_channels[c]
                                    } else {
                                        v.position_channels[c]
                                    },
                                )
                            })
                            .collect(),
                        in_score,
                    ));
                }
            }
            let curve = plot::sweep::GridCurve {
                title: format!("Grid \u{201c}{}\u{201d}: score against {}", g.name, g.keys[0]),
                x_label: g.keys[0].clone(),
                nominal: g.nominal[0],
                optimum: ga.optimum.as_ref().filter(|o| !o.at_edge).map(|o| (o.at[0], o.score)),
                total: idx.iter().map(|&i| (x(i), scores.variants[i].score)).collect(),
                channels,
            };
            plot::sweep::write_grid_curve(&curve, dir, &stem, formats)?;
        } else {
            let map = plot::sweep::GridMap {
                title: format!(
                    "Grid \u{201c}{}\u{201d}: score over {} × {}",
                    g.name, g.keys[0], g.keys[1]
                ),
                x_label: g.keys[0].clone(),
                y_label: g.keys[1].clone(),
                x: g.values[0].clone(),
                y: g.values[1].clone(),
                z: g.variants.iter().map(|&i| scores.variants[i].score).collect(),
                nominal: (g.nominal[0], g.nominal[1]),
                optimum: ga.optimum.as_ref().map(|o| (o.at[0], o.at[1])),
            };
            plot::sweep::write_grid_map(&map, dir, &stem, formats)?;
        }
        gs.figure = Some(stem.clone());
        summary.figures.push(FigureRef {
            stem,
            caption: format!(
                "Grid \u{201c}{}\u{201d}: the score (mean over runs of each run's residual relative to the nominal's) against {}{}.",
                g.name,
                g.keys.join(" and "),
                if g.keys.len() == 1 {
                    "; black: total, colours: each channel's mean ratio; dashed grey: nominal value; red: interpolated optimum"
                } else {
                    "; white cross: nominal; red dot: optimum"
                }
            ),
        });
    }
    if let Some(ms) = summary.monte_carlo.as_mut()
        && ms.analysis.note.is_none()
    {
        let a = &ms.analysis;
        let mut channels = Vec::new();
        for (c, id) in scores.channels.accel.iter().enumerate() {
            channels.push((
                plot_label(id),
                a.params.iter().map(|p| (p.accel[c].minus, p.accel[c].plus)).collect(),
            ));
        }
        for (c, id) in scores.channels.position.iter().enumerate() {
            channels.push((
                format!("{} (position)", plot_label(id)),
                a.params
                    .iter()
                    .map(|p| (p.position[c].minus, p.position[c].plus))
                    .collect(),
            ));
        }
        let t = plot::sweep::Tornado {
            title: format!(
                "Monte Carlo \u{201c}{}\u{201d}: sensitivity of the fit ({} draws)",
                ms.name, a.used
            ),
            params: a.params.iter().map(|p| p.key.clone()).collect(),
            total: a.params.iter().map(|p| (p.total.minus, p.total.plus)).collect(),
            channels,
        };
        plot::sweep::write_tornado(&t, dir, "tornado", formats)?;
        ms.figure = Some("tornado".into());
        summary.figures.push(FigureRef {
                stem: "tornado".into(),
                caption: "Monte Carlo sensitivities: the change of the score (top) and of each channel's mean ratio when a parameter is one standard deviation below (blue, upper bar) or above (orange, lower bar) its mean, from a quadratic fit in each parameter; largest effect on top.".into(),
            });
    }
    if let Some((fig, caption)) = best_figure(set, data, params, res, scores)? {
        plot::render(&fig, dir, formats)?;
        summary.figures.push(FigureRef {
            stem: fig.stem.clone(),
            caption,
        });
    }
    Ok(())
}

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
            crate::report::render(&crate::report::sweep::page(&summary, formats.contains(&Format::Png))).as_bytes(),
        )?;
        w("summary.json", serde_json::to_string_pretty(&summary)?.as_bytes())?;
        Ok(())
    })
    .with_context(|| format!("cannot write the sweep's outputs to {}", out.display()))?;
    Ok(summary)
}
