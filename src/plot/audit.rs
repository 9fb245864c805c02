//! The momentum audit run by run: the recorded base rotation against the
//! rotation conservation predicts, with the nominal model and with the
//! effects found.

use super::chapter4::Numbered;
use super::{Figure, Panel, Series, Style};

/// Runs whose recorded/predicted rotation is further than this from 1 are
/// left off the figure's scale (and named in its caption).
pub const MAX_OFF: f64 = 1.0;

/// One run of the figure.
#[derive(Debug, Clone)]
pub struct AuditPoint {
    /// Run.
    pub run: String,
    /// Recorded rotation (rad).
    pub recorded: f64,
    /// Predicted, nominal model (rad).
    pub predicted: f64,
    /// Predicted with the effects (rad).
    pub predicted_after: f64,
}

/// The figure; `None` when no run was audited (an empty plot is not a result).
pub fn figure(stem: &str, title: &str, points: &[AuditPoint], effects: &str) -> Option<Numbered> {
    let finite: Vec<&AuditPoint> = points
        .iter()
        .filter(|p| p.recorded.is_finite() && p.predicted.is_finite() && p.predicted != 0.0)
        .collect();
    // A run whose base turned far from any prediction (an outlier) would
    // flatten every other run: it is named in the caption instead.
    let on_scale = |p: &AuditPoint| (p.recorded / p.predicted - 1.0).abs() <= MAX_OFF;
    let off: Vec<String> = finite
        .iter()
        .filter(|p| !on_scale(p))
        .map(|p| format!("{} (ratio {:.1})", p.run, p.recorded / p.predicted))
        .collect();
    let pts: Vec<&AuditPoint> = finite.into_iter().filter(|p| on_scale(p)).collect();
    if pts.is_empty() {
        return None;
    }
    let at = |f: &dyn Fn(&AuditPoint) -> f64| -> Vec<(f64, f64)> {
        pts.iter().enumerate().map(|(i, p)| ((i + 1) as f64, f(p))).collect()
    };
    let n = pts.len() as f64;
    let rotation = Panel {
        title: "base rotation caused by the arm's motion, run by run".into(),
        y_label: "rotation (mrad)".into(),
        series: vec![
            Series {
                points: at(&|p| 1e3 * p.recorded),
                style: Style::Observed,
                run: None,
            },
            Series {
                points: at(&|p| 1e3 * p.predicted),
                style: Style::Calculated,
                run: None,
            },
            Series {
                points: at(&|p| 1e3 * p.predicted_after),
                style: Style::Augmented,
                run: None,
            },
        ],
        y_range: None,
    };
    let ratio = Panel {
        title: "recorded / predicted rotation (1: conservation holds)".into(),
        y_label: "ratio".into(),
        series: vec![
            Series {
                points: vec![(0.5, 1.0), (n + 0.5, 1.0)],
                style: Style::Filled,
                run: None,
            },
            Series {
                points: at(&|p| p.recorded / p.predicted),
                style: Style::Calculated,
                run: None,
            },
            Series {
                points: at(&|p| p.recorded / p.predicted_after),
                style: Style::Augmented,
                run: None,
            },
        ],
        y_range: None,
    };
    let list = pts
        .iter()
        .enumerate()
        .map(|(i, p)| format!("{}: {}", i + 1, p.run))
        .collect::<Vec<_>>()
        .join("; ");
    Some(Numbered {
        figure: Figure {
            stem: stem.into(),
            title: title.into(),
            panels: vec![rotation, ratio],
            legend: vec![
                (Style::Observed, "recorded".into()),
                (Style::Calculated, "predicted, nominal model".into()),
                (Style::Augmented, format!("predicted with {effects}")),
            ],
            x_range: (0.5, n + 0.5),
            x_label: Some("run".into()),
            runs: Vec::new(),
        },
        thesis: String::new(),
        caption: format!(
            "The momentum audit run by run: the base rotation the camera recorded over the arm's motion (quiet line before to quiet line after) against the rotation conservation of angular momentum predicts along the recorded joint path, with the nominal model and with {effects}. Runs: {list}.{}",
            if off.is_empty() {
                String::new()
            } else {
                format!(" Off the scale, not drawn: {}.", off.join(", "))
            }
        ),
    })
}
