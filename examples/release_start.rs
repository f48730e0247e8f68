//! Measures how the time loop's start from a released preload converges:
//! the paper's steel rod released from its point-loaded static shape, tip
//! `y` at a fixed time against Δt for each [`Start`], and the same starts
//! on a linear modal model of the cantilever (where the consistent start
//! with the delta-shaped post-release acceleration, option "impulse", can
//! be run exactly).
//!
//! ```text
//! cargo run --release --example release_start -- rod ga 1.0
//! cargo run --release --example release_start -- rod trap 0.5
//! cargo run --release --example release_start -- modal
//! cargo run --release --example release_start -- cost 0.001 80
//! ```
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::testing::steel_rod;
use cmech::analysis::transient::engine::{Engine, Start};
use cmech::model::Scheme;
use cmech::numerics::scheme::{PointHistory, SchemeParams};
use std::time::Instant;

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };

/// Tip y at `t_end` (the last row), wall time, E balance after step 1.
fn rod(dt: f64, t_end: f64, scheme: Scheme, nodes: u32, start: Start) -> (f64, f64, f64, usize) {
    let mut m = steel_rod(dt, t_end, scheme, nodes);
    if let Ok(tol) = std::env::var("TOL") {
        m.sim.newton_tol = tol.parse().unwrap();
    }
    let t0 = Instant::now();
    let mut eng = Engine::new(&m).expect("setup");
    eng.start = start;
    eng.initialize().map_err(|e| e.0).expect("statics");
    let e0 = eng.energy.strain;
    let total = eng.total_steps();
    let mut bal1 = f64::NAN;
    for k in 0..total {
        if eng.step().is_err() {
            println!("  failed at t = {}", eng.t);
            return (f64::NAN, f64::NAN, bal1, 0);
        }
        if k == 0 {
            let e = eng.energy;
            bal1 = (e.kinetic + e.strain - e.work + e.dissipated - e0) / e0;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    if std::env::var("STATS").is_ok() {
        println!("  {:?}", eng.stats);
    }
    let y = eng.end_state(cmech::model::LinkEnd {
        link: cmech::model::LinkId(0),
        end: cmech::model::End::End,
    })[cmech::numerics::beam::Y];
    (y, wall, bal1, eng.lay.links[0].intervals())
}

/// Tip y at every output step of the rod.
fn rod_series(dt: f64, t_end: f64, scheme: Scheme, nodes: u32, start: Start) -> Vec<f64> {
    let m = steel_rod(dt, t_end, scheme, nodes);
    let mut eng = Engine::new(&m).expect("setup");
    eng.start = start;
    eng.initialize().map_err(|e| e.0).expect("statics");
    let tip = |eng: &Engine| {
        eng.end_state(cmech::model::LinkEnd {
            link: cmech::model::LinkId(0),
            end: cmech::model::End::End,
        })[cmech::numerics::beam::Y]
    };
    let mut y = vec![tip(&eng)];
    for _ in 0..eng.total_steps() {
        if eng.step().is_err() {
            println!("  failed at t = {} (dt {dt})", eng.t);
            return vec![f64::NAN];
        }
        y.push(tip(&eng));
    }
    y
}

fn rod_window_study(scheme: Scheme, t_end: f64, nodes: u32, finest: u32) {
    for (name, s) in starts() {
        println!("\n### windowed mean of tip y over [0, {t_end}] s, start = {name}, {scheme:?}, nodes {nodes}");
        let rows: Vec<(f64, f64)> = (1..=finest)
            .map(|k| {
                let dt = 0.02 / 2f64.powi(k as i32);
                (dt, window(&rod_series(dt, t_end, scheme, nodes, s), dt))
            })
            .collect();
        let reference = rows.last().unwrap().1;
        order_table(&rows, reference);
    }
}

fn starts() -> Vec<(&'static str, Start)> {
    vec![
        ("jump", Start::Jump),
        ("graded2", Start::Graded(2)),
        ("graded4", Start::Graded(4)),
        ("release", Start::Release),
    ]
}

fn order_table(rows: &[(f64, f64)], reference: f64) {
    println!("| Δt [ms] | tip.y | error | order (err) | order (diffs) |");
    println!("|---|---|---|---|---|");
    for i in 0..rows.len() {
        let (dt, y) = rows[i];
        let e = (y - reference).abs();
        let p = if i > 0 {
            let e0 = (rows[i - 1].1 - reference).abs();
            format!("{:.2}", (e0 / e).log2())
        } else {
            String::new()
        };
        let q = if i > 1 {
            let d0 = rows[i - 2].1 - rows[i - 1].1;
            let d1 = rows[i - 1].1 - y;
            format!("{:.2}", (d0 / d1).abs().log2())
        } else {
            String::new()
        };
        println!("| {} | {y:.6} | {e:.2e} | {p} | {q} |", dt * 1e3);
    }
}

fn rod_study(scheme: Scheme, t_end: f64, nodes: u32, finest: u32) {
    let dts: Vec<f64> = (0..=finest).map(|k| 0.02 / 2f64.powi(k as i32)).collect();
    for (name, s) in starts() {
        println!("\n### start = {name}, {scheme:?}, t = {t_end} s, nodes {nodes}");
        let mut rows = Vec::new();
        for &dt in &dts {
            let (y, wall, bal1, n) = rod(dt, t_end, scheme, nodes, s);
            println!(
                "  dt {:.4} ms: y {y:.7} ({n} intervals, {wall:.2} s, balance after step 1 {bal1:.2e})",
                dt * 1e3
            );
            rows.push((dt, y));
        }
        let reference = rows.last().unwrap().1;
        order_table(&rows, reference);
    }
}

/// Linear Euler–Bernoulli modal model of the rod (first `n` modes), tip
/// force `P₀` released at t = 0: tip displacement at `t_end` for a start.
fn modal(scheme: Scheme, dt: f64, t_end: f64, start: &str) -> f64 {
    *modal_series(scheme, dt, t_end, start).last().unwrap()
}

/// Tip displacement of the modal model at every output step (t = 0 first).
fn modal_series(scheme: Scheme, dt: f64, t_end: f64, start: &str) -> Vec<f64> {
    let (l, ei, ra): (f64, f64, f64) = (
        1.11,
        200e9 * 0.0127 * 0.0032f64.powi(3) / 12.0,
        7850.0 * 0.0127 * 0.0032,
    );
    let p0 = 7.1871;
    let bl = |i: usize| match i {
        0 => 1.875_104_068_711_96,
        1 => 4.694_091_132_974_17,
        2 => 7.854_757_438_237_61,
        3 => 10.995_540_734_875_5,
        _ => (2.0 * i as f64 + 1.0) * std::f64::consts::FRAC_PI_2,
    };
    // mass-normalised modes: φ(L)² = 4/(ρA L)
    let phi2 = 4.0 / (ra * l);
    let steps = (t_end / dt).round() as usize;
    let mut tip = vec![0.0; steps + 1];
    for i in 0..40 {
        let w = bl(i).powi(2) * (ei / (ra * l.powi(4))).sqrt();
        let w2 = w * w;
        // modal coordinate scaled so the tip contribution is q (φ_L² P₀/ω² static)
        let q0 = phi2 * p0 / w2;
        let f0 = phi2 * p0; // modal tip force at t = 0 (scaled alike)
        let sp = SchemeParams::from_scheme(&scheme);
        let mut h = PointHistory {
            z: q0,
            v: 0.0,
            a: 0.0,
            x: -w2 * q0 + f0,
        };
        let mut k = 0;
        let mut t = 0.0;
        tip[0] += h.z;
        // step from the current h with params p and step size d, force at t+d zero
        let step = |h: &PointHistory, p: SchemeParams, d: f64| {
            let c = p.step(d, 0.0);
            // (1−αf)X1 = ρ(c z − d) ... X1 = −ω² z: z (c + ω²) = d + x_term
            let z = (c.history(h, 0.0) + c.x_term(h)) / (c.c() + w2);
            let (v, a) = c.update(h, z);
            PointHistory {
                z,
                v,
                a,
                x: -w2 * z,
            }
        };
        match start {
            "jump" => {}
            "impulse" => {
                h.a = -w2 * q0;
                h.x = -w2 * q0;
            }
            "release" => {
                let p = SchemeParams {
                    alpha_m: 0.0,
                    alpha_f: 0.0,
                    beta: 0.5,
                    gamma: 1.0,
                };
                h = step(&h, p, dt);
                k = 1;
                tip[1] += h.z;
            }
            g if g.starts_with("graded") => {
                let kk: i32 = g[6..].parse().unwrap();
                let mut d = dt * 0.5f64.powi(kk);
                h = step(&h, sp, d);
                t += d;
                for _ in 0..kk {
                    h = step(&h, sp, d);
                    t += d;
                    d *= 2.0;
                }
                let _ = t;
                k = 1;
                tip[1] += h.z;
            }
            _ => unreachable!(),
        }
        for n in k..steps {
            h = step(&h, sp, dt);
            tip[n + 1] += h.z;
        }
    }
    tip
}

/// `∫₀ᵀ w(t) y(t) dt / ∫₀ᵀ w` with the smooth window `w = sin⁴(πt/T)`
/// (trapezoidal sum over the output steps).
fn window(y: &[f64], dt: f64) -> f64 {
    if y.len() < 2 {
        return f64::NAN;
    }
    let t_end = dt * (y.len() - 1) as f64;
    let (mut s, mut ws) = (0.0, 0.0);
    for (n, v) in y.iter().enumerate() {
        let w = (std::f64::consts::PI * n as f64 * dt / t_end).sin().powi(4);
        s += w * v;
        ws += w;
    }
    s / ws
}

/// Relative energy change of the modal model over the first step.
fn modal_energy_step1(scheme: Scheme, dt: f64, start: &str) -> f64 {
    let (l, ei, ra): (f64, f64, f64) = (
        1.11,
        200e9 * 0.0127 * 0.0032f64.powi(3) / 12.0,
        7850.0 * 0.0127 * 0.0032,
    );
    let p0 = 7.1871;
    let phi2 = 4.0 / (ra * l);
    let sp = SchemeParams::from_scheme(&scheme);
    let (mut e0, mut e1) = (0.0, 0.0);
    for i in 0..400 {
        let bl = match i {
            0 => 1.875_104_068_711_96,
            1 => 4.694_091_132_974_17,
            2 => 7.854_757_438_237_61,
            _ => (2.0 * i as f64 + 1.0) * std::f64::consts::FRAC_PI_2,
        };
        let w: f64 = bl * bl * (ei / (ra * l.powi(4))).sqrt();
        let w2 = w * w;
        let q0 = phi2 * p0 / w2;
        let mut h = PointHistory {
            z: q0,
            v: 0.0,
            a: 0.0,
            x: 0.0,
        };
        let p = match start {
            "release" => SchemeParams {
                alpha_m: 0.0,
                alpha_f: 0.0,
                beta: 0.5,
                gamma: 1.0,
            },
            "impulse" => {
                h.a = -w2 * q0;
                h.x = -w2 * q0;
                sp
            }
            _ => sp,
        };
        let c = p.step(dt, 0.0);
        let z = (c.history(&h, 0.0) + c.x_term(&h)) / (c.c() + w2);
        let (v, _) = c.update(&h, z);
        e0 += w2 * q0 * q0;
        e1 += v * v + w2 * z * z;
    }
    e1 / e0 - 1.0
}

fn modal_exact(t_end: f64) -> f64 {
    let (l, ei, ra): (f64, f64, f64) = (
        1.11,
        200e9 * 0.0127 * 0.0032f64.powi(3) / 12.0,
        7850.0 * 0.0127 * 0.0032,
    );
    let p0 = 7.1871;
    let phi2 = 4.0 / (ra * l);
    let bl = |i: usize| match i {
        0 => 1.875_104_068_711_96,
        1 => 4.694_091_132_974_17,
        2 => 7.854_757_438_237_61,
        3 => 10.995_540_734_875_5,
        _ => (2.0 * i as f64 + 1.0) * std::f64::consts::FRAC_PI_2,
    };
    (0..40)
        .map(|i| {
            let w = bl(i).powi(2) * (ei / (ra * l.powi(4))).sqrt();
            phi2 * p0 / (w * w) * (w * t_end).cos()
        })
        .sum()
}

fn modal_window_study() {
    for scheme in [GA, TRAP] {
        let reference = window(
            &modal_series(scheme, 0.02 / 2f64.powi(12), 1.0, "impulse"),
            0.02 / 2f64.powi(12),
        );
        println!("\n## modal model, windowed mean of tip y over [0, 1] s, {scheme:?}, ref {reference:.9}");
        for start in ["jump", "graded2", "impulse", "release"] {
            println!("\n### {start}");
            let rows: Vec<(f64, f64)> = (0..=8)
                .map(|k| {
                    let dt = 0.02 / 2f64.powi(k);
                    (dt, window(&modal_series(scheme, dt, 1.0, start), dt))
                })
                .collect();
            order_table(&rows, reference);
        }
    }
}

fn modal_study(t_end: f64) {
    for scheme in [GA, TRAP] {
        let exact = modal_exact(t_end);
        println!("\n## modal model (40 EB modes), {scheme:?}, t = {t_end} s, exact {exact:.7}");
        for start in ["jump", "impulse", "release"] {
            println!("\n### {start}");
            let rows: Vec<(f64, f64)> = (0..=8)
                .map(|k| {
                    let dt = 0.02 / 2f64.powi(k);
                    (dt, modal(scheme, dt, t_end, start))
                })
                .collect();
            order_table(&rows, exact);
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("rod") => {
            let scheme = if args.get(1).map(String::as_str) == Some("trap") {
                TRAP
            } else {
                GA
            };
            let t_end: f64 = args.get(2).map_or(1.0, |s| s.parse().unwrap());
            let nodes: u32 = args.get(3).map_or(40, |s| s.parse().unwrap());
            let finest: u32 = args.get(4).map_or(6, |s| s.parse().unwrap());
            rod_study(scheme, t_end, nodes, finest);
        }
        Some("modal") => modal_study(args.get(1).map_or(1.0, |s| s.parse().unwrap())),
        Some("rod-window") => {
            let scheme = if args.get(1).map(String::as_str) == Some("trap") {
                TRAP
            } else {
                GA
            };
            let t_end: f64 = args.get(2).map_or(1.0, |s| s.parse().unwrap());
            let nodes: u32 = args.get(3).map_or(40, |s| s.parse().unwrap());
            let finest: u32 = args.get(4).map_or(6, |s| s.parse().unwrap());
            rod_window_study(scheme, t_end, nodes, finest);
        }
        Some("modal-window") => modal_window_study(),
        Some("defect") => {
            // the energy defect of tests/extremes.rs (largest loss of
            // K + V + D − W against E₀, per the largest energy scale)
            for (dt, dur) in [(1e-5, 2e-4), (1e-4, 5e-3), (1e-3, 0.05), (1e-2, 1.0)] {
                for scheme in [TRAP, Scheme::GeneralizedAlpha { rho_inf: 0.9 }] {
                    for (name, start) in [("jump", Start::Jump), ("release", Start::Release)] {
                        let m = steel_rod(dt, dur, scheme, 40);
                        let mut eng = Engine::new(&m).expect("setup");
                        eng.start = start;
                        eng.initialize().map_err(|e| e.0).expect("statics");
                        let e0 = eng.energy.strain;
                        let (mut scale, mut bal) = (e0, vec![0.0]);
                        let mut failed = false;
                        for _ in 0..eng.total_steps() {
                            if eng.step().is_err() {
                                failed = true;
                                break;
                            }
                            let e = eng.energy;
                            scale = scale.max(e.kinetic + e.strain).max(e.work.abs());
                            bal.push(e.kinetic + e.strain + e.dissipated - e.work - e0);
                        }
                        let loss = bal.iter().fold(0.0f64, |a, b| a.max(-b / scale));
                        let x = std::f64::consts::TAU / 0.49 * dt;
                        println!(
                            "dt {dt} {scheme:?} {name}: loss {loss:.3e} (0.2x²+1e-5 = {:.2e}, 0.5x²+1e-5 = {:.2e}){}",
                            0.2 * x * x + 1e-5,
                            0.5 * x * x + 1e-5,
                            if failed { " failed" } else { "" }
                        );
                    }
                }
            }
        }
        Some("modal-energy") => {
            for dt in [0.02, 0.01, 0.005, 0.0025, 0.00125, 0.001] {
                let e: Vec<String> = ["jump", "impulse", "release"]
                    .iter()
                    .map(|s| format!("{s} {:.3e}", modal_energy_step1(GA, dt, s)))
                    .collect();
                println!(
                    "dt {dt}: (E1 - E0)/E0 (400 modes, gen-alpha 0.8): {}",
                    e.join(", ")
                );
            }
        }
        Some("cost") => {
            let dt: f64 = args[1].parse().unwrap();
            let nodes: u32 = args[2].parse().unwrap();
            let rho: f64 = args.get(3).map_or(0.8, |s| s.parse().unwrap());
            let (y, wall, _, n) = rod(
                dt,
                1.0,
                Scheme::GeneralizedAlpha { rho_inf: rho },
                nodes,
                match std::env::var("START").as_deref() {
                    Ok("jump") => Start::Jump,
                    _ => Start::Release,
                },
            );
            println!("dt {dt} nodes {nodes} ({n} intervals) rho {rho}: y(1) {y:.7}, {wall:.3} s");
        }
        _ => println!(
            "usage: rod [ga|trap] [t_end] [nodes] [halvings] | modal | cost dt nodes [rho]"
        ),
    }
}
