//! The thrust model's figure data and its Markdown section (issue 18):
//! each run's windows and CM track for the figures, the figures' names,
//! the observed/modelled slopes. Drawn by [`crate::plot::thrust_fit`]
//! (plot depends on thrusters, never the reverse); written by the
//! diagnosis with the other figures (PNG and SVG, atomically).

use super::check::ThrustCheck;
use super::series::{Design, NP, RunSeries, Window};
use super::*;
use std::fmt::Write;

pub use super::{CHECK, DELIVERED, SLOPE_MAP};
fn modelled(w: &Window, th: &[f64; NP], ax: usize) -> f64 {
    (0..NP).map(|p| w.col[ax][p] * th[p]).sum()
}

/// What the figures draw of one run: every second 1 s window (the windows
/// are centred every 0.5 s, so these do not overlap) with the nominal
/// model `th0` on `d0` and the fitted `th1` on `d1`, and the CM's track.
pub fn run_figure(s: &RunSeries, d0: &Design, d1: &Design, th0: &[f64; NP], th1: &[f64; NP]) -> RunFigure {
    let windows = d0
        .windows
        .iter()
        .zip(&d1.windows)
        .step_by(2)
        .map(|(a, b)| {
            [
                a.obs,
                [0, 1].map(|ax| modelled(a, th0, ax)),
                [0, 1].map(|ax| modelled(b, th1, ax)),
            ]
        })
        .collect();
    let mut track = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for (j, &t) in s.s.iter().enumerate() {
        if t - last >= 0.5 {
            track.push([s.cm[0][j], s.cm[1][j]]);
            last = t;
        }
    }
    RunFigure {
        run: s.name.clone(),
        day: s.day.clone(),
        windows,
        track,
    }
}

/// Least-squares slope through the origin of y on x.
pub fn slope_through_origin(v: &[(f64, f64)]) -> f64 {
    let (sxy, sxx) = v
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x * y, b + x * x));
    sxy / sxx
}

/// Per Table axis, the least-squares slope through the origin of the
/// observed on the modelled acceleration over every run's windows, with
/// the nominal model and with the fitted one: delivered over modelled.
pub fn delivered_slopes(fit: &ThrustFit) -> [[f64; 2]; 2] {
    let all: Vec<&[[f64; 2]; 3]> = fit.figure_runs.iter().flat_map(|r| r.windows.iter()).collect();
    [0, 1].map(|ax| {
        [1, 2].map(|which| slope_through_origin(&all.iter().map(|w| (w[which][ax], w[0][ax])).collect::<Vec<_>>()))
    })
}

/// The box around the runs' CM tracks (x0, x1, y0, y1; m), None when no
/// track has a point.
pub fn bbox(tracks: &[&RunFigure]) -> Option<[f64; 4]> {
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    for p in tracks.iter().flat_map(|r| r.track.iter()) {
        if p[0].is_finite() && p[1].is_finite() {
            b = [b[0].min(p[0]), b[1].max(p[0]), b[2].min(p[1]), b[3].max(p[1])];
        }
    }
    b[0].is_finite().then_some(b)
}

fn cell(x: f64, scale: f64, d: usize) -> String {
    if x.is_finite() {
        format!("{:.d$}", x * scale)
    } else {
        "—".into()
    }
}

/// The thrust model's section of the Markdown report: its runs before and
/// after, the check's runs, and the figures.
pub fn markdown(fit: Option<&ThrustFit>, check: Option<&ThrustCheck>) -> String {
    let mut s = String::new();
    if let Some(f) = fit.filter(|f| f.status == "fitted") {
        let _ = writeln!(
            s,
            "## Thrusters, run by run\n\n{}.\n\n| run | day | delay (s) | residual before (mm/s²) | after | held out | ratio before | ratio after |\n|---|---|---|---|---|---|---|---|",
            super::output::model_sentence(f)
        );
        for r in &f.runs {
            let _ = writeln!(
                s,
                "| {} | {} | {:.2} | {} | {} | {} | {} ± {} | {} ± {} |",
                r.run,
                r.day,
                r.delay_s,
                cell(r.residual_before, 1e3, 3),
                cell(r.residual_after, 1e3, 3),
                cell(r.residual_held_out, 1e3, 3),
                cell(r.ratio_before, 1.0, 3),
                cell(r.ratio_before_sigma, 1.0, 3),
                cell(r.ratio_after, 1.0, 3),
                cell(r.ratio_after_sigma, 1.0, 3)
            );
        }
        for stem in &f.figures {
            let _ = writeln!(s, "\n![{stem}]({stem}.png) ([SVG]({stem}.svg))");
        }
        let _ = writeln!(s);
    }
    if let Some(c) = check {
        let _ = writeln!(
            s,
            "## Thrust model checked on the other folder\n\nThe model ({}) unchanged: the residual falls on {} of {} run(s).\n\n| run | status | delay (s) | residual before (mm/s²) | after | ratio before | ratio after |\n|---|---|---|---|---|---|---|",
            c.model, c.improved, c.checked
        );
        for r in &c.runs {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.run,
                r.status,
                cell(r.delay_s, 1.0, 2),
                cell(r.residual_before, 1e3, 3),
                cell(r.residual_after, 1e3, 3),
                cell(r.ratio_before, 1.0, 3),
                cell(r.ratio_after, 1.0, 3)
            );
        }
        if let Some(stem) = &c.figure {
            let _ = writeln!(s, "\n![{stem}]({stem}.png) ([SVG]({stem}.svg))");
        }
        let _ = writeln!(s);
    }
    s
}

/// Whether a fit has its delivered figure: fitted, with ten windows or more.
pub fn has_delivered(fit: &ThrustFit) -> bool {
    fit.status == "fitted" && fit.figure_runs.iter().map(|r| r.windows.len()).sum::<usize>() >= 10
}

/// Whether a fit has its slope map: fitted, a day fitted, and a CM track.
pub fn has_slope_map(fit: &ThrustFit) -> bool {
    let every: Vec<&RunFigure> = fit.figure_runs.iter().collect();
    fit.status == "fitted" && !fit.days.is_empty() && bbox(&every).is_some()
}

/// The figures a fit has, by name (as [`crate::plot::thrust_fit::fit_figures`] draws them).
pub fn figure_names(fit: &ThrustFit) -> Vec<String> {
    let mut out = Vec::new();
    if has_delivered(fit) {
        out.push(DELIVERED.to_string());
    }
    if has_slope_map(fit) {
        out.push(SLOPE_MAP.to_string());
    }
    out
}
