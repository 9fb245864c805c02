//! The HTML page of a parameter sweep (`summary.html` of `spacearm sweep`):
//! the verdict, the ranked named variants, each grid with its figure and
//! optimum, the Monte Carlo sensitivities with the tornado chart, the best
//! variants overall and the best variant against the nominal.

use super::{FigureRef, SCORE_DEFINITION, Summary, grid_channel_table, lead, mc_table, ranked_table};
use crate::report::{Block, Page, Section};

fn figure(f: &FigureRef, png: bool) -> Block {
    let (src, links) = if png {
        (
            format!("{}.png", f.stem),
            vec![("SVG".to_string(), format!("{}.svg", f.stem))],
        )
    } else {
        (format!("{}.svg", f.stem), Vec::new())
    };
    Block::Figure {
        src,
        caption: f.caption.clone(),
        links,
    }
}

fn find<'a>(s: &'a Summary, stem: &Option<String>) -> Option<&'a FigureRef> {
    let stem = stem.as_ref()?;
    s.figures.iter().find(|f| &f.stem == stem)
}

/// The page. `png`: the figures were written as PNG (else SVG is shown).
pub fn page(s: &Summary, png: bool) -> Page {
    let mut sections = Vec::new();
    let mut blocks = vec![Block::List(s.verdict.clone())];
    blocks.push(Block::Paragraph(lead(s)));
    blocks.push(Block::Links(vec![
        ("summary (Markdown)".into(), "summary.md".into()),
        ("summary (JSON)".into(), "summary.json".into()),
        ("every variant (CSV)".into(), "variants.csv".into()),
        ("every variant × run × channel (CSV)".into(), "results.csv".into()),
    ]));
    sections.push(Section {
        id: "verdict".into(),
        heading: "Verdict".into(),
        blocks,
    });
    if s.named.len() > 1 {
        let (header, rows) = ranked_table(s, &s.named);
        let mut blocks = vec![
            Block::Table { header, rows },
            Block::Paragraph("Ratios: the variant's RMS error over the nominal's, averaged over runs (below 1: better); in brackets the mean correlation of observed and calculated. Better runs: runs on which the variant scores below the nominal.".into()),
        ];
        blocks.push(Block::Table {
            header: vec!["variant".into(), "overrides".into(), "note".into()],
            rows: s
                .named
                .iter()
                .map(|r| vec![r.name.clone(), r.overrides.clone(), r.note.clone()])
                .collect(),
        });
        sections.push(Section {
            id: "named".into(),
            heading: "Named variants".into(),
            blocks,
        });
    }
    for (k, g) in s.grids.iter().enumerate() {
        let mut blocks: Vec<Block> = Vec::new();
        if !g.note.is_empty() {
            blocks.push(Block::Paragraph(g.note.clone()));
        }
        blocks.extend(g.sentences.iter().cloned().map(Block::Paragraph));
        if let Some(f) = find(s, &g.figure) {
            blocks.push(figure(f, png));
        }
        let (header, rows) = grid_channel_table(g);
        blocks.push(Block::Table { header, rows });
        let (header, rows) = ranked_table(s, &g.points);
        blocks.push(Block::Table { header, rows });
        sections.push(Section {
            id: format!("grid-{}", k + 1),
            heading: format!("Grid \u{201c}{}\u{201d}", g.name),
            blocks,
        });
    }
    if let Some(mc) = &s.monte_carlo {
        let mut blocks: Vec<Block> = Vec::new();
        if !mc.note.is_empty() {
            blocks.push(Block::Paragraph(mc.note.clone()));
        }
        blocks.extend(mc.sentences.iter().cloned().map(Block::Paragraph));
        if let Some(f) = find(s, &mc.figure) {
            blocks.push(figure(f, png));
        }
        if mc.analysis.note.is_none() {
            blocks.push(Block::Paragraph("Score change when the parameter is one standard deviation below / above its mean (quadratic fit in each parameter, no interactions); the channels' columns are their mean ratios:".into()));
            let (header, rows) = mc_table(s, mc);
            blocks.push(Block::Table { header, rows });
        }
        let (header, rows) = ranked_table(s, &mc.best);
        blocks.push(Block::Paragraph("Best draws:".into()));
        blocks.push(Block::Table { header, rows });
        sections.push(Section {
            id: "monte-carlo".into(),
            heading: format!(
                "Monte Carlo \u{201c}{}\u{201d} ({} draws, seed {})",
                mc.name, mc.draws, mc.seed
            ),
            blocks,
        });
    }
    let (header, rows) = ranked_table(s, &s.top);
    let mut blocks = vec![Block::Table { header, rows }];
    for f in &s.figures {
        let own = s.grids.iter().any(|g| g.figure.as_deref() == Some(f.stem.as_str()))
            || s.monte_carlo.as_ref().and_then(|m| m.figure.as_deref()) == Some(f.stem.as_str());
        if !own {
            blocks.push(figure(f, png));
        }
    }
    sections.push(Section {
        id: "best".into(),
        heading: "Best variants overall".into(),
        blocks,
    });
    let mut blocks = vec![Block::Paragraph(SCORE_DEFINITION.into())];
    if !s.skipped.is_empty() || !s.failures.is_empty() {
        blocks.push(Block::Paragraph("Problems:".into()));
        blocks.push(Block::List(s.skipped.iter().chain(&s.failures).cloned().collect()));
    }
    sections.push(Section {
        id: "score".into(),
        heading: "Score".into(),
        blocks,
    });
    Page {
        title: format!("Parameter sweep: {}", s.variants_file),
        lead: if s.description.is_empty() {
            "Which variant of the vehicle parameters the recordings support, and how sensitive each channel's fit is to each parameter.".into()
        } else {
            s.description.clone()
        },
        sections,
    }
}
