//! The motion of the mechanism: `motion.svg` (a SMIL animation that plays
//! by itself, [`write_motion_svg`]) and the thinned frames with the column
//! values at each frame that the report's scrubber shows ([`Animation`]).
//!
//! plotters draws static figures only, so these few SVG elements are
//! written here, in model coordinates ([`Stage`]).

use crate::analysis::transient::{ShapeFrame, SimResult};
use crate::output::figure::{nice_number, pick_frames, short, PALETTE};
use crate::output::mechanism::{Ground, Stage};
use crate::output::report::escape;
use serde::Serialize;
use std::fmt::Write as _;
use std::io::{self, Write};

/// Most points kept per link and frame (both ends kept).
pub const MAX_LINK_POINTS: usize = 48;

fn hex(c: plotters::style::RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// Colour of link `l` in the animations.
pub fn link_color(l: usize) -> String {
    hex(PALETTE[l % PALETTE.len()])
}

/// `pts` thinned to at most [`MAX_LINK_POINTS`], ends kept.
fn thin(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    pick_frames(pts.len(), MAX_LINK_POINTS)
        .into_iter()
        .map(|i| pts[i])
        .collect()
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
    let (bx, by, bw, bh) = (20.0, 50.0, width - 40.0, height - 110.0);
    let chosen: Vec<&ShapeFrame> = pick_frames(frames.len(), max_frames)
        .into_iter()
        .map(|i| &frames[i])
        .collect();
    let stage = Stage::fit(&chosen, ground);
    let t0 = chosen.first().map_or(0.0, |f| f.t);
    let t1 = chosen.last().map_or(0.0, |f| f.t);
    let span = t1 - t0;
    let play = if span.is_finite() && span > 0.0 {
        span.clamp(2.0, 20.0)
    } else {
        2.0
    };
    let speed = if span > 0.0 { span / play } else { 1.0 };
    writeln!(
        w,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif">
<title>{t}</title>
<rect x="0" y="0" width="{width}" height="{height}" fill="#ffffff"/>
<text x="{:.1}" y="30" font-size="16" text-anchor="middle" fill="#3c3c3c">{t} — t = {} … {} s, played at {}× speed</text>"##,
        width / 2.0,
        short(t0),
        short(t1),
        short(speed),
        t = escape(title),
    )?;
    // Scale bar: a nice length in metres, at the view's scale.
    let [x0, x1, y0, y1] = stage.bounds;
    let px_per_m = (bw / (x1 - x0)).min(bh / (y1 - y0));
    let bar_m = nice_number((x1 - x0) / 5.0);
    writeln!(
        w,
        r##"<polyline points="30,{y:.1} {x:.1},{y:.1}" stroke="#3c3c3c" stroke-width="2" fill="none"/><text x="30" y="{ty:.1}" font-size="13" fill="#3c3c3c">{} m</text>"##,
        short(bar_m),
        y = height - 24.0,
        x = 30.0 + bar_m * px_per_m,
        ty = height - 32.0
    )?;
    writeln!(
        w,
        r#"<svg x="{bx}" y="{by}" width="{bw}" height="{bh}" viewBox="{}" preserveAspectRatio="xMidYMid meet">"#,
        stage.view_box()
    )?;
    w.write_all(stage.ground_svg(ground).as_bytes())?;
    let key_times = (span > 0.0 && chosen.len() > 1).then(|| {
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
        s
    });
    let n_links = chosen.first().map_or(0, |f| f.links.len());
    for l in 0..n_links {
        let pts = |f: &ShapeFrame| stage.points(&thin(f.links.get(l).map_or(&[][..], |p| p)));
        let first = chosen.first().map(|f| pts(f)).unwrap_or_default();
        write!(
            w,
            r#"<polyline points="{first}" fill="none" stroke="{}" stroke-width="3" stroke-linejoin="round" stroke-linecap="round" vector-effect="non-scaling-stroke">"#,
            link_color(l)
        )?;
        if chosen.len() > 1 {
            let values: Vec<String> = chosen.iter().map(|f| pts(f)).collect();
            write!(
                w,
                r#"<animate attributeName="points" values="{}" dur="{play}s" repeatCount="indefinite""#,
                values.join(";")
            )?;
            if let Some(k) = &key_times {
                write!(w, r#" keyTimes="{k}""#)?;
            }
            write!(w, "/>")?;
        }
        writeln!(w, "</polyline>")?;
    }
    writeln!(w, "</svg>")?;
    // Progress bar along the bottom.
    let bar_w = width - 200.0;
    write!(
        w,
        r##"<rect x="180" y="{y:.1}" width="{bar_w}" height="6" fill="#e1e1e1"/><rect x="180" y="{y:.1}" width="0" height="6" fill="#1f77b4">"##,
        y = height - 30.0,
    )?;
    if chosen.len() > 1 {
        write!(
            w,
            r#"<animate attributeName="width" from="0" to="{bar_w}" dur="{play}s" repeatCount="indefinite"/>"#
        )?;
    }
    writeln!(w, "</rect>\n</svg>")
}

/// A column shown beside the animation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShownColumn {
    /// Name as in `timeseries.csv`.
    pub name: String,
    /// SI unit symbol.
    pub unit: String,
}

/// The frames the report's scrubber steps through: thinned shapes in
/// rounded model coordinates, and every column's value at each frame's
/// time (the nearest recorded row).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Animation {
    /// Where the links are drawn.
    #[serde(skip)]
    pub stage: Stage,
    /// Ground marks, SVG in stage coordinates.
    #[serde(skip)]
    pub ground_svg: String,
    /// Link names, in model order.
    pub links: Vec<String>,
    /// Link colours, in model order.
    pub colors: Vec<String>,
    /// Frame times \[s\].
    pub times: Vec<f64>,
    /// Per frame, per link, the points flattened `x0, y0, x1, y1, …` \[m\]
    /// (y up).
    pub shapes: Vec<Vec<Vec<f64>>>,
    /// The columns of [`Animation::values`].
    pub columns: Vec<ShownColumn>,
    /// Per frame, the value of each column (`null` when not finite).
    pub values: Vec<Vec<Option<f64>>>,
    /// Seconds of playback for the whole run.
    pub play_s: f64,
}

impl Animation {
    /// At most `max_frames` evenly spread recorded shapes of `res`.
    pub fn new(
        res: &SimResult,
        ground: &[Ground],
        links: Vec<String>,
        max_frames: usize,
    ) -> Animation {
        let chosen: Vec<&ShapeFrame> = pick_frames(res.shapes.len(), max_frames)
            .into_iter()
            .map(|i| &res.shapes[i])
            .collect();
        let stage = Stage::fit(&chosen, ground);
        let shapes = chosen
            .iter()
            .map(|f| {
                f.links
                    .iter()
                    .map(|pts| {
                        thin(pts)
                            .iter()
                            .flat_map(|p| [stage.round(p[0]), stage.round(p[1])])
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let values = chosen
            .iter()
            .map(|f| {
                let row = nearest(&res.times, f.t).and_then(|i| res.rows.get(i));
                (0..res.columns.len())
                    .map(|k| {
                        row.and_then(|r| r.get(k))
                            .copied()
                            .filter(|v| v.is_finite())
                    })
                    .collect()
            })
            .collect();
        let times: Vec<f64> = chosen.iter().map(|f| f.t).collect();
        let span = match (times.first(), times.last()) {
            (Some(a), Some(b)) if b > a => b - a,
            _ => 0.0,
        };
        Animation {
            ground_svg: stage.ground_svg(ground),
            stage,
            colors: (0..links.len()).map(link_color).collect(),
            links,
            times,
            shapes,
            columns: res
                .columns
                .iter()
                .map(|c| ShownColumn {
                    name: c.name.clone(),
                    unit: c.unit.to_string(),
                })
                .collect(),
            values,
            play_s: span.clamp(2.0, 20.0),
        }
    }
}

/// Index of the time in ascending `times` nearest to `t`.
pub fn nearest(times: &[f64], t: f64) -> Option<usize> {
    if times.is_empty() {
        return None;
    }
    let i = times.partition_point(|&x| x < t);
    if i == 0 {
        return Some(0);
    }
    if i == times.len() {
        return Some(i - 1);
    }
    Some(if t - times[i - 1] <= times[i] - t {
        i - 1
    } else {
        i
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::tests::synthetic;

    #[test]
    fn nearest_time() {
        let t = [0.0, 0.1, 0.2, 0.3];
        assert_eq!(nearest(&t, -1.0), Some(0));
        assert_eq!(nearest(&t, 0.14), Some(1));
        assert_eq!(nearest(&t, 0.16), Some(2));
        assert_eq!(nearest(&t, 9.0), Some(3));
        assert_eq!(nearest(&[], 0.0), None);
    }

    #[test]
    fn animation_values_are_the_rows_at_the_frame_times() {
        let res = synthetic();
        let a = Animation::new(&res, &[], vec!["rod".into()], 10);
        // shapes recorded at rows 0, 2, 4
        assert_eq!(a.times, [0.0, 0.02, 0.04]);
        assert_eq!(a.values.len(), 3);
        assert_eq!(a.values[1][0], Some(res.rows[2][0]));
        assert_eq!(a.values[2][3], Some(res.rows[4][3]));
        assert_eq!(a.columns[0].name, "tip.x");
        // 5 points per link, flattened
        assert_eq!(a.shapes[0][0].len(), 10);
        approx::assert_abs_diff_eq!(a.play_s, 2.0, epsilon = 1e-15);
    }

    #[test]
    fn long_links_are_thinned_with_their_ends() {
        let pts: Vec<[f64; 2]> = (0..201).map(|i| [f64::from(i), 0.0]).collect();
        let t = thin(&pts);
        assert_eq!(t.len(), MAX_LINK_POINTS);
        assert_eq!(t[0].map(f64::to_bits), [0f64, 0.0].map(f64::to_bits));
        assert_eq!(
            t[MAX_LINK_POINTS - 1].map(f64::to_bits),
            [200f64, 0.0].map(f64::to_bits)
        );
    }

    #[test]
    fn motion_svg_animates_every_link() {
        let res = synthetic();
        let mut buf = Vec::new();
        write_motion_svg(
            &mut buf,
            &res.shapes,
            &[Ground::Pivot([0.0, 0.0])],
            "rod",
            10,
        )
        .unwrap();
        let s = String::from_utf8(buf).unwrap();
        let doc = roxmltree::Document::parse(&s).unwrap();
        let anim: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("animate"))
            .collect();
        // one per link, one for the progress bar
        assert_eq!(anim.len(), 2);
        let values = anim[0].attribute("values").unwrap();
        assert_eq!(values.split(';').count(), 3);
        assert_eq!(
            anim[0].attribute("keyTimes"),
            Some("0.000000;0.500000;1.000000")
        );
    }
}
