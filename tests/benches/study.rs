//! Speed/accuracy benchmarks (release build): the paper's three problems,
//! sweeps over step and nodes for the rod, each scheme and fidelity, and
//! the scaling in nodes, steps, links and shooting segments.
//!
//! Two modes:
//! - `cargo bench --bench study` — criterion timings (10 samples, short
//!   measurement time);
//! - `CMECH_STUDY_TABLE=1 cargo bench --bench study` — prints the
//!   BENCHMARKS.md "Speed/accuracy" tables (median wall time of 3 runs,
//!   Newton iterations, error against a converged run) and skips criterion.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use cmech::analysis::study;
use cmech::analysis::testing::*;
use cmech::analysis::transient::{run, RunOptions, SimResult};
use cmech::model::{
    End, Find, Initial, Integrator, JointKind, LinkId, Mechanism, Probe, ProbeKind, Scheme, Theory,
};
use criterion::{BenchmarkId, Criterion};

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA9: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.9 };
const GA8: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };
const GA6: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.6 };
const EM: Scheme = Scheme::EnergyMomentum;

/// A shipped `mechanisms/NAME.mech`, as `cmech run` reads it.
fn shipped(name: &str) -> Mechanism {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("mechanisms")
        .join(format!("{name}.mech"));
    let text = std::fs::read_to_string(path).expect("shipped mechanism");
    let src = cmech::SourceFile::new(format!("{name}.mech"), text.as_str());
    match cmech::check::check(&src, &cmech::check::NoLibraries) {
        Ok(c) => c.model,
        Err(_) => panic!("{name}.mech should check clean"),
    }
}

/// `r` cut to the times `t ≤ t_max` (errors are then measured there only).
fn until(r: &SimResult, t_max: f64) -> SimResult {
    let mut r = r.clone();
    let n = r.times.partition_point(|&t| t <= t_max + 1e-9);
    r.times.truncate(n);
    r.rows.truncate(n);
    r
}

/// The rod cut into `k` equal links clamped end to end (the same physics
/// as one link), released from the paper's shape.
fn rod_chain(k: usize, step: f64, duration: f64, nodes: u32) -> Mechanism {
    let f = fidelity(Theory::Timoshenko, false, true);
    let len = 1.11 / k as f64;
    let links = (0..k)
        .map(|i| {
            let mut l = rect_link(
                &format!("rod{i}"),
                len,
                200e9,
                80e9,
                7850.0,
                0.0127,
                0.0032,
                f,
                [len * i as f64, 0.0],
                0.0,
            );
            l.nodes = Some(nodes);
            l
        })
        .collect();
    let mut joints = vec![joint(
        "base",
        clamp_at([0.0, 0.0]),
        vec![end(0, End::Start)],
    )];
    for i in 1..k {
        joints.push(joint(
            &format!("weld{i}"),
            JointKind::Clamp,
            vec![end(i as u32 - 1, End::End), end(i as u32, End::Start)],
        ));
    }
    let last = (k - 1) as u32;
    let mut m = mechanism("rod_chain", links, joints, Vec::new());
    m.probes.push(Probe {
        name: "tip".into(),
        kind: ProbeKind::Point {
            link: LinkId(last),
            u: 1.0,
        },
    });
    m.initial = Initial::Static {
        loads: vec![force("F", end(last, End::End), 0.0, 1.0)],
        find: Some(Find {
            load: 0,
            component: cmech::model::LoadComponent::Fy,
            link: LinkId(last),
            u: 1.0,
            coord: cmech::model::Coord::Y,
            value: 0.4061,
        }),
    };
    m.sim = settings(duration, step, GA9, nodes);
    m
}

fn with_fidelity(mut m: Mechanism, theory: Theory, extensible: bool, rotary: bool) -> Mechanism {
    for l in &mut m.links {
        l.fidelity = fidelity(theory, extensible, rotary);
    }
    m
}

fn with_segments(mut m: Mechanism, s: u32) -> Mechanism {
    for l in &mut m.links {
        l.segments = Some(s);
    }
    m
}

fn timed(m: &Mechanism, repeats: usize) -> (f64, SimResult) {
    let mut walls = Vec::new();
    let mut last = None;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let r = run(m, &RunOptions::default(), &mut ()).expect("setup");
        walls.push(t0.elapsed().as_secs_f64());
        last = Some(r);
    }
    walls.sort_by(f64::total_cmp);
    (walls[walls.len() / 2], last.expect("one run"))
}

/// Largest peak-relative error over the probe columns (not energies),
/// with the column's name.
fn worst_error(r: &SimResult, reference: &SimResult) -> Option<(f64, String)> {
    let errs = study::column_errors(r, reference);
    let n = r.columns.len().saturating_sub(4);
    let mut worst = (0.0, String::new());
    for (c, e) in errs.iter().enumerate().take(n) {
        if r.columns[c].unit == "J" {
            continue;
        }
        let e = (*e)?.rel;
        if e >= worst.0 {
            worst = (e, r.columns[c].name.clone());
        }
    }
    Some(worst)
}

fn rel_error(r: &SimResult, reference: &SimResult) -> Option<f64> {
    worst_error(r, reference).map(|w| w.0)
}

/// Peak-relative error of one column.
fn col_error(r: &SimResult, reference: &SimResult, name: &str) -> Option<f64> {
    let c = r.columns.iter().position(|c| c.name == name)?;
    study::column_errors(r, reference)
        .get(c)
        .copied()
        .flatten()
        .map(|e| e.rel)
}

/// `max_t |K + V + D − W − E₀| / max(E₀, max_t(K + V))`.
fn energy_defect(r: &SimResult) -> f64 {
    let n = r.columns.len();
    let (k, v, w, d) = (n - 4, n - 3, n - 2, n - 1);
    let e0 = r.rows[0][k] + r.rows[0][v];
    let scale = r
        .rows
        .iter()
        .map(|x| x[k] + x[v])
        .fold(e0.abs(), f64::max)
        .max(r.rows.iter().map(|x| x[w].abs()).fold(0.0, f64::max))
        .max(f64::MIN_POSITIVE);
    r.rows
        .iter()
        .map(|x| (x[k] + x[v] + x[d] - x[w] - e0).abs())
        .fold(0.0, f64::max)
        / scale
}

fn row(label: &str, m: &Mechanism, reference: Option<&SimResult>) -> String {
    let (wall, r) = timed(m, 3);
    let (seg, ints) = study::discretisation(m);
    let err = match (&r.failure, reference) {
        (Some(f), _) => format!("failed at t = {:.3} s", f.t),
        (None, Some(rf)) => worst_error(&r, rf).map_or("-".into(), |(e, c)| {
            let mut s = format!("{e:.2e} ({c})");
            for key in KEY_COLUMNS {
                if *key != c {
                    if let Some(k) = col_error(&r, rf, key) {
                        s.push_str(&format!("; {key} {k:.1e}"));
                    }
                }
            }
            s
        }),
        (None, None) => "(reference)".into(),
    };
    let steps = r.stats.steps.max(1);
    format!(
        "| {label} | {} | {} | {ints} | {seg} | {:.1} | {:.1} | {} | {:.2} | {} | {} |",
        fmt_dt(m.sim.step),
        study::scheme_label(&m.sim.scheme),
        wall * 1e3,
        wall * 1e6 / steps as f64,
        r.stats.newton_iterations,
        r.stats.newton_iterations as f64 / steps as f64,
        err,
        if r.failure.is_none() {
            format!("{:.1e}", energy_defect(&r))
        } else {
            "-".into()
        },
    )
}

fn fmt_dt(dt: f64) -> String {
    format!("{} ms", dt * 1e3)
}

/// Columns whose error is shown next to the worst one.
const KEY_COLUMNS: &[&str] = &["tip.y", "slider.x", "crank.angle"];

const HEADER: &str = "| case | Δt | scheme | intervals | segments | wall [ms] | per step [µs] | Newton its | its/step | rel. error: worst (column); others | energy defect |\n|---|---|---|--:|--:|--:|--:|--:|--:|--:|--:|";

/// The converged run errors are measured against: `m` at `step` with the
/// energy–momentum scheme (exactly conservative, second order, no
/// numerical damping) and at least `nodes` intervals per link.
fn reference(m: &Mechanism, step: f64, nodes: u32) -> SimResult {
    let mut r = m.clone();
    r.sim.step = step;
    r.sim.scheme = EM;
    r.sim.nodes = nodes;
    for l in &mut r.links {
        if let Some(n) = l.nodes {
            l.nodes = Some(n.max(nodes));
        }
    }
    let res = run(&r, &RunOptions::default(), &mut ()).expect("setup");
    if let Some(f) = &res.failure {
        // errors are then measured over the times the reference reached
        println!(
            "- note: the {} reference (Δt = {} ms) stopped at t = {:.3} s: {}",
            m.name,
            step * 1e3,
            f.t,
            f.reason
        );
    }
    res
}

/// The four-bar's motion is sensitive after its near-stop at t ≈ 0.95 s
/// (successive step halvings stop converging there with every scheme):
/// its errors are measured up to this time.
const FOUR_BAR_WINDOW: f64 = 0.9;

fn tables() {
    println!("### Reference runs\n");
    // --- the paper's three problems at the files' settings
    let rod = steel_rod(1e-2, 2.0, GA9, 20);
    let rod_ref = reference(&rod, 1e-2 / 32.0, 80);
    let rod_ref2 = reference(&rod, 1e-2 / 16.0, 80);
    println!(
        "- rod: energy–momentum, Δt = 0.3125 ms, 80 intervals; its own error (against 0.625 ms, second order, /3): {:.2e}",
        rel_error(&rod_ref2, &rod_ref).unwrap_or(f64::NAN) / 3.0
    );
    let sc = slider_crank(5e-3, 2.0, TRAP, 20);
    let sc_ref = reference(&sc, 5e-3 / 16.0, 80);
    let sc_ref2 = reference(&sc, 5e-3 / 8.0, 80);
    println!(
        "- slider-crank: energy–momentum, Δt = 0.3125 ms, 80 intervals; its own error (against 0.625 ms, second order, /3): {:.2e}",
        rel_error(&sc_ref2, &sc_ref).unwrap_or(f64::NAN) / 3.0
    );
    let fb = shipped("four_bar");
    let fb_ref = until(&reference(&fb, 5e-3 / 16.0, 80), FOUR_BAR_WINDOW);
    let fb_ref2 = until(&reference(&fb, 5e-3 / 8.0, 80), FOUR_BAR_WINDOW);
    println!(
        "- four-bar (the shipped file: rigid crank and rocker, Timoshenko inextensible coupler): energy–momentum, Δt = 0.3125 ms, 80 intervals, errors over t ≤ {FOUR_BAR_WINDOW} s; its own error (against 0.625 ms, second order, /3): {:.2e}\n",
        rel_error(&fb_ref2, &fb_ref).unwrap_or(f64::NAN) / 3.0
    );

    println!("### The paper's problems\n\n{HEADER}");
    for s in [TRAP, GA9, GA8, EM] {
        let mut m = rod.clone();
        m.sim.scheme = s;
        println!("{}", row("rod 2 s, 20 nodes", &m, Some(&rod_ref)));
    }
    for s in [TRAP, GA9, GA8, EM] {
        let mut m = sc.clone();
        m.sim.scheme = s;
        println!("{}", row("slider-crank 2 s, 20 nodes", &m, Some(&sc_ref)));
    }
    for s in [TRAP, GA9, GA8, EM] {
        let mut m = fb.clone();
        m.sim.scheme = s;
        println!("{}", row("four-bar 1.5 s, shipped", &m, Some(&fb_ref)));
    }

    println!("\n### Rod: time step × scheme (2 s, 20 nodes)\n\n{HEADER}");
    for s in [TRAP, GA9, GA8, GA6, EM] {
        for dt in [2e-2, 1e-2, 5e-3, 2.5e-3, 1.25e-3, 6.25e-4] {
            let mut m = rod.clone();
            m.sim.step = dt;
            m.sim.scheme = s;
            println!("{}", row("rod", &m, Some(&rod_ref)));
        }
    }

    println!("\n### Mechanisms: time step × scheme (slider-crank 20 nodes; the shipped four-bar)\n\n{HEADER}");
    for (name, base, rf) in [("slider-crank", &sc, &sc_ref), ("four-bar", &fb, &fb_ref)] {
        for s in [TRAP, GA9, GA8, EM] {
            for dt in [1e-2, 5e-3, 2.5e-3, 1.25e-3] {
                let mut m = base.clone();
                m.sim.step = dt;
                m.sim.scheme = s;
                println!("{}", row(name, &m, Some(rf)));
            }
        }
    }
    println!("\n### Mechanisms: nodes (Δt = 2.5 ms, ga(0.90))\n\n{HEADER}");
    for (name, base, rf) in [("slider-crank", &sc, &sc_ref), ("four-bar", &fb, &fb_ref)] {
        for n in [10, 20, 40, 80] {
            let mut m = base.clone();
            m.sim.step = 2.5e-3;
            m.sim.scheme = GA9;
            m.sim.nodes = n;
            println!("{}", row(&format!("{name}, {n} nodes"), &m, Some(rf)));
        }
    }

    // --- the spatial integrator: RK4 (4λ floor, interpolated history)
    // against collocation (the default: λ floor, its own stage states)
    println!("\n### Integrator: RK4 against collocation (ga(0.90))\n\n{HEADER}");
    for (name, base, rf, steps) in [
        ("rod", &rod, &rod_ref, &[1e-2, 2.5e-3, 1.25e-3][..]),
        ("slider-crank", &sc, &sc_ref, &[5e-3, 1.25e-3][..]),
    ] {
        for &dt in steps {
            for (it, label) in [
                (Integrator::Rk4, "rk4"),
                (Integrator::Collocation, "collocation"),
            ] {
                for n in [10, 20, 40] {
                    let mut m = base.clone();
                    m.sim.step = dt;
                    m.sim.scheme = GA9;
                    m.sim.nodes = n;
                    m.sim.integrator = it;
                    println!(
                        "{}",
                        row(&format!("{name}, {label}, {n} nodes"), &m, Some(rf))
                    );
                }
            }
        }
    }

    // --- fidelity: what each switched-on effect costs
    println!("\n### Fidelity (Δt = 5 ms, ga(0.90))\n\n{HEADER}");
    let rod1 = steel_rod(5e-3, 1.0, GA9, 20);
    let rod1_ref = reference(&rod1, 5e-3 / 16.0, 80);
    for (label, th, ext, rot) in [
        (
            "rod 1 s: Euler–Bernoulli, inextensible, no rotary inertia",
            Theory::EulerBernoulli,
            false,
            false,
        ),
        (
            "rod 1 s: Euler–Bernoulli, inextensible",
            Theory::EulerBernoulli,
            false,
            true,
        ),
        (
            "rod 1 s: Timoshenko, inextensible (paper)",
            Theory::Timoshenko,
            false,
            true,
        ),
        (
            "rod 1 s: Timoshenko, extensible (full)",
            Theory::Timoshenko,
            true,
            true,
        ),
    ] {
        let m = with_fidelity(rod1.clone(), th, ext, rot);
        println!("{}", row(label, &m, Some(&rod1_ref)));
    }
    // the shipped four-bar with its steel links at each fidelity; errors
    // against the shipped model's (rigid steel links) converged run, so
    // they include the modelling difference
    for (label, th, coupler_ext) in [
        ("crank, rocker rigid (shipped)", Theory::Rigid, false),
        (
            "crank, rocker Euler–Bernoulli",
            Theory::EulerBernoulli,
            false,
        ),
        (
            "crank, rocker Timoshenko (paper)",
            Theory::Timoshenko,
            false,
        ),
        (
            "crank, rocker rigid; coupler extensible",
            Theory::Rigid,
            true,
        ),
    ] {
        let mut m = fb.clone();
        m.sim.scheme = GA9;
        for l in &mut m.links {
            if l.name == "coupler" {
                l.fidelity.extensible = coupler_ext;
            } else {
                l.fidelity = fidelity(th, false, false);
            }
        }
        println!(
            "{}",
            row(&format!("four-bar 1.5 s: {label}"), &m, Some(&fb_ref))
        );
    }

    // --- scaling
    println!("\n### Scaling: nodes (rod 1 s, Δt = 5 ms, ga(0.90))\n\n{HEADER}");
    for n in [48, 96, 192, 384] {
        let mut m = rod1.clone();
        m.sim.nodes = n;
        println!("{}", row(&format!("rod, {n} nodes"), &m, Some(&rod1_ref)));
    }
    println!("\n### Scaling: steps (rod, Δt = 5 ms, ga(0.90), 20 nodes)\n\n{HEADER}");
    for d in [0.25, 0.5, 1.0, 2.0] {
        let m = steel_rod(5e-3, d, GA9, 20);
        println!("{}", row(&format!("rod {d} s"), &m, None));
    }
    println!("\n### Scaling: links (the rod as k clamped links, 20 intervals each, 1 s, Δt = 5 ms)\n\n{HEADER}");
    for k in [1, 2, 4, 8] {
        let m = rod_chain(k, 5e-3, 1.0, 20);
        println!("{}", row(&format!("{k} link(s)"), &m, Some(&rod1_ref)));
    }
    println!("\n### Scaling: shooting segments (rod 1 s, Δt = 5 ms, 96 intervals)\n\n{HEADER}");
    for s in [1, 2, 4, 8] {
        let mut m = with_segments(rod1.clone(), s);
        m.sim.nodes = 96;
        println!("{}", row(&format!("{s} segment(s)"), &m, Some(&rod1_ref)));
    }
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper_defaults");
    for (name, m) in [
        ("rod_2s_10ms_ga0.9", steel_rod(1e-2, 2.0, GA9, 40)),
        (
            "slider_crank_2s_5ms_ga0.9",
            slider_crank(5e-3, 2.0, GA9, 40),
        ),
        (
            "four_bar_1.5s_5ms_ga0.9",
            four_bar(
                5e-3,
                1.5,
                GA9,
                40,
                Theory::Timoshenko,
                Theory::EulerBernoulli,
            ),
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(run(&m, &RunOptions::default(), &mut ())))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("rod_step");
    for dt in [1e-2, 5e-3, 2.5e-3] {
        for (sn, s) in [("trap", TRAP), ("ga0.9", GA9)] {
            let m = steel_rod(dt, 0.5, s, 40);
            g.bench_with_input(BenchmarkId::new(sn, dt), &m, |b, m| {
                b.iter(|| black_box(run(m, &RunOptions::default(), &mut ())))
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("rod_nodes");
    for n in [48, 96, 192] {
        let m = steel_rod(5e-3, 0.5, GA9, n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &m, |b, m| {
            b.iter(|| black_box(run(m, &RunOptions::default(), &mut ())))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("rod_fidelity");
    for (name, th, ext, rot) in [
        ("eb_inext_norot", Theory::EulerBernoulli, false, false),
        ("eb_inext", Theory::EulerBernoulli, false, true),
        ("timo_inext", Theory::Timoshenko, false, true),
        ("timo_ext", Theory::Timoshenko, true, true),
    ] {
        let m = with_fidelity(steel_rod(5e-3, 0.5, GA9, 40), th, ext, rot);
        g.bench_function(name, |b| {
            b.iter(|| black_box(run(&m, &RunOptions::default(), &mut ())))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("rod_links");
    for k in [1, 2, 4] {
        let m = rod_chain(k, 5e-3, 0.5, 40);
        g.bench_with_input(BenchmarkId::from_parameter(k), &m, |b, m| {
            b.iter(|| black_box(run(m, &RunOptions::default(), &mut ())))
        });
    }
    g.finish();
}

fn main() {
    if std::env::var_os("CMECH_STUDY_TABLE").is_some() {
        tables();
        return;
    }
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    benches(&mut c);
    c.final_summary();
}
