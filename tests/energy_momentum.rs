//! The energy–momentum scheme (`scheme = energy_momentum`): energy balance
//! against the trapezoidal rule and generalized-α on the paper's problems,
//! and its temporal order.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use cmech::model::{Mechanism, Scheme, Theory};
use cmech::sim::testing::*;
use cmech::sim::{run, RunOptions, SimResult};

const EM: Scheme = Scheme::EnergyMomentum;
const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };

fn solve(m: &Mechanism) -> SimResult {
    let r = run(m, &RunOptions::default(), &mut ()).expect("setup");
    assert!(r.failure.is_none(), "{:?}", r.failure);
    r
}

fn series(r: &SimResult, name: &str) -> Vec<f64> {
    let c = r
        .columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    r.rows.iter().map(|row| row[c]).collect()
}

/// `max_t |K + V + D − W − (K₀ + V₀)|` and `max(K₀ + V₀, max_t |W|)` \[J\].
fn balance(r: &SimResult) -> (f64, f64) {
    let (k, v, w, d) = (
        series(r, "energy.kinetic"),
        series(r, "energy.strain"),
        series(r, "energy.work"),
        series(r, "energy.dissipated"),
    );
    let e0 = k[0] + v[0];
    let defect = (0..k.len()).fold(0.0f64, |a, i| a.max((k[i] + v[i] + d[i] - w[i] - e0).abs()));
    let scale = w.iter().fold(e0, |a, x| a.max(x.abs()));
    (defect, scale)
}

#[test]
fn measure() {
    for (name, m) in [
        ("small rod em 40", forced_rod(0.005, 0.005, 4.8, EM, 40)),
        ("small rod em 80", forced_rod(0.005, 0.005, 4.8, EM, 80)),
        ("small rod em 120", forced_rod(0.005, 0.005, 4.8, EM, 120)),
        (
            "small rod trap 120",
            forced_rod(0.005, 0.005, 4.8, TRAP, 120),
        ),
        ("rod em", steel_rod(0.01, 2.0, EM, 40)),
    ] {
        let t = std::time::Instant::now();
        let r = solve(&m);
        let (d, s) = balance(&r);
        println!(
            "{name}: {:.3e} of {s:.4e} J  ({:.2} s)",
            d / s,
            t.elapsed().as_secs_f64()
        );
    }
}

#[test]
fn measure_fourbar() {
    let fb =
        |dt: f64, s: Scheme, n: u32| four_bar(dt, 1.5, s, n, Theory::Rigid, Theory::Timoshenko);
    let mut out = Vec::new();
    for (dt, s, n) in [
        (0.005, EM, 80),
        (0.0025, EM, 80),
        (0.00125, EM, 80),
        (0.000625, EM, 80),
        (0.00125, GA, 80),
        (0.000625, GA, 80),
    ] {
        let t = std::time::Instant::now();
        let r = solve(&fb(dt, s, n));
        let (d, sc) = balance(&r);
        let c = series(&r, "crank.angle");
        let m = series(&r, "mid.deflection");
        let every = (0.1 / dt).round() as usize;
        let cs: Vec<f64> = c.iter().step_by(every).copied().collect();
        let ms: Vec<f64> = m.iter().step_by(every).copied().collect();
        println!(
            "{dt} {s:?} {n}: {:.3e} of {sc:.2} J ({:.2} s)",
            d / sc,
            t.elapsed().as_secs_f64()
        );
        out.push((cs, ms));
    }
    for i in 0..out[0].0.len() {
        let a = |k: usize| out[k].0[i];
        let b = |k: usize| out[k].1[i];
        println!(
            "t {:.1}: crank {:.6} diffs {:.2e} {:.2e} {:.2e} ratio {:.2} {:.2}; ga-em {:.2e}; mid {:.5} diffs {:.2e} {:.2e} {:.2e}",
            0.1 * i as f64,
            a(0),
            a(0) - a(1),
            a(1) - a(2),
            a(2) - a(3),
            (a(0) - a(1)) / (a(1) - a(2)),
            (a(1) - a(2)) / (a(2) - a(3)),
            a(5) - a(3),
            b(0),
            b(0) - b(1),
            b(1) - b(2),
            b(2) - b(3)
        );
    }
}
