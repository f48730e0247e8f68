//! Exploration (temporary).
use cmech::model::*;
use cmech::sim::testing::*;
use cmech::sim::{run, RunOptions, SimResult};

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.9 };

fn show(name: &str, r: &SimResult) {
    let n = r.rows.len();
    println!("== {name}: steps {} stats {:?}\n   failure {:?}", n, r.stats, r.failure);
    if n > 0 {
        println!("   first {:?}\n   last t={} {:?}", r.rows[0], r.times[n - 1], r.rows[n - 1]);
    }
}

#[test]
#[ignore]
fn explore_extremes() {
    for (dt, dur) in [(1e-5, 2e-4), (1e-4, 5e-3), (1e-3, 0.05), (1e-2, 0.5), (0.02, 1.0), (0.05, 1.0)] {
        for s in [TRAP, GA] {
            let m = steel_rod(dt, dur, s, 40);
            let t0 = std::time::Instant::now();
            let r = run(&m, &RunOptions::default(), &mut ()).unwrap();
            show(&format!("rod dt {dt} {s:?} {:.3}s", t0.elapsed().as_secs_f64()), &r);
        }
    }
    let t0 = std::time::Instant::now();
    let m = slider_crank(1e-3, 0.3, GA, 20);
    let r = run(&m, &RunOptions::default(), &mut ()).unwrap();
    show(&format!("slider crank {:.3}", t0.elapsed().as_secs_f64()), &r);
    let t0 = std::time::Instant::now();
    let m = four_bar(1e-3, 0.1, GA, 20, Theory::Timoshenko);
    let r = run(&m, &RunOptions::default(), &mut ()).unwrap();
    show(&format!("four bar {:.3}", t0.elapsed().as_secs_f64()), &r);
}
