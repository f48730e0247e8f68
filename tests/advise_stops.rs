//! The advisor's early stops and its early combination: a stopped run is
//! stopped at its first row out, whenever its reference or bound came, and
//! the advice does not depend on how the runs were timed.

use crate::common::{go, load_shipped, rich_of, with_edits};
use cmech::analysis::advise::{self, run_jobs, Above, Advice, Against, Job, Options, Slots, Stop};
use cmech::analysis::transient::SimResult;
use cmech::model::Mechanism;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The shipped four-bar up to 0.5 s (through the snap-through).
fn four_bar() -> Mechanism {
    load_shipped("four_bar.mech", 0.5)
}

/// `r` up to time `t` (the rows of a run stopped there).
fn up_to(r: &SimResult, t: f64) -> SimResult {
    let n = r.times.iter().filter(|&&s| s <= t).count();
    let mut x = r.clone();
    x.times.truncate(n);
    x.rows.truncate(n);
    x
}

/// A clock that only counts readings.
fn ticks() -> impl Fn() -> f64 + Sync {
    let n = AtomicUsize::new(0);
    move || n.fetch_add(1, Ordering::Relaxed) as f64
}

#[test]
fn a_stop_is_the_first_row_out_even_when_the_bound_comes_late_or_after_the_run() {
    let m = four_bar();
    let base = go(&m);
    let mut v = m.clone();
    v.links[1].fidelity.extensible = true;
    let above = 1e-2;
    // the bound known from the start, and known only after 90 rows (0.45 s,
    // past the stop): the rows made meanwhile are compared row by row and
    // the run cut back to the first one out
    let calls = AtomicUsize::new(0);
    let late = |_: &Slots| (calls.fetch_add(1, Ordering::Relaxed) >= 90).then_some(above);
    let now = run_jobs(
        &[Job::new(&v, stop(&base, Above::Value(above)))],
        &[0],
        1,
        &ticks(),
    );
    let later = run_jobs(
        &[Job::new(&v, stop(&base, Above::Later(&late)))],
        &[0],
        1,
        &ticks(),
    );
    // and known only once another job (after it, on one thread) is done:
    // the run goes to its end, then is cut back
    let base_job = Job::new(&m, None);
    let after = |slots: &Slots| slots[1].get().map(|_| above);
    let ended = run_jobs(
        &[Job::new(&v, stop(&base, Above::Later(&after))), base_job],
        &[0, 1],
        1,
        &ticks(),
    );
    let c = &ended[0];
    let (a, b) = (&now[0], &later[0]);
    assert_eq!(c.stopped_at, a.stopped_at);
    let rc = c.result.as_ref().unwrap();
    assert!(rc.stats.steps > a.result.as_ref().unwrap().stats.steps + 10);
    assert_eq!(rc.rows, a.result.as_ref().unwrap().rows);
    let t = a.stopped_at.unwrap();
    assert!(t > 0.2 && t < 0.45, "stopped at {t}");
    assert_eq!(b.stopped_at, Some(t));
    let (ra, rb) = (a.result.as_ref().unwrap(), b.result.as_ref().unwrap());
    // the late run went on past the stop (its steps), its rows are cut back
    assert!(rb.stats.steps > ra.stats.steps + 10);
    assert_eq!(ra.times, rb.times);
    assert_eq!(ra.rows, rb.rows);
    // the rows of a direct run up to the stop: out there, within a row before
    let direct = go(&v);
    assert_eq!(up_to(&direct, t).rows, ra.rows);
    let at = advise::change(&up_to(&direct, t), &base).unwrap().max();
    let before = advise::change(&up_to(&direct, t - 0.5 * m.sim.step), &base)
        .unwrap()
        .max();
    assert!(at > above && before <= above, "{before} then {at}");
}

/// Stop against `base` above `a`.
fn stop<'a>(base: &'a SimResult, a: Above<'a>) -> Option<Stop<'a>> {
    Some(Stop {
        against: Against::Run(base),
        above: a,
    })
}

fn advice(jobs: usize, rel: f64) -> Advice {
    let opts = Options {
        accuracy: rel,
        jobs,
        full: false,
    };
    advise::advise(&four_bar(), &opts, &ticks()).unwrap()
}

#[test]
fn a_rejected_combination_is_rejected_at_its_first_row_out_whatever_the_timing() {
    // at 4e-3 to 0.5 s the flexible crank (3.6e-4) and the coupler's rotary
    // inertia (3.2e-3) are negligible, but not both at once: the first
    // combination leaves 4e-3 of the richest model at 0.465 s
    let rel = 4e-3;
    let a = advice(2, rel);
    let r = &a.recommended;
    assert!(r.verified && r.tried.len() == 2, "{r:?}");
    let m = four_bar();
    let rich_run = go(&rich_of(&m, r));
    let first = &r.tried[0];
    let t = first.stopped_at.unwrap();
    assert!(t > 0.3 && t < 0.5, "rejected at {t}");
    let direct = go(&with_edits(&m, &first.edits));
    let at = advise::change(&up_to(&direct, t), &rich_run).unwrap().max();
    let before = advise::change(&up_to(&direct, t - 0.5 * m.sim.step), &rich_run)
        .unwrap()
        .max();
    assert!((at - first.max_change.unwrap()).abs() <= 1e-12, "{at}");
    assert!(at > rel && before <= rel, "{before} then {at}");
    // the verified one, by a direct run
    let last = go(&with_edits(&m, &r.edits));
    let c = advise::change(&last, &rich_run).unwrap().max();
    assert!(
        (c - r.max_change.unwrap()).abs() <= 1e-12 && c <= rel,
        "{c}"
    );
    // one thread: the early combination starts at other times (or guesses
    // otherwise), the advice is the same
    let b = advice(1, rel);
    let items = |a: &Advice| -> Vec<_> {
        a.items
            .iter()
            .map(|i| (i.change.clone(), i.stopped_at, i.verdict))
            .collect()
    };
    let numerical = |a: &Advice| -> Vec<_> {
        a.numerical
            .iter()
            .map(|n| (n.change.clone(), n.stopped_at))
            .collect()
    };
    assert_eq!(items(&a), items(&b));
    assert_eq!(numerical(&a), numerical(&b));
    let strip = |r: &advise::Recommended| (r.edits.clone(), r.tried.clone(), r.max_change);
    assert_eq!(strip(&a.recommended), strip(&b.recommended));
}

#[test]
fn the_advisors_runs_are_the_direct_runs_without_the_stress_peaks() {
    // `run_rows` skips only the peak search: every recorded value is the
    // very number `run` gives (compared exactly), the peaks are not there
    use cmech::analysis::transient::{self, RunOptions};
    let m = four_bar();
    let full = transient::run(&m, &RunOptions::default(), &mut ()).unwrap();
    let rows = transient::run_rows(&m, &RunOptions::default(), &mut ()).unwrap();
    assert!(full.failure.is_none() && !full.peak_stress.is_empty());
    assert!(rows.peak_stress.is_empty());
    assert_eq!(rows.times, full.times);
    assert_eq!(rows.rows, full.rows);
    assert_eq!(rows.stats.steps, full.stats.steps);
    assert_eq!(rows.stats.newton_iterations, full.stats.newton_iterations);
}
