//! The plot files and `report.html` of one `cmech run`: every figure drawn
//! once, written as its own SVG (and PNG on request) and inline in the page.

use crate::analysis::study::ErrorEstimate;
use crate::analysis::transient::SimResult;
use crate::model::Mechanism;
use crate::output::chart::Chart;
use crate::output::figure::{short, svg_string, write_png};
use crate::output::mechanism::Snapshots;
use crate::output::motion::{write_motion_svg, Animation};
use crate::output::report::{replace_section, write_html, Body, Plot, Report, Section};
use crate::output::summary::{SchemeSummary, Status, Summary};
use crate::output::{energy_chart, ground_marks, probe_charts};
use std::io;

/// PNG pixels per SVG pixel.
pub const PNG_SCALE: f64 = 2.0;
/// Snapshots drawn in `snapshots.svg`.
pub const SNAPSHOTS: usize = 8;
/// Frames of `motion.svg`.
pub const MOTION_FRAMES: usize = 240;
/// Frames the report's scrubber steps through.
pub const REPORT_FRAMES: usize = 400;
/// An energy gain above this fraction of the energy scale is a warning
/// (the threshold `cmech run` prints its warning at).
pub const ENERGY_GAIN_WARNING: f64 = 1e-2;

/// `name` with every character but ASCII letters, digits, `_` and `-`
/// replaced by `_`.
pub fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

enum Fig<'a> {
    Chart(Chart),
    Snapshots(Snapshots<'a>),
}

impl Fig<'_> {
    fn svg(&self) -> io::Result<String> {
        match self {
            Fig::Chart(c) => svg_string(c),
            Fig::Snapshots(s) => svg_string(s),
        }
    }
    fn png(&self) -> io::Result<Vec<u8>> {
        let mut buf = Vec::new();
        match self {
            Fig::Chart(c) => write_png(&mut buf, c, PNG_SCALE)?,
            Fig::Snapshots(s) => write_png(&mut buf, s, PNG_SCALE)?,
        }
        Ok(buf)
    }
    #[cfg(test)]
    fn size(&self) -> (u32, u32) {
        use crate::output::figure::Figure;
        match self {
            Fig::Chart(c) => c.size(),
            Fig::Snapshots(s) => s.size(),
        }
    }
}

/// The files of a run after the tables: `probe_<name>.svg` per probe,
/// `energy.svg`, `snapshots.svg` (each with a `.png` if `png`),
/// `motion.svg`, and `report.html`, in that order, as `(name, bytes)`.
pub fn run_files(
    res: &SimResult,
    mech: &Mechanism,
    summary: &Summary,
    png: bool,
) -> Vec<(String, io::Result<Vec<u8>>)> {
    let title = mech.title.clone().unwrap_or_else(|| mech.name.clone());
    let ground = ground_marks(mech);
    let mut figs: Vec<(String, Fig<'_>)> = Vec::new();
    for (probe, mut chart) in probe_charts(res) {
        chart.title = format!("{title}: {}", chart.title);
        figs.push((format!("probe_{}", file_safe(&probe)), Fig::Chart(chart)));
    }
    if let Some(chart) = energy_chart(res, &title) {
        figs.push(("energy".into(), Fig::Chart(chart)));
    }
    let snap_title = format!("{title}: snapshots");
    if !res.shapes.is_empty() {
        figs.push((
            "snapshots".into(),
            Fig::Snapshots(Snapshots {
                frames: &res.shapes,
                ground: &ground,
                max_frames: SNAPSHOTS,
                title: &snap_title,
                labels: None,
            }),
        ));
    }
    let mut files = Vec::new();
    let mut plots = Vec::new();
    for (stem, fig) in &figs {
        let svg = fig.svg();
        if let Ok(s) = &svg {
            plots.push(Plot {
                caption: format!("{stem}.svg"),
                svg: s.clone(),
            });
        }
        files.push((format!("{stem}.svg"), svg.map(String::into_bytes)));
        if png {
            files.push((format!("{stem}.png"), fig.png()));
        }
    }
    if !res.shapes.is_empty() {
        let mut buf = Vec::new();
        let r = write_motion_svg(&mut buf, &res.shapes, &ground, &title, MOTION_FRAMES);
        files.push(("motion.svg".into(), r.map(|()| buf)));
    }
    let report = run_report(res, mech, summary, plots);
    let mut buf = Vec::new();
    let r = write_html(&mut buf, &report);
    files.push(("report.html".into(), r.map(|()| buf)));
    files
}

fn sci(v: f64) -> String {
    format!("{v:.3e}")
}

fn scheme(s: &SchemeSummary) -> String {
    match s {
        SchemeSummary::Newmark { a1, a2 } => format!("Newmark (a1 = {a1}, a2 = {a2})"),
        SchemeSummary::GenAlpha { rho_inf } => format!("generalized-α (ρ∞ = {rho_inf})"),
        SchemeSummary::EnergyMomentum => "energy–momentum".into(),
    }
}

/// The page of one run.
pub fn run_report(res: &SimResult, mech: &Mechanism, s: &Summary, plots: Vec<Plot>) -> Report {
    let title = mech.title.clone().unwrap_or_else(|| mech.name.clone());
    let f = |k: &str, v: String| (k.to_string(), v);
    let status = match s.status {
        Status::Completed => "completed",
        Status::Failed => "failed",
        Status::Interrupted => "interrupted (Ctrl-C)",
    };
    let mut run = vec![
        f("status", status.into()),
        f("steps", s.steps.to_string()),
        f(
            "simulated to",
            s.t_end_s
                .map_or("–".into(), |t| format!("t = {} s", short(t))),
        ),
        f(
            "Newton iterations",
            format!(
                "{} in total, at most {} in one step",
                s.newton_iterations.total, s.newton_iterations.max_per_step
            ),
        ),
        f("residual evaluations", s.residual_evaluations.to_string()),
        f("wall time", format!("{:.3} s", s.wall_time_s)),
    ];
    if let Some(p) = s.found_load {
        run.push(f("load found by the initial search", sci(p)));
    }
    let mut sections = vec![Section {
        id: "run".into(),
        heading: "Run".into(),
        body: Body::Facts(run),
    }];
    sections.push(Section {
        id: "energy-balance".into(),
        heading: "Energy balance".into(),
        body: Body::Facts(vec![
            f(
                "error max |ΔK + ΔV − W + D| / scale",
                s.energy_balance_error.map_or("n/a".into(), sci),
            ),
            f(
                "largest gain (energy created)",
                s.energy_balance_gain.map_or("n/a".into(), sci),
            ),
            f(
                "scale",
                "max(K₀ + V₀, max |W|); the balance should stay constant".into(),
            ),
        ]),
    });
    sections.push(Section {
        id: "error-estimate".into(),
        heading: "Time-discretisation error".into(),
        body: Body::Text(
            "not estimated: run with --estimate-error for an estimate from one extra run at Δt/2"
                .into(),
        ),
    });
    let mut warnings = Vec::new();
    if let Some(g) = s.energy_balance_gain.filter(|g| *g > ENERGY_GAIN_WARNING) {
        warnings.push(format!(
            "the energy balance rose by {g:.2e} of the energy scale: energy was created \
             numerically, so the motion is not trustworthy (try more nodes, a smaller step, \
             or generalized_alpha(rho_inf = 0.8))"
        ));
    }
    if let Some(fl) = &s.failure {
        warnings.push(format!(
            "the solver stopped at step {} (t = {} s): {}{}; {}",
            fl.step,
            short(fl.t),
            fl.reason,
            fl.worst_residual
                .as_ref()
                .map_or(String::new(), |w| format!(", largest residual {w}")),
            fl.hint
        ));
        if let Some(loc) = &fl.location {
            warnings.push(format!("the failing part is declared at {loc}"));
        }
    }
    if s.status == Status::Interrupted {
        warnings.push("interrupted: the results stop where the run was stopped".into());
    }
    sections.push(Section {
        id: "warnings".into(),
        heading: "Warnings".into(),
        body: Body::List {
            items: warnings,
            empty: "none".into(),
        },
    });
    if !s.peak_stress.is_empty() {
        sections.push(Section {
            id: "peak-stress".into(),
            heading: "Peak outer-fibre stress".into(),
            body: Body::Table {
                header: vec![
                    "link".into(),
                    "stress [Pa]".into(),
                    "t [s]".into(),
                    "u [-]".into(),
                ],
                rows: s
                    .peak_stress
                    .iter()
                    .map(|p| vec![p.link.clone(), sci(p.pa), short(p.t), format!("{:.3}", p.u)])
                    .collect(),
            },
        });
    }
    let st = &s.settings;
    let mut settings = vec![
        f("duration", format!("{} s", short(st.duration_s))),
        f("time step", format!("{} s", st.step_s)),
        f("scheme", scheme(&st.scheme)),
        f("nodes (default per link)", st.nodes.to_string()),
        f("spatial integrator", format!("{:?}", st.integrator)),
        f("Newton tolerance", sci(st.newton_tol)),
        f("Newton iteration limit", st.max_iterations.to_string()),
    ];
    let over = serde_json::to_string(&s.overrides).unwrap_or_default();
    if over != "{}" {
        settings.push(f("command-line overrides", over));
    }
    sections.push(Section {
        id: "settings".into(),
        heading: "Settings".into(),
        body: Body::Facts(settings),
    });
    if !st.grid.is_empty() {
        sections.push(Section {
            id: "grid".into(),
            heading: "Grid per link".into(),
            body: Body::Table {
                header: vec![
                    "link".into(),
                    "intervals".into(),
                    "segments".into(),
                    "integrator".into(),
                ],
                rows: st
                    .grid
                    .iter()
                    .map(|g| {
                        vec![
                            g.link.clone(),
                            g.intervals.to_string(),
                            g.segments.to_string(),
                            format!("{:?}", g.integrator),
                        ]
                    })
                    .collect(),
            },
        });
    }
    let links = mech.links.iter().map(|l| l.name.clone()).collect();
    Report {
        title,
        source: s.source.clone(),
        generator: format!("cmech {} run", s.cmech_version),
        sections,
        animation: (!res.shapes.is_empty())
            .then(|| Animation::new(res, &ground_marks(mech), links, REPORT_FRAMES)),
        plots,
    }
}

/// The report section of an error estimate.
pub fn error_estimate_section(est: &ErrorEstimate) -> Section {
    let mut rows: Vec<Vec<String>> = est
        .columns
        .iter()
        .map(|c| {
            vec![
                c.column.clone(),
                format!("{} {}", sci(c.abs), c.unit),
                sci(c.rel),
                short(c.at),
            ]
        })
        .collect();
    if let Some(fl) = &est.extra_failure {
        rows.push(vec![
            format!("note: the half-step run stopped early ({fl})"),
            String::new(),
            String::new(),
            String::new(),
        ]);
    }
    Section {
        id: "error-estimate".into(),
        heading: format!(
            "Time-discretisation error (order {}, from a run at Δt/2)",
            est.order
        ),
        body: Body::Table {
            header: vec![
                "column".into(),
                "max |error|".into(),
                "of its peak".into(),
                "largest at t [s]".into(),
            ],
            rows,
        },
    }
}

/// A run's `report.html` with its error-estimate section filled in;
/// `None` if `html` has no such section.
pub fn with_error_estimate(html: &str, est: &ErrorEstimate) -> Option<String> {
    replace_section(html, &error_estimate_section(est))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::study::ProbeError;
    use crate::output::summary::Overrides;
    use crate::output::tests::{mechanism, synthetic};

    fn files(png: bool) -> Vec<(String, Vec<u8>)> {
        let res = synthetic();
        let m = mechanism();
        let s = Summary::new(&res, &m, "rod.mech", Overrides::default(), 0.25, None);
        run_files(&res, &m, &s, png)
            .into_iter()
            .map(|(n, b)| (n, b.unwrap()))
            .collect()
    }

    #[test]
    fn names_and_order_of_the_files() {
        let names: Vec<String> = files(true).into_iter().map(|f| f.0).collect();
        assert_eq!(
            names,
            [
                "probe_tip.svg",
                "probe_tip.png",
                "energy.svg",
                "energy.png",
                "snapshots.svg",
                "snapshots.png",
                "motion.svg",
                "report.html"
            ]
        );
        assert_eq!(files(false).len(), 5);
    }

    #[test]
    fn report_holds_summary_plots_and_animation() {
        let all = files(false);
        let html = String::from_utf8(all.last().unwrap().1.clone()).unwrap();
        for want in [
            "<h1>rod</h1>",
            "<code id=\"source\">rod.mech</code>",
            "<tr><th>steps</th><td>4</td></tr>",
            "12 in total, at most 4 in one step",
            "<tr><th>wall time</th><td>0.250 s</td></tr>",
            // energy balance error of the hand-made numbers: 0.06
            "6.000e-2",
            "not estimated",
            "<input id=\"scrub\" type=\"range\" min=\"0\" max=\"2\"",
            "<figcaption>energy.svg</figcaption>",
            "<figcaption>snapshots.svg</figcaption>",
        ] {
            assert!(html.contains(want), "missing {want}");
        }
        // each plot inline once, as in its own file
        assert_eq!(html.matches("<figure><svg").count(), 3);
        let energy = String::from_utf8(all[1].1.clone()).unwrap();
        assert!(html.contains(&energy[energy.find("<svg").unwrap()..]));
    }

    #[test]
    fn the_error_estimate_is_filled_in_later() {
        let all = files(false);
        let html = String::from_utf8(all.last().unwrap().1.clone()).unwrap();
        let est = ErrorEstimate {
            columns: vec![ProbeError {
                column: "tip.y".into(),
                unit: "m",
                abs: 1.5e-5,
                rel: 3.7e-5,
                at: 0.04,
            }],
            order: 2.0,
            extra_stats: Default::default(),
            extra_failure: None,
        };
        let h = with_error_estimate(&html, &est).unwrap();
        assert!(!h.contains("not estimated"));
        assert!(h.contains("<td>tip.y</td><td>1.500e-5 m</td><td>3.700e-5</td><td>0.04</td>"));
        assert!(h.contains("order 2, from a run at Δt/2"));
    }

    #[test]
    fn a_big_energy_gain_is_a_warning() {
        let res = synthetic();
        let m = mechanism();
        let mut s = Summary::new(&res, &m, "rod.mech", Overrides::default(), 0.25, None);
        s.energy_balance_gain = Some(0.2);
        let mut buf = Vec::new();
        write_html(&mut buf, &run_report(&res, &m, &s, vec![])).unwrap();
        let h = String::from_utf8(buf).unwrap();
        assert!(h.contains("the energy balance rose by 2.00e-1"), "{h}");
    }

    #[test]
    fn figure_sizes() {
        let res = synthetic();
        let g = [];
        let f = Fig::Snapshots(Snapshots {
            frames: &res.shapes,
            ground: &g,
            max_frames: 3,
            title: "x",
            labels: None,
        });
        assert_eq!(f.size().1, 640);
    }

    #[test]
    fn file_names_are_safe() {
        assert_eq!(file_safe("tip-1_a"), "tip-1_a");
        assert_eq!(file_safe("a b/c"), "a_b_c");
    }
}
