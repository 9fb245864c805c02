//! The thrust check's figures ([`crate::thrusters::measure`]): per measured
//! run, the system CM acceleration the position system observed (solid
//! blue) against the commanded force over the total mass through the same
//! fits, at the fitted delay (dashed red), Table x and y. The windows left
//! out of the comparison as outliers are gaps in the observed line.

use super::{Figure, Panel, Series, Style};
use crate::thrusters::measure::{FolderThrust, RunThrust, run_stem};

/// The x axis of the thrust figures: SPOT's runs are aligned on the arm's
/// power-on, not on line 101.
pub const X_LABEL: &str = "time from the alignment line (s; SPOT: the arm's power-on)";

/// The figure of one run, if it was measured.
pub fn run_figure(r: &RunThrust) -> Option<Figure> {
    let s = r.series.as_ref()?;
    let a = r.ratio()?;
    let (lo, hi) = (s.t.first().copied()?, s.t.last().copied()?);
    let panel = |ax: usize, name: &str| Panel {
        title: format!("system CM acceleration, Table {name}"),
        y_label: "m/s²".into(),
        series: vec![
            Series {
                points: (0..s.t.len())
                    .map(|i| (s.t[i], if s.used[i] { s.observed[ax][i] } else { f64::NAN }))
                    .collect(),
                style: Style::Observed,
                run: None,
            },
            Series {
                points: s.t.iter().copied().zip(s.commanded[ax].iter().copied()).collect(),
                style: Style::Calculated,
                run: None,
            },
        ],
        y_range: None,
    };
    Some(Figure {
        x_ticks: Vec::new(),
        stem: run_stem(&r.name),
        title: format!("{}: delivered/commanded {:.3} ± {:.3}", r.name, a.ratio, a.ratio_sigma),
        panels: vec![panel(0, "x"), panel(1, "y")],
        legend: vec![
            (Style::Observed, "observed (outliers left out)".into()),
            (Style::Calculated, format!("commanded F/M, {:.3} s later", a.delay_s)),
        ],
        x_range: if hi > lo { (lo, hi) } else { (lo - 1.0, lo + 1.0) },
        x_label: Some(X_LABEL.into()),
        runs: Vec::new(),
    })
}

/// The figures of a folder's thrust check: one per measured run.
pub fn figures(ft: &FolderThrust) -> Vec<Figure> {
    ft.runs.iter().filter_map(run_figure).collect()
}
