//! Figures of a parameter sweep (`spacearm sweep`):
//!
//! * [`GridCurve`]: the score against the swept parameter of a one-axis
//!   grid, the total in black and every channel's mean ratio in colour, the
//!   nominal value and the optimum marked;
//! * [`GridMap`]: the score over a two-axis grid as a colour map;
//! * [`Tornado`]: the Monte Carlo sensitivities, the score change for each
//!   parameter one standard deviation below and above its mean, for the
//!   total and for every channel;
//! * [`best_vs_nominal`]: the channel the best variant improves most, in the
//!   thesis's style (all runs overlaid, observed solid blue): calculated
//!   with the nominal parameters dashed red, with the best variant solid
//!   green.
//!
//! All are written as PNG and SVG with the bundled font, atomically.

use super::{Figure, Format, Panel, Series, Style};
use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const WIDTH: u32 = 1000;

/// Colours of the channel lines and bars, in channel order.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(170, 50, 50),
    RGBColor(60, 60, 160),
    RGBColor(140, 140, 0),
];

/// A figure drawn by its own code on any backend.
trait Drawing {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static;
}

fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow::anyhow!("drawing failed: {e:?}")
}

fn write<D: Drawing>(d: &D, dir: &Path, stem: &str, formats: &[Format]) -> anyhow::Result<Vec<PathBuf>> {
    super::register_font();
    let size = d.size();
    let mut out = Vec::new();
    for f in formats {
        let path = dir.join(format!("{stem}.{}", f.ext()));
        match f {
            Format::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                    d.draw(root)
                        .with_context(|| format!("cannot draw {}", path.display()))?;
                }
                crate::io::atomic_write(&path, svg.as_bytes())
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Format::Png => {
                let tmp = dir.join(format!(".{stem}.{}.tmp.png", std::process::id()));
                {
                    let root = BitMapBackend::new(&tmp, size).into_drawing_area();
                    d.draw(root)
                        .with_context(|| format!("cannot draw {}", path.display()))?;
                }
                std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
        out.push(path);
    }
    Ok(out)
}

fn range_of(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 * hi.abs().max(1.0) {
        let p = hi.abs().max(1e-3) * 0.05;
        return (lo - p, hi + p);
    }
    let p = pad * (hi - lo);
    (lo - p, hi + p)
}

fn title<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, text: &str) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.draw(&Text::new(
        text.to_string(),
        (20, 12),
        ("sans-serif", 24).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    Ok(())
}

/// The score of a one-axis grid against its parameter.
#[derive(Debug, Clone)]
pub struct GridCurve {
    /// Figure title.
    pub title: String,
    /// x-axis label (the key).
    pub x_label: String,
    /// The nominal value of the parameter.
    pub nominal: f64,
    /// The interpolated optimum (value, score).
    pub optimum: Option<(f64, f64)>,
    /// (value, total score), sorted by value.
    pub total: Vec<(f64, f64)>,
    /// Per channel: (label, (value, mean ratio), enters the score). The y
    /// range covers the total and the scored channels; the others are
    /// clipped.
    pub channels: Vec<ChannelCurve>,
}

/// One channel's curve of a [`GridCurve`]: (label, (value, mean ratio)
/// points, whether the channel enters the score).
pub type ChannelCurve = (String, Vec<(f64, f64)>, bool);

impl Drawing for GridCurve {
    fn size(&self) -> (u32, u32) {
        (WIDTH, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(60);
        title(&top, &self.title)?;
        let (plot, legend) = body.split_horizontally(WIDTH - 290);
        let xr = range_of(
            self.total.iter().map(|p| p.0).chain(std::iter::once(self.nominal)),
            0.03,
        );
        let yr = range_of(
            self.total
                .iter()
                .chain(self.channels.iter().filter(|c| c.2).flat_map(|c| c.1.iter()))
                .map(|p| p.1),
            0.06,
        );
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.clone())
            .y_desc("score (residual / nominal's)")
            .label_style(("sans-serif", 17))
            .axis_desc_style(("sans-serif", 19))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        let inside = |p: &&(f64, f64)| p.1.is_finite() && p.1 >= yr.0 && p.1 <= yr.1;
        for (k, (_, pts, _)) in self.channels.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let pts: Vec<(f64, f64)> = pts.iter().filter(inside).copied().collect();
            for piece in pts.chunk_by(|a, b| {
                // Consecutive grid points only: a clipped stretch breaks the line.
                let (i, j) = (
                    self.total.iter().position(|p| p.0 == a.0),
                    self.total.iter().position(|p| p.0 == b.0),
                );
                matches!((i, j), (Some(i), Some(j)) if j == i + 1)
            }) {
                chart
                    .draw_series(LineSeries::new(piece.to_vec(), c.mix(0.8).stroke_width(2)))
                    .map_err(err)?;
            }
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.mix(0.8).filled())))
                .map_err(err)?;
        }
        let tot: Vec<(f64, f64)> = self.total.iter().filter(inside).copied().collect();
        chart
            .draw_series(LineSeries::new(tot.clone(), BLACK.stroke_width(4)))
            .map_err(err)?;
        chart
            .draw_series(tot.iter().map(|p| Circle::new(*p, 4, BLACK.filled())))
            .map_err(err)?;
        // Nominal: dashed grey vertical line; optimum: red vertical line and dot.
        chart
            .draw_series(DashedLineSeries::new(
                vec![(self.nominal, yr.0), (self.nominal, yr.1)],
                8,
                6,
                RGBColor(110, 110, 110).stroke_width(2),
            ))
            .map_err(err)?;
        if let Some((x, y)) = self.optimum {
            chart
                .draw_series(LineSeries::new(
                    vec![(x, yr.0), (x, yr.1)],
                    RED.mix(0.7).stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Circle::new((x, y), 7, RED.filled())))
                .map_err(err)?;
        }
        // Legend.
        let mut y = 30;
        let mut item = |text: &str, color: RGBAColor, width: u32, dashed: bool| -> anyhow::Result<()> {
            if dashed {
                for k in 0..3 {
                    legend
                        .draw(&PathElement::new(
                            vec![(10 + k * 12, y), (16 + k * 12, y)],
                            color.stroke_width(width),
                        ))
                        .map_err(err)?;
                }
            } else {
                legend
                    .draw(&PathElement::new(vec![(10, y), (42, y)], color.stroke_width(width)))
                    .map_err(err)?;
            }
            legend
                .draw(&Text::new(
                    text.to_string(),
                    (50, y - 8),
                    ("sans-serif", 15).into_font().color(&BLACK),
                ))
                .map_err(err)?;
            y += 26;
            Ok(())
        };
        item("total score", BLACK.to_rgba(), 4, false)?;
        for (k, (name, _, _)) in self.channels.iter().enumerate() {
            item(name, PALETTE[k % PALETTE.len()].mix(0.8), 2, false)?;
        }
        item("nominal", RGBColor(110, 110, 110).to_rgba(), 2, true)?;
        if self.optimum.is_some() {
            item("optimum", RED.mix(0.7), 2, false)?;
        }
        root.present().map_err(err)?;
        Ok(())
    }
}

/// The score over a two-axis grid.
#[derive(Debug, Clone)]
pub struct GridMap {
    /// Figure title.
    pub title: String,
    /// x-axis label (first key).
    pub x_label: String,
    /// y-axis label (second key).
    pub y_label: String,
    /// First-axis values.
    pub x: Vec<f64>,
    /// Second-axis values.
    pub y: Vec<f64>,
    /// Scores, `z[i * y.len() + j]` at (`x[i]`, `y[j]`).
    pub z: Vec<f64>,
    /// The nominal values.
    pub nominal: (f64, f64),
    /// The interpolated optimum.
    pub optimum: Option<(f64, f64)>,
}

/// A perceptually ordered colour map (viridis, five anchors), t in [0, 1].
pub fn colormap(t: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
    let s = t * 4.0;
    let i = (s.floor() as usize).min(3);
    let f = s - i as f64;
    let (a, b) = (A[i], A[i + 1]);
    let m = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

fn edges(v: &[f64]) -> Vec<(f64, f64, usize)> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let s: Vec<f64> = idx.iter().map(|&i| v[i]).collect();
    (0..s.len())
        .map(|k| {
            let lo = if k == 0 {
                if s.len() > 1 {
                    s[0] - 0.5 * (s[1] - s[0])
                } else {
                    s[0] - 0.5
                }
            } else {
                0.5 * (s[k - 1] + s[k])
            };
            let hi = if k + 1 == s.len() {
                if s.len() > 1 {
                    s[k] + 0.5 * (s[k] - s[k - 1])
                } else {
                    s[k] + 0.5
                }
            } else {
                0.5 * (s[k] + s[k + 1])
            };
            (lo, hi, idx[k])
        })
        .collect()
}

impl Drawing for GridMap {
    fn size(&self) -> (u32, u32) {
        (WIDTH, 760)
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(60);
        title(&top, &self.title)?;
        let (plot, bar) = body.split_horizontally(WIDTH - 150);
        let ex = edges(&self.x);
        let ey = edges(&self.y);
        let xr = (
            ex.first().map(|e| e.0).unwrap_or(0.0),
            ex.last().map(|e| e.1).unwrap_or(1.0),
        );
        let yr = (
            ey.first().map(|e| e.0).unwrap_or(0.0),
            ey.last().map(|e| e.1).unwrap_or(1.0),
        );
        let (zlo, zhi) = range_of(self.z.iter().copied().filter(|v| *v < 10.0), 0.0);
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label.clone())
            .y_desc(self.y_label.clone())
            .label_style(("sans-serif", 17))
            .axis_desc_style(("sans-serif", 19))
            .draw()
            .map_err(err)?;
        let ny = self.y.len();
        let mut cells = Vec::new();
        for &(x0, x1, i) in &ex {
            for &(y0, y1, j) in &ey {
                let z = self.z[i * ny + j];
                let c = if z.is_finite() {
                    colormap((z - zlo) / (zhi - zlo).max(1e-300))
                } else {
                    RGBColor(200, 200, 200)
                };
                cells.push(Rectangle::new([(x0, y0), (x1, y1)], c.filled()));
            }
        }
        chart.draw_series(cells).map_err(err)?;
        let (nx, ny0) = self.nominal;
        chart
            .draw_series(std::iter::once(Cross::new((nx, ny0), 9, WHITE.stroke_width(3))))
            .map_err(err)?;
        if let Some(o) = self.optimum {
            chart
                .draw_series(std::iter::once(Circle::new(o, 8, RED.filled())))
                .map_err(err)?;
        }
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(30)
            .margin_bottom(62)
            .margin_right(70)
            .y_label_area_size(0)
            .right_y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, zlo..zhi)
            .map_err(err)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        let steps = 64;
        cb.draw_series((0..steps).map(|k| {
            let a = zlo + (zhi - zlo) * k as f64 / steps as f64;
            let b = zlo + (zhi - zlo) * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], colormap(k as f64 / (steps - 1) as f64).filled())
        }))
        .map_err(err)?;
        bar.draw(&Text::new(
            "score".to_string(),
            (10, 4),
            ("sans-serif", 16).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        body.draw(&Text::new(
            "white cross: nominal; red dot: optimum".to_string(),
            (110, 700 - 20),
            ("sans-serif", 15).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        root.present().map_err(err)?;
        Ok(())
    }
}

/// Monte Carlo sensitivities: per parameter, the score change at −1 sd and
/// +1 sd.
#[derive(Debug, Clone)]
pub struct Tornado {
    /// Figure title.
    pub title: String,
    /// Parameter labels.
    pub params: Vec<String>,
    /// On the total score: (Δ₋, Δ₊) per parameter.
    pub total: Vec<(f64, f64)>,
    /// Per channel: (label, (Δ₋, Δ₊) per parameter).
    pub channels: Vec<(String, Vec<(f64, f64)>)>,
}

const BELOW: RGBColor = RGBColor(0, 114, 178);
const ABOVE: RGBColor = RGBColor(213, 94, 0);

fn bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    names: &[String],
    order: &[usize],
    values: &[(f64, f64)],
    big: bool,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let p = order.len();
    let m = values
        .iter()
        .flat_map(|v| [v.0.abs(), v.1.abs()])
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-6)
        * 1.1;
    let fs = if big { 17 } else { 13 };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", if big { 20 } else { 16 }))
        .margin(8)
        .x_label_area_size(if big { 44 } else { 30 })
        .y_label_area_size(if big { 200 } else { 150 })
        .build_cartesian_2d(-m..m, -0.5..(p as f64 - 0.5))
        .map_err(err)?;
    // Row `slot` (0 at the bottom) holds order[p − 1 − slot]: the largest effect on top.
    let label = |y: &f64| {
        let k = y.round();
        if (y - k).abs() > 1e-6 || k < 0.0 || k as usize >= p {
            return String::new();
        }
        names[order[p - 1 - k as usize]].clone()
    };
    let mut mesh = chart.configure_mesh();
    mesh.disable_y_mesh()
        .y_label_formatter(&label)
        .y_labels(2 * p + 1)
        .label_style(("sans-serif", fs))
        .axis_desc_style(("sans-serif", fs + 2))
        .light_line_style(RGBColor(235, 235, 235));
    if big {
        mesh.x_desc("score change at mean − 1 sd (blue, upper bar) and + 1 sd (orange, lower bar)");
    }
    mesh.draw().map_err(err)?;
    for (row, &k) in order.iter().enumerate() {
        let y = (p - 1 - row) as f64;
        let (dm, dp) = values[k];
        for (d, c, lo, hi) in [(dm, BELOW, y, y + 0.38), (dp, ABOVE, y - 0.38, y)] {
            if d.is_finite() {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(0.0f64.min(d), lo), (0.0f64.max(d), hi)],
                        c.mix(0.85).filled(),
                    )))
                    .map_err(err)?;
            }
        }
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, -0.5), (0.0, p as f64 - 0.5)],
            BLACK.stroke_width(1),
        )))
        .map_err(err)?;
    Ok(())
}

impl Drawing for Tornado {
    fn size(&self) -> (u32, u32) {
        let rows = self.channels.len().div_ceil(2) as u32;
        let per = (28 * self.params.len() as u32 + 90).max(170);
        (WIDTH, 70 + (34 * self.params.len() as u32 + 130).max(220) + rows * per)
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(60);
        title(&top, &self.title)?;
        let mut order: Vec<usize> = (0..self.params.len()).collect();
        let size = |v: &(f64, f64)| {
            let s = v.0.abs().max(v.1.abs());
            if s.is_finite() { s } else { 0.0 }
        };
        order.sort_by(|&a, &b| size(&self.total[b]).total_cmp(&size(&self.total[a])).then(a.cmp(&b)));
        let main_h = (34 * self.params.len() as u32 + 130).max(220);
        let (main, rest) = body.split_vertically(main_h);
        bars(&main, "total score", &self.params, &order, &self.total, true)?;
        if !self.channels.is_empty() {
            let rows = self.channels.len().div_ceil(2);
            let cells = rest.split_evenly((rows, 2));
            for ((name, vals), cell) in self.channels.iter().zip(cells) {
                bars(&cell, name, &self.params, &order, vals, false)?;
            }
        }
        root.present().map_err(err)?;
        Ok(())
    }
}

/// Write a one-axis grid figure; returns the files written.
pub fn write_grid_curve(c: &GridCurve, dir: &Path, stem: &str, formats: &[Format]) -> anyhow::Result<Vec<PathBuf>> {
    write(c, dir, stem, formats)
}

/// Write a two-axis grid figure.
pub fn write_grid_map(m: &GridMap, dir: &Path, stem: &str, formats: &[Format]) -> anyhow::Result<Vec<PathBuf>> {
    write(m, dir, stem, formats)
}

/// Write the tornado chart.
pub fn write_tornado(t: &Tornado, dir: &Path, stem: &str, formats: &[Format]) -> anyhow::Result<Vec<PathBuf>> {
    write(t, dir, stem, formats)
}

/// One run's channel under the nominal and under the best variant.
#[derive(Debug, Clone)]
pub struct Compared {
    /// Time from line 101 (s).
    pub t: Vec<f64>,
    /// Observed with the nominal parameters (the observed CM depends on them).
    pub observed_nominal: Vec<f64>,
    /// Calculated with the nominal parameters.
    pub calculated_nominal: Vec<f64>,
    /// Observed with the best variant.
    pub observed_best: Vec<f64>,
    /// Calculated with the best variant.
    pub calculated_best: Vec<f64>,
}

/// The "best variant against the nominal" figure: two panels, all runs
/// overlaid, observed solid blue; calculated with the nominal dashed red
/// (top) and with the best variant solid green (bottom).
pub fn best_vs_nominal(
    stem: &str,
    title: &str,
    panel_titles: [&str; 2],
    y_label: &str,
    variant_legend: &str,
    runs: &[Compared],
) -> Figure {
    let pts = |t: &[f64], v: &[f64]| -> Vec<(f64, f64)> { t.iter().copied().zip(v.iter().copied()).collect() };
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for r in runs {
        top.push(Series {
            points: pts(&r.t, &r.observed_nominal),
            style: Style::Observed,
            run: None,
        });
        top.push(Series {
            points: pts(&r.t, &r.calculated_nominal),
            style: Style::Calculated,
            run: None,
        });
        bottom.push(Series {
            points: pts(&r.t, &r.observed_best),
            style: Style::Observed,
            run: None,
        });
        bottom.push(Series {
            points: pts(&r.t, &r.calculated_best),
            style: Style::Augmented,
            run: None,
        });
    }
    // One y range for both panels, so that they compare at a glance.
    let all = top.iter().chain(&bottom).flat_map(|s| s.points.iter().map(|p| p.1));
    let yr = range_of(all, 0.06);
    let x = runs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, r| {
        (
            a.0.min(*r.t.first().unwrap_or(&0.0)),
            a.1.max(*r.t.last().unwrap_or(&0.0)),
        )
    });
    Figure {
        x_ticks: Vec::new(),
        x_label: None,
        stem: stem.to_string(),
        title: title.to_string(),
        panels: vec![
            Panel {
                title: panel_titles[0].to_string(),
                y_label: y_label.to_string(),
                series: top,
                y_range: Some(yr),
            },
            Panel {
                title: panel_titles[1].to_string(),
                y_label: y_label.to_string(),
                series: bottom,
                y_range: Some(yr),
            },
        ],
        legend: vec![
            (Style::Observed, "experiment".into()),
            (Style::Calculated, "nominal".into()),
            (Style::Augmented, variant_legend.to_string()),
        ],
        x_range: if x.0.is_finite() { x } else { (0.0, 1.0) },
        runs: Vec::new(),
    }
}
