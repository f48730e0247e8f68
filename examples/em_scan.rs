//! Energy balance of the energy–momentum scheme against the trapezoidal
//! rule and generalized-α on the paper's problems, per stage-history
//! recovery (the measurements of the `energy_momentum` report).
//!
//! ```text
//! cargo run --release --example em_scan -- CASE SCHEME DT NODES RECOVERY
//! ```
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::testing::*;
use cmech::analysis::transient::engine::{Engine, Recovery};
use cmech::model::{Scheme, Theory};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let case = a.get(1).map_or("fourbar", |s| s.as_str());
    let scheme = match a.get(2).map_or("em", |s| s.as_str()) {
        "trap" => Scheme::Newmark { a1: 0.5, a2: 0.5 },
        "ga" => Scheme::GeneralizedAlpha { rho_inf: 0.8 },
        _ => Scheme::EnergyMomentum,
    };
    let dt: f64 = a.get(3).map_or(5e-3, |s| s.parse().unwrap());
    let nodes: u32 = a.get(4).map_or(40, |s| s.parse().unwrap());
    let rec = match a.get(5).map_or("hermite", |s| s.as_str()) {
        "stages" => Recovery::Stages,
        _ => Recovery::Hermite,
    };
    let m = match case {
        "rod" => steel_rod(dt, 2.0, scheme, nodes),
        "slider" => slider_crank(dt, 1.0, scheme, nodes),
        "fourbar_eb" => four_bar(
            dt,
            1.5,
            scheme,
            nodes,
            Theory::Rigid,
            Theory::EulerBernoulli,
        ),
        "fourbar_ext" => {
            let mut m = four_bar(dt, 1.5, scheme, nodes, Theory::Rigid, Theory::Timoshenko);
            m.links[1].fidelity.extensible = true;
            m
        }
        "fourbar_rot" => {
            let mut m = four_bar(dt, 1.5, scheme, nodes, Theory::Rigid, Theory::Timoshenko);
            m.links[1].fidelity.rotary_inertia = true;
            m
        }
        "fourbar_flex" => four_bar(
            dt,
            1.5,
            scheme,
            nodes,
            Theory::Timoshenko,
            Theory::Timoshenko,
        ),
        _ => four_bar(dt, 1.5, scheme, nodes, Theory::Rigid, Theory::Timoshenko),
    };
    let mut eng = Engine::new(&m).expect("setup");
    eng.set_recovery(rec);
    eng.initialize().expect("init");
    let e0 = eng.energy.kinetic + eng.energy.strain;
    let t0 = std::time::Instant::now();
    let mut wmax: f64 = 0.0;
    let mut worst: f64 = 0.0;
    let mut t_worst = 0.0;
    let n = eng.total_steps();
    let mut fail = None;
    for k in 0..n {
        if let Err(e) = eng.step() {
            println!("  step failed: {:?}", e.termination);
            fail = Some(eng.t);
            break;
        }
        let e = eng.energy;
        wmax = wmax.max(e.work.abs());
        let d = e.kinetic + e.strain + e.dissipated - e.work - e0;
        if d.abs() > worst.abs() {
            worst = d;
            t_worst = eng.t;
        }
        if (k + 1) % (n / 10).max(1) == 0 {
            println!("  t {:.3}  defect {:+.3e} J  K {:.4e}", eng.t, d, e.kinetic);
        }
    }
    let scale = wmax.max(e0);
    println!(
        "{case} {scheme:?} dt {dt} nodes {nodes} {rec:?}: worst defect {:.3e} of {:.4} J at t {:.3}; {} steps, newton {} (max {}), {:.2} s{}",
        worst / scale,
        scale,
        t_worst,
        eng.stats.steps,
        eng.stats.newton_iterations,
        eng.stats.max_newton_per_step,
        t0.elapsed().as_secs_f64(),
        fail.map_or(String::new(), |t| format!(", FAILED at {t:.3}"))
    );
}
