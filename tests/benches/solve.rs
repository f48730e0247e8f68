//! Criterion benchmarks of whole simulations (release build).
//!
//! `cargo bench --bench solve`; numbers and settings in `BENCHMARKS.md`.
#![allow(clippy::expect_used)]

use cmech::analysis::testing::*;
use cmech::analysis::transient::{run, RunOptions};
use cmech::model::{End, Integrator, JointKind, Scheme, Theory};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::Duration;

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };

fn simulate(m: &cmech::model::Mechanism) -> usize {
    let r = run(m, &RunOptions::default(), &mut ()).expect("setup");
    assert!(r.failure.is_none(), "{:?}", r.failure);
    r.rows.len()
}

/// A chain of `k` steel links clamped end to end along x (2 s would be
/// long: 0.1 s at 5 ms), for the cost per link.
fn chain(k: usize) -> cmech::model::Mechanism {
    let len = 1.0 / k as f64;
    let links = (0..k)
        .map(|i| {
            let mut l = rect_link(
                &format!("l{i}"),
                len,
                200e9,
                80e9,
                7850.0,
                0.0127,
                0.0032,
                fidelity(Theory::EulerBernoulli, false, false),
                [i as f64 * len, 0.0],
                0.0,
            );
            l.nodes = Some(8);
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
            &format!("j{i}"),
            JointKind::Clamp,
            vec![end(i as u32 - 1, End::End), end(i as u32, End::Start)],
        ));
    }
    let mut m = mechanism("chain", links, joints, Vec::new());
    m.gravity = [0.0, -9.81];
    m.sim = settings(0.1, 5e-3, GA, 8);
    m
}

/// The shipped `mechanisms/four_bar.mech` (rigid crank and rocker, soft
/// Timoshenko coupler) at step `dt`, generalized-α 0.8.
fn shipped_four_bar(dt: f64) -> cmech::model::Mechanism {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/four_bar.mech");
    let text = std::fs::read_to_string(path).expect("four_bar.mech");
    let src = cmech::SourceFile::new("four_bar.mech", text.as_str());
    let Ok(checked) = cmech::check::check(&src, &cmech::check::NoLibraries) else {
        panic!("four_bar.mech should check clean")
    };
    let mut m = checked.model;
    m.sim.step = dt;
    m.sim.scheme = GA;
    m
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    // the shipped settings: collocation (the default) on 20 intervals
    let rod = steel_rod(0.01, 2.0, GA, 20);
    g.bench_function("steel_rod 2s dt=10ms gen-alpha 20 nodes", |b| {
        b.iter(|| simulate(black_box(&rod)))
    });
    // the previous default: RK4 on 40 (its spatial error is 10x larger)
    let mut rod_rk4 = steel_rod(0.01, 2.0, GA, 40);
    rod_rk4.sim.integrator = Integrator::Rk4;
    g.bench_function("steel_rod 2s dt=10ms gen-alpha rk4 40 nodes", |b| {
        b.iter(|| simulate(black_box(&rod_rk4)))
    });
    // The cheapest settings measured to keep tip.y(1 s) within 1e-3 m of a
    // converged run (issue 3; reference 0.29295 ± 3e-4 m from Δt = 0.4 …
    // 0.156 ms at ~480 intervals), released with the default start:
    // Δt = 1 ms, ρ∞ = 0.9 (error 7.4e-4 m; collocation on 24 intervals,
    // λ ≈ 23; RK4 needs its 4λ floor, 96) is the marginal one, Δt = 0.8 ms,
    // ρ∞ = 0.8 (1.2e-4 m) the safe one. docs/rod-budget.md: honest
    // (windowed) 1e-3 m needs ≈ 0.45 ms.
    let rod_1ms = steel_rod(1e-3, 2.0, Scheme::GeneralizedAlpha { rho_inf: 0.9 }, 20);
    g.bench_function(
        "steel_rod 2s dt=1ms gen-alpha 0.9 (tip.y(1s) within 1e-3 m)",
        |b| b.iter(|| simulate(black_box(&rod_1ms))),
    );
    let mut rod_1ms_rk4 = rod_1ms.clone();
    rod_1ms_rk4.sim.integrator = Integrator::Rk4;
    g.bench_function(
        "steel_rod 2s dt=1ms gen-alpha 0.9 rk4 (96 intervals)",
        |b| b.iter(|| simulate(black_box(&rod_1ms_rk4))),
    );
    let rod_08ms = steel_rod(8e-4, 2.0, GA, 20);
    g.bench_function(
        "steel_rod 2s dt=0.8ms gen-alpha (tip.y(1s) within 1e-3 m)",
        |b| b.iter(|| simulate(black_box(&rod_08ms))),
    );
    // the conservative scheme at the shipped files' settings
    let mut rod_em = steel_rod(0.01, 2.0, GA, 20);
    rod_em.sim.scheme = Scheme::EnergyMomentum;
    g.bench_function("steel_rod 2s dt=10ms energy-momentum", |b| {
        b.iter(|| simulate(black_box(&rod_em)))
    });
    let mut sc_em = slider_crank(5e-3, 2.0, TRAP, 20);
    sc_em.sim.scheme = Scheme::EnergyMomentum;
    g.bench_function("slider_crank 2s dt=5ms energy-momentum 20 nodes", |b| {
        b.iter(|| simulate(black_box(&sc_em)))
    });
    let mut shipped_em = shipped_four_bar(5e-3);
    shipped_em.sim.scheme = Scheme::EnergyMomentum;
    g.bench_function("four_bar.mech 1.5s dt=5ms energy-momentum", |b| {
        b.iter(|| simulate(black_box(&shipped_em)))
    });
    let mut shipped_em10 = shipped_four_bar(1e-2);
    shipped_em10.sim.scheme = Scheme::EnergyMomentum;
    g.bench_function("four_bar.mech 1.5s dt=10ms energy-momentum", |b| {
        b.iter(|| simulate(black_box(&shipped_em10)))
    });
    let sc20 = slider_crank(5e-3, 2.0, TRAP, 20);
    g.bench_function("slider_crank 2s dt=5ms trapezoidal 20 nodes", |b| {
        b.iter(|| simulate(black_box(&sc20)))
    });
    let mut sc_rk4 = slider_crank(5e-3, 2.0, TRAP, 20);
    sc_rk4.sim.integrator = Integrator::Rk4;
    g.bench_function("slider_crank 2s dt=5ms trapezoidal rk4 20 nodes", |b| {
        b.iter(|| simulate(black_box(&sc_rk4)))
    });
    let fb5 = four_bar(5e-3, 1.5, GA, 20, Theory::Rigid, Theory::EulerBernoulli);
    g.bench_function("four_bar 1.5s dt=5ms gen-alpha", |b| {
        b.iter(|| simulate(black_box(&fb5)))
    });
    let fb = four_bar(2e-3, 1.5, GA, 20, Theory::Rigid, Theory::EulerBernoulli);
    g.bench_function("four_bar 1.5s dt=2ms gen-alpha", |b| {
        b.iter(|| simulate(black_box(&fb)))
    });
    let shipped = shipped_four_bar(5e-3);
    g.bench_function("four_bar.mech 1.5s dt=5ms gen-alpha", |b| {
        b.iter(|| simulate(black_box(&shipped)))
    });
    let mut shipped_rk4 = shipped_four_bar(5e-3);
    shipped_rk4.sim.integrator = Integrator::Rk4;
    g.bench_function("four_bar.mech 1.5s dt=5ms gen-alpha rk4", |b| {
        b.iter(|| simulate(black_box(&shipped_rk4)))
    });
    // the energy–momentum scheme on the four-bar of tests/energy_momentum.rs
    let fb_em = four_bar(
        5e-3,
        1.5,
        Scheme::EnergyMomentum,
        40,
        Theory::Rigid,
        Theory::Timoshenko,
    );
    g.bench_function(
        "four_bar 1.5s dt=5ms energy-momentum 40 nodes timoshenko",
        |b| b.iter(|| simulate(black_box(&fb_em))),
    );
    for k in [2usize, 8, 32] {
        let m = chain(k);
        g.bench_with_input(BenchmarkId::new("clamped chain 0.1s", k), &m, |b, m| {
            b.iter(|| simulate(black_box(m)))
        });
    }
    g.finish();
}

criterion_group!(solve, benches);
criterion_main!(solve);
