//! Where an accuracy run puts its steps and where its error comes from:
//! per time window, the mean step and the largest relative error (over the
//! probe columns, against a converged fixed-step run) of fixed and
//! adaptive runs (BENCHMARKS.md, "Accuracy-controlled runs").
//!
//! ```text
//! cargo run --release --example step_history -- FILE DURATION HREF WINDOW RUN… [--flex]
//! ```
//!
//! `RUN` is `fixed:DT` (fixed steps on the adaptive grid), `dfix:DT` (fixed
//! steps on the grid `cmech run --dt DT` gives: the λ-floor sized for `DT`),
//! `tol:TOL` (one adaptive run at local tolerance `TOL`) or `acc:REL` (the
//! whole `--accuracy REL` request; `acc:REL,key=value,…` changes that
//! request's plan: `k`, `q`, `first`, `target`, `ki`, `kp`, `safety`,
//! `grow`, `lo` and `hi` (the controller's dead band), `hw` (its window),
//! `vp`, `two`, `spatial` (0: no grid stage), `grid` (0: the λ-floored grid,
//! not the requested one), `gfr` (the requested grid's floor sized for the
//! largest step / `gfr`)). `--grid 0` puts the `fixed:` and `tol:` runs on
//! the λ-floored adaptive grid too. `HREF = 0` skips the reference and the
//! errors: the runs alone, for counting their instructions
//! (`tools/accuracy_cost.sh`).
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::adaptive::{self, AdaptiveSettings};
use cmech::analysis::study;
use cmech::analysis::transient::{RunOptions, SimResult};
use std::time::Instant;

mod common;
use common::load;

/// Largest relative error over the probe columns per window of `w` s.
fn windows(run: &SimResult, reference: &SimResult, w: f64, nw: usize) -> Vec<f64> {
    let sc = study::scales(reference);
    let cols = study::probe_columns(reference);
    let mut out = vec![0.0f64; nw];
    for (i, &t) in run.times.iter().enumerate() {
        let k = ((t / w) as usize).min(nw - 1);
        for &c in &cols {
            if let Some(g) = study::interpolate(reference, c, t) {
                out[k] = out[k].max((run.rows[i][c] - g).abs() / sc[c]);
            }
        }
    }
    out
}

fn mean_steps(run: &SimResult, w: f64, nw: usize) -> Vec<f64> {
    let mut n = vec![0usize; nw];
    for t in run.times.iter().skip(1) {
        n[((t / w) as usize).min(nw - 1)] += 1;
    }
    n.iter()
        .map(|&k| if k > 0 { w / k as f64 } else { 0.0 })
        .collect()
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = a[1].as_str();
    let duration: f64 = a[2].parse().unwrap();
    let h_ref: f64 = a[3].parse().unwrap();
    let w: f64 = a[4].parse().unwrap();
    let flex = a.iter().any(|s| s == "--flex");
    let m = load(path, duration, flex);
    let opts = RunOptions::default();
    let nw = (duration / w).ceil() as usize;
    let reference = (h_ref > 0.0).then(|| {
        let mut mr = m.clone();
        mr.sim.step = h_ref;
        let r = cmech::analysis::transient::run(&mr, &opts, &mut ()).unwrap();
        assert!(r.failure.is_none(), "{:?}", r.failure);
        r
    });
    let opt = |name: &str| {
        a.iter()
            .position(|s| s == name)
            .map(|i| a[i + 1].parse::<f64>().unwrap())
    };
    let mut plan = cmech::analysis::accuracy::Plan::default();
    plan.first_tolerance = opt("--first").unwrap_or(plan.first_tolerance);
    plan.pair_ratio = opt("--q").unwrap_or(plan.pair_ratio);
    plan.global_per_local = opt("--k").unwrap_or(plan.global_per_local);
    plan.tighten_target = opt("--target").unwrap_or(plan.tighten_target);
    let c = &mut plan.controller;
    c.unit_step = opt("--theta").unwrap_or(c.unit_step);
    c.k_i = opt("--ki").unwrap_or(c.k_i);
    c.k_p = opt("--kp").unwrap_or(c.k_p);
    println!("{plan:?}");
    plan.variable_predictor = opt("--vp").is_none_or(|x| x != 0.0);
    plan.two_step_estimate = opt("--two").is_none_or(|x| x != 0.0);
    plan.spatial = opt("--spatial").is_none_or(|x| x != 0.0);
    plan.requested_grid = opt("--grid").is_none_or(|x| x != 0.0);
    plan.grid_floor_range = opt("--gfr").unwrap_or(plan.grid_floor_range);
    let base = AdaptiveSettings {
        controller: plan.controller,
        variable_predictor: plan.variable_predictor,
        two_step_estimate: plan.two_step_estimate,
        ..AdaptiveSettings::new(&m, 1.0)
    };
    let base = AdaptiveSettings {
        requested_grid: plan
            .requested_grid
            .then_some(base.dt_max / plan.grid_floor_range),
        ..base
    };
    print!("{:<16}", "window start");
    for k in 0..nw {
        print!(" {:>8.3}", k as f64 * w);
    }
    println!();
    for spec in a[5..].iter().filter(|s| s.contains(':')) {
        let (kind, v) = spec.split_once(':').unwrap();
        // `acc:REL,k=K,q=Q,first=F,target=G`: that request's own plan
        let mut parts = v.split(',');
        let v: f64 = parts.next().unwrap().parse().unwrap();
        let mut plan = plan;
        for kv in parts {
            let (key, x) = kv.split_once('=').unwrap();
            let x: f64 = x.parse().unwrap();
            match key {
                "k" => plan.global_per_local = x,
                "q" => plan.pair_ratio = x,
                "first" => plan.first_tolerance = x,
                "target" => plan.tighten_target = x,
                "kp" => plan.controller.k_p = x,
                "ki" => plan.controller.k_i = x,
                "safety" => plan.controller.safety = x,
                "grow" => plan.controller.grow = x,
                "lo" => plan.controller.hold[0] = x,
                "hi" => plan.controller.hold[1] = x,
                "hw" => plan.controller.hold_window = x as usize,
                "vp" => plan.variable_predictor = x != 0.0,
                "two" => plan.two_step_estimate = x != 0.0,
                "spatial" => plan.spatial = x != 0.0,
                "grid" => plan.requested_grid = x != 0.0,
                "gfr" => plan.grid_floor_range = x,
                _ => panic!("unknown plan key {key}"),
            }
        }
        let t0 = Instant::now();
        let (res, steps, rejected, runs, evals) = match kind {
            "fixed" => {
                let r = adaptive::run(&m, &opts, &base.fixed(v), &mut ()).unwrap();
                let e = r.result.stats.residual_evaluations;
                (r.result, r.steps.accepted, 0, 1, e)
            }
            "dfix" => {
                let mut md = m.clone();
                md.sim.step = v;
                let r = cmech::analysis::transient::run(&md, &opts, &mut ()).unwrap();
                let e = r.stats.residual_evaluations;
                let n = r.times.len() - 1;
                (r, n, 0, 1, e)
            }
            "tol" => {
                let s = AdaptiveSettings { tol: v, ..base };
                let r = adaptive::run(&m, &opts, &s, &mut ()).unwrap();
                println!("  {spec}: {:?}", r.steps);
                let e = r.result.stats.residual_evaluations;
                (r.result, r.steps.accepted, r.steps.rejected, 1, e)
            }
            _ => {
                let r = cmech::analysis::accuracy::run_with(&m, v, &plan, &opts, &mut ()).unwrap();
                println!(
                    "  {spec}: est {:.3e}, runs {}, steps {:?}, tolerances {:?}",
                    r.report.achieved, r.report.runs, r.report.run_steps, r.report.tolerances
                );
                if let Some(sp) = &r.report.spatial {
                    let links: Vec<String> = sp
                        .links
                        .iter()
                        .map(|l| format!("{} {} → {} → {}", l.link, l.before, l.check, l.after))
                        .collect();
                    println!(
                        "  {spec}: grid {}, temporal {:.3e}, file grid {:.3e}, after {:.3e}, {} replays, {} evaluations",
                        links.join(", "),
                        sp.temporal,
                        sp.file_grid,
                        sp.achieved,
                        sp.replays,
                        sp.evaluations
                    );
                }
                let e = r.report.evaluations;
                (
                    r.result,
                    r.report.steps.accepted,
                    r.report.steps.rejected,
                    r.report.runs,
                    e,
                )
            }
        };
        let wall = t0.elapsed().as_secs_f64();
        let Some(reference) = reference.as_ref() else {
            println!(
                "{spec}: {steps} steps, {rejected} rejected, {runs} runs, {evals} evaluations"
            );
            continue;
        };
        let errs = study::column_errors(&res, reference);
        let tru = study::probe_columns(reference)
            .into_iter()
            .map(|c| errs[c].map_or(f64::INFINITY, |e| e.rel))
            .fold(0.0, f64::max);
        println!(
            "{spec}: true {tru:.3e}, {steps} steps, {rejected} rejected, {runs} runs, {evals} evaluations, {wall:.2} s{}",
            res.failure.as_ref().map_or(String::new(), |f| format!(" FAILED at {}", f.t))
        );
        print!("{:<16}", "  error");
        for e in windows(&res, reference, w, nw) {
            print!(" {e:>8.1e}");
        }
        println!();
        print!("{:<16}", "  mean step [ms]");
        for h in mean_steps(&res, w, nw) {
            print!(" {:>8.3}", h * 1e3);
        }
        println!();
    }
}
