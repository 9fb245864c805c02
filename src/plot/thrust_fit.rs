//! The thrust model's figures (issue 18): the system CM's observed
//! acceleration against the modelled one per Table axis (nominal and
//! fitted), a map of each day's fitted table slope over the area its runs
//! visited, and, for `--check-on`, the other folder's runs before and
//! after. The data come from [`crate::thrusters::fit`]; the names from
//! [`crate::thrusters::fit::figures`].

use super::chapter4::Numbered;
use super::{Figure, Panel, Series, Style};
use crate::thrusters::fit::figures::{
    CHECK, DELIVERED, SLOPE_MAP, bbox, delivered_slopes, has_delivered, has_slope_map,
};
use crate::thrusters::fit::{DaySlope, RunFigure, ThrustFit, check, check::ThrustCheck};

/// Equal-count bins of the delivered figure, per model and axis.
const BINS: usize = 12;
/// Arrows per side of a day's slope map.
const GRID: usize = 5;

/// A series' points.
type Points = Vec<(f64, f64)>;

/// Equal-count bins of (x, y) by x: each bin's mean x, mean y and the σ of
/// its mean y.
fn binned(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64, f64)> {
    v.retain(|(x, y)| x.is_finite() && y.is_finite());
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nb = BINS.min(v.len() / 5);
    (0..nb)
        .filter_map(|b| {
            let c = &v[b * v.len() / nb..(b + 1) * v.len() / nb];
            let n = c.len() as f64;
            if c.len() < 2 {
                return None;
            }
            let mx = c.iter().map(|p| p.0).sum::<f64>() / n;
            let my = c.iter().map(|p| p.1).sum::<f64>() / n;
            let var = c.iter().map(|p| (p.1 - my).powi(2)).sum::<f64>() / (n - 1.0);
            Some((mx, my, (var / n).sqrt()))
        })
        .collect()
}

fn bar_series(b: &[(f64, f64, f64)], style: Style) -> [Series; 2] {
    let mut bars = Vec::new();
    for &(x, y, s) in b {
        bars.extend([(x, y - s), (x, y + s), (f64::NAN, f64::NAN)]);
    }
    [
        Series {
            points: bars,
            style: Style::ErrorBar,
            run: None,
        },
        Series {
            points: b.iter().map(|&(x, y, _)| (x, y)).collect(),
            style,
            run: None,
        },
    ]
}

/// Observed against modelled system-CM acceleration, per Table axis, with
/// the nominal model and the fitted one: equal-count bins of the runs' 1 s
/// windows, each bin's mean with the σ of its mean. On the diagonal the
/// thrusters deliver what the model says. None without a fitted model.
pub fn delivered_figure(fit: &ThrustFit) -> Option<Numbered> {
    if !has_delivered(fit) {
        return None;
    }
    let all: Vec<&[[f64; 2]; 3]> = fit.figure_runs.iter().flat_map(|r| r.windows.iter()).collect();
    let pts = |ax: usize, which: usize| -> Vec<(f64, f64)> {
        all.iter().map(|w| (1e3 * w[which][ax], 1e3 * w[0][ax])).collect()
    };
    let mut panels = Vec::new();
    let mut words = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let slopes = delivered_slopes(fit);
    for (ax, name) in [(0, "x"), (1, "y")] {
        let (nom, fitted) = (binned(pts(ax, 1)), binned(pts(ax, 2)));
        for &(x, _, _) in nom.iter().chain(&fitted) {
            lo = lo.min(x);
            hi = hi.max(x);
        }
        words.push(format!(
            "Table {name}: observed/modelled {:.3} nominal, {:.3} fitted",
            slopes[ax][0], slopes[ax][1]
        ));
        let mut series = Vec::new();
        series.extend(bar_series(&nom, Style::CalculatedPoints));
        series.extend(bar_series(&fitted, Style::AugmentedPoints));
        panels.push(Panel {
            title: format!("system CM acceleration, Table {name}"),
            y_label: "observed (mm/s²)".into(),
            series,
            y_range: None,
        });
    }
    if !(lo.is_finite() && hi > lo) {
        return None;
    }
    let pad = 0.08 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    for p in &mut panels {
        p.series.insert(
            0,
            Series {
                points: vec![(lo, lo), (hi, hi)],
                style: Style::Filled,
                run: None,
            },
        );
    }
    Some(Numbered {
        figure: Figure {
            stem: DELIVERED.into(),
            title: format!(
                "Delivered against commanded: {} run(s), {} window(s) of 1 s",
                fit.figure_runs.len(),
                all.len()
            ),
            panels,
            legend: vec![
                (Style::CalculatedPoints, "nominal".into()),
                (Style::AugmentedPoints, format!("fitted ({:?})", fit.form)),
                (Style::ErrorBar, "±1σ of a bin's mean".into()),
                (Style::Filled, "observed = modelled".into()),
            ],
            x_range: (lo, hi),
            x_label: Some("modelled acceleration (mm/s²)".into()),
            runs: Vec::new(),
            x_ticks: Vec::new(),
        },
        thesis: String::new(),
        caption: format!(
            "The system CM's acceleration the position system observed (1 s quadratics, 1 s apart) against the one the thrust model predicts from the logged command through the lab's allocation and 5 Hz PWM, at each run's delay: the windows of every run in {BINS} equal-count bins of the modelled acceleration per model, each bin's mean with the σ of its mean. Least-squares slopes through the origin over the windows: {}. The model: {}.",
            words.join("; "),
            crate::thrusters::fit::output::model_sentence(fit)
        ),
    })
}

/// A day's in-plane gravity at (x, y) (m/s²).
fn gravity(d: &DaySlope, x: f64, y: f64) -> [f64; 2] {
    let (dx, dy) = (x - d.reference[0], y - d.reference[1]);
    let a = d.at_reference;
    [a[0] + a[2] * dx + a[3] * dy, a[1] + a[4] * dx + a[5] * dy]
}

/// An arrow from `p` to `q` with a head, as one series' points.
fn arrow(p: [f64; 2], q: [f64; 2], out: &mut Vec<(f64, f64)>) {
    let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
    out.extend([(p[0], p[1]), (q[0], q[1]), (f64::NAN, f64::NAN)]);
    for s in [1.0f64, -1.0] {
        let (c, n) = (0.42f64.cos(), (0.42 * s).sin());
        let h = [-(dx * c - dy * n) * 0.3, -(dx * n + dy * c) * 0.3];
        out.extend([(q[0], q[1]), (q[0] + h[0], q[1] + h[1]), (f64::NAN, f64::NAN)]);
    }
}

/// The table's slope: each day's fitted g(x, y) = g₀ + G (r − r_day) as
/// arrows over the area its runs visited, with the runs' CM tracks; one
/// panel per day, the arrows on one scale.
pub fn slope_figure(fit: &ThrustFit) -> Option<Numbered> {
    if !has_slope_map(fit) {
        return None;
    }
    let every: Vec<&RunFigure> = fit.figure_runs.iter().collect();
    let b = bbox(&every)?;
    let pad = |lo: f64, hi: f64| {
        let p = (0.08 * (hi - lo)).max(0.05);
        (lo - p, hi + p)
    };
    let (x_range, y_range) = (pad(b[0], b[1]), pad(b[2], b[3]));
    let grid = |d: &DaySlope| -> Vec<[f64; 2]> {
        let runs: Vec<&RunFigure> = every.iter().copied().filter(|r| r.day == d.day).collect();
        let Some(b) = bbox(&runs) else { return Vec::new() };
        let at = |lo: f64, hi: f64, i: usize| lo + (hi - lo) * (i as f64 + 0.5) / GRID as f64;
        (0..GRID * GRID)
            .map(|k| [at(b[0], b[1], k % GRID), at(b[2], b[3], k / GRID)])
            .collect()
    };
    let gmax = fit
        .days
        .iter()
        .flat_map(|d| grid(d).into_iter().map(move |p| gravity(d, p[0], p[1])))
        .map(|g| g[0].hypot(g[1]))
        .fold(0.0f64, f64::max);
    let span = (x_range.1 - x_range.0).min(y_range.1 - y_range.0);
    let scale = if gmax > 0.0 { 0.12 * span / gmax } else { 0.0 };
    let mut panels = Vec::new();
    let mut words = Vec::new();
    for d in &fit.days {
        let mut series: Vec<Series> = every
            .iter()
            .filter(|r| r.day == d.day)
            .map(|r| Series {
                points: r.track.iter().map(|p| (p[0], p[1])).collect(),
                style: Style::Observed,
                run: None,
            })
            .collect();
        let mut arrows = Vec::new();
        for p in grid(d) {
            let g = gravity(d, p[0], p[1]);
            arrow(p, [p[0] + scale * g[0], p[1] + scale * g[1]], &mut arrows);
        }
        series.push(Series {
            points: arrows,
            style: Style::Augmented,
            run: None,
        });
        series.push(Series {
            points: vec![(d.reference[0], d.reference[1])],
            style: Style::CalculatedPoints,
            run: None,
        });
        let (a, s) = (d.at_reference, d.sigma);
        words.push(format!(
            "{}: g = ({:.2} ± {:.2}, {:.2} ± {:.2}) mm/s² at ({:.2}, {:.2}) m, gradient [[{:.2} ± {:.2}, {:.2} ± {:.2}], [{:.2} ± {:.2}, {:.2} ± {:.2}]] mm/s² per m",
            d.day,
            1e3 * a[0],
            1e3 * s[0],
            1e3 * a[1],
            1e3 * s[1],
            d.reference[0],
            d.reference[1],
            1e3 * a[2],
            1e3 * s[2],
            1e3 * a[3],
            1e3 * s[3],
            1e3 * a[4],
            1e3 * s[4],
            1e3 * a[5],
            1e3 * s[5]
        ));
        panels.push(Panel {
            title: format!(
                "{}: {} run(s); g at the reference ({:.2}, {:.2}) mm/s²",
                d.day,
                d.runs,
                1e3 * a[0],
                1e3 * a[1]
            ),
            y_label: "Table y (m)".into(),
            series,
            y_range: Some(y_range),
        });
    }
    let per_arrow = if scale > 0.0 {
        format!("0.1 m: {:.2} mm/s²", 1e3 * 0.1 / scale)
    } else {
        "the fitted slope is zero everywhere".to_string()
    };
    Some(Numbered {
        figure: Figure {
            stem: SLOPE_MAP.into(),
            title: "The table's slope: fitted in-plane gravity over the area the runs visited".into(),
            panels,
            legend: vec![
                (Style::Observed, "CM tracks".into()),
                (Style::Augmented, format!("gravity ({per_arrow})")),
                (Style::CalculatedPoints, "reference".into()),
            ],
            x_range,
            x_label: Some("Table x (m)".into()),
            runs: Vec::new(),
            x_ticks: Vec::new(),
        },
        thesis: String::new(),
        caption: format!(
            "Each day's table slope as the thrust model fits it, g(x, y) = g₀ + G (r − r_day), drawn on a {GRID}×{GRID} grid over the box of the day's CM tracks (arrow length {per_arrow}; the axes are not to the same scale). {}. σ: jackknife over runs and a change of model form.",
            words.join("; ")
        ),
    })
}

/// A run's short label: the last two components of its path, a SPOT
/// session folder reduced to its date and time.
fn short(run: &str) -> String {
    let parts: Vec<&str> = run.rsplit('/').take(2).collect();
    let mut v: Vec<&str> = parts.into_iter().rev().collect();
    if let Some(first) = v.first_mut()
        && let Some(i) = first.find("RED_")
    {
        let rest = &first[i + 4..];
        *first = rest.split_once('_').map_or(rest, |(_, b)| b);
    }
    v.join("/")
}

/// The check's runs: each run's residual with the nominal model and with
/// the model found on the other folder, side by side. None when no run
/// was checked.
pub fn check_figure(c: &ThrustCheck) -> Option<Numbered> {
    let rows: Vec<&check::RunThrustCheck> = c.charted().collect();
    if rows.is_empty() {
        return None;
    }
    let n = rows.len() as f64;
    let stems = |dx: f64, f: &dyn Fn(&check::RunThrustCheck) -> f64| -> [Points; 2] {
        let mut lines = Vec::new();
        let mut tops = Vec::new();
        for (i, r) in rows.iter().enumerate() {
            let (x, y) = ((i + 1) as f64 + dx, 1e3 * f(r));
            lines.extend([(x, 0.0), (x, y), (f64::NAN, f64::NAN)]);
            tops.push((x, y));
        }
        [lines, tops]
    };
    let [bl, bt] = stems(-0.12, &|r| r.residual_before);
    let [al, at] = stems(0.12, &|r| r.residual_after);
    let top = bt.iter().chain(&at).map(|p| p.1).fold(0.0f64, f64::max);
    let series = vec![
        Series {
            points: bl,
            style: Style::Observed,
            run: None,
        },
        Series {
            points: bt,
            style: Style::ObservedPoints,
            run: None,
        },
        Series {
            points: al,
            style: Style::Augmented,
            run: None,
        },
        Series {
            points: at,
            style: Style::AugmentedPoints,
            run: None,
        },
    ];
    let not: Vec<String> = c
        .runs
        .iter()
        .filter(|r| r.status != "checked")
        .map(|r| format!("{} ({})", r.run, r.status))
        .collect();
    let names: Vec<String> = rows.iter().map(|r| short(&r.run)).collect();
    Some(Numbered {
        figure: Figure {
            stem: CHECK.into(),
            title: format!(
                "Thrust model checked unchanged: the residual falls on {} of {} run(s)",
                c.improved, c.checked
            ),
            panels: vec![Panel {
                title: "RMS of observed − modelled system-CM acceleration over the controlled phase".into(),
                y_label: "mm/s²".into(),
                series,
                y_range: Some((0.0, 1.08 * top.max(1e-6))),
            }],
            legend: vec![
                (Style::ObservedPoints, "nominal model (scale 1, level table)".into()),
                (Style::AugmentedPoints, "the model found on the fitted folder".into()),
            ],
            x_range: (0.5, n + 0.5),
            x_label: Some("run".into()),
            runs: Vec::new(),
            x_ticks: names,
        },
        thesis: String::new(),
        caption: format!(
            "Each checked run's residual, the RMS of the observed minus the modelled system-CM acceleration over its controlled phase (1 s quadratics), with the nominal model and with the model {}, unchanged. Runs: {}.{}",
            c.model,
            rows.iter().map(|r| r.run.as_str()).collect::<Vec<_>>().join("; "),
            if not.is_empty() {
                String::new()
            } else {
                format!(" Not checked: {}.", not.join("; "))
            }
        ),
    })
}

/// The figures of a fit: delivered against commanded, the slope map.
pub fn fit_figures(fit: &ThrustFit) -> Vec<Numbered> {
    delivered_figure(fit).into_iter().chain(slope_figure(fit)).collect()
}

/// Every thrust figure of a diagnosis and of its check.
pub fn figures(fit: Option<&ThrustFit>, check: Option<&ThrustCheck>) -> Vec<Numbered> {
    let mut v = fit.map(fit_figures).unwrap_or_default();
    v.extend(check.and_then(check_figure));
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::thrusters::fit::figures::slope_through_origin;

    fn day(at: [f64; 6]) -> DaySlope {
        DaySlope {
            day: "d".into(),
            runs: 2,
            reference: [1.0, 2.0],
            at_reference: at,
            sigma: [1e-4; 6],
            table_slope: at,
        }
    }

    /// The slope field is g₀ at the reference and changes by G per metre.
    #[test]
    fn gravity_is_linear_about_the_reference() {
        let d = day([1e-3, -2e-3, 0.5e-3, 0.0, 0.0, -1e-3]);
        assert_eq!(gravity(&d, 1.0, 2.0), [1e-3, -2e-3]);
        let g = gravity(&d, 1.2, 1.5);
        assert!((g[0] - (1e-3 + 0.1e-3)).abs() < 1e-12);
        assert!((g[1] - (-2e-3 + 0.5e-3)).abs() < 1e-12);
    }

    /// Equal-count bins keep every point once and the slope through the
    /// origin of y = 0.8 x is 0.8.
    #[test]
    fn bins_and_slope() {
        let v: Vec<(f64, f64)> = (0..120).map(|i| (i as f64 - 60.0, 0.8 * (i as f64 - 60.0))).collect();
        assert!((slope_through_origin(&v) - 0.8).abs() < 1e-12);
        let b = binned(v);
        assert_eq!(b.len(), BINS);
        for (x, y, _) in b {
            assert!((y - 0.8 * x).abs() < 1e-9);
        }
        assert!(binned(vec![(1.0, 1.0)]).is_empty());
    }

    /// The check's figure draws the checked runs only, and nothing when
    /// none was checked.
    #[test]
    fn the_check_figure_has_a_run_per_checked_run() {
        let row = |run: &str, status: &str, b: f64, a: f64| check::RunThrustCheck {
            run: run.into(),
            status: status.into(),
            delay_s: 0.2,
            residual_before: b,
            residual_after: a,
            ratio_before: 0.7,
            ratio_after: 1.0,
        };
        let mut c = ThrustCheck {
            model: "m".into(),
            runs: vec![
                row("ExperimentData_RED_2023_4_7_11_26/ExpLog1", "checked", 5e-3, 4e-3),
                row("b", "too short", f64::NAN, f64::NAN),
                row("c", "checked", 3e-3, 2e-3),
            ],
            improved: 2,
            checked: 2,
            figure: None,
        };
        let f = check_figure(&c).unwrap();
        assert_eq!(f.figure.stem, CHECK);
        assert_eq!(f.figure.x_ticks, vec!["4_7_11_26/ExpLog1", "c"]);
        assert!(f.caption.contains("Not checked: b (too short)"));
        // The residuals are drawn in mm/s², from 0.
        let tops = &f.figure.panels[0].series[1].points;
        assert_eq!(tops.len(), 2);
        for ((x, y), (wx, wy)) in tops.iter().zip([(0.88, 5.0), (1.88, 3.0)]) {
            assert!((x - wx).abs() < 1e-12 && (y - wy).abs() < 1e-9, "{tops:?}");
        }
        c.runs.retain(|r| r.status != "checked");
        assert!(check_figure(&c).is_none());
    }

    /// An arrow's shaft runs from its foot to its tip and both head strokes
    /// start at the tip and point back toward the foot.
    #[test]
    fn arrows_point_along_the_field() {
        let mut v = Vec::new();
        arrow([0.0, 0.0], [1.0, 0.0], &mut v);
        assert_eq!(v[0], (0.0, 0.0));
        assert_eq!(v[1], (1.0, 0.0));
        for k in [3, 6] {
            assert_eq!(v[k], (1.0, 0.0));
            assert!(v[k + 1].0 < 1.0);
        }
        assert!(v[4].1 * v[7].1 < 0.0, "the two strokes are on either side");
    }
}
