//! Requested against achieved accuracy of `cmech run --accuracy` (the
//! measurements of BENCHMARKS.md, "Accuracy-controlled runs").
//!
//! ```text
//! cargo run --release --example accuracy -- FILE DURATION REL [REL …] [--flex] [--fixed] [--no-reference] [--ref-step DT]
//! ```
//!
//! For each `REL`: the accuracy run, then its true error against a
//! converged fixed-step run (the smallest adaptive step / 4 of the
//! tightest request, on the grid `cmech run --dt` gives that step), and with `--fixed` the fixed steps
//! `dt_max / 2^k` on that grid with their errors and costs. `--flex` makes
//! every link of the file Timoshenko and extensible.
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::adaptive::{self, AdaptiveSettings};
use cmech::analysis::transient::RunOptions;
use std::time::Instant;

mod common;
use common::load;

fn max_rel(errs: &[Option<cmech::analysis::study::ColumnError>], cols: &[usize]) -> f64 {
    cols.iter()
        .map(|&c| errs[c].map_or(f64::INFINITY, |e| e.rel))
        .fold(0.0, f64::max)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = a[1].as_str();
    let duration: f64 = a[2].parse().unwrap();
    let flex = a.iter().any(|s| s == "--flex");
    let fixed = a.iter().any(|s| s == "--fixed");
    let rels: Vec<f64> = a[3..]
        .iter()
        .filter(|s| !s.starts_with("--") && s.parse::<f64>().is_ok())
        .filter(|s| {
            a.iter()
                .position(|x| x == "--ref-step")
                .is_none_or(|i| a[i + 1] != **s)
        })
        .map(|s| s.parse().unwrap())
        .collect();
    let m = load(path, duration, flex);
    let opts = RunOptions::default();
    let base = AdaptiveSettings::new(&m, 1.0);
    let given_ref: Option<f64> = a
        .iter()
        .position(|s| s == "--ref-step")
        .map(|i| a[i + 1].parse().unwrap());
    // a reference step given: its run beside the requests (a second core)
    let early = given_ref.filter(|_| !a.iter().any(|s| s == "--no-reference"));
    let (runs, early_ref) = std::thread::scope(|sc| {
        let rf = early.map(|h| {
            let (m, opts) = (&m, &opts);
            sc.spawn(move || {
                let t0 = Instant::now();
                let mut mr = m.clone();
                mr.sim.step = h;
                let r = cmech::analysis::transient::run(&mr, opts, &mut ()).unwrap();
                (r, t0.elapsed().as_secs_f64())
            })
        });
        let mut runs = Vec::new();
        for &rel in &rels {
            let t0 = Instant::now();
            let r = cmech::analysis::accuracy::run(&m, rel, &opts, &mut ()).unwrap();
            runs.push((rel, r, t0.elapsed().as_secs_f64()));
        }
        (runs, rf.map(|h| h.join().unwrap()))
    });
    let smallest = runs
        .iter()
        .map(|r| r.1.report.steps.smallest)
        .fold(base.dt_max, f64::min);
    let h_ref = given_ref.unwrap_or((smallest / 4.0).max(base.dt_max / 256.0));
    for (rel, r, wall) in &runs {
        println!("{rel}: est {:.2e}, {} runs, steps {} rejected {} smallest {:.3e} largest {:.3e}, {wall:.2} s {:?}", r.report.achieved, r.report.runs, r.report.steps.accepted, r.report.steps.rejected, r.report.steps.smallest, r.report.steps.largest, r.report.note);
        println!(
            "  tolerances {:?} run_steps {:?} evaluations {} method {}",
            r.report.tolerances, r.report.run_steps, r.report.evaluations, r.report.method
        );
    }
    if a.iter().any(|s| s == "--no-reference") {
        return;
    }
    let t0 = Instant::now();
    // its own grid (the node floor and segments of its step)
    let (result, ref_wall) = early_ref.unwrap_or_else(|| {
        let mut mr = m.clone();
        mr.sim.step = h_ref;
        let r = cmech::analysis::transient::run(&mr, &opts, &mut ()).unwrap();
        (r, t0.elapsed().as_secs_f64())
    });
    let reference = adaptive::AdaptiveResult {
        result,
        steps: Default::default(),
    };
    assert!(
        reference.result.failure.is_none(),
        "{:?}",
        reference.result.failure
    );
    let cols = cmech::analysis::study::probe_columns(&reference.result);
    println!(
        "{path} ({}s{}): reference {h_ref:.3e} s fixed, {:.2} s",
        duration,
        if flex {
            ", all links flexible+extensible"
        } else {
            ""
        },
        ref_wall
    );
    println!("REL      estimated  true       true/REL  runs  steps(out)  rejected  smallest   largest    wall[s]");
    for (rel, r, wall) in &runs {
        let errs = cmech::analysis::study::column_errors(&r.result, &reference.result);
        let tru = max_rel(&errs, &cols);
        let rep = &r.report;
        println!(
            "{rel:<8.1e} {:<10.2e} {tru:<10.2e} {:<9.2} {:<5} {:<11} {:<9} {:<10.3e} {:<10.3e} {wall:.2}",
            rep.achieved,
            tru / rel,
            rep.runs,
            rep.steps.accepted,
            rep.steps.rejected,
            rep.steps.smallest,
            rep.steps.largest
        );
        if let Some(n) = &rep.note {
            println!("         note: {n}");
        }
    }
    if fixed {
        println!("fixed steps on the same grid:");
        println!("dt[s]      true       steps  wall[s]");
        for k in 0..8 {
            let dt = base.dt_max / 2f64.powi(k);
            if dt < 2.0 * h_ref {
                break;
            }
            let t0 = Instant::now();
            let f = adaptive::run(&m, &opts, &base.fixed(dt), &mut ()).unwrap();
            let wall = t0.elapsed().as_secs_f64();
            let note = f
                .result
                .failure
                .as_ref()
                .map_or(String::new(), |x| format!("  failed at {:.4} s", x.t));
            let errs = cmech::analysis::study::column_errors(&f.result, &reference.result);
            println!(
                "{dt:<10.3e} {:<10.2e} {:<6} {wall:.2}{note}",
                max_rel(&errs, &cols),
                f.steps.accepted
            );
        }
    }
}
