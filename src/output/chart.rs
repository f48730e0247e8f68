//! Line charts of columns against time: one or more stacked panels sharing
//! the time axis, each with its own y axis (label with unit) and a legend in
//! a column of its own to the right, so that it never covers a curve.

use crate::output::figure::titled;
use crate::output::figure::{
    draw_legend, finite_range, font, format_tick, legend_width, px, Figure, AXIS, GRID, PALETTE,
};
use plotters::coord::Shift;
use plotters::prelude::*;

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

/// Width of the plotting part \[px\]; the legend column is added to it.
const PLOT_W: f64 = 800.0;
/// Height of the title band \[px\].
const TITLE_H: f64 = 40.0;
/// Height of one panel, axis labels included \[px\].
const PANEL_H: f64 = 300.0;
/// Most tick labels on the time axis.
const X_LABELS: usize = 9;
/// Most tick labels on a y axis.
const Y_LABELS: usize = 7;
/// Most points drawn per series; longer series are decimated.
const MAX_POINTS: usize = 2000;

impl Chart {
    fn legend_w(&self) -> f64 {
        legend_width(
            self.panels
                .iter()
                .flat_map(|p| p.series.iter().map(|s| s.label.clone())),
        )
    }
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as f64;
        (
            (PLOT_W + self.legend_w()) as u32,
            (TITLE_H + n * PANEL_H) as u32,
        )
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: f64,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let body = titled(root, &self.title, TITLE_H, s)?;
        let all_x = self
            .panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.x.iter().copied()));
        let (x0, x1) = widen(finite_range(all_x).unwrap_or((0.0, 1.0)), 0.0);
        let areas = body.split_evenly((self.panels.len().max(1), 1));
        let mut color_index = 0;
        for (panel, area) in self.panels.iter().zip(&areas) {
            let (plot, legend) = area.split_horizontally(px(PLOT_W, s));
            let ys = panel.series.iter().flat_map(|s| s.y.iter().copied());
            let (y0, y1) = widen(finite_range(ys).unwrap_or((0.0, 1.0)), 0.05);
            let mut chart = ChartBuilder::on(&plot)
                .margin(px(10.0, s))
                .margin_right(px(16.0, s))
                .x_label_area_size(px(50.0, s))
                .y_label_area_size(px(90.0, s))
                .build_cartesian_2d(x0..x1, y0..y1)?;
            let fx = |v: &f64| format_tick(*v, x1 - x0, X_LABELS);
            let fy = |v: &f64| format_tick(*v, y1 - y0, Y_LABELS);
            chart
                .configure_mesh()
                .x_desc(self.x_label.clone())
                .y_desc(panel.y_label.clone())
                .x_labels(X_LABELS)
                .y_labels(Y_LABELS)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .label_style(font(15.0, s, AXIS))
                .axis_desc_style(font(16.5, s, AXIS))
                .axis_style(AXIS.stroke_width(1))
                .bold_line_style(GRID.stroke_width(1))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            let mut entries = Vec::new();
            for series in &panel.series {
                let color = PALETTE[color_index % PALETTE.len()];
                color_index += 1;
                let style = color.stroke_width(px(1.8, s) as u32);
                let (xs, ys) = decimate(&series.x, &series.y, MAX_POINTS);
                for run in finite_runs(&xs, &ys) {
                    if run.len() == 1 {
                        chart.draw_series(std::iter::once(Circle::new(
                            run[0],
                            px(2.5, s),
                            color.filled(),
                        )))?;
                    } else if series.dashed {
                        chart.draw_series(DashedLineSeries::new(
                            run,
                            px(7.0, s),
                            px(4.0, s),
                            style,
                        ))?;
                    } else {
                        chart.draw_series(LineSeries::new(run, style))?;
                    }
                }
                entries.push((series.label.clone(), color, series.dashed));
            }
            draw_legend(&legend, &entries, 10.0, s)?;
        }
        Ok(())
    }
}

/// `(lo, hi)` padded by `pad` of its span; an empty span is widened.
fn widen((lo, hi): (f64, f64), pad: f64) -> (f64, f64) {
    let span = hi - lo;
    if span <= f64::EPSILON * lo.abs().max(hi.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    (lo - pad * span, hi + pad * span)
}

/// The stretches of consecutive finite points.
fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            run.push((a, b));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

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
        let (mut lo, mut hi) = (start, start);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::figure::svg_string;

    fn chart() -> Chart {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.02).collect();
        let y: Vec<f64> = x.iter().map(|t| (6.0 * t).sin()).collect();
        let mut broken = y.clone();
        broken[20] = f64::NAN;
        Chart {
            title: "rod: probe tip".into(),
            x_label: "t [s]".into(),
            panels: vec![
                Panel {
                    y_label: "length [m]".into(),
                    series: vec![
                        Series {
                            label: "tip.x".into(),
                            x: x.clone(),
                            y,
                            dashed: false,
                        },
                        Series {
                            label: "tip.y".into(),
                            x: x.clone(),
                            y: broken,
                            dashed: true,
                        },
                    ],
                },
                Panel {
                    y_label: "angle [rad]".into(),
                    series: vec![Series {
                        label: "tip.angle".into(),
                        x,
                        y: vec![0.25; 50],
                        dashed: false,
                    }],
                },
            ],
        }
    }

    #[test]
    fn svg_has_labels_units_and_a_legend_beside_the_plot() {
        let c = chart();
        let svg = svg_string(&c).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let texts: Vec<String> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").trim().to_string())
            .collect();
        for want in [
            "rod: probe tip",
            "t [s]",
            "length [m]",
            "angle [rad]",
            "tip.y",
        ] {
            assert!(texts.iter().any(|t| t == want), "{want} in {texts:?}");
        }
        // Every legend label starts right of the plotting part (800 px):
        // it cannot cover a curve.
        for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
            let t = n.text().unwrap_or("").trim();
            if t.starts_with("tip.") {
                let x: f64 = n.attribute("x").unwrap().parse().unwrap();
                assert!(x > PLOT_W, "{t} at x = {x}");
            }
        }
        // The curves: the solid one whole, the broken dashed one in pieces.
        let lines = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .count();
        assert!(lines > 10, "{lines}");
        let (w, h) = c.size();
        assert_eq!(h, 640);
        assert!(w > 850 && w < 1000, "{w}");
    }

    #[test]
    fn png_is_drawn_with_the_embedded_font() {
        let mut buf = Vec::new();
        crate::output::figure::write_png(&mut buf, &chart(), 2.0).unwrap();
        assert_eq!(&buf[..8], b"\x89PNG\r\n\x1a\n");
        let dec = png::Decoder::new(std::io::Cursor::new(buf));
        let reader = dec.read_info().unwrap();
        let (w, h) = chart().size();
        assert_eq!(reader.info().width, 2 * w);
        assert_eq!(reader.info().height, 2 * h);
    }

    #[test]
    fn decimation_keeps_peaks_and_ends() {
        let x: Vec<f64> = (0..10_000).map(f64::from).collect();
        let mut y = vec![0.0; 10_000];
        y[4321] = 7.0;
        let (xo, yo) = decimate(&x, &y, 100);
        assert!(xo.len() <= 102, "{}", xo.len());
        assert!(yo.contains(&7.0));
        assert_eq!(xo.last().map(|x| x.to_bits()), Some(9999f64.to_bits()));
        assert_eq!(xo[0].to_bits(), 0f64.to_bits());
    }
}
