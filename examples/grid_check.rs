//! How well the spatial stage's check grid estimates the grid's error: an
//! accuracy request's output steps (spatial stage off) replayed on
//! several interval counts, each count's error per probe column against
//! the finest (× 16/15: its own error removed), and the Richardson
//! estimates of the requested grid from a coarser and a finer check
//! (BENCHMARKS.md, "The grid chosen by the accuracy run (acc9)").
//!
//! ```text
//! cargo run --release --example grid_check -- FILE DURATION REL N N_CHECK… N_FINEST
//! ```
//!
//! Every flexible link gets the same count (the shipped files have one
//! flexible link).
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::accuracy::{self, Plan};
use cmech::analysis::accuracy_grid::{self, SPACE_ORDER};
use cmech::analysis::adaptive::AdaptiveSettings;
use cmech::analysis::study;
use cmech::analysis::transient::{RunOptions, SimResult};
use cmech::model::{Mechanism, Theory};

mod common;
use common::load;

fn with_nodes(m: &Mechanism, n: u32) -> Mechanism {
    let mut o = m.clone();
    for l in o.links.iter_mut() {
        if l.fidelity.theory != Theory::Rigid {
            l.nodes = Some(n);
        }
    }
    o
}

/// Relative `max_t |a − b|` per probe column of `b`.
fn diffs(a: &SimResult, b: &SimResult) -> Vec<(String, f64)> {
    let e = study::column_errors(a, b);
    study::probe_columns(b)
        .into_iter()
        .map(|c| (b.columns[c].name.clone(), e[c].unwrap().rel))
        .collect()
}

fn worst(d: &[(String, f64)]) -> f64 {
    d.iter().map(|c| c.1).fold(0.0, f64::max)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = load(&a[1], a[2].parse().unwrap(), false);
    let rel: f64 = a[3].parse().unwrap();
    let counts: Vec<u32> = a[4..].iter().map(|s| s.parse().unwrap()).collect();
    let (n, checks, finest) = (
        counts[0],
        &counts[1..counts.len() - 1],
        counts[counts.len() - 1],
    );
    let plan = Plan {
        spatial: false,
        ..Plan::default()
    };
    let m0 = with_nodes(&m, n);
    let run = accuracy::run_with(&m0, rel, &plan, &RunOptions::default(), &mut ()).unwrap();
    let steps = &run.report.steps;
    println!(
        "{}: {} output steps, {:.3} … {:.3} ms, temporal estimate {:.3e}",
        a[1],
        steps.accepted,
        steps.smallest * 1e3,
        steps.largest * 1e3,
        run.report.achieved
    );
    let set = AdaptiveSettings::new(&m, 1.0);
    let set = AdaptiveSettings {
        requested_grid: Some(set.dt_max / plan.grid_floor_range),
        ..set
    };
    let at = |k: u32| {
        let (r, _) = accuracy_grid::replay(
            &with_nodes(&m, k),
            &set,
            &run.result.times,
            &RunOptions::default(),
            &mut (),
        )
        .unwrap();
        assert!(r.failure.is_none(), "{k}: {:?}", r.failure);
        r
    };
    let fine = at(finest);
    let base = at(n);
    let p = SPACE_ORDER;
    let f = 1.0 / (1.0 - (f64::from(n) / f64::from(finest)).powf(p));
    let tru = worst(&diffs(&base, &fine)) * f;
    println!("{n} intervals: error {tru:.3e} against {finest} (× {f:.3})");
    for &k in checks {
        let r = at(k);
        let s = f64::from(k) / f64::from(n);
        let factor = if s < 1.0 {
            1.0 / (s.powf(-p) - 1.0)
        } else {
            1.0 / (1.0 - s.powf(-p))
        };
        let est = worst(&diffs(&base, &r)) * factor;
        let own = worst(&diffs(&r, &fine)) / (1.0 - (f64::from(k) / f64::from(finest)).powf(p));
        println!(
            "  check {k}: estimate of {n} = {est:.3e} ({:.2} of the error); {k}'s own error {own:.3e}",
            est / tru
        );
    }
}
