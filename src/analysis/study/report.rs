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
