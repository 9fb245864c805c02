//! Text in the figures: titles, panel captions and legends.
//!
//! plotters' `ab_glyph` path draws each glyph at the pen position without
//! its left bearing, so a combining mark (q̈ is `q` + U+0308, a glyph with
//! no advance whose outline lies left of the pen) lands beside its letter
//! or outside the image. In PNGs this module draws the text itself, glyph
//! by glyph with the bundled DejaVu Sans: every glyph at its own outline
//! bounds, and a combining mark centred over the letter before it and
//! raised clear of it (DejaVu places its marks for x-height letters; θ is
//! taller). In SVGs the text stays text, and the browser's shaper places
//! the marks.

use ab_glyph::{Font, FontRef, OutlinedGlyph, PxScale, ScaleFont, point};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::OnceLock;

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(include_bytes!("DejaVuSans.ttf")).expect("the bundled font parses"))
}

/// Whether `c` is a combining mark (drawn over the character before it).
pub fn is_mark(c: char) -> bool {
    matches!(c as u32, 0x0300..=0x036F | 0x1AB0..=0x1AFF | 0x1DC0..=0x1DFF | 0x20D0..=0x20FF | 0xFE20..=0xFE2F)
}

/// A laid-out line of text: glyph outlines in pixels relative to the top
/// left of the line's box (the box is `size` tall, its baseline at the
/// font's ascent), and the advance width.
pub struct Line {
    /// The outlines, one per visible glyph, in the order of the text.
    pub glyphs: Vec<(char, OutlinedGlyph)>,
    /// Advance width (px).
    pub width: f32,
    /// Ascent: the baseline's distance below the top of the box (px).
    pub ascent: f32,
}

/// Lay out `text` at `size` px (plotters' font size: ascent − descent).
pub fn layout(text: &str, size: f32) -> Line {
    let f = font().as_scaled(PxScale::from(size));
    let ascent = f.ascent();
    let gap = 0.06 * size;
    let mut pen = 0.0f32;
    let mut prev = None;
    // The bounds (min x, min y, max x) of the last letter, or of the last
    // mark stacked on it, for the next mark.
    let mut base: Option<(f32, f32, f32)> = None;
    let mut glyphs = Vec::new();
    for c in text.chars() {
        let id = f.glyph_id(c);
        if is_mark(c)
            && let Some((x0, top, x1)) = base
        {
            let probe = f.outline_glyph(id.with_scale_and_position(PxScale::from(size), point(0.0, ascent)));
            if let Some(probe) = probe {
                let b = probe.px_bounds();
                let dx = 0.5 * (x0 + x1) - 0.5 * (b.min.x + b.max.x);
                let dy = ((top - gap) - b.max.y).min(0.0);
                let g = id.with_scale_and_position(PxScale::from(size), point(dx, ascent + dy));
                if let Some(o) = f.outline_glyph(g) {
                    let nb = o.px_bounds();
                    base = Some((x0, nb.min.y, x1));
                    glyphs.push((c, o));
                }
            }
            continue;
        }
        if let Some(p) = prev {
            pen += f.kern(p, id);
        }
        let g = id.with_scale_and_position(PxScale::from(size), point(pen, ascent));
        match f.outline_glyph(g) {
            Some(o) => {
                let b = o.px_bounds();
                base = Some((b.min.x, b.min.y, b.max.x));
                glyphs.push((c, o));
            }
            None => base = None,
        }
        pen += f.h_advance(id);
        prev = Some(id);
    }
    Line {
        glyphs,
        width: pen,
        ascent,
    }
}

/// The advance width of `text` at `size` (px).
pub fn width(text: &str, size: f64) -> f64 {
    layout(text, size as f32).width as f64
}

/// Every covered pixel of `text` at `size`: (x, y, coverage 0–1), relative
/// to the top left of its box.
pub fn rasterize(text: &str, size: f32, mut pixel: impl FnMut(i32, i32, f32)) {
    for (_, o) in layout(text, size).glyphs {
        let b = o.px_bounds();
        o.draw(|x, y, c| pixel(b.min.x as i32 + x as i32, b.min.y as i32 + y as i32, c));
    }
}

/// Horizontal alignment of a line of text at its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// The anchor is the left end.
    Left,
    /// The anchor is the middle.
    Center,
}

/// Draw `text` with the top of its box at `at.1` and aligned at `at.0`:
/// pixel by pixel when `raster` (PNG), as SVG text otherwise, with the same
/// baseline in both.
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    at: (i32, i32),
    size: f64,
    color: RGBColor,
    align: Align,
    raster: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let line = layout(text, size as f32);
    if raster {
        let x0 = match align {
            Align::Left => at.0,
            Align::Center => at.0 - (line.width / 2.0).round() as i32,
        };
        for (_, o) in &line.glyphs {
            let b = o.px_bounds();
            let mut px = Vec::new();
            o.draw(|x, y, c| px.push((b.min.x as i32 + x as i32, b.min.y as i32 + y as i32, c)));
            for (x, y, c) in px {
                if c > 0.0 {
                    area.draw_pixel((x0 + x, at.1 + y), &color.mix(c.min(1.0) as f64))?;
                }
            }
        }
        Ok(())
    } else {
        // plotters' SVG text: font-size = size / 1.24, baseline 0.76 em below y.
        let y = at.1 + (line.ascent as f64 - 0.76 * size / 1.24).round() as i32;
        let h = match align {
            Align::Left => HPos::Left,
            Align::Center => HPos::Center,
        };
        area.draw(&Text::new(
            text.to_string(),
            (at.0, y),
            ("sans-serif", size)
                .into_font()
                .color(&color)
                .pos(Pos::new(h, VPos::Top)),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds(l: &Line, c: char) -> ab_glyph::Rect {
        l.glyphs
            .iter()
            .find(|(g, _)| *g == c)
            .map(|(_, o)| o.px_bounds())
            .unwrap()
    }

    /// The diaeresis of q̈ and θ̈ sits over its letter, clear of it, and
    /// the next letter is not pushed aside.
    #[test]
    fn combining_marks_sit_over_their_letter() {
        for base in ['q', 'θ', 'x'] {
            let text = format!("{base}\u{308}1");
            let l = layout(&text, 26.0);
            let b = bounds(&l, base);
            let m = bounds(&l, '\u{308}');
            let cx = 0.5 * (m.min.x + m.max.x);
            assert!(cx > b.min.x && cx < b.max.x, "{base}: mark centre {cx} outside {:?}", b);
            assert!(
                (cx - 0.5 * (b.min.x + b.max.x)).abs() <= 1.5,
                "{base}: mark not centred"
            );
            assert!(m.max.y <= b.min.y, "{base}: mark {m:?} overlaps its letter {b:?}");
            // Over a tall letter the mark may rise a little above the ascent
            // (the callers leave room above the line).
            assert!(m.min.y >= -0.2 * 26.0, "{base}: mark {m:?} far above the box");
            let plain = layout(&format!("{base}1"), 26.0);
            assert_eq!(l.width, plain.width, "{base}: a mark has no advance");
        }
    }

    /// A dot above (U+0307) works the same way, and stacked marks stack.
    #[test]
    fn dots_and_stacks() {
        let l = layout("q\u{307}\u{308}", 26.0);
        let marks: Vec<_> = l
            .glyphs
            .iter()
            .filter(|(c, _)| is_mark(*c))
            .map(|(_, o)| o.px_bounds())
            .collect();
        assert_eq!(marks.len(), 2);
        assert!(marks[1].max.y <= marks[0].min.y, "the second mark is above the first");
    }

    /// Rasterized pixels cover the mark's place: above the letter's top.
    #[test]
    fn rasterized_mark_is_drawn() {
        let l = layout("θ\u{308}", 26.0);
        let top = bounds(&l, 'θ').min.y as i32;
        let mut above = 0;
        rasterize("θ\u{308}", 26.0, |_, y, c| {
            if y < top && c > 0.5 {
                above += 1;
            }
        });
        assert!(above >= 4, "only {above} pixels above θ");
        assert!(layout("θ", 26.0).glyphs.len() == 1);
    }
}
