//! Text forms of a study: CSV, the fixed-width table and the Pareto SVG
//! (strings only; the CLI writes them).

use super::*;

/// The study as CSV: one row per run.
pub fn to_csv(s: &Study) -> String {
    let mut out = String::from(
        "step_s,nodes,segments,segments_used,intervals_used,scheme,wall_s,steps,newton_iterations,max_newton_per_step,residual_evaluations,rel_error,reference,pareto,failure",
    );
    for c in &s.columns {
        out.push_str(&format!(",{c}.abs_error,{c}.rel_error"));
    }
    out.push('\n');
    for (i, r) in s.runs.iter().enumerate() {
        let st = &r.setting;
        out.push_str(&format!(
            "{},{},{},{},{},{},{:.6e},{},{},{},{},{},{},{},{}",
            st.step,
            st.nodes,
            st.segments.map_or("auto".into(), |x| x.to_string()),
            r.segments_used,
            r.intervals_used,
            scheme_label(&st.scheme),
            r.wall,
            r.stats.steps,
            r.stats.newton_iterations,
            r.stats.max_newton_per_step,
            r.stats.residual_evaluations,
            r.error.map_or(String::new(), |e| format!("{e:.6e}")),
            r.is_reference,
            s.pareto.contains(&i),
            r.failure.as_deref().map_or(String::new(), csv_quote),
        ));
        for k in 0..s.columns.len() {
            match r.errors.get(k).copied().flatten() {
                Some(e) => out.push_str(&format!(",{:.6e},{:.6e}", e.abs, e.rel)),
                None => out.push_str(",,"),
            }
        }
        out.push('\n');
    }
    out
}

pub(super) fn csv_quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// The study as a plain-text table (what `cmech study` prints).
pub fn to_table(s: &Study) -> String {
    let mut out = format!(
        "{:>10} {:>5} {:>5} {:>4} {:>10} {:>10} {:>7} {:>6} {:>11}  {}\n",
        "dt [s]", "nodes", "used", "seg", "scheme", "wall [s]", "newton", "max/st", "rel error", ""
    );
    for (i, r) in s.runs.iter().enumerate() {
        let st = &r.setting;
        let err = if r.is_reference {
            "reference".to_string()
        } else {
            r.error.map_or("-".into(), |e| format!("{e:.3e}"))
        };
        let mark = if s.pareto.contains(&i) {
            "pareto"
        } else if r.failure.is_some() {
            "FAILED"
        } else {
            ""
        };
        out.push_str(&format!(
            "{:>10} {:>5} {:>5} {:>4} {:>10} {:>10.4} {:>7} {:>6} {:>11}  {}\n",
            fmt_g(st.step),
            st.nodes,
            r.intervals_used,
            r.segments_used,
            scheme_label(&st.scheme),
            r.wall,
            r.stats.newton_iterations,
            r.stats.max_newton_per_step,
            err,
            mark
        ));
        if let Some(f) = &r.failure {
            out.push_str(&format!("{:>12}{f}\n", ""));
        }
    }
    if !s.richardson.is_empty() {
        out.push_str("\nRichardson (three levels of one parameter, the others fixed):\n");
        for rc in &s.richardson {
            out.push_str(&format!(
                "  {:<6} {:<22} levels {} {} {}: order {}, finest-level error {}\n",
                rc.parameter,
                rc.column,
                fmt_g(rc.levels[0]),
                fmt_g(rc.levels[1]),
                fmt_g(rc.levels[2]),
                rc.order.map_or("n/a".into(), |p| format!("{p:.2}")),
                rc.error_estimate
                    .map_or("n/a".into(), |e| format!("{e:.3e}")),
            ));
        }
    }
    out
}

/// A log–log SVG of relative error against wall time: every successful run
/// as a dot, the Pareto front as a line.
pub fn pareto_svg(s: &Study, title: &str) -> String {
    let pts: Vec<(usize, f64, f64)> = s
        .runs
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r.error {
            Some(e) if e > 0.0 && r.wall > 0.0 => Some((i, r.wall, e)),
            _ => None,
        })
        .collect();
    let (w, h, ml, mr, mt, mb) = (640.0, 440.0, 70.0, 20.0, 40.0, 50.0);
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n",
        w / 2.0,
        xml_escape(title)
    );
    if pts.is_empty() {
        svg.push_str("<text x=\"320\" y=\"220\" text-anchor=\"middle\">no run with a measured error</text>\n</svg>\n");
        return svg;
    }
    let lg = |x: f64| x.log10();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(_, x, y) in &pts {
        x0 = x0.min(lg(x));
        x1 = x1.max(lg(x));
        y0 = y0.min(lg(y));
        y1 = y1.max(lg(y));
    }
    let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let px = |x: f64| ml + (lg(x) - x0) / (x1 - x0) * (w - ml - mr);
    let py = |y: f64| h - mb - (lg(y) - y0) / (y1 - y0) * (h - mt - mb);
    svg.push_str(&format!(
        "<rect x=\"{ml}\" y=\"{mt}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n",
        w - ml - mr,
        h - mt - mb
    ));
    for d in (x0 as i32)..=(x1 as i32) {
        let x = px(10f64.powi(d));
        svg.push_str(&format!(
            "<line x1=\"{x:.1}\" y1=\"{mt}\" x2=\"{x:.1}\" y2=\"{}\" stroke=\"#ddd\"/><text x=\"{x:.1}\" y=\"{}\" text-anchor=\"middle\">1e{d}</text>\n",
            h - mb,
            h - mb + 16.0
        ));
    }
    for d in (y0 as i32)..=(y1 as i32) {
        let y = py(10f64.powi(d));
        svg.push_str(&format!(
            "<line x1=\"{ml}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">1e{d}</text>\n",
            w - mr,
            ml - 6.0,
            y + 4.0
        ));
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">wall time [s]</text>\n<text x=\"16\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {})\">relative error</text>\n",
        (ml + w - mr) / 2.0,
        h - 12.0,
        (mt + h - mb) / 2.0,
        (mt + h - mb) / 2.0
    ));
    let front: Vec<(f64, f64)> = s
        .pareto
        .iter()
        .filter_map(|&i| pts.iter().find(|p| p.0 == i).map(|p| (px(p.1), py(p.2))))
        .collect();
    if front.len() > 1 {
        let path: Vec<String> = front
            .iter()
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect();
        svg.push_str(&format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"#c03\" stroke-width=\"2\"/>\n",
            path.join(" ")
        ));
    }
    for &(i, x, y) in &pts {
        let on = s.pareto.contains(&i);
        svg.push_str(&format!(
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{}\" fill=\"{}\"><title>{}</title></circle>\n",
            px(x),
            py(y),
            if on { 4 } else { 3 },
            if on { "#c03" } else { "#369" },
            xml_escape(&s.runs[i].setting.label())
        ));
    }
    svg.push_str("</svg>\n");
    svg
}

pub(super) fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
