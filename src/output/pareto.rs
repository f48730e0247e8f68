//! The study's error–cost plot (`study_pareto.svg`): every run of a
//! `cmech study` with a measured error, relative error against wall time
//! on log–log axes, the Pareto front joined and its runs named.

use crate::analysis::study::Study;
use crate::output::figure::titled;
use crate::output::figure::{draw_legend, font, legend_width, px, svg_string, Figure, AXIS, GRID};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::io;

/// Colour of the runs off the front.
const RUN: RGBColor = RGBColor(51, 102, 153);
/// Colour of the front and its runs.
const FRONT: RGBColor = RGBColor(204, 0, 51);
/// Plot area with axis labels \[px\]; the legend column is added to it.
const PLOT: (f64, f64) = (760.0, 460.0);
/// Height of the title band \[px\].
const TITLE_H: f64 = 40.0;

/// The error–cost figure of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Pareto {
    title: String,
    /// `(wall [s], relative error, setting)` of every run with an error > 0.
    runs: Vec<(f64, f64, String)>,
    /// The same for the Pareto front, cheapest first.
    front: Vec<(f64, f64, String)>,
}

impl Pareto {
    /// The figure of study `s` under `title`.
    #[must_use]
    pub fn new(s: &Study, title: &str) -> Pareto {
        let point = |i: usize| {
            let r = &s.runs[i];
            match r.error {
                Some(e) if e > 0.0 && r.wall > 0.0 => Some((r.wall, e, r.setting.label())),
                _ => None,
            }
        };
        Pareto {
            title: title.to_string(),
            runs: (0..s.runs.len()).filter_map(point).collect(),
            front: s.pareto.iter().filter_map(|&i| point(i)).collect(),
        }
    }

    fn labels(&self) -> [String; 2] {
        ["run".to_string(), "Pareto front".to_string()]
    }
}

/// Decades covering `values` (> 0), at least one.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    let (a, b) = (lo.log10().floor(), hi.log10().ceil());
    (10f64.powf(a), 10f64.powf(b.max(a + 1.0)))
}

impl Figure for Pareto {
    fn size(&self) -> (u32, u32) {
        let legend = legend_width(self.labels().into_iter());
        ((PLOT.0 + legend) as u32, (TITLE_H + PLOT.1) as u32)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: f64,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let body = titled(root, &self.title, TITLE_H, s)?;
        let (plot, legend) = body.split_horizontally(px(PLOT.0, s));
        if self.runs.is_empty() {
            let (w, h) = plot.dim_in_pixel();
            plot.draw(&Text::new(
                "no run with a measured error",
                ((w / 2) as i32, (h / 2) as i32),
                font(16.0, s, AXIS).pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
            return Ok(());
        }
        let (x0, x1) = decades(self.runs.iter().map(|r| r.0));
        let (y0, y1) = decades(self.runs.iter().map(|r| r.1));
        let mut chart = ChartBuilder::on(&plot)
            .margin(px(10.0, s))
            .margin_right(px(16.0, s))
            .x_label_area_size(px(50.0, s))
            .y_label_area_size(px(80.0, s))
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        let tick = |v: &f64| format!("{v:.0e}");
        chart
            .configure_mesh()
            .x_desc("wall time [s]")
            .y_desc("relative error (max over time, of the peak)")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(font(15.0, s, AXIS))
            .axis_desc_style(font(16.5, s, AXIS))
            .axis_style(AXIS.stroke_width(1))
            .bold_line_style(GRID.stroke_width(1))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        chart.draw_series(
            self.runs
                .iter()
                .map(|r| Circle::new((r.0, r.1), px(3.0, s), RUN.filled())),
        )?;
        if self.front.len() > 1 {
            chart.draw_series(LineSeries::new(
                self.front.iter().map(|r| (r.0, r.1)),
                FRONT.stroke_width(px(2.0, s) as u32),
            ))?;
        }
        let name = font(12.0, s, AXIS).pos(Pos::new(HPos::Left, VPos::Bottom));
        for r in &self.front {
            chart.draw_series(std::iter::once(Circle::new(
                (r.0, r.1),
                px(4.5, s),
                FRONT.filled(),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                r.2.clone(),
                (r.0, r.1),
                name.clone(),
            )))?;
        }
        let [a, b] = self.labels();
        draw_legend(&legend, &[(a, RUN, false), (b, FRONT, false)], 10.0, s)
    }
}

/// `study_pareto.svg` of study `s`.
pub fn svg(s: &Study, title: &str) -> io::Result<String> {
    svg_string(&Pareto::new(s, title))
}
