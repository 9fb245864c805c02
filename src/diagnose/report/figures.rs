//! Before-and-after figures of a diagnosis in the thesis's style: the
//! recording (solid blue), the nominal model (dashed red) and the model
//! with the effects found (solid green), all held-out runs overlaid.

use crate::diagnose::Diagnosis;
use crate::diagnose::augment::BeforeAfter;
use crate::plot::chapter4::Numbered;
use crate::plot::{Figure, Panel, Series, Style};

fn legend() -> Vec<(Style, String)> {
    vec![
        (Style::Observed, "observed".into()),
        (Style::Calculated, "nominal model".into()),
        (Style::Augmented, "with the effects".into()),
    ]
}

/// A channel counts as improved when its held-out RMS residual falls to
/// this fraction of the nominal's or below.
const IMPROVED: f64 = 0.8;

/// The improved channels of `v`, most improved first.
fn improved(v: &[crate::diagnose::augment::BeforeAfter]) -> Vec<crate::diagnose::augment::BeforeAfter> {
    let mut out: Vec<_> = v
        .iter()
        .filter(|b| b.before > 0.0 && b.after.is_finite() && b.after <= IMPROVED * b.before)
        .cloned()
        .collect();
    out.sort_by(|a, b| (a.after / a.before).total_cmp(&(b.after / b.before)));
    out
}

fn position_name(channel: &str) -> String {
    match channel {
        "base_x" => "base x-position (Table frame)".to_string(),
        "base_y" => "base y-position (Table frame)".to_string(),
        "theta" => "base attitude θ".to_string(),
        q => format!("joint {} position", q.trim_start_matches('q')),
    }
}

/// The figures, one per chapter-4 channel and per integrated position that
/// the effects improve (held-out RMS at most 80 % of the nominal's): the
/// recording against the nominal and the augmented model, and below it the
/// residual of each, all held-out runs overlaid. None when nothing was found.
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
    let names: Vec<String> = d.comparisons.iter().map(|c| c.nominal.name.clone()).collect();
    for b in improved(&d.accelerations) {
        out.push(acceleration_figure(d, &b, x, &names));
    }
    for b in improved(&d.positions).into_iter().take(3) {
        out.push(position_figure(d, &b, x, &names));
    }
    out.extend(between_runs(d));
    out
}

/// Observed minus calculated at each time.
fn diff(t: &[f64], a: &[f64], b: &[f64]) -> Vec<(f64, f64)> {
    t.iter().zip(a.iter().zip(b)).map(|(t, (a, b))| (*t, a - b)).collect()
}

/// The before-and-after figure of one improved chapter-4 channel.
fn acceleration_figure(d: &Diagnosis, b: &BeforeAfter, x: (f64, f64), names: &[String]) -> Numbered {
    let (mut over, mut resid) = (Vec::new(), Vec::new());
    for (k, c) in d.comparisons.iter().enumerate() {
        let (Some(n), Some(a)) = (
            c.nominal.channels.iter().find(|k| k.id == b.channel),
            c.augmented.channels.iter().find(|k| k.id == b.channel),
        ) else {
            continue;
        };
        let (tn, ta) = (&c.nominal.t, &c.augmented.t);
        over.push(Series {
            points: tn.iter().copied().zip(n.observed.iter().copied()).collect(),
            style: Style::Observed,
            run: Some(k),
        });
        over.push(Series {
            points: tn.iter().copied().zip(n.calculated.iter().copied()).collect(),
            style: Style::Calculated,
            run: Some(k),
        });
        over.push(Series {
            points: ta.iter().copied().zip(a.calculated.iter().copied()).collect(),
            style: Style::Augmented,
            run: Some(k),
        });
        resid.push(Series {
            points: diff(tn, &n.observed, &n.calculated),
            style: Style::Calculated,
            run: Some(k),
        });
        resid.push(Series {
            points: diff(ta, &a.observed, &a.calculated),
            style: Style::Augmented,
            run: Some(k),
        });
    }
    let label = d.comparisons[0]
        .nominal
        .channels
        .iter()
        .find(|k| k.id == b.channel)
        .map(|k| k.label.clone())
        .unwrap_or_default();
    Numbered {
        figure: Figure {
            x_ticks: Vec::new(),
            x_label: None,
            stem: format!("before_after_{}", b.channel),
            title: format!("{label}: before and after"),
            panels: vec![
                Panel {
                    title: label.clone(),
                    y_label: b.unit.clone(),
                    series: over,
                    y_range: None,
                },
                Panel {
                    title: "residual: observed − calculated".into(),
                    y_label: b.unit.clone(),
                    series: resid,
                    y_range: None,
                },
            ],
            legend: legend(),
            x_range: x,
            runs: names.to_vec(),
        },
        thesis: String::new(),
        caption: format!(
            "{label} on held-out runs, and the residual below: RMS {:.4} → {:.4} {} with the effects found.",
            b.before, b.after, b.unit
        ),
    }
}

/// The before-and-after figure of one improved integrated position.
fn position_figure(d: &Diagnosis, b: &BeforeAfter, x: (f64, f64), names: &[String]) -> Numbered {
    let (mut over, mut resid) = (Vec::new(), Vec::new());
    for (run, c) in d.comparisons.iter().enumerate() {
        let Some(p) = &c.positions else { continue };
        let Some(k) = p.names.iter().position(|n| *n == b.channel) else {
            continue;
        };
        over.push(Series {
            points: p.t.iter().copied().zip(p.recorded[k].iter().copied()).collect(),
            style: Style::Observed,
            run: Some(run),
        });
        over.push(Series {
            points: p.t.iter().copied().zip(p.nominal[k].iter().copied()).collect(),
            style: Style::Calculated,
            run: Some(run),
        });
        over.push(Series {
            points: p.t.iter().copied().zip(p.augmented[k].iter().copied()).collect(),
            style: Style::Augmented,
            run: Some(run),
        });
        resid.push(Series {
            points: diff(&p.t, &p.recorded[k], &p.nominal[k]),
            style: Style::Calculated,
            run: Some(run),
        });
        resid.push(Series {
            points: diff(&p.t, &p.recorded[k], &p.augmented[k]),
            style: Style::Augmented,
            run: Some(run),
        });
    }
    let name = position_name(&b.channel);
    Numbered {
        figure: Figure {
            x_ticks: Vec::new(),
            x_label: None,
            stem: format!("before_after_position_{}", b.channel),
            title: format!("{name}, integrated with the recorded torques: before and after"),
            panels: vec![
                Panel {
                    title: name.clone(),
                    y_label: b.unit.clone(),
                    series: over,
                    y_range: None,
                },
                Panel {
                    title: "error: recorded − integrated".into(),
                    y_label: b.unit.clone(),
                    series: resid,
                    y_range: None,
                },
            ],
            legend: vec![
                (Style::Observed, "recorded".into()),
                (Style::Calculated, "nominal model".into()),
                (Style::Augmented, "with the effects".into()),
            ],
            x_range: (0.0, x.1),
            runs: names.to_vec(),
        },
        thesis: String::new(),
        caption: format!(
            "{name} on held-out runs, integrated from the state before the maneuver with the recorded currents, and the error below: RMS {:.4} → {:.4} {} with the effects found.",
            b.before, b.after, b.unit
        ),
    }
}

/// For each named effect whose parameter differs between runs: each run's
/// estimate with its ±1σ (solid blue bars), the runs' mean (solid green)
/// and the mean ± the spread between runs (dashed red), against the run's
/// number.
pub fn between_runs(d: &Diagnosis) -> Vec<Numbered> {
    let mut out = Vec::new();
    for f in &d.identification.found {
        let Some(v) = f.between_runs.as_ref().filter(|v| v.varies) else {
            continue;
        };
        let names = crate::diagnose::parameter_names(&f.effect);
        let runs = v.per_run.len();
        let mut panels = Vec::new();
        for (j, name) in names.iter().enumerate() {
            if v.spread.get(j).is_none_or(|t| *t <= 0.0) {
                continue;
            }
            let mut bars = Vec::new();
            for r in 0..runs {
                let (b, s) = (v.per_run[r][j], v.per_run_sigma[r][j]);
                let x = (r + 1) as f64;
                bars.extend([(x, b - s), (x, b + s), (f64::NAN, f64::NAN)]);
                bars.extend([(x - 0.15, b), (x + 0.15, b), (f64::NAN, f64::NAN)]);
            }
            let line = |y: f64| vec![(0.5, y), (runs as f64 + 0.5, y)];
            let (m, t) = (v.mean[j], v.spread[j]);
            panels.push(Panel {
                title: format!("{}.{name}: each run's value", crate::diagnose::term_name(&f.effect)),
                y_label: name.clone(),
                series: vec![
                    Series {
                        points: bars,
                        style: Style::Observed,
                        run: None,
                    },
                    Series {
                        points: line(m),
                        style: Style::Augmented,
                        run: None,
                    },
                    Series {
                        points: line(m - t),
                        style: Style::Calculated,
                        run: None,
                    },
                    Series {
                        points: line(m + t),
                        style: Style::Calculated,
                        run: None,
                    },
                ],
                y_range: None,
            });
        }
        if panels.is_empty() {
            continue;
        }
        let term = crate::diagnose::term_name(&f.effect);
        out.push(Numbered {
            figure: Figure {
                x_label: Some("run".into()),
                stem: format!("between_runs_{}", term.replace(['[', ']'], "_").trim_end_matches('_')),
                title: format!("{term}: a value per run"),
                panels,
                legend: vec![
                    (Style::Observed, "each run's estimate ± 1σ".into()),
                    (Style::Augmented, "mean over runs".into()),
                    (Style::Calculated, "mean ± 1σ between runs".into()),
                ],
                x_range: (0.5, runs as f64 + 0.5),
                runs: Vec::new(),
                x_ticks: d.runs.clone(),
            },
            thesis: String::new(),
            caption: format!(
                "{term} fitted run by run (every other effect shared): one value for all {runs} runs is rejected (χ² = {:.1} > {:.1} with {} degrees of freedom); the runs are numbered in the order of the diagnosis ({}).",
                v.q,
                v.threshold,
                v.dof,
                d.runs.join(", ")
            ),
        });
    }
    out
}
