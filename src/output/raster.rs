//! PNG rendering of a [`Scene`] with tiny-skia and the built-in 8×8 bitmap
//! font of `font8x8` (public domain), so no system font is needed.

use crate::output::plot::{Anchor, Color, Scene, Shape};
use font8x8::{UnicodeFonts, BASIC_FONTS, GREEK_FONTS, LATIN_FONTS};
use std::io::{self, Write};
use tiny_skia::{
    FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform,
};

fn paint(c: Color) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c.0, c.1, c.2, 255);
    p.anti_alias = true;
    p
}

fn glyph(c: char) -> [u8; 8] {
    let c = match c {
        '−' | '–' | '—' => '-',
        '…' => '~',
        '·' | '×' => '*',
        c => c,
    };
    BASIC_FONTS
        .get(c)
        .or_else(|| LATIN_FONTS.get(c))
        .or_else(|| GREEK_FONTS.get(c))
        .or_else(|| BASIC_FONTS.get('?'))
        .unwrap_or([0; 8])
}

/// Render `scene` at `scale` device pixels per scene pixel and write a PNG.
pub fn write_png(w: &mut impl Write, scene: &Scene, scale: f32) -> io::Result<()> {
    let s = scale.max(0.1);
    let width = (scene.width as f32 * s).ceil().max(1.0) as u32;
    let height = (scene.height as f32 * s).ceil().max(1.0) as u32;
    let mut pix = Pixmap::new(width, height)
        .ok_or_else(|| io::Error::other(format!("cannot allocate a {width}×{height} image")))?;
    pix.fill(tiny_skia::Color::WHITE);
    let tf = Transform::from_scale(s, s);
    for shape in &scene.shapes {
        match shape {
            Shape::Polyline {
                points,
                color,
                width,
                dashed,
            } => {
                let mut pb = PathBuilder::new();
                for (i, p) in points.iter().enumerate() {
                    if i == 0 {
                        pb.move_to(p[0] as f32, p[1] as f32);
                    } else {
                        pb.line_to(p[0] as f32, p[1] as f32);
                    }
                }
                if let Some(path) = pb.finish() {
                    let stroke = Stroke {
                        width: *width as f32,
                        line_cap: LineCap::Round,
                        line_join: LineJoin::Round,
                        dash: if *dashed {
                            StrokeDash::new(vec![6.0, 4.0], 0.0)
                        } else {
                            None
                        },
                        ..Stroke::default()
                    };
                    pix.stroke_path(&path, &paint(*color), &stroke, tf, None);
                }
            }
            Shape::Rect {
                at,
                size,
                stroke,
                fill,
            } => {
                if let Some(r) =
                    Rect::from_xywh(at[0] as f32, at[1] as f32, size[0] as f32, size[1] as f32)
                {
                    if let Some(f) = fill {
                        pix.fill_rect(r, &paint(*f), tf, None);
                    }
                    if let Some(c) = stroke {
                        let path = PathBuilder::from_rect(r);
                        pix.stroke_path(&path, &paint(*c), &Stroke::default(), tf, None);
                    }
                }
            }
            Shape::Circle { at, r, fill } => {
                if let Some(path) = PathBuilder::from_circle(at[0] as f32, at[1] as f32, *r as f32)
                {
                    pix.fill_path(&path, &paint(*fill), FillRule::Winding, tf, None);
                }
            }
            Shape::Text {
                at,
                text,
                size,
                anchor,
                vertical,
                color,
            } => draw_text(&mut pix, s, *at, text, *size, *anchor, *vertical, *color),
        }
    }
    let bytes = pix.encode_png().map_err(io::Error::other)?;
    w.write_all(&bytes)
}

/// Blit `text` with the 8×8 font. One font pixel is a whole number of
/// device pixels chosen so that a character advances about 0.6 em, like
/// the proportional font of the SVG (best at `scale` ≈ 2).
#[allow(clippy::too_many_arguments)]
fn draw_text(
    pix: &mut Pixmap,
    scale: f32,
    at: [f64; 2],
    text: &str,
    size: f64,
    anchor: Anchor,
    vertical: bool,
    color: Color,
) {
    let cell = (0.075 * size as f32 * scale).round().max(1.0);
    let n = text.chars().count() as f32;
    let advance = 8.0 * cell;
    let len = n * advance;
    let offset = match anchor {
        Anchor::Start => 0.0,
        Anchor::Middle => -len / 2.0,
        Anchor::End => -len,
    };
    let (ax, ay) = (at[0] as f32 * scale, at[1] as f32 * scale);
    let p = paint(color);
    for (k, c) in text.chars().enumerate() {
        let g = glyph(c);
        let along = offset + k as f32 * advance;
        for (row, bits) in g.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                // Glyph cell (col, row) with the baseline at row 7.
                let u = along + col as f32 * cell;
                let v = (row as f32 - 7.0) * cell;
                let (x, y) = if vertical {
                    (ax + v, ay - u - cell)
                } else {
                    (ax + u, ay + v - cell)
                };
                if let Some(r) = Rect::from_xywh(x, y, cell, cell) {
                    pix.fill_rect(r, &p, Transform::identity(), None);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::plot::{line_chart, Chart, Panel, Series};

    #[test]
    fn png_has_signature_and_size() {
        let chart = Chart {
            title: "t".into(),
            x_label: "t [s]".into(),
            panels: vec![Panel {
                y_label: "y".into(),
                series: vec![Series {
                    label: "a".into(),
                    x: vec![0.0, 1.0, 2.0],
                    y: vec![0.0, 1.0, 0.5],
                    dashed: false,
                }],
            }],
        };
        let scene = line_chart(&chart);
        let mut buf = Vec::new();
        write_png(&mut buf, &scene, 1.0).unwrap();
        assert_eq!(&buf[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let w = u32::from_be_bytes([buf[16], buf[17], buf[18], buf[19]]);
        let h = u32::from_be_bytes([buf[20], buf[21], buf[22], buf[23]]);
        assert_eq!(w, scene.width.ceil() as u32);
        assert_eq!(h, scene.height.ceil() as u32);
    }

    #[test]
    fn text_darkens_pixels() {
        let scene = Scene {
            width: 40.0,
            height: 20.0,
            title: String::new(),
            shapes: vec![Shape::Text {
                at: [2.0, 14.0],
                text: "H".into(),
                size: 8.0,
                anchor: Anchor::Start,
                vertical: false,
                color: Color::BLACK,
            }],
        };
        let mut pix = Pixmap::new(40, 20).unwrap();
        pix.fill(tiny_skia::Color::WHITE);
        if let Shape::Text { at, text, size, .. } = &scene.shapes[0] {
            draw_text(
                &mut pix,
                1.0,
                *at,
                text,
                *size,
                Anchor::Start,
                false,
                Color::BLACK,
            );
        }
        let dark = pix.pixels().iter().filter(|p| p.red() < 128).count();
        // 'H' in font8x8 has 2 columns × 7 rows + a 4-pixel bar (≈ 16 px).
        assert!((10..=30).contains(&dark), "{dark}");
    }
}
