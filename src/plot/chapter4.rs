//! The chapter-4 figures (thesis figs 4.3–4.14): joint motions, system CM
//! acceleration (with the close-up of fig 4.12(b)), base angular
//! acceleration, joint angular accelerations; all runs of a folder
//! overlaid.

use super::{Figure, Panel, Series, Style};
use crate::analysis::RunAnalysis;
use crate::analysis::folder::{FolderAnalysis, experiment_label};
use crate::recording::ExperimentKind;

/// A figure with the thesis figure number it stands for.
#[derive(Debug, Clone)]
pub struct Numbered {
    /// The figure.
    pub figure: Figure,
    /// Thesis figure number(s), e.g. "4.8", or empty for a custom experiment.
    pub thesis: String,
    /// Caption.
    pub caption: String,
}

fn numbers(kind: ExperimentKind) -> Option<[&'static str; 4]> {
    match kind {
        ExperimentKind::OneDof => Some(["4.3", "4.4", "4.5", "4.6"]),
        ExperimentKind::TwoDof => Some(["4.7", "4.8", "4.9", "4.10"]),
        ExperimentKind::Thruster => Some(["4.11", "4.12", "4.13", "4.14"]),
        ExperimentKind::Custom => None,
    }
}

fn x_range(runs: &[RunAnalysis]) -> (f64, f64) {
    let lo = runs
        .iter()
        .filter_map(|r| r.t.first())
        .fold(f64::INFINITY, |a, b| a.min(*b));
    let hi = runs
        .iter()
        .filter_map(|r| r.t.last())
        .fold(f64::NEG_INFINITY, |a, b| a.max(*b));
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (-1.0, 3.5)
    }
}

fn legend() -> Vec<(Style, String)> {
    vec![
        (Style::Observed, "observed".into()),
        (Style::Calculated, "calculated".into()),
    ]
}

fn channel_panel(runs: &[RunAnalysis], id: &str, title: &str, unit: &str, y_range: Option<(f64, f64)>) -> Panel {
    let mut series = Vec::new();
    for (k, r) in runs.iter().enumerate() {
        if let Some(c) = r.channels.iter().find(|c| c.id == id) {
            series.push(Series {
                points: r.t.iter().copied().zip(c.observed.iter().copied()).collect(),
                style: Style::Observed,
                run: Some(k),
            });
            series.push(Series {
                points: r.t.iter().copied().zip(c.calculated.iter().copied()).collect(),
                style: Style::Calculated,
                run: Some(k),
            });
        }
    }
    Panel {
        title: title.into(),
        y_label: unit.into(),
        series,
        y_range,
    }
}

/// The close-up range of fig 4.12(b): the calculated CM x acceleration
/// (0.017 m/s² for the thruster) with room for a few times its size.
fn closeup_range(runs: &[RunAnalysis]) -> (f64, f64) {
    let mut peak: f64 = 0.0;
    for r in runs {
        if let Some(c) = r.channels.iter().find(|c| c.id == "cm_x") {
            for v in &c.calculated {
                if v.is_finite() {
                    peak = peak.max(v.abs());
                }
            }
        }
    }
    let half = (4.0 * peak).max(0.05);
    (-half, half)
}

/// All chapter-4 figures of a folder.
pub fn figures(fa: &FolderAnalysis) -> Vec<Numbered> {
    let runs = &fa.runs;
    let label = experiment_label(&fa.experiment);
    let nums = numbers(fa.experiment.kind);
    let num = |k: usize| nums.map(|n| n[k].to_string()).unwrap_or_default();
    let x = x_range(runs);
    let free = runs.first().map(|r| r.free_joints.clone()).unwrap_or_default();
    let names: Vec<String> = runs.iter().map(|r| r.name.clone()).collect();
    let mut out = Vec::new();

    // Joint motions.
    let panels: Vec<Panel> = free
        .iter()
        .map(|&j| Panel {
            title: format!("joint {j} angle"),
            y_label: "rad".into(),
            series: runs
                .iter()
                .enumerate()
                .map(|(k, r)| Series {
                    points: r.t.iter().copied().zip(r.q[j - 1].iter().copied()).collect(),
                    style: Style::Observed,
                    run: Some(k),
                })
                .collect(),
            y_range: None,
        })
        .collect();
    out.push(Numbered {
        figure: Figure {
            x_ticks: Vec::new(),
            x_label: None,
            stem: "joint_motion".into(),
            title: format!("{label} joint motions"),
            panels,
            legend: vec![(Style::Observed, "encoder".into())],
            x_range: x,
            runs: names.clone(),
        },
        thesis: num(0),
        caption: format!("{label} joint motions: encoder angles of every run."),
    });

    // System CM acceleration.
    out.push(Numbered {
        figure: Figure {
            x_ticks: Vec::new(),
            x_label: None,
            stem: "cm_acceleration".into(),
            title: format!("{label} system CM acceleration"),
            panels: vec![
                channel_panel(runs, "cm_x", "x-acceleration of the system CM (link 0 frame)", "m/s²", None),
                channel_panel(runs, "cm_y", "y-acceleration of the system CM (link 0 frame)", "m/s²", None),
            ],
            legend: legend(),
            x_range: x,
            runs: names.clone(),
        },
        thesis: num(1),
        caption: format!("{label} system CM acceleration, observed (accelerometer minus ⁰ρ̈ of the IMU) against calculated (external force / M)."),
    });
    out.push(Numbered {
        figure: Figure {
            x_ticks: Vec::new(),
            x_label: None,
            stem: "cm_acceleration_closeup".into(),
            title: format!("{label} system CM x-acceleration, close-up"),
            panels: vec![channel_panel(runs, "cm_x", "x-acceleration of the system CM, close-up", "m/s²", Some(closeup_range(runs)))],
            legend: legend(),
            x_range: x,
            runs: names.clone(),
        },
        thesis: if fa.experiment.kind == ExperimentKind::Thruster { "4.12(b)".into() } else { String::new() },
        caption: if fa.experiment.thrusters.is_empty() {
            format!("{label} close-up of the system CM x-acceleration: with no thruster firing the model says zero, so what shows is sensor noise and any external force (puck drag, a table tilt).")
        } else {
            format!("{label} close-up of the system CM x-acceleration (the thruster's F/M ≈ 0.017 m/s² is the size to look for).")
        },
    });

    // Base angular acceleration.
    out.push(Numbered {
        figure: Figure {
            x_ticks: Vec::new(),
            x_label: None,
            stem: "base_angular_acceleration".into(),
            title: format!("{label} angular acceleration of the base"),
            panels: vec![channel_panel(
                runs,
                "theta_dd",
                "base angular acceleration θ̈",
                "rad/s²",
                None,
            )],
            legend: legend(),
            x_range: x,
            runs: names.clone(),
        },
        thesis: num(2),
        caption: format!(
            "{label} base angular acceleration θ̈: five-point difference of the gyro rate against the model."
        ),
    });

    // Joint angular accelerations.
    let panels: Vec<Panel> = free
        .iter()
        .map(|&j| {
            channel_panel(
                runs,
                &format!("q{j}_dd"),
                &format!("angular acceleration of joint {j}, q̈{j}"),
                "rad/s²",
                None,
            )
        })
        .collect();
    out.push(Numbered {
        figure: Figure {
            x_ticks: Vec::new(),
            x_label: None,
            stem: "joint_acceleration".into(),
            title: format!("{label} angular acceleration of the joints"),
            panels,
            legend: legend(),
            x_range: x,
            runs: names.clone(),
        },
        thesis: num(3),
        caption: format!(
            "{label} joint angular accelerations: double five-point difference of the encoder angles against the model."
        ),
    });
    out
}
