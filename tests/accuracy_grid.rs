//! The spatial part of accuracy runs (`src/analysis/accuracy_grid.rs`):
//! the collocation's spatial order, the stated grid estimate against a
//! grid twice as fine, a too-coarse file grid raised until the run
//! meets the request against a converged run, and the accuracy run's own
//! grid (the requested intervals, not a fixed step's λ-floor) kept where
//! it suffices and raised where it does not.

use crate::common::load_shipped;
use cmech::analysis::accuracy_grid::{self, SpatialReport};
use cmech::analysis::adaptive::{self, AdaptiveSettings};
use cmech::analysis::study;
use cmech::analysis::transient::{RunOptions, SimResult};
use cmech::model::{Mechanism, Theory};

/// `m` with every flexible link asking for `n(link)` intervals.
fn with_nodes(m: &Mechanism, n: impl Fn(&str) -> u32) -> Mechanism {
    let mut o = m.clone();
    for l in o.links.iter_mut() {
        if l.fidelity.theory != Theory::Rigid {
            l.nodes = Some(n(&l.name));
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

#[test]
fn the_spatial_order_is_four() {
    // the same adaptive steps replayed on n, 2n, 4n intervals: the
    // differences fall 16× per halving (measured 15.7–16.6 on the rod, the
    // four-bar and the slider-crank, RK4 on the rod 15.3–19.1)
    for (name, duration, n) in [("steel_rod.mech", 0.1, 20), ("four_bar.mech", 0.1, 44)] {
        let m = load_shipped(name, duration);
        let set = AdaptiveSettings::new(&m, 1e-4);
        let a = adaptive::run(&m, &RunOptions::default(), &set, &mut ()).unwrap();
        let at = |k: u32| {
            let mk = with_nodes(&m, |_| k);
            let times = &a.result.times;
            accuracy_grid::replay(&mk, &set, times, &RunOptions::default(), &mut ())
                .unwrap()
                .0
        };
        let (r1, r2, r4) = (at(n), at(2 * n), at(4 * n));
        for ((c, d12), (_, d24)) in diffs(&r1, &r2).into_iter().zip(diffs(&r2, &r4)) {
            let ratio = d12 / d24;
            assert!(
                (13.0..19.5).contains(&ratio),
                "{name} {c}: ratio {ratio:.2} ({d12:.3e} / {d24:.3e})"
            );
        }
    }
}

/// Accuracy run of `m` to `rel`; the spatial report, and the output's
/// error per probe column against the same steps replayed on a grid twice
/// as fine (× 16/15: that grid's own error removed).
fn against_twice_as_fine(m: &Mechanism, rel: f64) -> (SpatialReport, Vec<(String, f64)>) {
    let run = cmech::analysis::accuracy::run(m, rel, &RunOptions::default(), &mut ()).unwrap();
    assert!(run.result.failure.is_none(), "{:?}", run.result.failure);
    let sp = run.report.spatial.clone().unwrap();
    let after = |name: &str| sp.links.iter().find(|l| l.link == name).unwrap().after;
    let fine = with_nodes(m, |l| 2 * after(l) as u32);
    let set = AdaptiveSettings::new(m, 1.0);
    let times = &run.result.times;
    let (r, _) =
        accuracy_grid::replay(&fine, &set, times, &RunOptions::default(), &mut ()).unwrap();
    let tru = diffs(&run.result, &r)
        .into_iter()
        .map(|(c, d)| (c, d * 16.0 / 15.0))
        .collect();
    (sp, tru)
}

/// Every column's stated spatial estimate within 2× of its error against
/// a grid twice as fine (columns at round-off, below 1e-9 of their peak,
/// excepted).
fn assert_estimate_within_2x(name: &str, sp: &SpatialReport, tru: &[(String, f64)]) {
    let mut checked = 0;
    for (c, t) in tru {
        let est = sp.columns.iter().find(|e| &e.column == c).unwrap().rel;
        if *t < 1e-9 {
            continue;
        }
        checked += 1;
        assert!(
            est <= 2.0 * t && est >= 0.5 * t,
            "{name} {c}: estimate {est:.3e} against {t:.3e}"
        );
    }
    assert!(checked > 0, "{name}: no column above round-off");
}

#[test]
fn the_grid_estimate_matches_a_grid_twice_as_fine() {
    // measured estimate / true: rod 0.99, slider-crank 0.97–1.01, base
    // rotation 1.00–1.10 (a finer check grid: these file grids sit at
    // their λ-floors), parallel flexure 1.01 on stage_rot.angle (checked
    // on 14 intervals, its floor, for its 21)
    for (name, duration, rel) in [
        ("steel_rod.mech", 0.2, 1e-2),
        ("slider_crank.mech", 0.3, 1e-3),
        ("base_rotation.mech", 0.3, 3e-3),
        ("parallel_flexure.mech", 0.5, 1e-3),
    ] {
        let m = load_shipped(name, duration);
        let (sp, tru) = against_twice_as_fine(&m, rel);
        assert!(!sp.raised && sp.replays == 1, "{name}: {sp:?}");
        assert_estimate_within_2x(name, &sp, &tru);
    }
}

#[test]
fn a_grid_above_its_floor_is_checked_on_a_coarser_one() {
    // the rod on 40 intervals (floor 20): checked on 27 (30 while the
    // temporal grid was rounded to the segments), estimate 0.96 of the
    // error against 80
    let m = with_nodes(&load_shipped("steel_rod.mech", 0.2), |_| 40);
    let (sp, tru) = against_twice_as_fine(&m, 1e-2);
    assert!(sp.method.contains("coarser"), "{}", sp.method);
    assert_eq!((sp.links[0].before, sp.links[0].check), (40, 27));
    assert_estimate_within_2x("rod on 40", &sp, &tru);
}

#[test]
fn a_coarse_file_grid_is_raised_and_its_true_error_meets_the_request() {
    // the rod with `nodes = 4` and a 5 ms largest step: the λ-floor of
    // that step raises it to 11 intervals (the accuracy run's grid, not
    // rounded to the segments; 28 with the fixed-step floor), but the steps
    // of 3e-4 fall to ~0.1 ms, where 11 intervals cost 5e-4 of tip.y, more
    // than the tenth of the request; raised (measured 11 → 17 → 41)
    let rel = 3e-4;
    let mut m = with_nodes(&load_shipped("steel_rod.mech", 0.1), |_| 4);
    m.sim.step = 0.005;
    let run = cmech::analysis::accuracy::run(&m, rel, &RunOptions::default(), &mut ()).unwrap();
    assert!(run.result.failure.is_none(), "{:?}", run.result.failure);
    let sp = run.report.spatial.clone().unwrap();
    let l = &sp.links[0];
    assert!(sp.raised && l.after > l.before, "{sp:?}");
    assert!(sp.file_grid > sp.bound, "{sp:?}");
    assert!(sp.achieved <= sp.bound, "{sp:?}");
    // at 3e-4 the plan's first pair asks too much of this model: its finer
    // run holds nearly every step at the minimum (5 ms / 64), where the
    // pair's difference says little (it was stated as met with 1.7e-5
    // against a true 8.4e-5). On 28 intervals the pair was taken a ratio
    // looser (3 runs); on the 11 of the accuracy run's grid the looser run
    // holds 20 % of its steps too, so the pair is rerun with the minimum
    // lowered (5 runs; measured stated 8.9e-5 against a true 6.9e-5)
    let held = run.report.steps.at_minimum as f64 / run.report.steps.accepted as f64;
    assert!(
        held <= cmech::analysis::accuracy::FLOOR_SHARE,
        "{:?}",
        run.report.steps
    );
    assert_eq!(run.report.runs, 5, "{:?}", run.report.tolerances);
    assert!(run.report.met, "{:?}", run.report);
    // the output's total error against a converged run: fixed steps of
    // half the smallest adaptive step on the grid floored for that step
    // (measured: stated 1.06e-4 against a true 8.5e-5)
    let mut mr = m.clone();
    mr.sim.step = run.report.steps.smallest / 2.0;
    let reference = cmech::analysis::transient::run(&mr, &RunOptions::default(), &mut ()).unwrap();
    assert!(reference.failure.is_none(), "{:?}", reference.failure);
    let tru = diffs(&run.result, &reference)
        .into_iter()
        .map(|c| c.1)
        .fold(0.0, f64::max);
    assert!(tru <= rel, "true error {tru:.3e}");
    assert!(
        (0.5..=2.0).contains(&(run.report.achieved / tru)),
        "stated {:.3e} against true {tru:.3e}",
        run.report.achieved
    );
}

#[test]
fn the_grid_error_grows_as_the_steps_shrink() {
    // why the check replays the output's own steps and not those of the
    // pair's coarser run (a third to half as many): on the rod the grid's
    // error is not `C hᵖ` alone, the smaller steps resolve more of what
    // the grid gets wrong. Uniform steps of 1.2 ms and 0.4 ms (the rod's
    // pair at 1e-2) replayed on 20 and 30 intervals: the difference at the
    // small steps measured 3.4–3.5× that at the large ones (from the pair's
    // partner the estimate was 0.21–0.33 of the output's true grid error)
    let m = load_shipped("steel_rod.mech", 0.2);
    let set = AdaptiveSettings::new(&m, 1e-2);
    let grid_diff = |dt: f64| {
        let n = (0.2 / dt).round() as usize;
        let times: Vec<f64> = (0..=n).map(|k| 0.2 * k as f64 / n as f64).collect();
        let at = |k: u32| {
            let mk = with_nodes(&m, |_| k);
            let (r, _) =
                accuracy_grid::replay(&mk, &set, &times, &RunOptions::default(), &mut ()).unwrap();
            assert!(
                r.failure.is_none(),
                "{k} intervals at {dt} s: {:?}",
                r.failure
            );
            r
        };
        diffs(&at(20), &at(30))
    };
    for ((c, large), (_, small)) in grid_diff(1.2e-3).into_iter().zip(grid_diff(0.4e-3)) {
        assert!(
            small > 2.0 * large,
            "{c}: {small:.3e} at 0.4 ms against {large:.3e} at 1.2 ms"
        );
    }
}

/// The output's largest peak-relative error over the probe columns against
/// a fixed-step run of `m` at `dt` on the grid `cmech run --dt` gives.
fn against_fixed(m: &Mechanism, dt: f64, out: &SimResult) -> f64 {
    let mut mr = m.clone();
    mr.sim.step = dt;
    let r = cmech::analysis::transient::run(&mr, &RunOptions::default(), &mut ()).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    diffs(out, &r).into_iter().map(|c| c.1).fold(0.0, f64::max)
}

/// The true error of the accuracy run `run` (against a fixed `dt` \[s\]
/// run of `m` on its floored grid) within twice `rel`, and its stated
/// error at least half the true one.
fn assert_true_error_within_2x(
    m: &Mechanism,
    dt: f64,
    run: &cmech::analysis::accuracy::AccuracyRun,
    rel: f64,
) {
    let tru = against_fixed(m, dt, &run.result);
    assert!(tru <= 2.0 * rel, "true error {tru:.3e}");
    assert!(
        run.report.achieved >= 0.5 * tru,
        "stated {:.3e} against true {tru:.3e}",
        run.report.achieved
    );
}

/// Intervals of `link` in `grid`.
fn intervals(grid: &[cmech::analysis::transient::LinkGrid], link: &str) -> usize {
    grid.iter().find(|g| g.link == link).unwrap().intervals
}

#[test]
fn the_four_bars_accuracy_run_keeps_its_requested_grid_and_meets_the_request() {
    // the accuracy run's temporal runs on the coupler's requested 20
    // intervals (the λ-floor of the 5 ms step is 16), not the 44 of the
    // floor sized for a quarter of that step and rounded to the segments;
    // the check on 30 (20 is below that floor) finds 9e-5, under the
    // tenth of 3e-3, so the output stays on 20. Against a fixed 0.2 ms run
    // on its own floored grid (138 intervals; its error about 2e-4 over
    // 1.5 s): measured stated 1.21e-3, true 7.46e-4
    let rel = 3e-3;
    let m = load_shipped("four_bar.mech", 1.1);
    let run = cmech::analysis::accuracy::run(&m, rel, &RunOptions::default(), &mut ()).unwrap();
    assert!(run.result.failure.is_none(), "{:?}", run.result.failure);
    let sp = run.report.spatial.clone().unwrap();
    assert_eq!(sp.links[0].before, 20, "{sp:?}");
    assert!(sp.method.contains("finer"), "{}", sp.method);
    let set = AdaptiveSettings::new(&m, 1.0);
    let floored = cmech::analysis::transient::grid_sized(&m, set.size_nodes, set.size_segments);
    let used = intervals(&run.grid, "coupler");
    assert_eq!(used, sp.links[0].after);
    assert!(
        used < intervals(&floored, "coupler"),
        "{used} against the floor's {}",
        intervals(&floored, "coupler")
    );
    assert_true_error_within_2x(&m, 2e-4, &run, rel);
}

#[test]
fn where_the_floor_was_needed_the_spatial_stage_raises_the_grid() {
    // the rod over 0.2 s at 1e-3: the output's steps fall to ~0.17 ms,
    // where a fixed step's λ-floor would give the rod 57 intervals; the
    // accuracy run keeps the requested 20, whose error the check on 30
    // measures at 2.1e-4, over the tenth of the request: raised to 30 (the
    // check's grid reused). Against a fixed 40 µs run on its floored grid:
    // measured stated 3.65e-4, true 4.15e-4
    let rel = 1e-3;
    let m = load_shipped("steel_rod.mech", 0.2);
    let run = cmech::analysis::accuracy::run(&m, rel, &RunOptions::default(), &mut ()).unwrap();
    assert!(run.result.failure.is_none(), "{:?}", run.result.failure);
    let sp = run.report.spatial.clone().unwrap();
    let l = &sp.links[0];
    let smallest = run.report.steps.smallest;
    let floor = intervals(
        &cmech::analysis::transient::grid_sized(&m, smallest, smallest),
        "rod",
    );
    assert!(l.before == 20 && floor > l.before, "{sp:?}, floor {floor}");
    assert!(sp.raised && l.after > l.before, "{sp:?}");
    assert!(sp.file_grid > sp.bound && sp.achieved <= sp.bound, "{sp:?}");
    assert_eq!(intervals(&run.grid, "rod"), l.after);
    assert_true_error_within_2x(&m, 4e-5, &run, rel);
}

#[test]
fn an_undamped_scheme_keeps_the_floored_grid_and_meets_the_request() {
    // the shipped slider-crank is trapezoidal (no numerical dissipation):
    // on its 20 requested intervals a 3e-3 request over the 2 s failed at
    // 1.81 s (the steps shrank to the minimum, the energy balance grew
    // ×1.4 every two steps), on a fixed step's floored grid it is met.
    // Measured: conrod 34 intervals, 3 runs, stated 9.5e-4, true 1.1e-3
    // against a fixed 0.1 ms run (conrod 104 intervals)
    let rel = 3e-3;
    let m = load_shipped("slider_crank.mech", 2.0);
    assert!(!cmech::analysis::accuracy::damps_or_conserves(
        &m.sim.scheme
    ));
    let run = cmech::analysis::accuracy::run(&m, rel, &RunOptions::default(), &mut ()).unwrap();
    assert!(run.result.failure.is_none(), "{:?}", run.result.failure);
    assert!(run.report.met, "{:?}", run.report.note);
    let set = AdaptiveSettings::new(&m, 1.0);
    let floored = cmech::analysis::transient::grid_sized(&m, set.size_nodes, set.size_segments);
    let sp = run.report.spatial.clone().unwrap();
    let conrod = sp.links.iter().find(|l| l.link == "conrod").unwrap();
    assert_eq!(conrod.before, intervals(&floored, "conrod"), "{sp:?}");
    assert!(conrod.before > 20, "{sp:?}");
    assert_true_error_within_2x(&m, 1e-4, &run, rel);
    // the same file under a damped scheme takes the requested grid
    let mut ga = load_shipped("slider_crank.mech", 0.2);
    ga.sim.scheme = cmech::model::Scheme::GeneralizedAlpha { rho_inf: 0.8 };
    assert!(cmech::analysis::accuracy::damps_or_conserves(
        &ga.sim.scheme
    ));
    let run = cmech::analysis::accuracy::run(&ga, rel, &RunOptions::default(), &mut ()).unwrap();
    let sp = run.report.spatial.clone().unwrap();
    let conrod = sp.links.iter().find(|l| l.link == "conrod").unwrap();
    assert_eq!(conrod.before, 20, "{sp:?}");
}
