//! Figures in the thesis's style: every run overlaid, observed in solid
//! blue, calculated in dashed red, time in seconds from line 101. A figure
//! is a stack of panels; it is rendered to PNG and SVG by the same code.
//!
//! One file per figure family: [`chapter4`] (the observed-vs-calculated
//! figures 4.3–4.14) and, as later analyses land, their own files. A
//! diagnosis draws its own figures with these panels
//! (`diagnose::report::figures`): `plot` knows no diagnosis.

pub mod alternate;
pub mod audit;
pub mod chapter4;
pub mod sweep;
pub mod text;
pub mod thrust;
pub mod thrust_fit;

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
    /// Blue circles, not joined: one value per category (a run).
    ObservedPoints,
    /// Red circles, not joined.
    CalculatedPoints,
    /// Green circles, not joined.
    AugmentedPoints,
    /// Thin black vertical bars: the points come in pairs (x, low), (x,
    /// high), each pair followed by a NaN point.
    ErrorBar,
}

impl Style {
    /// Whether the style draws markers, not lines.
    pub fn is_points(self) -> bool {
        matches!(
            self,
            Style::ObservedPoints | Style::CalculatedPoints | Style::AugmentedPoints
        )
    }
    /// The line style whose colour a point style takes.
    fn hue(self) -> Style {
        match self {
            Style::ObservedPoints => Style::Observed,
            Style::CalculatedPoints => Style::Calculated,
            Style::AugmentedPoints => Style::Augmented,
            s => s,
        }
    }
}

/// One line; NaN points break it.
#[derive(Debug, Clone)]
pub struct Series {
    /// (t, value).
    pub points: Vec<(f64, f64)>,
    /// Style.
    pub style: Style,
    /// The run it belongs to (an index into [`Figure::runs`]): its shade of
    /// the style's hue, light for the first run to dark for the last. None
    /// for the style's one colour.
    pub run: Option<usize>,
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
    /// x-axis label; `None` for the time from the alignment line.
    pub x_label: Option<String>,
    /// The runs overlaid, in the order of their shades (empty when the
    /// series are not told apart by run).
    pub runs: Vec<String>,
    /// Names of the categories at x = 1, 2, … (a figure of one value per
    /// run); empty for a numeric x axis.
    pub x_ticks: Vec<String>,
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

/// Pixels between the top of a panel and its chart, for the caption.
const CAPTION_HEIGHT: u32 = 34;

/// How a legend entry's sample is drawn: a line of the style's colour, in
/// the run shades when the figure has them, dashed for the calculated.
fn legend_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: Style,
    runs: usize,
    (x, y): (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (_, dashed) = style_color(style, None, 0);
    if style.is_points() || style == Style::ErrorBar {
        let c = style_color(style, None, 0).0;
        if style == Style::ErrorBar {
            area.draw(&PathElement::new(
                vec![(x + 18, y - 9), (x + 18, y + 9)],
                c.stroke_width(2),
            ))?;
        } else {
            area.draw(&Circle::new((x + 18, y), POINT_RADIUS, c.filled()))?;
        }
        return Ok(());
    }
    let n = if style == Style::Filled { 1 } else { runs.max(1) };
    let color = |k: usize| {
        style_color(
            style,
            if n > 1 {
                Some(k * (runs - 1) / (n - 1).max(1))
            } else {
                None
            },
            runs,
        )
        .0
    };
    if style == Style::Filled {
        area.draw(&PathElement::new(
            vec![(x, y), (x + 36, y)],
            color(0).stroke_width(FILLED_WIDTH),
        ))?;
        for k in [x + 6, x + 30] {
            area.draw(&Circle::new((k, y), FILLED_MARK, color(0).filled()))?;
        }
        return Ok(());
    }
    if dashed {
        for k in 0..3 {
            let c = color(k * (n - 1) / 2);
            area.draw(&PathElement::new(
                vec![(x + k as i32 * 14, y), (x + k as i32 * 14 + 8, y)],
                c.stroke_width(3),
            ))?;
        }
    } else {
        // One piece per shade, light to dark.
        let w = 36.0 / n as f64;
        for k in 0..n {
            let x0 = x + (k as f64 * w).round() as i32;
            let x1 = x + ((k + 1) as f64 * w).round() as i32;
            area.draw(&PathElement::new(vec![(x0, y), (x1, y)], color(k).stroke_width(3)))?;
        }
    }
    Ok(())
}

/// Radius of a point style's marker (px).
const POINT_RADIUS: i32 = 6;

/// Stroke width and marker radius of a filled-in gap (a vision dropout).
const FILLED_WIDTH: u32 = 3;
const FILLED_MARK: i32 = 3;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
    raster: bool,
    x_label: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("drawing failed: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (title_area, body) = root.split_vertically(TITLE_HEIGHT);
    text::draw(
        &title_area,
        &fig.title,
        (20, 10),
        26.0,
        BLACK,
        text::Align::Left,
        raster,
    )
    .map_err(err)?;
    // Legend in the title bar, right-aligned, each entry as wide as its
    // text; then, when runs are told apart, which shade is which run.
    let mut entries: Vec<(Option<Style>, String)> = fig.legend.iter().map(|(s, t)| (Some(*s), t.clone())).collect();
    let runs = fig.runs.len();
    if runs > 1 {
        entries.push((
            None,
            format!("shade: {} light … {} dark", fig.runs[0], fig.runs[runs - 1]),
        ));
    }
    let widths: Vec<i32> = entries
        .iter()
        .map(|(s, t)| text::width(t, 20.0).ceil() as i32 + if s.is_some() { 44 } else { 0 } + 30)
        .collect();
    let total: i32 = widths.iter().sum::<i32>() - 30;
    let mut lx = (WIDTH as i32 - 20 - total).max(20);
    let y = 62;
    for ((style, label), width) in entries.iter().zip(&widths) {
        let mut tx = lx;
        if let Some(style) = style {
            legend_sample(&title_area, *style, runs, (lx, y)).map_err(err)?;
            tx += 44;
        }
        text::draw(&title_area, label, (tx, y - 12), 20.0, BLACK, text::Align::Left, raster).map_err(err)?;
        lx += width;
    }
    let areas = body.split_evenly((fig.panels.len(), 1));
    for (panel, area) in fig.panels.iter().zip(areas) {
        let y = panel.y_range.unwrap_or_else(|| data_range(&panel.series));
        let (caption, area) = area.split_vertically(CAPTION_HEIGHT);
        let cx = caption.dim_in_pixel().0 as i32 / 2;
        text::draw(
            &caption,
            &panel.title,
            (cx, 8),
            22.0,
            BLACK,
            text::Align::Center,
            raster,
        )
        .map_err(err)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            .margin_top(2)
            .x_label_area_size(48)
            .y_label_area_size(90)
            .build_cartesian_2d(fig.x_range.0..fig.x_range.1, y.0..y.1)
            .map_err(err)?;
        let span = (y.1 - y.0).abs().max(1e-300);
        let decimals = (2 - span.log10().floor() as i32).clamp(0, 8) as usize;
        let y_tick = |v: &f64| tick_label(*v, decimals);
        let x_tick = |v: &f64| {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 1.0 && (k as usize) <= fig.x_ticks.len() {
                fig.x_ticks[k as usize - 1].clone()
            } else {
                String::new()
            }
        };
        let mut mesh = chart.configure_mesh();
        if !fig.x_ticks.is_empty() {
            mesh.x_labels(fig.x_ticks.len() + 2).x_label_formatter(&x_tick);
        }
        mesh.y_label_formatter(&y_tick)
            .x_desc(fig.x_label.clone().unwrap_or_else(|| x_label.to_string()))
            .y_desc(panel.y_label.clone())
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        // Observed first, then calculated on top, as in the thesis; the
        // filled-in gaps over the recording they interrupt.
        let mut order: Vec<&Series> = panel.series.iter().collect();
        order.sort_by_key(|s| match s.style {
            // The augmented model under the recording: where they agree the
            // thinner blue line stays visible on the wider green one.
            Style::Augmented => 0,
            Style::Observed => 1,
            Style::Filled => 2,
            Style::Calculated => 3,
            Style::ErrorBar => 4,
            Style::ObservedPoints | Style::CalculatedPoints | Style::AugmentedPoints => 5,
        });
        for s in order {
            let (color, dashed) = style_color(s.style, s.run, runs);
            let width = match s.style {
                Style::Filled => FILLED_WIDTH,
                Style::Augmented => 4,
                _ => 2,
            };
            if s.style.is_points() {
                let inside = s
                    .points
                    .iter()
                    .filter(|(t, v)| t.is_finite() && v.is_finite() && *v >= y.0 && *v <= y.1)
                    .map(|p| Circle::new(*p, POINT_RADIUS, color.filled()));
                chart.draw_series(inside).map_err(err)?;
                continue;
            }
            for piece in pieces(&s.points, fig.x_range, y) {
                if s.style == Style::Filled {
                    // A gap is a few lines: mark its filled points so it shows.
                    // (The piece has one recorded neighbour each side.)
                    let inner = if piece.len() > 2 {
                        &piece[1..piece.len() - 1]
                    } else {
                        &piece[..]
                    };
                    chart
                        .draw_series(inner.iter().map(|p| Circle::new(*p, FILLED_MARK, color.filled())))
                        .map_err(err)?;
                }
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

/// The light and dark ends of each style's hue family (RGB).
fn family(s: Style) -> ([u8; 3], [u8; 3]) {
    match s {
        Style::Observed => ([140, 180, 245], [0, 35, 140]),
        Style::Calculated => ([250, 150, 135], [135, 0, 0]),
        Style::Augmented => ([140, 215, 155], [0, 95, 30]),
        Style::Filled => ([90, 90, 90], [90, 90, 90]),
        other => family(other.hue()),
    }
}

/// The colour of a style, and whether it is dashed: the style's one colour,
/// or run `run` of `runs`' shade of its hue family (light to dark).
pub fn style_color(s: Style, run: Option<usize>, runs: usize) -> (RGBAColor, bool) {
    if s == Style::ErrorBar {
        return (RGBColor(40, 40, 40).mix(0.8), false);
    }
    let s = s.hue();
    let dashed = s == Style::Calculated;
    let one = match s {
        Style::Observed => OBSERVED.mix(0.85),
        Style::Calculated => CALCULATED.mix(0.9),
        Style::Augmented => AUGMENTED.mix(0.9),
        Style::Filled => RGBColor(90, 90, 90).mix(0.9),
        _ => RGBColor(40, 40, 40).mix(0.8),
    };
    match run {
        Some(k) if runs > 1 && s != Style::Filled => {
            let t = k.min(runs - 1) as f64 / (runs - 1) as f64;
            let (lo, hi) = family(s);
            let c = |i: usize| (lo[i] as f64 + t * (hi[i] as f64 - lo[i] as f64)).round() as u8;
            (RGBColor(c(0), c(1), c(2)).mix(0.9), dashed)
        }
        _ => (one, dashed),
    }
}

/// The x axis of the figures' time panels.
pub const TIME_AXIS: &str = "time from the alignment line (s)";

/// Render `fig` into `dir` in each format; returns the files written.
pub fn render(fig: &Figure, dir: &Path, formats: &[Format]) -> anyhow::Result<Vec<PathBuf>> {
    render_with_x_label(fig, dir, formats, TIME_AXIS)
}

/// [`render`] with another label of the x axis (e.g. a time from another
/// alignment than line 101).
pub fn render_with_x_label(
    fig: &Figure,
    dir: &Path,
    formats: &[Format],
    x_label: &str,
) -> anyhow::Result<Vec<PathBuf>> {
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
                    draw(root, fig, false, x_label).with_context(|| format!("cannot draw {}", path.display()))?;
                }
                crate::io::atomic_write(&path, svg.as_bytes())
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Format::Png => {
                // Render to a temporary file beside the target, then rename.
                let tmp = dir.join(format!(".{}.{}.tmp.png", fig.stem, std::process::id()));
                {
                    let root = BitMapBackend::new(&tmp, (WIDTH, height)).into_drawing_area();
                    draw(root, fig, true, x_label).with_context(|| format!("cannot draw {}", path.display()))?;
                }
                std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs are told apart: each run its own shade, within the style's hue
    /// (observed blue, calculated red), light to dark.
    #[test]
    fn runs_have_their_own_shades() {
        let n = 10;
        for style in [Style::Observed, Style::Calculated] {
            let shades: Vec<RGBAColor> = (0..n).map(|k| style_color(style, Some(k), n).0).collect();
            for w in shades.windows(2) {
                assert_ne!(w[0].rgb(), w[1].rgb(), "{style:?}: two runs share a shade");
            }
            let lum = |c: &RGBAColor| {
                let (r, g, b) = c.rgb();
                r as u32 + g as u32 + b as u32
            };
            assert!(lum(&shades[0]) > lum(&shades[n - 1]), "{style:?}: first run lighter");
            for c in &shades {
                let (r, _, b) = c.rgb();
                match style {
                    Style::Observed => assert!(b > r, "observed stays blue"),
                    _ => assert!(r > b, "calculated stays red"),
                }
            }
        }
        assert!(style_color(Style::Calculated, Some(3), n).1, "calculated is dashed");
        assert_eq!(style_color(Style::Observed, None, 0).0.rgb(), OBSERVED.rgb());
    }
}
