//! The chapter-4 sections of a report: each figure with its thesis number,
//! caption and the key numbers of its channels.

use super::{Block, Section};
use crate::analysis::folder::FolderAnalysis;
use crate::analysis::stats::ChannelStats;
use crate::plot::chapter4::Numbered;

use crate::stats::robust::upper_median as median;

fn cell(v: f64, p: usize) -> String {
    if v.is_finite() {
        format!("{v:.p$}")
    } else {
        "—".into()
    }
}

/// Medians over runs of the statistics of one channel.
pub fn key_numbers(stats: &[ChannelStats], channel: &str) -> Option<Vec<String>> {
    let rows: Vec<&ChannelStats> = stats.iter().filter(|s| s.channel == channel).collect();
    if rows.is_empty() {
        return None;
    }
    Some(vec![
        format!("{} [{}]", channel, rows[0].unit),
        cell(median(rows.iter().map(|s| s.rms_observed).collect()), 4),
        cell(median(rows.iter().map(|s| s.rms_calculated).collect()), 4),
        cell(median(rows.iter().map(|s| s.rms_difference).collect()), 4),
        cell(median(rows.iter().map(|s| s.rms_difference_quiet).collect()), 4),
        cell(median(rows.iter().map(|s| s.correlation).collect()), 3),
        cell(median(rows.iter().map(|s| s.slope).collect()), 3),
        cell(median(rows.iter().map(|s| s.peak_observed).collect()), 3),
        cell(median(rows.iter().map(|s| s.peak_calculated).collect()), 3),
    ])
}

/// The channels a chapter-4 figure shows.
fn channels_of(stem: &str, fa: &FolderAnalysis) -> Vec<String> {
    match stem {
        "cm_acceleration" => vec!["cm_x".into(), "cm_y".into()],
        "cm_acceleration_closeup" => vec!["cm_x".into()],
        "base_angular_acceleration" => vec!["theta_dd".into()],
        "joint_acceleration" => fa
            .runs
            .first()
            .map(|r| r.free_joints.iter().map(|j| format!("q{j}_dd")).collect())
            .unwrap_or_default(),
        _ => Vec::new(),
    }
}

/// One section per analysed folder. `rel` is the folder's path relative to the page.
pub fn section(fa: &FolderAnalysis, figures: &[Numbered], rel: &str, id: &str) -> Section {
    let mut blocks = vec![Block::Paragraph(format!(
        "{} run(s) of {} analysed{}; time is in seconds from line 101. Observed values are solid blue, calculated dashed red, each run its own shade (light for the first run, dark for the last).",
        fa.runs.len() + fa.thrust.as_ref().map_or(0, |t| t.runs.len()),
        fa.dir.display(),
        if fa.failures.is_empty() {
            String::new()
        } else {
            format!(", {} skipped", fa.failures.len())
        }
    ))];
    blocks.push(Block::Links(vec![
        ("summary (Markdown)".into(), format!("{rel}/summary.md")),
        ("summary (CSV)".into(), format!("{rel}/summary.csv")),
        ("columns".into(), format!("{rel}/COLUMNS.md")),
    ]));
    // The key numbers of every channel in one table, then the figures.
    let mut rows: Vec<Vec<String>> = Vec::new();
    for f in figures {
        for c in channels_of(&f.figure.stem, fa) {
            if let Some(r) = key_numbers(&fa.stats, &c)
                && !rows.contains(&r)
            {
                rows.push(r);
            }
        }
    }
    if !rows.is_empty() {
        blocks.push(Block::Table {
            header: [
                "channel",
                "RMS obs",
                "RMS calc",
                "RMS diff",
                "RMS diff (quiet)",
                "corr",
                "slope",
                "peak obs",
                "peak calc",
            ]
            .map(String::from)
            .to_vec(),
            rows,
        });
        blocks.push(Block::Paragraph("Medians over the runs. The quiet RMS difference (before the maneuver) is the sensor-noise level; a slope of 1 means the model has the right size.".into()));
    }
    for f in figures {
        let number = if f.thesis.is_empty() {
            String::new()
        } else {
            format!("Figure {}: ", f.thesis)
        };
        blocks.push(Block::Figure {
            src: format!("{rel}/{}.png", f.figure.stem),
            caption: format!("{number}{}", f.caption),
            links: vec![("SVG".into(), format!("{rel}/{}.svg", f.figure.stem))],
        });
    }
    if let Some(ft) = &fa.thrust {
        blocks.extend(super::thrust::blocks(ft, rel));
    }
    Section {
        id: id.into(),
        heading: fa.title(),
        blocks,
    }
}
