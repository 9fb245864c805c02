//! The tables of the summary (shared by Markdown and HTML) and the
//! Markdown summary.

use super::super::score;
use super::format::pct;
use super::summary::{GridSummary, McSummary, Row, SCORE_DEFINITION, Summary};
use super::{channel_label, f3, fmt_sig};
use std::fmt::Write as _;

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
