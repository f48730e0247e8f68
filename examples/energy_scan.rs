//! Reproduces the measurements of `docs/energy-growth.md`: the energy
//! balance of a small-amplitude cantilever strip (the one of
//! `tests/extremes.rs`) against the intervals per link, the steps per
//! period, the scheme and the stage-history recovery.
//!
//! ```text
//! cargo run --profile test --example energy_scan
//! ```
//!
//! Per case it prints `λ·Δu` (the spatial growth rate per RK4 interval at
//! this step), the largest gain of `(K + V + D − W − E₀)/E₀`, its value at
//! the end, and the growth rate `g` of the per-period envelope of
//! `|K + V + D − W − E₀|` over the second half of the run (ln per period;
//! for an exponentially growing parasitic mode the step map's spectral
//! radius is `exp(g / (2 · steps per period))`).
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::testing::*;
use cmech::analysis::transient::engine::{Engine, Recovery};
use cmech::model::{End, Initial, JointKind, Mechanism, Scheme, Theory};

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.9 };

/// The strip of `tests/extremes.rs` (L = 0.2 m, 10 × 2 mm steel,
/// Euler–Bernoulli) released from a tip deflection δ/L = 1e-3; returns the
/// mechanism and its first period T₁ \[s\].
fn strip(scheme: Scheme, periods: f64, spp: f64, nodes: u32) -> (Mechanism, f64) {
    let mut l = rect_link(
        "strip",
        0.2,
        200e9,
        80e9,
        7850.0,
        0.01,
        0.002,
        fidelity(Theory::EulerBernoulli, false, false),
        [0.0, 0.0],
        0.0,
    );
    l.nodes = Some(nodes);
    let beta = 1.875_104_f64;
    let t1 =
        std::f64::consts::TAU / (beta * beta * (l.ei() / (l.rho_a() * l.length.powi(4))).sqrt());
    let p = 1e-3 * l.length * 3.0 * l.ei() / l.length.powi(3);
    let mut m = cantilever(l);
    m.initial = Initial::Static {
        loads: vec![force("P", end(0, End::End), 0.0, p)],
        find: None,
    };
    m.sim = settings(periods * t1, t1 / spp, scheme, nodes);
    (m, t1)
}

/// Energy defect per step (relative to E₀) until the end or a failure.
fn defects(m: &Mechanism, rec: Recovery) -> (Vec<f64>, Option<f64>) {
    let mut eng = Engine::new(m).expect("setup");
    eng.set_recovery(rec);
    if eng.initialize().is_err() {
        return (Vec::new(), Some(0.0));
    }
    let e0 = eng.energy.kinetic + eng.energy.strain;
    let d = |eng: &Engine| {
        let e = eng.energy;
        (e.kinetic + e.strain + e.dissipated - e.work - e0) / e0
    };
    let mut out = vec![d(&eng)];
    for _ in 0..eng.total_steps() {
        if eng.step().is_err() {
            return (out, Some(eng.t));
        }
        out.push(d(&eng));
    }
    (out, None)
}

fn case(scheme: Scheme, nodes: u32, spp: f64, periods: f64, rec: Recovery) {
    let (m, _) = strip(scheme, periods, spp, nodes);
    // λ of the bending ODE, (ρA c L⁴/EI)^¼ with c the scheme's inertia
    // coefficient at this step
    let params = cmech::numerics::scheme::SchemeParams::from_scheme(&scheme);
    let c = params.step(m.sim.step, 0.0).c();
    let lam = cmech::shooting::growth(&m.links[0], c);
    let (e, fail) = defects(&m, rec);
    let w = spp as usize;
    let env: Vec<f64> = e
        .chunks(w)
        .map(|c| c.iter().map(|x| x.abs()).fold(0.0, f64::max))
        .collect();
    let k = env.len();
    let g = if k >= 6 {
        (env[k - 2] / env[k / 2]).ln() / ((k - 2 - k / 2) as f64)
    } else {
        f64::NAN
    };
    let gain = e.iter().copied().fold(f64::MIN, f64::max);
    let label = match scheme {
        Scheme::Newmark { .. } => "trap",
        Scheme::GeneralizedAlpha { .. } => "ga0.9",
        Scheme::EnergyMomentum => "em",
    };
    println!(
        "| {label} | {rec:?} | {nodes} | {spp} | {:.2} | {gain:.2e} | {:.2e} | {g:.3} | {} |",
        lam / nodes as f64,
        e.last().copied().unwrap_or(f64::NAN),
        fail.map_or("-".to_string(), |t| format!("{t:.3} s"))
    );
}

/// The stepped cantilever of `tests/extremes.rs` (root 0.5 m, tip 0.5 m
/// with `ratio` × the root's stiffness, 20 × 10 mm steel, Euler–Bernoulli),
/// released from a small tip load; 10 ms with generalized-α 0.9.
fn stepped_case(ratio: f64, nodes: u32, dt: f64, rec: Recovery) {
    let f = fidelity(Theory::EulerBernoulli, false, false);
    let link = |name: &str, k: f64, x: f64| {
        let mut l = rect_link(
            name,
            0.5,
            200e9 * k,
            80e9 * k,
            7850.0,
            0.02,
            0.01,
            f,
            [x, 0.0],
            0.0,
        );
        l.nodes = Some(nodes);
        l
    };
    let mut m = mechanism(
        "stepped",
        vec![link("root", 1.0, 0.0), link("tip", ratio, 0.5)],
        vec![
            joint("base", clamp_at([0.0, 0.0]), vec![end(0, End::Start)]),
            joint(
                "weld",
                JointKind::Clamp,
                vec![end(0, End::End), end(1, End::Start)],
            ),
        ],
        Vec::new(),
    );
    // tip deflection 1e-5 m (unit-load method)
    let flex = (1.0 - 0.125) / (3.0 * m.links[0].ei()) + 0.125 / (3.0 * m.links[1].ei());
    m.initial = Initial::Static {
        loads: vec![force("P", end(1, End::End), 0.0, 1e-5 / flex)],
        find: None,
    };
    m.sim = settings(0.01, dt, GA, 20);
    let c = cmech::numerics::scheme::SchemeParams::from_scheme(&GA)
        .step(dt, 0.0)
        .c();
    let lam: Vec<f64> = m
        .links
        .iter()
        .map(|l| cmech::shooting::growth(l, c) / nodes as f64)
        .collect();
    let (e, fail) = defects(&m, rec);
    let gain = e.iter().copied().fold(f64::MIN, f64::max);
    println!(
        "| {rec:?} | {ratio:e} | {nodes} | {dt:e} | {:.2} / {:.2} | {gain:.2e} | {} |",
        lam[0],
        lam[1],
        fail.map_or("-".to_string(), |t| format!("{t:.4} s"))
    );
}

fn main() {
    println!("| recovery | EI tip/root | intervals per link | Δt | λΔu root / tip | max gain | failed at |");
    println!("|---|---|---|---|---|---|---|");
    for rec in [Recovery::Hermite, Recovery::Stages] {
        for ratio in [1e4, 1.0, 1e-4] {
            for nodes in [20, 40, 80] {
                for dt in [2e-4, 5e-5] {
                    stepped_case(ratio, nodes, dt, rec);
                }
            }
        }
    }
    println!();
    println!("| scheme | recovery | intervals | steps/period | λΔu | max gain | end | g (ln/period) | failed at |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for rec in [Recovery::Hermite, Recovery::Stages] {
        for (nodes, spp) in [
            (8, 20.0),
            (8, 40.0),
            (16, 20.0),
            (16, 40.0),
            (32, 20.0),
            (32, 40.0),
            (64, 20.0),
            (64, 40.0),
            (64, 80.0),
        ] {
            case(TRAP, nodes, spp, 60.0, rec);
        }
        for (nodes, spp) in [
            (8, 20.0),
            (8, 40.0),
            (16, 20.0),
            (16, 40.0),
            (16, 80.0),
            (16, 120.0),
            (16, 160.0),
            (32, 40.0),
        ] {
            case(GA, nodes, spp, 40.0, rec);
        }
    }
}
