//! The `report.html` of `cmech advise`: the settings and the file's run,
//! the numerical refinements, every item with its verdict, and the
//! recommended model with its measured change against the richest one.

use crate::analysis::advise::{
    bound, numerical_error_words, numerics_note, verdict_note, Advice, Item, LinkChoice, Verdict,
};
use crate::output::report::{Body, Report};

/// A relative change in the table's notation (`—` when not measured).
fn rel(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), |v| format!("{v:.2e}"))
}

/// A cost ratio (`1.50×`).
fn cost(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), |c| format!("{c:.2}×"))
}

/// An item's verdict as printed by `cmech advise`.
fn verdict(it: &Item) -> String {
    let v = match it.verdict {
        Verdict::Needed => "needed".to_string(),
        Verdict::Negligible => "negligible".to_string(),
        Verdict::Skipped => format!(
            "skipped: {}",
            it.reason.as_deref().unwrap_or("not applicable")
        ),
        Verdict::Failed => format!("failed: {}", it.reason.as_deref().unwrap_or("?")),
    };
    format!("{v}{}", verdict_note(it))
}

fn on_off(b: bool) -> &'static str {
    if b {
        "on"
    } else {
        "off"
    }
}

fn links_table(links: &[LinkChoice]) -> Body {
    Body::Table {
        header: ["link", "model", "extensible", "rotary inertia"]
            .map(String::from)
            .to_vec(),
        rows: links
            .iter()
            .map(|l| {
                vec![
                    l.link.clone(),
                    l.model.to_string(),
                    on_off(l.extensible).into(),
                    on_off(l.rotary_inertia).into(),
                ]
            })
            .collect(),
    }
}

/// The advice `a` on a page titled `title`, from `source`; `duration` is
/// the simulated time of every run \[s\].
pub fn advise_report(a: &Advice, title: &str, source: &str, duration: f64) -> Report {
    let r = &a.reference;
    let intervals: Vec<String> = r
        .intervals
        .iter()
        .map(|(l, n)| format!("{l} {n}"))
        .collect();
    let settings = vec![
        ("accuracy (REL)".to_string(), format!("{:.1e}", a.accuracy)),
        ("simulated duration".into(), format!("{duration} s")),
        ("time step".into(), format!("{} s", r.step)),
        ("intervals per link".into(), intervals.join(", ")),
        (
            "the file's run".into(),
            format!(
                "{} steps, {} Newton iterations, {:.3} s wall",
                r.steps, r.newton_iterations, r.wall
            ),
        ),
        ("numerical error".into(), numerical_error_words(a)),
        ("advice wall time".into(), format!("{:.2} s", a.wall)),
    ];
    let header = [
        "link",
        "effect",
        "current",
        "alternative",
        "change",
        "largest in",
        "work change",
        "cost",
        "verdict",
    ]
    .map(String::from)
    .to_vec();
    let numerics = a
        .numerical
        .iter()
        .map(|n| {
            vec![
                "(numerics)".to_string(),
                n.setting.to_string(),
                n.current.clone(),
                n.alternative.clone(),
                bound(n.max_change, n.stopped_at),
                n.largest.clone().unwrap_or_else(|| "—".into()),
                bound(n.change.get("energy.work").copied(), n.stopped_at),
                cost(n.cost_ratio),
                numerics_note(n, a.accuracy),
            ]
        })
        .collect();
    let items = a
        .items
        .iter()
        .map(|it| {
            vec![
                it.link.clone(),
                it.effect.name().to_string(),
                it.current.to_string(),
                it.alternative.to_string(),
                bound(it.max_change, it.stopped_at),
                it.largest.clone().unwrap_or_else(|| "—".into()),
                bound(it.change.get("energy.work").copied(), it.stopped_at),
                cost(it.cost_ratio),
                verdict(it),
            ]
        })
        .collect();
    let rec = &a.recommended;
    let edits = if rec.edits.is_empty() {
        "none: the file's model as written".to_string()
    } else {
        rec.edits
            .iter()
            .map(|e| format!("{}: {} {} → {}", e.link, e.key, e.from, e.to))
            .collect::<Vec<_>>()
            .join("; ")
    };
    let mut recommended = vec![
        ("changes".to_string(), edits),
        (
            "against the richest model".into(),
            if rec.verified {
                "verified (within the accuracy)".into()
            } else {
                "NOT verified".into()
            },
        ),
        ("largest change".into(), rel(rec.max_change)),
        (
            "in column".into(),
            rec.largest.clone().unwrap_or_else(|| "—".into()),
        ),
        ("cost of the file's run".into(), cost(rec.cost_ratio)),
        ("richest model's cost".into(), cost(rec.richest_cost_ratio)),
        ("combinations run".into(), rec.rounds.to_string()),
    ];
    if let Some(n) = &rec.note {
        recommended.push(("note".into(), n.clone()));
    }
    let tried = rec
        .tried
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let e: Vec<String> = t
                .edits
                .iter()
                .map(|e| format!("{} {} {}", e.link, e.key, e.to))
                .collect();
            vec![
                (k + 1).to_string(),
                if e.is_empty() {
                    "the file's model".into()
                } else {
                    e.join(", ")
                },
                bound(t.max_change, t.stopped_at),
                t.largest.clone().unwrap_or_else(|| "—".into()),
            ]
        })
        .collect();
    Report::new(title, source, "advise")
        .section("settings", "Advice", Body::Facts(settings))
        .section("reference", "The file's model", links_table(&r.links))
        .section(
            "numerics",
            "Numerical error (Richardson estimates)",
            Body::Table {
                header: header.clone(),
                rows: numerics,
            },
        )
        .section(
            "items",
            "Effects",
            Body::Table {
                header,
                rows: items,
            },
        )
        .section("recommended", "Recommended model", Body::Facts(recommended))
        .section(
            "recommended-links",
            "Recommended settings",
            links_table(&rec.links),
        )
        .section(
            "tried",
            "Combinations tried",
            Body::Table {
                header: ["#", "changes", "change", "largest in"]
                    .map(String::from)
                    .to_vec(),
                rows: tried,
            },
        )
}
