//! The advice as a plain-text table.

use super::{Advice, Verdict};
use std::fmt::Write;

fn pct(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), |v| format!("{v:.2e}"))
}

/// A change, marked `≥` when its run was stopped early (a lower bound).
pub fn bound(x: Option<f64>, stopped_at: Option<f64>) -> String {
    match (x, stopped_at) {
        (Some(v), Some(_)) => format!("≥{v:.2e}"),
        _ => pct(x),
    }
}

/// The words after a verdict: a lower bound's stop time, a change below
/// the numerical error.
pub fn verdict_note(it: &super::Item) -> String {
    let mut s = String::new();
    if let Some(t) = it.stopped_at {
        let _ = write!(s, " (lower bound: stopped at t = {t:.3} s)");
    }
    if it.above_numerical_error == Some(false) {
        s.push_str(" (below the numerical error)");
    }
    s
}

/// The words of a numerical check's row: its failure, or whether its
/// estimate is above `rel` (and where it was stopped, a lower bound).
pub fn numerics_note(n: &super::Numerical, rel: f64) -> String {
    let mut s = match (&n.failure, n.max_change) {
        (Some(f), _) => return f.clone(),
        (None, Some(c)) if c > rel => "estimated error above the accuracy".to_string(),
        _ => "estimated error within the accuracy".to_string(),
    };
    if let Some(t) = n.stopped_at {
        let _ = write!(
            s,
            " (lower bound: stopped at t = {t:.3} s, above every change below)"
        );
    }
    s
}

/// The largest numerical error, `≥` when it is a lower bound.
pub fn numerical_error_words(a: &Advice) -> String {
    let sign = if a.numerical_error_bound { "≥" } else { "" };
    format!("{sign}{:.2e}", a.numerical_error)
}

/// The advice as a table: the numerics, every item (its largest change,
/// the column it is in, the change of the input work `energy.work`, the
/// cost against the file's run), the recommendation.
pub fn to_table(a: &Advice) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "accuracy {:.1e}; the file's run: {} steps in {:.3} s",
        a.accuracy, a.reference.steps, a.reference.wall
    );
    let _ = writeln!(
        s,
        "{:<10} {:<15} {:<16} {:<16} {:>9} {:<22} {:>9} {:>6}  verdict",
        "link", "effect", "current", "alternative", "change", "largest in", "work", "cost"
    );
    for n in &a.numerical {
        let _ = writeln!(
            s,
            "{:<10} {:<15} {:<16} {:<16} {:>9} {:<22} {:>9} {:>6}  {}",
            "(numerics)",
            n.setting,
            n.current,
            n.alternative,
            bound(n.max_change, n.stopped_at),
            n.largest.as_deref().unwrap_or("—"),
            bound(n.change.get("energy.work").copied(), n.stopped_at),
            n.cost_ratio.map_or("—".into(), |c| format!("{c:.2}×")),
            numerics_note(n, a.accuracy)
        );
    }
    for it in &a.items {
        let verdict = match it.verdict {
            Verdict::Needed => "needed".to_string(),
            Verdict::Negligible => "negligible".to_string(),
            Verdict::Skipped => format!(
                "skipped: {}",
                it.reason.as_deref().unwrap_or("not applicable")
            ),
            Verdict::Failed => format!("failed: {}", it.reason.as_deref().unwrap_or("?")),
        };
        let note = verdict_note(it);
        let _ = writeln!(
            s,
            "{:<10} {:<15} {:<16} {:<16} {:>9} {:<22} {:>9} {:>6}  {verdict}{note}",
            it.link,
            it.effect.name(),
            it.current,
            it.alternative,
            bound(it.max_change, it.stopped_at),
            it.largest.as_deref().unwrap_or("—"),
            bound(it.change.get("energy.work").copied(), it.stopped_at),
            it.cost_ratio.map_or("—".into(), |c| format!("{c:.2}×")),
        );
    }
    let r = &a.recommended;
    let _ = writeln!(s);
    if r.edits.is_empty() {
        let _ = writeln!(s, "recommended: the file's model as written");
    } else {
        let e: Vec<String> = r
            .edits
            .iter()
            .map(|e| format!("{}: {} {} → {}", e.link, e.key, e.from, e.to))
            .collect();
        let _ = writeln!(s, "recommended: {}", e.join("; "));
    }
    let _ = writeln!(
        s,
        "  {} against the richest model: largest change {} in {} (cost {} of the file's run; richest {}){}",
        if r.verified { "verified" } else { "NOT verified" },
        pct(r.max_change),
        r.largest.as_deref().unwrap_or("—"),
        r.cost_ratio.map_or("—".into(), |c| format!("{c:.2}×")),
        r.richest_cost_ratio.map_or("—".into(), |c| format!("{c:.2}×")),
        if r.rounds > 1 {
            format!(", after {} combinations", r.rounds)
        } else {
            String::new()
        }
    );
    if r.tried.len() > 1 {
        for (k, t) in r.tried.iter().enumerate() {
            let e: Vec<String> = t
                .edits
                .iter()
                .map(|e| format!("{} {} {}", e.link, e.key, e.to))
                .collect();
            let _ = writeln!(
                s,
                "  tried {}: {} → change {} in {}{}",
                k + 1,
                if e.is_empty() {
                    "the file's model".into()
                } else {
                    e.join(", ")
                },
                bound(t.max_change, t.stopped_at),
                t.largest.as_deref().unwrap_or("—"),
                t.stopped_at
                    .map_or(String::new(), |t| format!(" (stopped at t = {t:.3} s)"))
            );
        }
    }
    if let Some(n) = &r.note {
        let _ = writeln!(s, "  note: {n}");
    }
    let _ = write!(
        s,
        "numerical error (largest estimate, Richardson from the runs above): {}; advice took {:.2} s",
        numerical_error_words(a),
        a.wall
    );
    s
}
