//! Drawings of the deformed mechanism: the static [`Snapshots`] figure
//! (plotters), and the [`Stage`] — bounds and ground marks in model
//! coordinates — that the animations ([`crate::output::motion`]) share.
//!
//! Model coordinates are metres, y up; SVG's y runs down, so the stage
//! writes `(x, −y)`.

use crate::analysis::transient::ShapeFrame;
use crate::output::figure::titled;
use crate::output::figure::{
    draw_legend, finite_range, font, format_tick, legend_width, pick_frames, px, short, Figure,
    AXIS, GRID,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;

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
        /// Direction \[rad\], counter-clockwise from +x.
        direction: f64,
    },
}

const GROUND: RGBColor = RGBColor(110, 110, 110);

/// The box `[x0, x1] × [y0, y1]` \[m\] holding every finite point of
/// `frames` and every fixed ground point, padded by 6 % of the larger span.
pub fn bounds(frames: &[&ShapeFrame], ground: &[Ground]) -> [f64; 4] {
    let fixed = ground.iter().filter_map(|g| match g {
        Ground::Pivot(p) | Ground::Clamp(p) => Some(*p),
        Ground::Line { .. } => None,
    });
    let pts: Vec<[f64; 2]> = frames
        .iter()
        .flat_map(|f| f.links.iter().flatten().copied())
        .chain(fixed)
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    let (x0, x1) = finite_range(pts.iter().map(|p| p[0])).unwrap_or((0.0, 1.0));
    let (y0, y1) = finite_range(pts.iter().map(|p| p[1])).unwrap_or((0.0, 1.0));
    let pad = 0.06 * (x1 - x0).max(y1 - y0).max(1e-9);
    [x0 - pad, x1 + pad, y0 - pad, y1 + pad]
}

/// The segment of the line through `p` along `d` inside the box
/// `[x0, x1] × [y0, y1]`, if it crosses it.
fn clip_line(p: [f64; 2], d: [f64; 2], b: [f64; 4]) -> Option<[[f64; 2]; 2]> {
    let (mut s0, mut s1) = (f64::NEG_INFINITY, f64::INFINITY);
    for (i, (lo, hi)) in [(b[0], b[1]), (b[2], b[3])].into_iter().enumerate() {
        if d[i].abs() < 1e-12 {
            if p[i] < lo || p[i] > hi {
                return None;
            }
        } else {
            let (a, c) = ((lo - p[i]) / d[i], (hi - p[i]) / d[i]);
            s0 = s0.max(a.min(c));
            s1 = s1.min(a.max(c));
        }
    }
    (s0.is_finite() && s1.is_finite() && s1 > s0)
        .then(|| [s0, s1].map(|s| [p[0] + s * d[0], p[1] + s * d[1]]))
}

/// Shading from light (early) to dark (late) for snapshot `k` of `n`.
fn time_color(k: usize, n: usize) -> RGBColor {
    let f = if n <= 1 {
        1.0
    } else {
        k as f64 / (n - 1) as f64
    };
    let lerp = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(lerp(158.0, 8.0), lerp(202.0, 48.0), lerp(225.0, 107.0))
}

/// The deformed mechanism at up to `max_frames` evenly spread recorded
/// times, shaded light (early) to dark (late), over its ground supports;
/// equal axis scales, in metres; the times in a legend beside the axes.
#[derive(Debug, Clone, Copy)]
pub struct Snapshots<'a> {
    /// Recorded shapes.
    pub frames: &'a [ShapeFrame],
    /// Ground supports.
    pub ground: &'a [Ground],
    /// Most shapes drawn.
    pub max_frames: usize,
    /// Title.
    pub title: &'a str,
    /// The legend's text per frame (as many as `frames`); `None`: each
    /// frame's time, `t = … s`.
    pub labels: Option<&'a [String]>,
}

const SNAP_W: f64 = 800.0;
const SNAP_H: f64 = 640.0;
const MARGIN: f64 = 10.0;
const X_AREA: f64 = 50.0;
const Y_AREA: f64 = 90.0;
const TITLE_H: f64 = 40.0;

impl Snapshots<'_> {
    fn chosen(&self) -> Vec<&ShapeFrame> {
        pick_frames(self.frames.len(), self.max_frames)
            .into_iter()
            .map(|i| &self.frames[i])
            .collect()
    }
    fn labels(&self) -> Vec<String> {
        let chosen = pick_frames(self.frames.len(), self.max_frames);
        match self.labels {
            Some(l) => chosen
                .into_iter()
                .map(|i| l.get(i).cloned().unwrap_or_default())
                .collect(),
            None => chosen
                .into_iter()
                .map(|i| format!("t = {} s", short(self.frames[i].t)))
                .collect(),
        }
    }
}

impl Figure for Snapshots<'_> {
    fn size(&self) -> (u32, u32) {
        let w = SNAP_W + legend_width(self.labels().into_iter());
        (w as u32, SNAP_H as u32)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: f64,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let body = titled(root, self.title, TITLE_H, s)?;
        let (plot, legend) = body.split_horizontally(px(SNAP_W, s));
        let chosen = self.chosen();
        // Equal scales: widen the shorter side of the box to the plotting
        // area's aspect.
        let (pw, ph) = plot.dim_in_pixel();
        let aw = f64::from(pw) - f64::from(px(2.0 * MARGIN + Y_AREA, s));
        let ah = f64::from(ph) - f64::from(px(2.0 * MARGIN + X_AREA, s));
        let [mut x0, mut x1, mut y0, mut y1] = bounds(&chosen, self.ground);
        let scale = (aw / (x1 - x0)).min(ah / (y1 - y0));
        let (ex, ey) = (
            (aw / scale - (x1 - x0)) / 2.0,
            (ah / scale - (y1 - y0)) / 2.0,
        );
        (x0, x1, y0, y1) = (x0 - ex, x1 + ex, y0 - ey, y1 + ey);
        let mut chart = ChartBuilder::on(&plot)
            .margin(px(MARGIN, s))
            .x_label_area_size(px(X_AREA, s))
            .y_label_area_size(px(Y_AREA, s))
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let fx = |v: &f64| format_tick(*v, x1 - x0, 10);
        let fy = |v: &f64| format_tick(*v, y1 - y0, 10);
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(font(15.0, s, AXIS))
            .axis_desc_style(font(16.5, s, AXIS))
            .axis_style(AXIS.stroke_width(1))
            .bold_line_style(GRID.stroke_width(1))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        let gstyle = GROUND.stroke_width(px(1.5, s) as u32);
        for g in self.ground {
            match *g {
                Ground::Pivot([x, y]) => {
                    let (a, h) = (px(7.0, s), px(12.0, s));
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (-a, h), (a, h), (0, 0)], gstyle)
                            + PathElement::new(
                                vec![(-a - px(4.0, s), h), (a + px(4.0, s), h)],
                                GROUND.stroke_width(px(2.5, s) as u32),
                            ),
                    ))?;
                }
                Ground::Clamp([x, y]) => {
                    let a = px(6.0, s);
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((x, y))
                            + Rectangle::new([(-a, -a), (a, a)], RGBColor(200, 200, 200).filled())
                            + Rectangle::new([(-a, -a), (a, a)], gstyle),
                    ))?;
                }
                Ground::Line { through, direction } => {
                    let d = [direction.cos(), direction.sin()];
                    if let Some([a, b]) = clip_line(through, d, [x0, x1, y0, y1]) {
                        chart.draw_series(DashedLineSeries::new(
                            [(a[0], a[1]), (b[0], b[1])],
                            px(6.0, s),
                            px(4.0, s),
                            GROUND.stroke_width(px(1.2, s) as u32),
                        ))?;
                    }
                }
            }
        }
        let n = chosen.len();
        let labels = self.labels();
        let mut entries = Vec::new();
        for (k, (f, label)) in chosen.iter().zip(labels).enumerate() {
            let color = time_color(k, n);
            for link in &f.links {
                let pts: Vec<(f64, f64)> = link
                    .iter()
                    .filter(|p| p[0].is_finite() && p[1].is_finite())
                    .map(|p| (p[0], p[1]))
                    .collect();
                if let (Some(&a), Some(&b)) = (pts.first(), pts.last()) {
                    chart
                        .draw_series(LineSeries::new(pts, color.stroke_width(px(2.0, s) as u32)))?;
                    chart.draw_series(
                        [a, b]
                            .into_iter()
                            .map(|p| Circle::new(p, px(2.8, s), color.filled())),
                    )?;
                }
            }
            entries.push((label, color, false));
        }
        draw_legend(&legend, &entries, MARGIN, s)
    }
}

/// Where the mechanism is drawn in an animation: a box in model
/// coordinates and the ground marks, as SVG in those coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// `[x0, x1, y0, y1]` \[m\].
    pub bounds: [f64; 4],
    /// Decimals that resolve 1/10 000 of the box.
    pub decimals: usize,
}

impl Stage {
    /// The stage holding `frames` and `ground`.
    pub fn fit(frames: &[&ShapeFrame], ground: &[Ground]) -> Stage {
        let bounds = bounds(frames, ground);
        let span = (bounds[1] - bounds[0]).max(bounds[3] - bounds[2]);
        let decimals = (4.0 - span.log10().floor()).clamp(0.0, 12.0) as usize;
        Stage { bounds, decimals }
    }

    /// The larger side of the box \[m\].
    pub fn span(&self) -> f64 {
        (self.bounds[1] - self.bounds[0]).max(self.bounds[3] - self.bounds[2])
    }

    /// The SVG `viewBox` (y flipped).
    pub fn view_box(&self) -> String {
        let [x0, x1, y0, y1] = self.bounds;
        let d = self.decimals;
        format!("{x0:.d$} {:.d$} {:.d$} {:.d$}", -y1, x1 - x0, y1 - y0)
    }

    /// `v` rounded to the stage's resolution.
    pub fn round(&self, v: f64) -> f64 {
        let f = 10f64.powi(self.decimals as i32);
        if v.is_finite() {
            (v * f).round() / f
        } else {
            0.0
        }
    }

    /// An SVG `points` attribute of model points (y flipped).
    pub fn points(&self, pts: &[[f64; 2]]) -> String {
        let d = self.decimals;
        let mut s = String::with_capacity(pts.len() * 16);
        for (i, p) in pts.iter().enumerate() {
            if i > 0 {
                s.push(' ');
            }
            push_fixed(&mut s, self.round(p[0]), d);
            s.push(',');
            push_fixed(&mut s, -self.round(p[1]), d);
        }
        s
    }

    /// The ground marks as SVG elements in stage coordinates, sized as a
    /// fraction of the box; strokes do not scale with the view.
    pub fn ground_svg(&self, ground: &[Ground]) -> String {
        let a = 0.02 * self.span();
        let mut out = String::new();
        let style = r##"fill="none" stroke="#6e6e6e" stroke-width="1.5" vector-effect="non-scaling-stroke""##;
        for g in ground {
            match *g {
                Ground::Pivot([x, y]) => {
                    let tri = [[x, y], [x - a, y - 1.7 * a], [x + a, y - 1.7 * a], [x, y]];
                    let base = [[x - 1.6 * a, y - 1.7 * a], [x + 1.6 * a, y - 1.7 * a]];
                    let _ = writeln!(
                        out,
                        r#"<polyline points="{}" {style}/><polyline points="{}" {style}/>"#,
                        self.points(&tri),
                        self.points(&base)
                    );
                }
                Ground::Clamp([x, y]) => {
                    let d = self.decimals;
                    let _ = writeln!(
                        out,
                        r##"<rect x="{:.d$}" y="{:.d$}" width="{:.d$}" height="{:.d$}" fill="#c8c8c8" stroke="#6e6e6e" stroke-width="1.5" vector-effect="non-scaling-stroke"/>"##,
                        x - a,
                        -y - a,
                        2.0 * a,
                        2.0 * a
                    );
                }
                Ground::Line { through, direction } => {
                    let d = [direction.cos(), direction.sin()];
                    if let Some(seg) = clip_line(through, d, self.bounds) {
                        let _ = writeln!(
                            out,
                            r#"<polyline points="{}" {style} stroke-dasharray="6 4"/>"#,
                            self.points(&seg)
                        );
                    }
                }
            }
        }
        out
    }
}

/// Appends `v`, a value already rounded to `d ≤ 12` decimals
/// ([`Stage::round`]), exactly as `{v:.d$}` prints it (sign of zero
/// included), by integer formatting (`itoa`): the motion SVG's points were
/// a constant ≈ 23 M instructions of every run through `core::fmt`'s
/// exact float formatting (issue 12). Large values fall back to `fmt`.
fn push_fixed(s: &mut String, v: f64, d: usize) {
    const POW10: [u64; 13] = [
        1,
        10,
        100,
        1_000,
        10_000,
        100_000,
        1_000_000,
        10_000_000,
        100_000_000,
        1_000_000_000,
        10_000_000_000,
        100_000_000_000,
        1_000_000_000_000,
    ];
    // |v|·10^d is within 2.2e-16 relative of an integer k: below 1e15
    // it rounds to k, and `{:.d$}` prints exactly k's digits
    let n = (v.abs() * POW10[d.min(12)] as f64).round();
    if d > 12 || n.is_nan() || n >= 1e15 {
        let _ = write!(s, "{v:.d$}");
        return;
    }
    let n = n as u64;
    if v.is_sign_negative() {
        s.push('-');
    }
    let mut b = itoa::Buffer::new();
    s.push_str(b.format(n / POW10[d]));
    if d > 0 {
        s.push('.');
        let frac = b.format(n % POW10[d]);
        for _ in frac.len()..d {
            s.push('0');
        }
        s.push_str(frac);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn push_fixed_prints_what_fmt_prints() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for d in 0..=12usize {
            let st = super::Stage {
                bounds: [0.0; 4],
                decimals: d,
            };
            for k in 0..20_000 {
                // magnitudes from 1e-14 to 1e6 (the box is ≤ 10^(4−d+1)),
                // both signs, and exact zeros of both signs
                let r = (next() >> 11) as f64 / (1u64 << 53) as f64;
                let mag = 10f64.powf(20.0 * r - 14.0).min(10f64.powi(16 - d as i32));
                let v = match k {
                    0 => 0.0,
                    1 => -0.0,
                    _ if next() & 1 == 0 => -mag,
                    _ => mag,
                };
                let v = st.round(v);
                let mut s = String::new();
                super::push_fixed(&mut s, v, d);
                assert_eq!(s, format!("{v:.d$}"), "{v:e} at {d} decimals");
                let mut s = String::new();
                super::push_fixed(&mut s, -v, d);
                assert_eq!(s, format!("{:.d$}", -v));
            }
        }
    }

    use super::*;
    use crate::output::figure::svg_string;

    fn frames() -> Vec<ShapeFrame> {
        (0..5)
            .map(|i| ShapeFrame {
                t: i as f64 * 0.01,
                links: vec![(0..5)
                    .map(|j| [j as f64 * 0.25, j as f64 * 0.1 * (1.0 - i as f64 / 4.0)])
                    .collect()],
                resultants: Vec::new(),
                rates: Vec::new(),
            })
            .collect()
    }

    #[test]
    fn bounds_hold_points_and_ground() {
        let f = frames();
        let refs: Vec<&ShapeFrame> = f.iter().collect();
        let b = bounds(&refs, &[Ground::Pivot([-1.0, 0.0])]);
        // x from −1 to 1, y from 0 to 0.4; pad 6 % of 2 m = 0.12 m
        let want = [-1.12, 1.12, -0.12, 0.52];
        for (got, want) in b.iter().zip(want) {
            approx::assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
        }
    }

    #[test]
    fn slider_line_is_clipped_to_the_box() {
        let seg = clip_line([0.0, 0.5], [1.0, 0.0], [-1.0, 2.0, 0.0, 1.0]).unwrap();
        assert_eq!(seg, [[-1.0, 0.5], [2.0, 0.5]]);
        assert!(clip_line([0.0, 5.0], [1.0, 0.0], [-1.0, 2.0, 0.0, 1.0]).is_none());
    }

    #[test]
    fn stage_flips_y_and_rounds() {
        let f = frames();
        let refs: Vec<&ShapeFrame> = f.iter().collect();
        let st = Stage::fit(&refs, &[]);
        // span 1.0 + 2·0.06 = 1.12 m: 4 decimals resolve 0.1 mm
        assert_eq!(st.decimals, 4);
        assert_eq!(st.points(&[[0.25, 0.1]]), "0.2500,-0.1000");
        assert!(st.view_box().starts_with("-0.0600 -0.4600 "));
        let g = st.ground_svg(&[Ground::Line {
            through: [0.0, 0.2],
            direction: 0.0,
        }]);
        assert!(g.contains("-0.0600,-0.2000 1.0600,-0.2000"), "{g}");
    }

    #[test]
    fn snapshots_svg_has_equal_scales_and_a_time_legend() {
        let f = frames();
        let ground = [Ground::Clamp([0.0, 0.0]), Ground::Pivot([1.0, 0.0])];
        let fig = Snapshots {
            frames: &f,
            ground: &ground,
            max_frames: 3,
            title: "rod: snapshots",
            labels: None,
        };
        let svg = svg_string(&fig).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let texts: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text())
            .map(str::trim)
            .collect();
        for want in ["x [m]", "y [m]", "t = 0 s", "t = 0.02 s", "t = 0.04 s"] {
            assert!(texts.contains(&want), "{want} in {texts:?}");
        }
        assert!(!texts.contains(&"t = 0.01 s"));
    }
}
