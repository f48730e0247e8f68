//! Plain-words forms of run results for the terminal: times, stresses, and
//! source positions.

use super::*;

/// A time for messages: rounded to 1 ns, shortest form (`2`, `0.91`).
pub(super) fn secs(t: f64) -> String {
    let r = (t * 1e9).round() / 1e9;
    if r.is_finite() {
        format!("{r}")
    } else {
        format!("{t}")
    }
}

/// A stress with an SI prefix and four significant digits: `360.4 MPa`.
pub(super) fn pascals(pa: f64) -> String {
    let (scale, unit) = match pa.abs() {
        x if x >= 1e9 => (1e9, "GPa"),
        x if x >= 1e6 => (1e6, "MPa"),
        x if x >= 1e3 => (1e3, "kPa"),
        _ => (1.0, "Pa"),
    };
    let v = pa / scale;
    let decimals = if v.abs() >= 100.0 {
        1
    } else if v.abs() >= 10.0 {
        2
    } else {
        3
    };
    format!("{v:.decimals$} {unit}")
}

/// One line per link a `stress` probe watches: its peak over the run,
/// when and where (the full list, every link with a fibre distance, is in
/// the summary).
pub(super) fn peak_stress_lines(
    res: &cmech::analysis::transient::SimResult,
    mech: &Mechanism,
) -> Vec<String> {
    let probed: Vec<&str> = mech
        .probes
        .iter()
        .filter_map(|p| match p.kind {
            cmech::model::ProbeKind::Stress(l) => {
                mech.links.get(l.index()).map(|l| l.name.as_str())
            }
            _ => None,
        })
        .collect();
    res.peak_stress
        .iter()
        .filter(|p| probed.contains(&p.link.as_str()))
        .map(|p| {
            format!(
                "peak stress in `{}`: {} at t = {} s, u = {:.3}",
                p.link,
                pascals(p.pa),
                secs(p.t),
                p.u
            )
        })
        .collect()
}

/// 1-based line and column of byte `offset` in `text`.
pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The grid's part of an accuracy run, one line.
fn spatial_line(sp: &cmech::analysis::accuracy_grid::SpatialReport) -> String {
    let links = sp
        .links
        .iter()
        .map(|l| {
            if l.after == l.before {
                format!("{} {}", l.link, l.before)
            } else {
                format!("{} {} -> {}", l.link, l.before, l.after)
            }
        })
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "  grid: {:.2e} of the peak (bound {:.1e}, included above), intervals {links}{}; {} \
         replay(s) of the steps",
        sp.achieved,
        sp.bound,
        if sp.raised { " (raised)" } else { "" },
        sp.replays
    )
}

/// What an accuracy run achieved, for stderr.
pub(super) fn accuracy_lines(a: &cmech::analysis::accuracy::AccuracyReport) -> Vec<String> {
    let st = &a.steps;
    let mut out = vec![format!(
        "accuracy: requested {:.1e}, achieved {:.2e} (estimated from {} adaptive runs); \
         {} steps accepted, {} rejected, from {} to {} s",
        a.requested,
        a.achieved,
        a.runs,
        st.accepted,
        st.rejected,
        secs(st.smallest),
        secs(st.largest),
    )];
    for c in &a.columns {
        out.push(format!(
            "  {:<24} {:>10.3e} {:<4} ({:.2e} of its peak, largest at t = {} s)",
            c.column,
            c.abs,
            c.unit,
            c.rel,
            secs(c.at)
        ));
    }
    if let Some(sp) = &a.spatial {
        out.push(spatial_line(sp));
    }
    if let Some(n) = &a.note {
        out.push(format!("warning: the accuracy was not reached: {n}"));
    }
    out
}
