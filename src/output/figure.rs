//! Figures drawn with the `plotters` crate, written as SVG ([`write_svg`])
//! or PNG ([`write_png`]) from one drawing routine ([`Figure::draw`]).
//!
//! Text is measured, and in PNGs drawn, with DejaVu Sans (Bitstream Vera
//! licence, bytes shipped by the `dejavu` crate), registered with plotters
//! as `sans-serif`: no system font is looked up. SVGs name the family
//! `sans-serif`, which a browser resolves to its own sans-serif face.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::io::{self, Write};
use std::sync::OnceLock;

/// Line colours, in series order (Tableau 10).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Dark grey for axes and text.
pub const AXIS: RGBColor = RGBColor(60, 60, 60);
/// Light grey for grid lines.
pub const GRID: RGBColor = RGBColor(225, 225, 225);

/// The font family every figure uses (registered by [`ensure_font`]).
pub const FAMILY: &str = "sans-serif";

/// Register the embedded DejaVu Sans with plotters (once per process).
pub fn ensure_font() -> io::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(io::Error::other(
            "the embedded DejaVu Sans font did not load",
        ))
    }
}

/// Something drawable at any resolution: `scale` multiplies every length
/// (fonts, margins, line widths) of the 1× layout.
pub trait Figure {
    /// Size \[px\] at scale 1.
    fn size(&self) -> (u32, u32);
    /// Draw on `root`, whose size is [`Figure::size`] × `scale`.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        scale: f64,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

fn draw_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> io::Error {
    io::Error::other(format!("drawing failed: {e}"))
}

/// `fig` as an SVG document.
pub fn svg_string(fig: &impl Figure) -> io::Result<String> {
    ensure_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size()).into_drawing_area();
        fig.draw(&root, 1.0).map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(s)
}

/// Write `fig` as an SVG document.
pub fn write_svg(w: &mut impl Write, fig: &impl Figure) -> io::Result<()> {
    w.write_all(svg_string(fig)?.as_bytes())
}

/// Write `fig` as an 8-bit RGB PNG at `scale` device pixels per 1× pixel.
pub fn write_png(w: &mut impl Write, fig: &impl Figure, scale: f64) -> io::Result<()> {
    ensure_font()?;
    let s = scale.clamp(0.25, 8.0);
    let (w1, h1) = fig.size();
    let (width, height) = (
        (f64::from(w1) * s).round().max(1.0) as u32,
        (f64::from(h1) * s).round().max(1.0) as u32,
    );
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        fig.draw(&root, s).map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    let mut enc = png::Encoder::new(&mut *w, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut out = enc.write_header().map_err(io::Error::other)?;
    out.write_image_data(&buf).map_err(io::Error::other)?;
    out.finish().map_err(io::Error::other)
}

/// Fill `root` white, centre `title` in a band `title_h` \[px at 1×\] high
/// at its top, and return the area below the band.
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    title_h: f64,
    s: f64,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (band, body) = root.split_vertically(px(title_h, s));
    let (tw, th) = band.dim_in_pixel();
    band.draw(&Text::new(
        title.to_string(),
        ((tw / 2) as i32, (th / 2) as i32),
        font(20.0, s, AXIS).pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    Ok(body)
}

/// A text style of `size` \[px at 1×\] in the figure font.
pub fn font(size: f64, scale: f64, color: RGBColor) -> TextStyle<'static> {
    let mut t = TextStyle::from((FAMILY, size * scale).into_font());
    t.color = color.to_backend_color();
    t
}

/// `v` px at 1× scaled, rounded to whole device pixels (at least 1).
pub fn px(v: f64, scale: f64) -> i32 {
    (v * scale).round().max(1.0) as i32
}

/// The "nice" number closest to `x > 0`: 1, 2, 5 or 10 times a power of
/// ten (Heckbert, *Graphics Gems*, 1990).
pub fn nice_number(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let base = 10f64.powf(x.log10().floor());
    let f = x / base;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.0 {
        2.0
    } else if f < 7.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// The smallest of 1, 2, 5 × 10ⁿ not below `x > 0` (the step plotters
/// takes for an axis of `span` with at most `n` labels is this of `span/n`).
pub fn nice_ceil(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let base = 10f64.powf(x.log10().floor());
    let f = x / base;
    let nice = if f <= 1.0 + 1e-9 {
        1.0
    } else if f <= 2.0 + 1e-9 {
        2.0
    } else if f <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// Label of tick value `v` on an axis spanning `span` with at most `n`
/// labels: as many decimals as the tick step needs, scientific notation
/// for very large or small steps; `-0` prints as `0`.
pub fn format_tick(v: f64, span: f64, n: usize) -> String {
    let step = nice_ceil(span.abs() / n.max(1) as f64);
    let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
    let e = (step.log10() + 1e-9).floor();
    if !(-4.0..=5.0).contains(&e) {
        if v == 0.0 {
            return "0".into();
        }
        let prec = (v.abs().log10().floor() - e).max(0.0) as usize;
        return format!("{v:.prec$e}");
    }
    let decimals = if e < 0.0 { (-e) as usize } else { 0 };
    format!("{v:.decimals$}")
}

/// A time for a label: at most 4 significant digits, no trailing zeros.
pub fn short(t: f64) -> String {
    if t == 0.0 || !t.is_finite() {
        return format!("{t}");
    }
    let digits = (3 - t.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{t:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `[lo, hi]` of the finite values, if any.
pub fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Evenly spread indices into `0..n`, at most `max`, first and last kept.
pub fn pick_frames(n: usize, max: usize) -> Vec<usize> {
    if n == 0 || max == 0 {
        return Vec::new();
    }
    if n <= max {
        return (0..n).collect();
    }
    if max == 1 {
        return vec![n - 1];
    }
    let mut out: Vec<usize> = (0..max)
        .map(|k| ((k as f64) * (n - 1) as f64 / (max - 1) as f64).round() as usize)
        .collect();
    out.dedup();
    out
}

/// A legend drawn in its own area (never over data): one row per entry, a
/// line sample (dashed if asked) and the label, from the area's top left.
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, bool)],
    top: f64,
    scale: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let style = font(15.0, scale, AXIS);
    for (i, (label, color, dashed)) in entries.iter().enumerate() {
        let y = px(top + 10.0 + 20.0 * i as f64, scale);
        let (x0, x1) = (px(8.0, scale), px(34.0, scale));
        let line_style = color.stroke_width(px(2.2, scale) as u32);
        if *dashed {
            let gap = px(4.0, scale);
            let mut x = x0;
            while x < x1 {
                let e = (x + gap).min(x1);
                area.draw(&PathElement::new(vec![(x, y), (e, y)], line_style))?;
                x += 2 * gap;
            }
        } else {
            area.draw(&PathElement::new(vec![(x0, y), (x1, y)], line_style))?;
        }
        area.draw(&Text::new(
            label.clone(),
            (px(40.0, scale), y),
            style.pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// Width \[px at 1×\] a legend of these labels needs.
pub fn legend_width(labels: impl Iterator<Item = String>) -> f64 {
    // Measured with the embedded font where it is available; a generous
    // 0.62 em per character otherwise.
    let style = (FAMILY, 15.0).into_font();
    let widest = labels
        .map(|l| {
            style
                .box_size(&l)
                .map_or(l.chars().count() as f64 * 15.0 * 0.62, |(w, _)| {
                    f64::from(w)
                })
        })
        .fold(0.0, f64::max);
    (widest + 52.0).ceil()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_numbers_and_ticks() {
        approx::assert_abs_diff_eq!(nice_number(0.13), 0.1, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(nice_number(2.6), 2.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(nice_number(4.0), 5.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(nice_number(8.0), 10.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(nice_ceil(0.0714), 0.1, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(nice_ceil(0.2), 0.2, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(nice_ceil(0.17), 0.2, epsilon = 1e-15);
        // span 0.5 in at most 7 labels: step 0.1, one decimal
        assert_eq!(format_tick(0.30000000000000004, 0.5, 7), "0.3");
        assert_eq!(format_tick(-1e-17, 0.5, 7), "0.0");
        assert_eq!(format_tick(2.0e-6, 8e-6, 8), "2e-6");
        assert_eq!(format_tick(0.0, 4e8, 7), "0");
        assert_eq!(format_tick(3e8, 4e8, 7), "3e8");
        assert_eq!(format_tick(1500.0, 8000.0, 8), "1500");
    }

    #[test]
    fn frames_are_spread_with_both_ends() {
        assert_eq!(pick_frames(5, 10), vec![0, 1, 2, 3, 4]);
        assert_eq!(pick_frames(11, 3), vec![0, 5, 10]);
        assert_eq!(pick_frames(0, 3), Vec::<usize>::new());
        assert_eq!(pick_frames(4, 1), vec![3]);
    }

    #[test]
    fn short_times() {
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(1.0 / 3.0), "0.3333");
        assert_eq!(short(12.5), "12.5");
        assert_eq!(short(0.0), "0");
    }

    #[test]
    fn legend_width_grows_with_the_text() {
        ensure_font().unwrap();
        let a = legend_width(["K".to_string()].into_iter());
        let b = legend_width(["K + V - W + D".to_string()].into_iter());
        assert!(b > a + 50.0, "{a} {b}");
    }
}
