//! The alternate-analysis figures (thesis figs 4.15–4.20): base position,
//! base orientation and joint positions, recorded (solid blue; dropouts
//! filled linearly in grey) against integrated (dashed red), all runs
//! overlaid, one set per torque choice.

use super::chapter4::Numbered;
use super::{Figure, Panel, Series, Style};
use crate::analysis::folder::experiment_label;
use crate::integrate::folder::{Choice, FolderIntegration, RunIntegration};
use crate::recording::ExperimentKind;

fn numbers(kind: ExperimentKind) -> Option<[&'static str; 3]> {
    match kind {
        ExperimentKind::OneDof => Some(["4.15", "4.16", "4.17"]),
        ExperimentKind::TwoDof => Some(["4.18", "4.19", "4.20"]),
        _ => None,
    }
}

/// Recorded series of run `k`, split into recorded (blue) and filled (grey) parts.
fn recorded(k: usize, r: &RunIntegration, v: &[f64], filled: &[bool]) -> Vec<Series> {
    let real: Vec<(f64, f64)> =
        r.t.iter()
            .zip(v)
            .zip(filled)
            .map(|((t, v), f)| (*t, if *f { f64::NAN } else { *v }))
            .collect();
    // Filled spans with one recorded neighbour each side, so the grey joins the blue.
    let mut gap = vec![(f64::NAN, f64::NAN); v.len()];
    for i in 0..v.len() {
        if filled[i] || (i > 0 && filled[i - 1]) || (i + 1 < v.len() && filled[i + 1]) {
            gap[i] = (r.t[i], v[i]);
        }
    }
    vec![
        Series {
            points: real,
            style: Style::Observed,
            run: Some(k),
        },
        Series {
            points: gap,
            style: Style::Filled,
            run: Some(k),
        },
    ]
}

fn integrated(
    k: usize,
    r: &RunIntegration,
    choice: Choice,
    pick: impl Fn(&crate::integrate::Trajectory) -> &Vec<f64>,
) -> Option<Series> {
    let c = r.results.iter().find(|c| c.choice == choice)?;
    let tr = &c.trajectory;
    Some(Series {
        points: r.t[tr.first..].iter().copied().zip(pick(tr).iter().copied()).collect(),
        style: Style::Calculated,
        run: Some(k),
    })
}

/// All alternate-analysis figures of a folder.
pub fn figures(f: &FolderIntegration) -> Vec<Numbered> {
    let label = experiment_label(&f.experiment);
    let nums = numbers(f.experiment.kind);
    let choices: Vec<Choice> = f
        .runs
        .first()
        .map(|r| r.results.iter().map(|c| c.choice).collect())
        .unwrap_or_default();
    let x = f.runs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, r| {
        (
            a.0.min(*r.t.first().unwrap_or(&0.0)),
            a.1.max(*r.t.last().unwrap_or(&0.0)),
        )
    });
    let free = f.runs.first().map(|r| r.free_joints.clone()).unwrap_or_default();
    let names: Vec<String> = f.runs.iter().map(|r| r.name.clone()).collect();
    let dropouts = f.runs.iter().any(|r| r.filled.iter().any(|x| *x));
    let legend = |c: Choice, vision: bool| {
        let mut l = vec![
            (Style::Observed, "experiment".to_string()),
            (Style::Calculated, format!("integrated ({})", c.name())),
        ];
        if vision && dropouts {
            l.push((Style::Filled, "vision dropout, filled".to_string()));
        }
        l
    };
    let mut out = Vec::new();
    for c in choices {
        let tag = |k: usize| -> String {
            // The thesis's figures used its PD law.
            match (nums, c) {
                (Some(n), Choice::Pd) => n[k].to_string(),
                _ => String::new(),
            }
        };
        let mm = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x * 1e3).collect() };
        let mut px = Vec::new();
        let mut py = Vec::new();
        let mut po = Vec::new();
        for (k, r) in f.runs.iter().enumerate() {
            px.extend(recorded(k, r, &mm(&r.base_filled[0]), &r.filled));
            py.extend(recorded(k, r, &mm(&r.base_filled[1]), &r.filled));
            po.extend(recorded(k, r, &r.base_filled[2], &r.filled));
            if let Some(mut s) = integrated(k, r, c, |t| &t.base[0]) {
                s.points.iter_mut().for_each(|p| p.1 *= 1e3);
                px.push(s);
            }
            if let Some(mut s) = integrated(k, r, c, |t| &t.base[1]) {
                s.points.iter_mut().for_each(|p| p.1 *= 1e3);
                py.push(s);
            }
            if let Some(s) = integrated(k, r, c, |t| &t.base[2]) {
                po.push(s);
            }
        }
        out.push(Numbered {
            figure: Figure {
                x_ticks: Vec::new(),
                x_label: None,
                stem: format!("base_position_{}", c.name()),
                title: format!("{label} inertial position of the base ({} torques)", c.name()),
                panels: vec![
                    Panel { title: "base x-position (Table frame)".into(), y_label: "mm".into(), series: px, y_range: None },
                    Panel { title: "base y-position (Table frame)".into(), y_label: "mm".into(), series: py, y_range: None },
                ],
                legend: legend(c, true),
                x_range: x,
                runs: names.clone(),
            },
            thesis: tag(0),
            caption: format!("{label} inertial position of the base (link 0 origin), ARToolkit against the integrated equations of motion with {} torques; vision dropouts filled linearly (grey, marked).", c.name()),
        });
        out.push(Numbered {
            figure: Figure {
                x_ticks: Vec::new(),
                x_label: None,
                stem: format!("base_orientation_{}", c.name()),
                title: format!("{label} orientation of the base ({} torques)", c.name()),
                panels: vec![Panel {
                    title: "base attitude θ".into(),
                    y_label: "rad".into(),
                    series: po,
                    y_range: None,
                }],
                legend: legend(c, true),
                x_range: x,
                runs: names.clone(),
            },
            thesis: tag(1),
            caption: format!(
                "{label} base orientation, ARToolkit against integrated ({} torques).",
                c.name()
            ),
        });
        let panels = free
            .iter()
            .enumerate()
            .map(|(k, j)| {
                let mut series = Vec::new();
                for (n, r) in f.runs.iter().enumerate() {
                    series.push(Series {
                        points: r.t.iter().copied().zip(r.q[k].iter().copied()).collect(),
                        style: Style::Observed,
                        run: Some(n),
                    });
                    if let Some(s) = integrated(n, r, c, |t| &t.q[k]) {
                        series.push(s);
                    }
                }
                Panel {
                    title: format!("joint {j} position"),
                    y_label: "rad".into(),
                    series,
                    y_range: None,
                }
            })
            .collect();
        out.push(Numbered {
            figure: Figure {
                x_ticks: Vec::new(),
                x_label: None,
                stem: format!("joint_position_{}", c.name()),
                title: format!("{label} joint positions ({} torques)", c.name()),
                panels,
                legend: legend(c, false),
                x_range: x,
                runs: names.clone(),
            },
            thesis: tag(2),
            caption: format!(
                "{label} joint positions, encoders against integrated ({} torques).",
                c.name()
            ),
        });
    }
    out
}
