//! The alternate-analysis section of a report (thesis §4.6, figs 4.15–4.20).

use super::{Block, Section};
use crate::integrate::folder::FolderIntegration;
use crate::integrate::output::verdict;
use crate::plot::chapter4::Numbered;

/// One section per integrated folder. `rel` is its path relative to the page.
/// `notes` follow the verdict (the reconciliation of `spacearm reproduce`).
pub fn section(
    f: &FolderIntegration,
    figures: &[Numbered],
    rel: &str,
    id: &str,
    heading: &str,
    notes: Vec<Block>,
) -> Section {
    let mut blocks: Vec<Block> = verdict(f).into_iter().map(Block::Paragraph).collect();
    blocks.extend(notes);
    blocks.push(Block::Links(vec![
        ("summary (Markdown)".into(), format!("{rel}/summary.md")),
        ("summary (CSV)".into(), format!("{rel}/summary.csv")),
        ("summary (JSON)".into(), format!("{rel}/summary.json")),
    ]));
    let choices: Vec<String> = f
        .runs
        .first()
        .map(|r| r.results.iter().map(|c| c.choice.name().to_string()).collect())
        .unwrap_or_default();
    let mut header = vec!["run".to_string()];
    header.extend(choices.iter().map(|c| format!("{c}: joints RMS (rad)")));
    header.push("noise explains (rad)".into());
    blocks.push(Block::Paragraph(
        "Torque choices compared on every run, RMS joint-angle error against the encoders (the thesis reported that the measured torques did not reproduce the motion and that its PD law did):".into(),
    ));
    blocks.push(Block::Table {
        header,
        rows: f
            .runs
            .iter()
            .map(|r| {
                let mut row = vec![r.name.clone()];
                row.extend(r.results.iter().map(|c| format!("{:.4}", c.rms_joints)));
                row.push(
                    r.noise_envelope
                        .map(|e| format!("{e:.4}"))
                        .unwrap_or_else(|| "—".into()),
                );
                row
            })
            .collect(),
    });
    // The thesis's figures (its PD law) shown; the same with the measured
    // and the fitted torques on request.
    let block = |fig: &Numbered| {
        let number = if fig.thesis.is_empty() {
            String::new()
        } else {
            format!("Figure {}: ", fig.thesis)
        };
        Block::Figure {
            src: format!("{rel}/{}.png", fig.figure.stem),
            caption: format!("{number}{}", fig.caption),
            links: vec![("SVG".into(), format!("{rel}/{}.svg", fig.figure.stem))],
        }
    };
    let (pd, others): (Vec<&Numbered>, Vec<&Numbered>) = figures.iter().partition(|f| f.figure.stem.ends_with("_pd"));
    blocks.extend(pd.iter().map(|f| block(f)));
    if !others.is_empty() {
        let what: Vec<&str> = choices.iter().map(String::as_str).filter(|c| *c != "pd").collect();
        blocks.push(Block::Details(
            format!(
                "The same figures with the {} torques ({})",
                what.join(" and the "),
                others.len()
            ),
            others.iter().map(|f| block(f)).collect(),
        ));
    }
    Section {
        id: id.into(),
        heading: heading.into(),
        blocks,
    }
}
