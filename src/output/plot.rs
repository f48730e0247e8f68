//! Small, dependency-free plots: a [`Scene`] of shapes in pixel coordinates
//! (y down), built by [`line_chart`] and [`snapshots`], written as SVG by
//! [`write_svg`] or rasterised by [`crate::output::raster`]; plus the SMIL
//! animation [`write_motion_svg`].
//!
//! Axis ticks use "nice numbers" (1, 2, 5 × 10ⁿ; Heckbert, *Graphics Gems*,
//! 1990).

use crate::analysis::transient::ShapeFrame;
use std::fmt::Write as _;
use std::io::{self, Write};

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// Black.
    pub const BLACK: Color = Color(0, 0, 0);
    /// Mid grey for grid lines.
    pub const GRID: Color = Color(225, 225, 225);
    /// Dark grey for axes and text.
    pub const AXIS: Color = Color(60, 60, 60);
    /// White.
    pub const WHITE: Color = Color(255, 255, 255);

    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Line colours, in series order (Tableau 10).
pub const PALETTE: [Color; 8] = [
    Color(31, 119, 180),
    Color(255, 127, 14),
    Color(44, 160, 44),
    Color(214, 39, 40),
    Color(148, 103, 189),
    Color(140, 86, 75),
    Color(227, 119, 194),
    Color(127, 127, 127),
];

/// Horizontal text alignment relative to the anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// Text starts at the point.
    Start,
    /// Text is centred on the point.
    Middle,
    /// Text ends at the point.
    End,
}

/// One drawable element; coordinates in pixels, origin top left, y down.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// An open polyline.
    Polyline {
        /// Vertices \[px\].
        points: Vec<[f64; 2]>,
        /// Stroke colour.
        color: Color,
        /// Stroke width \[px\].
        width: f64,
        /// Dashed stroke.
        dashed: bool,
    },
    /// An axis-aligned rectangle.
    Rect {
        /// Top-left corner \[px\].
        at: [f64; 2],
        /// Width and height \[px\].
        size: [f64; 2],
        /// Outline colour, if any.
        stroke: Option<Color>,
        /// Fill colour, if any.
        fill: Option<Color>,
    },
    /// A filled disc.
    Circle {
        /// Centre \[px\].
        at: [f64; 2],
        /// Radius \[px\].
        r: f64,
        /// Fill colour.
        fill: Color,
    },
    /// A line of text; `at` is on its baseline.
    Text {
        /// Anchor point \[px\].
        at: [f64; 2],
        /// The text.
        text: String,
        /// Font size \[px\].
        size: f64,
        /// Alignment along the text direction.
        anchor: Anchor,
        /// Rotated 90° counter-clockwise (reads bottom to top).
        vertical: bool,
        /// Colour.
        color: Color,
    },
}

/// A picture: size and shapes in drawing order.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Width \[px\].
    pub width: f64,
    /// Height \[px\].
    pub height: f64,
    /// Title (also the SVG `<title>`).
    pub title: String,
    /// Shapes, back to front.
    pub shapes: Vec<Shape>,
}

/// The "nice" number closest to (`round`) or not below (`!round`) `x > 0`:
/// 1, 2, 5 or 10 times a power of ten.
pub fn nice_number(x: f64, round: bool) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let exp = x.log10().floor();
    let base = 10f64.powf(exp);
    let f = x / base;
    let nice = if round {
        if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        }
    } else if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// Tick positions of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Tick values, ascending; the first and last are the axis limits.
    pub values: Vec<f64>,
    /// Spacing of the ticks.
    pub step: f64,
}

impl Ticks {
    /// Lower axis limit.
    pub fn lo(&self) -> f64 {
        self.values.first().copied().unwrap_or(0.0)
    }
    /// Upper axis limit.
    pub fn hi(&self) -> f64 {
        self.values.last().copied().unwrap_or(1.0)
    }
}

/// About `target` nice ticks covering `[min, max]`; the axis runs from the
/// first to the last tick. An empty or degenerate range is widened.
pub fn nice_ticks(min: f64, max: f64, target: usize) -> Ticks {
    let (mut lo, mut hi) = if min.is_finite() && max.is_finite() && min <= max {
        (min, max)
    } else {
        (0.0, 1.0)
    };
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        lo -= pad;
        hi += pad;
    }
    let target = target.max(2) as f64;
    let step = nice_number(nice_number(hi - lo, false) / (target - 1.0), true);
    // A data end within round-off of a tick stays on that tick.
    let first = (lo / step + 1e-9).floor();
    let last = (hi / step - 1e-9).ceil();
    let n = (last - first) as i64;
    let values = (0..=n.clamp(1, 1000))
        .map(|k| snap((first + k as f64) * step, step))
        .collect();
    Ticks { values, step }
}

/// Ticks at multiples of a nice step inside `[lo, hi]` (the axis limits stay).
fn inner_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    inner_ticks_step(lo, hi, nice_ticks(lo, hi, target).step)
}

/// Multiples of `step` inside `[lo, hi]`.
fn inner_ticks_step(lo: f64, hi: f64, step: f64) -> Ticks {
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    let n = ((last - first) as i64).clamp(0, 1000);
    let values = (0..=n)
        .map(|k| snap((first + k as f64) * step, step))
        .collect();
    Ticks { values, step }
}

/// Remove round-off such as `0.30000000000000004` and `-0`.
fn snap(v: f64, step: f64) -> f64 {
    if v.abs() < step * 1e-9 {
        0.0
    } else {
        v
    }
}

/// Label of tick value `v` on an axis with spacing `step`: as many decimals
/// as the step needs, scientific notation for very large or small steps.
pub fn format_tick(v: f64, step: f64) -> String {
    let v = snap(v, step);
    let e = (step.abs().log10() + 1e-9).floor();
    if !(-4.0..=5.0).contains(&e) {
        let mant = step / 10f64.powf(e);
        let digits = if (mant - mant.round()).abs() < 1e-9 {
            0
        } else {
            1
        };
        // The value's own exponent decides the mantissa; keep the step's
        // resolution.
        let ve = if v == 0.0 { e } else { v.abs().log10().floor() };
        let prec = (ve - e).max(0.0) as usize + digits;
        return format!("{v:.prec$e}");
    }
    let decimals = if e < 0.0 { (-e) as usize } else { 0 };
    // A step of 2.5 × 10ⁿ never occurs (1, 2, 5 only), so `decimals` suffices.
    format!("{v:.decimals$}")
}

/// One curve of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (non-finite values break the line).
    pub y: Vec<f64>,
    /// Draw dashed.
    pub dashed: bool,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// y-axis label, with unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
}

/// A chart of one or more panels stacked vertically, sharing the x axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title above the panels.
    pub title: String,
    /// x-axis label, with unit.
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

const WIDTH: f64 = 800.0;
const LEFT: f64 = 90.0;
const RIGHT: f64 = 24.0;
const TOP: f64 = 44.0;
const BOTTOM: f64 = 56.0;
const PANEL_H: f64 = 260.0;
const GAP: f64 = 36.0;
const FONT: f64 = 13.0;

fn text(at: [f64; 2], s: impl Into<String>, size: f64, anchor: Anchor) -> Shape {
    Shape::Text {
        at,
        text: s.into(),
        size,
        anchor,
        vertical: false,
        color: Color::AXIS,
    }
}

fn line(a: [f64; 2], b: [f64; 2], color: Color, width: f64) -> Shape {
    Shape::Polyline {
        points: vec![a, b],
        color,
        width,
        dashed: false,
    }
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Lay out `chart` as a scene: axes, nice ticks, grid, labels, legend.
pub fn line_chart(chart: &Chart) -> Scene {
    let n = chart.panels.len().max(1) as f64;
    let height = TOP + BOTTOM + n * PANEL_H + (n - 1.0) * GAP;
    let pw = WIDTH - LEFT - RIGHT;
    let mut shapes = vec![
        Shape::Rect {
            at: [0.0, 0.0],
            size: [WIDTH, height],
            stroke: None,
            fill: Some(Color::WHITE),
        },
        text(
            [WIDTH / 2.0, 26.0],
            chart.title.clone(),
            16.0,
            Anchor::Middle,
        ),
    ];
    let all_x = chart
        .panels
        .iter()
        .flat_map(|p| p.series.iter().flat_map(|s| s.x.iter().copied()));
    let (x0, x1) = finite_range(all_x).unwrap_or((0.0, 1.0));
    let xt = nice_ticks(x0, x1, 8);
    let (xlo, xhi) = (xt.lo(), xt.hi());
    let sx = |x: f64| LEFT + (x - xlo) / (xhi - xlo) * pw;
    let mut palette_index = 0;
    for (k, panel) in chart.panels.iter().enumerate() {
        let top = TOP + k as f64 * (PANEL_H + GAP);
        let bottom = top + PANEL_H;
        let ys = panel.series.iter().flat_map(|s| s.y.iter().copied());
        let (y0, y1) = finite_range(ys).unwrap_or((0.0, 1.0));
        let yt = nice_ticks(y0, y1, 6);
        let (ylo, yhi) = (yt.lo(), yt.hi());
        let sy = |y: f64| bottom - (y - ylo) / (yhi - ylo) * PANEL_H;
        for &v in &yt.values {
            let y = sy(v);
            shapes.push(line([LEFT, y], [LEFT + pw, y], Color::GRID, 1.0));
            shapes.push(text(
                [LEFT - 8.0, y + FONT * 0.35],
                format_tick(v, yt.step),
                FONT,
                Anchor::End,
            ));
        }
        for &v in &xt.values {
            let x = sx(v);
            shapes.push(line([x, top], [x, bottom], Color::GRID, 1.0));
            shapes.push(line([x, bottom], [x, bottom + 5.0], Color::AXIS, 1.0));
            if k + 1 == chart.panels.len() {
                shapes.push(text(
                    [x, bottom + 20.0],
                    format_tick(v, xt.step),
                    FONT,
                    Anchor::Middle,
                ));
            }
        }
        shapes.push(Shape::Text {
            at: [22.0, (top + bottom) / 2.0],
            text: panel.y_label.clone(),
            size: FONT,
            anchor: Anchor::Middle,
            vertical: true,
            color: Color::AXIS,
        });
        for s in &panel.series {
            let color = PALETTE[palette_index % PALETTE.len()];
            palette_index += 1;
            let mut run: Vec<[f64; 2]> = Vec::new();
            let (xs, ys) = decimate(&s.x, &s.y, MAX_POINTS);
            for (&x, &y) in xs.iter().zip(&ys) {
                if x.is_finite() && y.is_finite() {
                    run.push([sx(x), sy(y)]);
                } else if !run.is_empty() {
                    shapes.push(polyline(std::mem::take(&mut run), color, s.dashed));
                }
            }
            if run.len() == 1 {
                shapes.push(Shape::Circle {
                    at: run[0],
                    r: 2.5,
                    fill: color,
                });
            } else if !run.is_empty() {
                shapes.push(polyline(run, color, s.dashed));
            }
        }
        shapes.push(Shape::Rect {
            at: [LEFT, top],
            size: [pw, PANEL_H],
            stroke: Some(Color::AXIS),
            fill: None,
        });
        let first = palette_index - panel.series.len();
        legend(
            &mut shapes,
            &panel.series,
            first,
            [LEFT + pw - 10.0, top + 10.0],
        );
    }
    shapes.push(text(
        [LEFT + pw / 2.0, height - 14.0],
        chart.x_label.clone(),
        FONT,
        Anchor::Middle,
    ));
    Scene {
        width: WIDTH,
        height,
        title: chart.title.clone(),
        shapes,
    }
}

/// Most points drawn per series; longer series are decimated.
const MAX_POINTS: usize = 4000;

/// At most about `max` points of `(x, y)`: each bucket of consecutive
/// points is replaced by its minimum and maximum (in time order), so peaks
/// survive; non-finite values are kept (they break the line).
pub fn decimate(x: &[f64], y: &[f64], max: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if n <= max || max < 4 {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let bucket = n.div_ceil(max / 2);
    let (mut xo, mut yo) = (Vec::with_capacity(max + 2), Vec::with_capacity(max + 2));
    let mut start = 0;
    while start < n {
        let end = (start + bucket).min(n);
        let mut lo = start;
        let mut hi = start;
        for i in start..end {
            if !y[i].is_finite() {
                lo = i;
                hi = i;
                break;
            }
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        xo.push(x[a]);
        yo.push(y[a]);
        if b != a {
            xo.push(x[b]);
            yo.push(y[b]);
        }
        start = end;
    }
    if xo.last() != Some(&x[n - 1]) {
        xo.push(x[n - 1]);
        yo.push(y[n - 1]);
    }
    (xo, yo)
}

fn polyline(points: Vec<[f64; 2]>, color: Color, dashed: bool) -> Shape {
    Shape::Polyline {
        points,
        color,
        width: 1.8,
        dashed,
    }
}

/// A boxed legend whose top-right corner is `corner`.
fn legend(shapes: &mut Vec<Shape>, series: &[Series], first_color: usize, corner: [f64; 2]) {
    let entries: Vec<(&str, Color, bool)> = series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            (
                s.label.as_str(),
                PALETTE[(first_color + i) % PALETTE.len()],
                s.dashed,
            )
        })
        .collect();
    legend_entries(shapes, &entries, corner);
}

fn legend_entries(shapes: &mut Vec<Shape>, entries: &[(&str, Color, bool)], corner: [f64; 2]) {
    if entries.is_empty() {
        return;
    }
    let chars = entries
        .iter()
        .map(|e| e.0.chars().count())
        .max()
        .unwrap_or(0);
    let w = 40.0 + chars as f64 * FONT * 0.62;
    let h = 8.0 + entries.len() as f64 * 18.0;
    let x = corner[0] - w;
    let y = corner[1];
    shapes.push(Shape::Rect {
        at: [x, y],
        size: [w, h],
        stroke: Some(Color::GRID),
        fill: Some(Color::WHITE),
    });
    for (i, (label, color, dashed)) in entries.iter().enumerate() {
        let cy = y + 13.0 + i as f64 * 18.0;
        shapes.push(Shape::Polyline {
            points: vec![[x + 8.0, cy], [x + 30.0, cy]],
            color: *color,
            width: 2.2,
            dashed: *dashed,
        });
        shapes.push(text(
            [x + 36.0, cy + FONT * 0.35],
            label.to_string(),
            FONT,
            Anchor::Start,
        ));
    }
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

/// Shading from light (early) to dark (late) for snapshot `k` of `n`.
fn time_color(k: usize, n: usize) -> Color {
    let f = if n <= 1 {
        1.0
    } else {
        k as f64 / (n - 1) as f64
    };
    let lerp = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    Color(lerp(158.0, 8.0), lerp(202.0, 48.0), lerp(225.0, 107.0))
}

/// A ground support, drawn behind the links.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ground {
    /// A pivot (revolute joint to ground) at a point \[m\].
    Pivot([f64; 2]),
    /// A clamp to ground at a point \[m\].
    Clamp([f64; 2]),
    /// A slider's line through a point \[m\] along a direction \[rad\].
    Line {
        /// A point of the line \[m\].
        through: [f64; 2],
        /// Direction \[rad\].
        direction: f64,
    },
}

const GROUND: Color = Color(110, 110, 110);

/// Shapes of the ground supports inside the box `at`, `size` \[px\].
fn ground_shapes(fr: &Frame, ground: &[Ground], at: [f64; 2], size: [f64; 2]) -> Vec<Shape> {
    let mut out = Vec::new();
    for g in ground {
        match *g {
            Ground::Pivot(p) => {
                let [x, y] = fr.map(p);
                out.push(Shape::Polyline {
                    points: vec![[x, y], [x - 7.0, y + 12.0], [x + 7.0, y + 12.0], [x, y]],
                    color: GROUND,
                    width: 1.5,
                    dashed: false,
                });
                out.push(line(
                    [x - 11.0, y + 12.0],
                    [x + 11.0, y + 12.0],
                    GROUND,
                    2.5,
                ));
            }
            Ground::Clamp(p) => {
                let [x, y] = fr.map(p);
                out.push(Shape::Rect {
                    at: [x - 6.0, y - 6.0],
                    size: [12.0, 12.0],
                    stroke: Some(GROUND),
                    fill: Some(Color(200, 200, 200)),
                });
            }
            Ground::Line { through, direction } => {
                let p = fr.map(through);
                let d = [direction.cos(), -direction.sin()];
                let (mut s0, mut s1) = (f64::NEG_INFINITY, f64::INFINITY);
                for i in 0..2 {
                    let (lo, hi) = (at[i], at[i] + size[i]);
                    if d[i].abs() < 1e-12 {
                        if p[i] < lo || p[i] > hi {
                            s1 = s0 - 1.0;
                        }
                    } else {
                        let a = (lo - p[i]) / d[i];
                        let b = (hi - p[i]) / d[i];
                        s0 = s0.max(a.min(b));
                        s1 = s1.min(a.max(b));
                    }
                }
                if s0.is_finite() && s1.is_finite() && s1 > s0 {
                    let q = |s: f64| [p[0] + s * d[0], p[1] + s * d[1]];
                    out.push(Shape::Polyline {
                        points: vec![q(s0), q(s1)],
                        color: GROUND,
                        width: 1.2,
                        dashed: true,
                    });
                }
            }
        }
    }
    out
}

/// Maps model coordinates \[m\] to pixels with equal scales on both axes.
#[derive(Debug, Clone, Copy)]
struct Frame {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    left: f64,
    top: f64,
    scale: f64,
}

impl Frame {
    fn fit(
        frames: &[&ShapeFrame],
        ground: &[Ground],
        left: f64,
        top: f64,
        w: f64,
        h: f64,
    ) -> Frame {
        let fixed: Vec<[f64; 2]> = ground
            .iter()
            .filter_map(|g| match g {
                Ground::Pivot(p) | Ground::Clamp(p) => Some(*p),
                Ground::Line { .. } => None,
            })
            .collect();
        let pts = frames
            .iter()
            .flat_map(|f| f.links.iter().flatten())
            .chain(fixed.iter())
            .filter(|p| p[0].is_finite() && p[1].is_finite());
        let (x0, x1) = finite_range(pts.clone().map(|p| p[0])).unwrap_or((0.0, 1.0));
        let (y0, y1) = finite_range(pts.map(|p| p[1])).unwrap_or((0.0, 1.0));
        let span = (x1 - x0).max(y1 - y0).max(1e-12);
        let pad = 0.06 * span;
        let (mut x0, mut x1, mut y0, mut y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
        let scale = (w / (x1 - x0)).min(h / (y1 - y0));
        let extra_x = (w / scale - (x1 - x0)) / 2.0;
        let extra_y = (h / scale - (y1 - y0)) / 2.0;
        x0 -= extra_x;
        x1 += extra_x;
        y0 -= extra_y;
        y1 += extra_y;
        Frame {
            x0,
            y0,
            x1,
            y1,
            left,
            top,
            scale,
        }
    }
    fn map(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.left + (p[0] - self.x0) * self.scale,
            self.top + (self.y1 - p[1]) * self.scale,
        ]
    }
}

/// Deformed mechanism at up to `max_frames` evenly spread recorded times,
/// shaded light (early) to dark (late), over its ground supports; equal
/// axis scales, in metres.
pub fn snapshots(
    frames: &[ShapeFrame],
    ground: &[Ground],
    max_frames: usize,
    title: &str,
) -> Scene {
    let (width, height) = (800.0, 620.0);
    let (pw, ph) = (width - LEFT - 170.0, height - TOP - BOTTOM);
    let chosen: Vec<&ShapeFrame> = pick_frames(frames.len(), max_frames)
        .into_iter()
        .map(|i| &frames[i])
        .collect();
    let fr = Frame::fit(&chosen, ground, LEFT, TOP, pw, ph);
    let mut shapes = vec![
        Shape::Rect {
            at: [0.0, 0.0],
            size: [width, height],
            stroke: None,
            fill: Some(Color::WHITE),
        },
        text([width / 2.0, 26.0], title, 16.0, Anchor::Middle),
    ];
    // One grid spacing for both axes (equal scales).
    let xt = inner_ticks(fr.x0, fr.x1, 8);
    let yt = inner_ticks_step(fr.y0, fr.y1, xt.step);
    for &v in &xt.values {
        let [x, _] = fr.map([v, 0.0]);
        shapes.push(line([x, TOP], [x, TOP + ph], Color::GRID, 1.0));
        shapes.push(text(
            [x, TOP + ph + 20.0],
            format_tick(v, xt.step),
            FONT,
            Anchor::Middle,
        ));
    }
    for &v in &yt.values {
        let [_, y] = fr.map([0.0, v]);
        shapes.push(line([LEFT, y], [LEFT + pw, y], Color::GRID, 1.0));
        shapes.push(text(
            [LEFT - 8.0, y + FONT * 0.35],
            format_tick(v, yt.step),
            FONT,
            Anchor::End,
        ));
    }
    shapes.extend(ground_shapes(&fr, ground, [LEFT, TOP], [pw, ph]));
    let n = chosen.len();
    let mut entries = Vec::new();
    for (k, f) in chosen.iter().enumerate() {
        let color = time_color(k, n);
        for link in &f.links {
            let pts: Vec<[f64; 2]> = link
                .iter()
                .filter(|p| p[0].is_finite() && p[1].is_finite())
                .map(|&p| fr.map(p))
                .collect();
            if let (Some(&a), Some(&b)) = (pts.first(), pts.last()) {
                shapes.push(Shape::Polyline {
                    points: pts,
                    color,
                    width: 2.0,
                    dashed: false,
                });
                for at in [a, b] {
                    shapes.push(Shape::Circle {
                        at,
                        r: 2.8,
                        fill: color,
                    });
                }
            }
        }
        entries.push((format!("t = {} s", short(f.t)), color));
    }
    shapes.push(Shape::Rect {
        at: [LEFT, TOP],
        size: [pw, ph],
        stroke: Some(Color::AXIS),
        fill: None,
    });
    let refs: Vec<(&str, Color, bool)> = entries
        .iter()
        .map(|(s, c)| (s.as_str(), *c, false))
        .collect();
    legend_entries(&mut shapes, &refs, [width - 8.0, TOP]);
    shapes.push(text(
        [LEFT + pw / 2.0, height - 14.0],
        "x [m]",
        FONT,
        Anchor::Middle,
    ));
    shapes.push(Shape::Text {
        at: [22.0, TOP + ph / 2.0],
        text: "y [m]".into(),
        size: FONT,
        anchor: Anchor::Middle,
        vertical: true,
        color: Color::AXIS,
    });
    Scene {
        width,
        height,
        title: title.into(),
        shapes,
    }
}

/// A time for a label: at most 4 significant digits, no trailing zeros.
fn short(t: f64) -> String {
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

/// Escape text for XML content and attribute values.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

fn points_attr(points: &[[f64; 2]]) -> String {
    let mut s = String::with_capacity(points.len() * 14);
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{:.2},{:.2}", p[0], p[1]);
    }
    s
}

/// Write `scene` as a standalone SVG document.
pub fn write_svg(w: &mut impl Write, scene: &Scene) -> io::Result<()> {
    writeln!(
        w,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{0}" height="{1}" viewBox="0 0 {0} {1}" font-family="Helvetica, Arial, sans-serif">"#,
        scene.width, scene.height
    )?;
    writeln!(w, "<title>{}</title>", xml_escape(&scene.title))?;
    for shape in &scene.shapes {
        write_shape(w, shape)?;
    }
    writeln!(w, "</svg>")
}

/// Write one shape as an SVG element.
fn write_shape(w: &mut dyn Write, shape: &Shape) -> io::Result<()> {
    match shape {
        Shape::Polyline {
            points,
            color,
            width,
            dashed,
        } => {
            let dash = if *dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            writeln!(
                w,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width}" stroke-linejoin="round"{dash}/>"#,
                points_attr(points),
                color.hex()
            )?;
        }
        Shape::Rect {
            at,
            size,
            stroke,
            fill,
        } => {
            let fill = fill.map_or("none".to_string(), Color::hex);
            let stroke = stroke.map_or("none".to_string(), Color::hex);
            writeln!(
                w,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{fill}" stroke="{stroke}"/>"#,
                at[0], at[1], size[0], size[1]
            )?;
        }
        Shape::Circle { at, r, fill } => {
            writeln!(
                w,
                r#"<circle cx="{:.2}" cy="{:.2}" r="{r}" fill="{}"/>"#,
                at[0],
                at[1],
                fill.hex()
            )?;
        }
        Shape::Text {
            at,
            text,
            size,
            anchor,
            vertical,
            color,
        } => {
            let anchor = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            let rot = if *vertical {
                format!(r#" transform="rotate(-90 {:.2} {:.2})""#, at[0], at[1])
            } else {
                String::new()
            };
            writeln!(
                w,
                r#"<text x="{:.2}" y="{:.2}" font-size="{size}" text-anchor="{anchor}" fill="{}"{rot}>{}</text>"#,
                at[0],
                at[1],
                color.hex(),
                xml_escape(text)
            )?;
        }
    }
    Ok(())
}

/// Write an animated SVG (SMIL `<animate>` of each link's polyline) of the
/// recorded shapes, at most `max_frames` frames. Playback lasts the
/// simulated time span clamped to 2–20 s; the speed factor is printed.
pub fn write_motion_svg(
    w: &mut impl Write,
    frames: &[ShapeFrame],
    ground: &[Ground],
    title: &str,
    max_frames: usize,
) -> io::Result<()> {
    let (width, height) = (800.0, 640.0);
    let chosen: Vec<&ShapeFrame> = pick_frames(frames.len(), max_frames)
        .into_iter()
        .map(|i| &frames[i])
        .collect();
    let fr = Frame::fit(&chosen, ground, 20.0, 50.0, width - 40.0, height - 100.0);
    let t0 = chosen.first().map_or(0.0, |f| f.t);
    let t1 = chosen.last().map_or(0.0, |f| f.t);
    let span = t1 - t0;
    let play = if span.is_finite() && span > 0.0 {
        span.clamp(2.0, 20.0)
    } else {
        2.0
    };
    let key_times = if span > 0.0 && chosen.len() > 1 {
        let mut s = String::new();
        for (i, f) in chosen.iter().enumerate() {
            let k = if i + 1 == chosen.len() {
                1.0
            } else {
                ((f.t - t0) / span).clamp(0.0, 1.0)
            };
            if i > 0 {
                s.push(';');
            }
            let _ = write!(s, "{k:.6}");
        }
        Some(s)
    } else {
        None
    };
    writeln!(
        w,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{0}" height="{1}" viewBox="0 0 {0} {1}" font-family="Helvetica, Arial, sans-serif">"#,
        width, height
    )?;
    writeln!(w, "<title>{}</title>", xml_escape(title))?;
    writeln!(
        w,
        r##"<rect x="0" y="0" width="{width}" height="{height}" fill="#ffffff"/>"##
    )?;
    let speed = if span > 0.0 { span / play } else { 1.0 };
    writeln!(
        w,
        r##"<text x="{:.1}" y="28" font-size="16" text-anchor="middle" fill="#3c3c3c">{} — t = {} … {} s, played at {}× speed</text>"##,
        width / 2.0,
        xml_escape(title),
        short(t0),
        short(t1),
        short(speed)
    )?;
    // Scale bar: a nice length in metres.
    let bar_m = nice_number((fr.x1 - fr.x0) / 5.0, true);
    let bar_px = bar_m * fr.scale;
    writeln!(
        w,
        r##"<polyline points="30,{y:.1} {x:.1},{y:.1}" stroke="#3c3c3c" stroke-width="2" fill="none"/><text x="30" y="{ty:.1}" font-size="13" fill="#3c3c3c">{} m</text>"##,
        short(bar_m),
        y = height - 30.0,
        x = 30.0 + bar_px,
        ty = height - 38.0
    )?;
    for g in ground_shapes(&fr, ground, [0.0, 40.0], [width, height - 80.0]) {
        write_shape(w, &g)?;
    }
    let n_links = chosen.first().map_or(0, |f| f.links.len());
    let timing = |w: &mut dyn Write| -> io::Result<()> {
        write!(w, r#" dur="{play}s" repeatCount="indefinite""#)?;
        if let Some(k) = &key_times {
            write!(w, r#" keyTimes="{k}""#)?;
        }
        Ok(())
    };
    for l in 0..n_links {
        let color = PALETTE[l % PALETTE.len()];
        let frame_pts = |f: &ShapeFrame| -> String {
            let pts: Vec<[f64; 2]> = f
                .links
                .get(l)
                .map(|p| p.iter().map(|&q| fr.map(finite_or_zero(q))).collect())
                .unwrap_or_default();
            points_attr(&pts)
        };
        let first = chosen.first().map(|f| frame_pts(f)).unwrap_or_default();
        write!(
            w,
            r#"<polyline points="{first}" fill="none" stroke="{}" stroke-width="3" stroke-linejoin="round" stroke-linecap="round">"#,
            color.hex()
        )?;
        if chosen.len() > 1 {
            let values: Vec<String> = chosen.iter().map(|f| frame_pts(f)).collect();
            write!(
                w,
                r#"<animate attributeName="points" values="{}""#,
                values.join(";")
            )?;
            timing(w)?;
            write!(w, "/>")?;
        }
        writeln!(w, "</polyline>")?;
    }
    // Progress bar along the bottom.
    let bar_w = width - 200.0;
    write!(
        w,
        r##"<rect x="180" y="{:.1}" width="{bar_w}" height="6" fill="#e1e1e1"/><rect x="180" y="{:.1}" width="0" height="6" fill="#1f77b4">"##,
        height - 36.0,
        height - 36.0
    )?;
    if chosen.len() > 1 {
        write!(w, r#"<animate attributeName="width" from="0" to="{bar_w}""#)?;
        write!(w, r#" dur="{play}s" repeatCount="indefinite"/>"#)?;
    }
    writeln!(w, "</rect>")?;
    writeln!(w, "</svg>")
}

fn finite_or_zero(p: [f64; 2]) -> [f64; 2] {
    [
        if p[0].is_finite() { p[0] } else { 0.0 },
        if p[1].is_finite() { p[1] } else { 0.0 },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn approx(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn nice_numbers_are_one_two_five() {
        assert!(approx(nice_number(0.9, true), 1.0));
        assert!(approx(nice_number(1.6, true), 2.0));
        assert!(approx(nice_number(3.2, true), 5.0));
        assert!(approx(nice_number(8.0, true), 10.0));
        assert!(approx(nice_number(0.034, false), 0.05));
        assert!(approx(nice_number(120.0, false), 200.0));
    }

    #[test]
    fn ticks_cover_the_range_with_nice_steps() {
        let t = nice_ticks(0.0, 2.0, 8);
        // range 2 → nice 2 → /7 ≈ 0.286 → rounds to 0.2 (f = 2.86 < 3).
        assert!(approx(t.step, 0.2), "{t:?}");
        assert!(approx(t.lo(), 0.0) && approx(t.hi(), 2.0));
        assert_eq!(t.values.len(), 11);
        // Accumulated time steps end a hair above 0.5: no extra tick.
        let t = nice_ticks(0.0, 0.1 * 5.000000000000001, 8);
        assert!(approx(t.hi(), 0.5), "{t:?}");
        let t = nice_ticks(-0.013, 0.407, 6);
        assert!(approx(t.step, 0.1), "{t:?}");
        assert!(t.lo() <= -0.013 && t.hi() >= 0.407);
        assert!(approx(t.lo(), -0.1) && approx(t.hi(), 0.5));
        // Every tick is an integer multiple of the step.
        for v in &t.values {
            let k = v / t.step;
            assert!((k - k.round()).abs() < 1e-9, "{v}");
        }
    }

    #[test]
    fn degenerate_ranges_are_widened() {
        let t = nice_ticks(3.0, 3.0, 6);
        assert!(t.lo() < 3.0 && t.hi() > 3.0);
        let t = nice_ticks(0.0, 0.0, 6);
        assert!(t.lo() <= -1.0 && t.hi() >= 1.0);
        let t = nice_ticks(f64::NAN, 1.0, 6);
        assert!(t.values.len() >= 2);
    }

    #[test]
    fn tick_labels() {
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(-1e-17, 0.1), "0.0");
        assert_eq!(format_tick(20.0, 5.0), "20");
        assert_eq!(format_tick(0.0015, 0.0005), "0.0015");
        assert_eq!(format_tick(2e-6, 1e-6), "2e-6");
        assert_eq!(format_tick(3e7, 1e7), "3e7");
    }

    #[test]
    fn decimation_keeps_peaks_and_ends() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64 * 1e-4).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (20.0 * t).sin()).collect();
        y[54_321] = 7.0; // a spike must survive
        let (xd, yd) = decimate(&x, &y, 4000);
        assert!(xd.len() <= 4002, "{}", xd.len());
        assert!(yd.contains(&7.0));
        assert_eq!(xd.first(), x.first());
        assert_eq!(xd.last(), x.last());
        assert!(xd.windows(2).all(|w| w[0] < w[1]), "time order kept");
        let (xs, _) = decimate(&x[..10], &y[..10], 4000);
        assert_eq!(xs.len(), 10);
    }

    #[test]
    fn frames_are_spread_and_keep_the_ends() {
        assert_eq!(pick_frames(3, 8), vec![0, 1, 2]);
        assert_eq!(pick_frames(101, 5), vec![0, 25, 50, 75, 100]);
        assert_eq!(pick_frames(0, 5), Vec::<usize>::new());
        assert_eq!(pick_frames(7, 1), vec![6]);
    }

    fn chart() -> Chart {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.02).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (6.0 * t).sin()).collect();
        y[10] = f64::NAN;
        Chart {
            title: "tip <&> \"test\"".into(),
            x_label: "t [s]".into(),
            panels: vec![Panel {
                y_label: "length [m]".into(),
                series: vec![
                    Series {
                        label: "tip.x".into(),
                        x: x.clone(),
                        y: y.clone(),
                        dashed: false,
                    },
                    Series {
                        label: "tip.y".into(),
                        x,
                        y: y.iter().map(|v| 2.0 * v).collect(),
                        dashed: true,
                    },
                ],
            }],
        }
    }

    #[test]
    fn chart_svg_is_well_formed_and_labelled() {
        let mut buf = Vec::new();
        write_svg(&mut buf, &line_chart(&chart())).unwrap();
        let s = String::from_utf8(buf).unwrap();
        let doc = roxmltree::Document::parse(&s).unwrap();
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        let texts: Vec<&str> = root
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text())
            .collect();
        for want in ["tip.x", "tip.y", "t [s]", "length [m]", "tip <&> \"test\""] {
            assert!(texts.contains(&want), "missing {want}: {texts:?}");
        }
        // The NaN splits the first series: two polylines for it.
        let lines = root
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#1f77b4"))
            .count();
        assert!(lines >= 3, "{lines}"); // 2 pieces + legend sample
        assert!(s.contains("stroke-dasharray"));
    }

    fn frames() -> Vec<ShapeFrame> {
        (0..30)
            .map(|k| {
                let t = k as f64 * 0.1;
                let a = 0.3 * (t).sin();
                let link: Vec<[f64; 2]> = (0..=10)
                    .map(|i| {
                        let s = i as f64 * 0.1;
                        [s * a.cos(), s * a.sin()]
                    })
                    .collect();
                ShapeFrame {
                    t,
                    links: vec![
                        link.clone(),
                        link.iter().map(|p| [p[0] + 1.0, p[1]]).collect(),
                    ],
                    resultants: Vec::new(),
                }
            })
            .collect()
    }

    #[test]
    fn snapshots_svg_has_one_polyline_per_link_and_frame() {
        let mut buf = Vec::new();
        let ground = [
            Ground::Clamp([0.0, 0.0]),
            Ground::Pivot([1.0, 0.0]),
            Ground::Line {
                through: [0.0, -0.2],
                direction: 0.0,
            },
        ];
        write_svg(&mut buf, &snapshots(&frames(), &ground, 6, "snap")).unwrap();
        let s = String::from_utf8(buf).unwrap();
        let doc = roxmltree::Document::parse(&s).unwrap();
        let thick = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("2"))
            .count();
        assert_eq!(thick, 6 * 2);
        // The slider line is dashed and spans the plot box (LEFT … LEFT + pw).
        let dashed: Vec<_> = doc
            .descendants()
            .filter(|n| {
                n.has_tag_name("polyline")
                    && n.attribute("stroke") == Some("#6e6e6e")
                    && n.attribute("stroke-dasharray").is_some()
            })
            .collect();
        assert_eq!(dashed.len(), 1);
        let pts = dashed[0].attribute("points").unwrap();
        assert!(pts.starts_with("90.00,"), "{pts}");
        // The clamp square and the pivot's base line.
        assert!(doc
            .descendants()
            .any(|n| n.has_tag_name("rect") && n.attribute("width") == Some("12.00")));
        assert!(s.contains("t = 0 s") && s.contains("t = 2.9 s"));
    }

    #[test]
    fn motion_svg_animates_every_link() {
        let mut buf = Vec::new();
        write_motion_svg(
            &mut buf,
            &frames(),
            &[Ground::Pivot([0.0, 0.0])],
            "motion",
            20,
        )
        .unwrap();
        let s = String::from_utf8(buf).unwrap();
        let doc = roxmltree::Document::parse(&s).unwrap();
        let anims: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("animate") && n.attribute("attributeName") == Some("points"))
            .collect();
        assert_eq!(anims.len(), 2);
        for a in anims {
            let values = a.attribute("values").unwrap().split(';').count();
            let keys = a.attribute("keyTimes").unwrap().split(';').count();
            assert_eq!(values, 20);
            assert_eq!(keys, 20);
        }
        // 2.9 s of motion plays in 2.9 s.
        assert!(s.contains(r#"dur="2.9"#), "{s}");
    }

    #[test]
    fn short_times() {
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(2.0), "2");
        assert_eq!(short(0.0123456), "0.01235");
    }
}
