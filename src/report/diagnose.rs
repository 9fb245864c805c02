//! The diagnosis section of an HTML page (`spacearm diagnose`'s own page
//! and `spacearm reproduce`'s index).

use super::{Block, Section};
use crate::diagnose::{Diagnosis, report};
use crate::plot::chapter4::Numbered;

/// A section for diagnosis `d`, its files and figures under `rel` (relative
/// to the page).
pub fn section(d: &Diagnosis, figures: &[Numbered], rel: &str, id: &str, heading: &str) -> Section {
    let path = |f: &str| {
        if rel.is_empty() || rel == "." {
            f.to_string()
        } else {
            format!("{rel}/{f}")
        }
    };
    let mut blocks = vec![Block::List(report::findings(d))];
    if let Some(n) = report::locked_note(d) {
        blocks.push(Block::Paragraph(n));
    }
    blocks.push(Block::Paragraph(
        "Residual RMS on each run held out of the fit (the effects' parameters fitted on the other runs only), before and after:".into(),
    ));
    blocks.push(Block::Table {
        header: ["channel", "unit", "RMS before", "RMS after", "change"]
            .map(String::from)
            .to_vec(),
        rows: d
            .accelerations
            .iter()
            .chain(d.positions.iter())
            .map(|b| {
                vec![
                    b.channel.clone(),
                    b.unit.clone(),
                    format!("{:.4}", b.before),
                    format!("{:.4}", b.after),
                    format!("{:+.0} %", 100.0 * (b.after - b.before) / b.before.max(1e-300)),
                ]
            })
            .collect(),
    });
    for f in figures {
        blocks.push(Block::Figure {
            src: path(&format!("{}.png", f.figure.stem)),
            caption: f.caption.clone(),
            links: vec![("SVG".into(), path(&format!("{}.svg", f.figure.stem)))],
        });
    }
    blocks.push(Block::Links(vec![
        ("report (Markdown)".into(), path("report.md")),
        ("diagnosis (JSON)".into(), path("diagnosis.json")),
    ]));
    Section {
        id: id.into(),
        heading: heading.into(),
        blocks,
    }
}
