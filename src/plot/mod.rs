//! Figures in the thesis's style: every run overlaid, observed in solid
//! blue, calculated in dashed red, time in seconds from line 101. A figure
//! is a stack of panels; it is rendered to PNG and SVG by the same code.
//!
//! One file per figure family: [`chapter4`] (the observed-vs-calculated
//! figures 4.3–4.14) and, as later analyses land, their own files.

pub mod alternate;
pub mod chapter4;
pub mod diagnose;
pub mod sweep;

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Observed data: solid blue.
pub const OBSERVED: RGBColor = RGBColor(0, 70, 200);
/// Calculated data: dashed red.
pub const CALCULATED: RGBColor = RGBColor(210, 20, 20);
/// A third family (e.g. an augmented model): solid green.
pub const AUGMENTED: RGBColor = RGBColor(20, 150, 60);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Solid blue.
    Observed,
    /// Dashed red.
    Calculated,
    /// Solid green.
    Augmented,
    /// Thin grey (e.g. a filled-in gap).
    Filled,
}

/// One line; NaN points break it.
#[derive(Debug, Clone)]
pub struct Series {
    /// (t, value).
    pub points: Vec<(f64, f64)>,
    /// Style.
    pub style: Style,
}

/// One panel of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// y-axis label, with unit.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series>,
    /// Fixed y range, else from the data.
    pub y_range: Option<(f64, f64)>,
}

/// A figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name without extension.
    pub stem: String,
    /// Overall title.
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Labels of the legend: (style, text).
    pub legend: Vec<(Style, String)>,
    /// x range (s).
    pub x_range: (f64, f64),
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum Format {
    /// Portable Network Graphics.
    Png,
    /// Scalable Vector Graphics.
    Svg,
}

impl Format {
    /// File extension.
    pub fn ext(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

static FONT: Once = Once::new();

pub(crate) fn register_font() {
    FONT.call_once(|| {
        // DejaVu Sans (free licence, src/plot/DejaVuSans-LICENSE.txt) is
        // bundled so that PNGs render the same on any machine.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("DejaVuSans.ttf"));
    });
}

const WIDTH: u32 = 1000;
const PANEL_HEIGHT: u32 = 380;
const TITLE_HEIGHT: u32 = 80;

fn data_range(series: &[Series]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in series {
        for &(_, y) in &s.points {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-12 * hi.abs().max(1.0) {
        let pad = hi.abs().max(1e-3) * 0.5;
        return (lo - pad, hi + pad);
    }
    let pad = 0.06 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Split a series into drawable pieces at NaN values and where it leaves
/// the panel (a fixed close-up range), so that nothing is drawn outside.
fn pieces(points: &[(f64, f64)], x: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(t, y) in points {
        if t.is_finite() && y.is_finite() && t >= x.0 && t <= x.1 && y >= yr.0 && y <= yr.1 {
            cur.push((t, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("drawing failed: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (title_area, body) = root.split_vertically(TITLE_HEIGHT);
    title_area
        .draw(&Text::new(
            fig.title.clone(),
            (20, 12),
            ("sans-serif", 26).into_font().color(&BLACK),
        ))
        .map_err(err)?;
    // Legend in the title bar, right-aligned, each entry as wide as its text.
    let legend_font = ("sans-serif", 20).into_font().color(&BLACK);
    let widths: Vec<i32> = fig
        .legend
        .iter()
        .map(|(_, text)| {
            let w = title_area
                .estimate_text_size(text, &legend_font)
                .map(|s| s.0)
                .unwrap_or(150);
            44 + w as i32 + 36
        })
        .collect();
    let mut lx = WIDTH as i32 - 20 - widths.iter().sum::<i32>() + 36;
    for ((style, text), width) in fig.legend.iter().zip(&widths) {
        let (color, dashed) = style_color(*style);
        let y = 62;
        if dashed {
            for k in 0..3 {
                title_area
                    .draw(&PathElement::new(
                        vec![(lx + k * 14, y), (lx + k * 14 + 8, y)],
                        color.stroke_width(3),
                    ))
                    .map_err(err)?;
            }
        } else {
            title_area
                .draw(&PathElement::new(vec![(lx, y), (lx + 36, y)], color.stroke_width(3)))
                .map_err(err)?;
        }
        title_area
            .draw(&Text::new(text.clone(), (lx + 44, y - 10), legend_font.clone()))
            .map_err(err)?;
        lx += width;
    }
    let areas = body.split_evenly((fig.panels.len(), 1));
    for (panel, area) in fig.panels.iter().zip(areas) {
        let y = panel.y_range.unwrap_or_else(|| data_range(&panel.series));
        let mut chart = ChartBuilder::on(&area)
            .caption(panel.title.clone(), ("sans-serif", 22))
            .margin(10)
            .x_label_area_size(48)
            .y_label_area_size(90)
            .build_cartesian_2d(fig.x_range.0..fig.x_range.1, y.0..y.1)
            .map_err(err)?;
        let span = (y.1 - y.0).abs().max(1e-300);
        let decimals = (2 - span.log10().floor() as i32).clamp(0, 8) as usize;
        let y_tick = |v: &f64| tick_label(*v, decimals);
        chart
            .configure_mesh()
            .y_label_formatter(&y_tick)
            .x_desc("time from line 101 (s)")
            .y_desc(panel.y_label.clone())
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        // Observed first, then calculated on top, as in the thesis.
        let mut order: Vec<&Series> = panel.series.iter().collect();
        order.sort_by_key(|s| match s.style {
            // The augmented model under the recording: where they agree the
            // thinner blue line stays visible on the wider green one.
            Style::Filled => 0,
            Style::Augmented => 1,
            Style::Observed => 2,
            Style::Calculated => 3,
        });
        for s in order {
            let (color, dashed) = style_color(s.style);
            let width = match s.style {
                Style::Filled => 1,
                Style::Augmented => 4,
                _ => 2,
            };
            for piece in pieces(&s.points, fig.x_range, y) {
                if dashed {
                    chart
                        .draw_series(DashedLineSeries::new(piece, 7, 5, color.stroke_width(width)))
                        .map_err(err)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(piece, color.stroke_width(width)))
                        .map_err(err)?;
                }
            }
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// A tick label with `decimals` decimals, never "-0.0".
fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

fn style_color(s: Style) -> (RGBAColor, bool) {
    match s {
        Style::Observed => (OBSERVED.mix(0.85), false),
        Style::Calculated => (CALCULATED.mix(0.9), true),
        Style::Augmented => (AUGMENTED.mix(0.9), false),
        Style::Filled => (RGBColor(150, 150, 150).mix(0.9), false),
    }
}

/// Render `fig` into `dir` in each format; returns the files written.
pub fn render(fig: &Figure, dir: &Path, formats: &[Format]) -> anyhow::Result<Vec<PathBuf>> {
    register_font();
    let height = TITLE_HEIGHT + PANEL_HEIGHT * fig.panels.len().max(1) as u32;
    let mut out = Vec::new();
    for f in formats {
        let path = dir.join(format!("{}.{}", fig.stem, f.ext()));
        match f {
            Format::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
                    draw(root, fig).with_context(|| format!("cannot draw {}", path.display()))?;
                }
                crate::io::atomic_write(&path, svg.as_bytes())
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Format::Png => {
                // Render to a temporary file beside the target, then rename.
                let tmp = dir.join(format!(".{}.{}.tmp.png", fig.stem, std::process::id()));
                {
                    let root = BitMapBackend::new(&tmp, (WIDTH, height)).into_drawing_area();
                    draw(root, fig).with_context(|| format!("cannot draw {}", path.display()))?;
                }
                std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
        out.push(path);
    }
    Ok(out)
}
