//! The momentum audit run by run: each run's recorded over predicted
//! rotation with its σ, with the nominal model and with the effects found,
//! and each run's quiet-line misfit before and after. One point per run,
//! never a line joining separate runs; the runs are named on the x axis.

use super::chapter4::Numbered;
use super::{Figure, Panel, Series, Style};

/// Runs whose ratio lies further than this from 1 are left off the
/// figure's scale (and named in its caption).
pub const MAX_OFF: f64 = 1.0;

/// One run of the figure.
#[derive(Debug, Clone)]
pub struct AuditPoint {
    /// Run (its label on the axis).
    pub run: String,
    /// Recorded over predicted rotation, nominal model, and its σ.
    pub ratio: (f64, f64),
    /// With the effects, and its σ (NaN when there are none).
    pub ratio_after: (f64, f64),
    /// Quiet-line RMS attitude misfit over the camera's noise, nominal.
    pub misfit_before: f64,
    /// With the effects.
    pub misfit_after: f64,
}

/// A short label for a run: the last two components of its path.
fn short(run: &str) -> String {
    let parts: Vec<&str> = run.rsplit('/').take(2).collect();
    let mut v: Vec<&str> = parts.into_iter().rev().collect();
    if let Some(first) = v.first_mut() {
        // ExperimentData_RED_2023_3_25_11_0 → 3_25_11_0
        if let Some(i) = first.find("RED_") {
            let rest = &first[i + 4..];
            *first = rest.split_once('_').map_or(rest, |(_, b)| b);
        }
    }
    v.join("/")
}

fn bars(v: &[(f64, (f64, f64))]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for &(x, (m, s)) in v {
        if m.is_finite() && s.is_finite() {
            out.push((x, m - s));
            out.push((x, m + s));
            out.push((f64::NAN, f64::NAN));
        }
    }
    out
}

/// The figure; `None` when no run was audited (an empty plot is not a result).
pub fn figure(stem: &str, title: &str, points: &[AuditPoint], effects: &str) -> Option<Numbered> {
    let on_scale = |p: &AuditPoint| p.ratio.0.is_finite() && (p.ratio.0 - 1.0).abs() <= MAX_OFF;
    let off: Vec<String> = points
        .iter()
        .filter(|p| p.ratio.0.is_finite() && !on_scale(p))
        .map(|p| format!("{} (ratio {:.1})", p.run, p.ratio.0))
        .collect();
    let pts: Vec<&AuditPoint> = points.iter().filter(|p| on_scale(p)).collect();
    if pts.is_empty() {
        return None;
    }
    let n = pts.len() as f64;
    let has_after = pts.iter().any(|p| p.ratio_after.0.is_finite());
    // Before and after side by side at each run, a little apart.
    let dx = if has_after { 0.12 } else { 0.0 };
    let at = |shift: f64, f: &dyn Fn(&AuditPoint) -> (f64, f64)| -> Vec<(f64, (f64, f64))> {
        pts.iter()
            .enumerate()
            .map(|(i, p)| ((i + 1) as f64 + shift, f(p)))
            .collect()
    };
    let before = at(-dx, &|p| p.ratio);
    let after = at(dx, &|p| p.ratio_after);
    let mut ratio_series = vec![
        Series {
            points: vec![(0.5, 1.0), (n + 0.5, 1.0)],
            style: Style::Filled,
            run: None,
        },
        Series {
            points: bars(&before),
            style: Style::ErrorBar,
            run: None,
        },
        Series {
            points: before.iter().map(|(x, (m, _))| (*x, *m)).collect(),
            style: Style::ObservedPoints,
            run: None,
        },
    ];
    let mut legend = vec![(Style::ObservedPoints, "nominal model".to_string())];
    if has_after {
        ratio_series.push(Series {
            points: bars(&after),
            style: Style::ErrorBar,
            run: None,
        });
        ratio_series.push(Series {
            points: after.iter().map(|(x, (m, _))| (*x, *m)).collect(),
            style: Style::AugmentedPoints,
            run: None,
        });
        legend.push((Style::AugmentedPoints, format!("with {effects}")));
    }
    legend.push((Style::ErrorBar, "±1σ".to_string()));
    let ratio = Panel {
        title: "recorded / predicted base rotation over the arm's motion (1: conservation holds)".into(),
        y_label: "ratio".into(),
        series: ratio_series,
        y_range: None,
    };
    let mut misfit_series = vec![Series {
        points: at(-dx, &|p| (p.misfit_before, 0.0))
            .iter()
            .map(|(x, (m, _))| (*x, *m))
            .collect(),
        style: Style::ObservedPoints,
        run: None,
    }];
    if has_after {
        misfit_series.push(Series {
            points: at(dx, &|p| (p.misfit_after, 0.0))
                .iter()
                .map(|(x, (m, _))| (*x, *m))
                .collect(),
            style: Style::AugmentedPoints,
            run: None,
        });
    }
    let misfit = Panel {
        title: "quiet-line attitude misfit with the ratio held at 1, in camera noise".into(),
        y_label: "RMS / noise".into(),
        series: misfit_series,
        y_range: None,
    };
    let names: Vec<String> = pts.iter().map(|p| short(&p.run)).collect();
    let list = pts
        .iter()
        .zip(&names)
        .map(|(p, s)| {
            if *s == p.run {
                s.clone()
            } else {
                format!("{s} = {}", p.run)
            }
        })
        .collect::<Vec<_>>()
        .join("; ");
    Some(Numbered {
        figure: Figure {
            stem: stem.into(),
            title: title.into(),
            panels: vec![ratio, misfit],
            legend,
            x_range: (0.5, n + 0.5),
            x_label: Some("run".into()),
            runs: Vec::new(),
            x_ticks: names,
        },
        thesis: String::new(),
        caption: format!(
            "The momentum audit run by run, one point per run with its ±1σ bar: the base rotation the camera recorded over the arm's motion (the quiet lines before it to those after it) over the rotation conservation of angular momentum predicts along the recorded joint path, with the nominal model{}; below, each run's quiet-line misfit. Runs: {list}.{}",
            if has_after {
                format!(" and with {effects}")
            } else {
                String::new()
            },
            if off.is_empty() {
                String::new()
            } else {
                format!(" Off the scale, not drawn: {}.", off.join(", "))
            }
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_named_on_the_axis_and_never_joined() {
        let p = |run: &str, r: f64| AuditPoint {
            run: run.into(),
            ratio: (r, 0.02),
            ratio_after: (r + 0.05, 0.02),
            misfit_before: 3.0,
            misfit_after: 2.0,
        };
        let f = figure(
            "a",
            "t",
            &[
                p("ExperimentData_RED_2023_3_25_11_0/ExpLog", 0.9),
                p("x/ExpLog1", 0.95),
                p("y", 30.0),
            ],
            "e",
        )
        .unwrap();
        assert_eq!(f.figure.x_ticks, vec!["3_25_11_0/ExpLog", "x/ExpLog1"]);
        // Every per-run series is points or bars, never a line through runs.
        for panel in &f.figure.panels {
            for s in &panel.series {
                assert!(s.style.is_points() || s.style == Style::ErrorBar || s.points.len() == 2);
            }
        }
        assert!(f.caption.contains("Off the scale, not drawn: y"));
        assert!(figure("a", "t", &[], "e").is_none());
    }
}
