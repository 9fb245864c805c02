//! Before-and-after figures of a diagnosis in the thesis's style: the
//! recording (solid blue), the nominal model (dashed red) and the model
//! with the effects found (solid green), all held-out runs overlaid.

use super::chapter4::Numbered;
use super::{Figure, Panel, Series, Style};
use crate::diagnose::Diagnosis;

fn legend() -> Vec<(Style, String)> {
    vec![
        (Style::Observed, "observed".into()),
        (Style::Calculated, "nominal model".into()),
        (Style::Augmented, "with the effects".into()),
    ]
}

/// The figures: the acceleration channel and the position channel that
/// improve most (none when nothing was found).
pub fn figures(d: &Diagnosis) -> Vec<Numbered> {
    let mut out = Vec::new();
    if d.identification.fitted().next().is_none() || d.comparisons.is_empty() {
        return out;
    }
    let x = d.comparisons.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, c| {
        (
            a.0.min(*c.nominal.t.first().unwrap_or(&0.0)),
            a.1.max(*c.nominal.t.last().unwrap_or(&0.0)),
        )
    });
    let best = |v: &[crate::diagnose::augment::BeforeAfter]| {
        v.iter()
            .filter(|b| b.before > 0.0 && b.after.is_finite())
            .min_by(|a, b| (a.after / a.before).total_cmp(&(b.after / b.before)))
            .cloned()
    };
    if let Some(b) = best(&d.accelerations) {
        let mut series = Vec::new();
        for c in &d.comparisons {
            if let (Some(n), Some(a)) = (
                c.nominal.channels.iter().find(|k| k.id == b.channel),
                c.augmented.channels.iter().find(|k| k.id == b.channel),
            ) {
                series.push(Series {
                    points: c.nominal.t.iter().copied().zip(n.observed.iter().copied()).collect(),
                    style: Style::Observed,
                });
                series.push(Series {
                    points: c.nominal.t.iter().copied().zip(n.calculated.iter().copied()).collect(),
                    style: Style::Calculated,
                });
                series.push(Series {
                    points: c
                        .augmented
                        .t
                        .iter()
                        .copied()
                        .zip(a.calculated.iter().copied())
                        .collect(),
                    style: Style::Augmented,
                });
            }
        }
        let label = d.comparisons[0]
            .nominal
            .channels
            .iter()
            .find(|k| k.id == b.channel)
            .map(|k| k.label.clone())
            .unwrap_or_default();
        out.push(Numbered {
            figure: Figure {
                stem: "before_after_acceleration".into(),
                title: format!("{label}: before and after"),
                panels: vec![Panel {
                    title: label.clone(),
                    y_label: b.unit.clone(),
                    series,
                    y_range: None,
                }],
                legend: legend(),
                x_range: x,
            },
            thesis: String::new(),
            caption: format!(
                "{label} on held-out runs: RMS residual {:.4} → {:.4} {} with the effects found.",
                b.before, b.after, b.unit
            ),
        });
    }
    if let Some(b) = best(&d.positions) {
        let mut series = Vec::new();
        for c in &d.comparisons {
            if let Some(p) = &c.positions {
                if let Some(k) = p.names.iter().position(|n| *n == b.channel) {
                    series.push(Series {
                        points: p.t.iter().copied().zip(p.recorded[k].iter().copied()).collect(),
                        style: Style::Observed,
                    });
                    series.push(Series {
                        points: p.t.iter().copied().zip(p.nominal[k].iter().copied()).collect(),
                        style: Style::Calculated,
                    });
                    series.push(Series {
                        points: p.t.iter().copied().zip(p.augmented[k].iter().copied()).collect(),
                        style: Style::Augmented,
                    });
                }
            }
        }
        let name = match b.channel.as_str() {
            "base_x" => "base x-position (Table frame)".to_string(),
            "base_y" => "base y-position (Table frame)".to_string(),
            "theta" => "base attitude θ".to_string(),
            q => format!("joint {} position", q.trim_start_matches('q')),
        };
        out.push(Numbered {
            figure: Figure {
                stem: "before_after_position".into(),
                title: format!("{name}, integrated with the recorded torques: before and after"),
                panels: vec![Panel { title: name.clone(), y_label: b.unit.clone(), series, y_range: None }],
                legend: vec![(Style::Observed, "recorded".into()), (Style::Calculated, "nominal model".into()), (Style::Augmented, "with the effects".into())],
                x_range: (0.0, x.1),
            },
            thesis: String::new(),
            caption: format!("{name} on held-out runs, integrated from the state before the maneuver with the recorded currents: RMS error {:.4} → {:.4} {} with the effects found.", b.before, b.after, b.unit),
        });
    }
    out
}
