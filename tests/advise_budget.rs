//! The recommendation's first combination is the first of the switch-back
//! sequence (the negligible item with the largest single change first)
//! whose single changes, summed per column over the items left at their
//! cheaper choice, stay within `REL`; the ones before it are not run. On
//! the shipped bistable beam they are out, by direct runs.

use crate::common::{go, load_shipped, rich_of, with_edits};
use cmech::analysis::advise::{self, Advice, Effect, Item, Options, Verdict};
use cmech::model::{Mechanism, Theory};
use std::collections::BTreeMap;

const REL: f64 = 1e-2;

/// A clock that only counts readings.
fn ticks() -> impl Fn() -> f64 + Sync {
    let n = std::sync::atomic::AtomicUsize::new(0);
    move || n.fetch_add(1, std::sync::atomic::Ordering::Relaxed) as f64
}

fn advice(m: &Mechanism, jobs: usize) -> Advice {
    let opts = Options {
        accuracy: REL,
        jobs,
        full: false,
    };
    advise::advise(m, &opts, &ticks()).unwrap()
}

/// Whether `x` takes the cheaper choice of item `it` where it matters.
fn cheaper(it: &Item, x: &Mechanism) -> bool {
    let l = x.links.iter().find(|l| l.name == it.link).unwrap();
    let f = l.fidelity;
    match it.effect {
        Effect::Flexible => f.theory == Theory::Rigid,
        _ if f.theory == Theory::Rigid => false,
        Effect::Shear => f.theory == Theory::EulerBernoulli,
        Effect::Extensible => !f.extensible,
        Effect::RotaryInertia => !f.rotary_inertia,
    }
}

/// The largest per-column sum of the negligible items' changes that `x`
/// takes the cheaper choice of.
fn summed(a: &Advice, x: &Mechanism) -> f64 {
    let mut sums: BTreeMap<&str, f64> = BTreeMap::new();
    for it in a.items.iter().filter(|i| i.verdict == Verdict::Negligible) {
        if cheaper(it, x) {
            for (c, v) in &it.change {
                *sums.entry(c).or_insert(0.0) += v;
            }
        }
    }
    sums.values().fold(0.0f64, |a, &b| a.max(b))
}

#[test]
fn the_first_combination_run_is_the_first_within_the_summed_changes() {
    // the bistable beam (5 ms): five items are negligible (the shears 8.5e-3
    // and 8.4e-3, the right extensibility 5.2e-3, the rotary inertias
    // 1.6e-3), 2.5e-2 summed: the sequence's first two combinations sum to
    // more than 1e-2 and are not run
    let m = load_shipped("bistable_beam.mech", 5e-3);
    let a = advice(&m, 2);
    let r = &a.recommended;
    assert!(r.verified && r.rounds == 1 && r.tried.len() == 1, "{r:?}");
    let first = with_edits(&m, &r.tried[0].edits);
    let s = summed(&a, &first);
    assert!(s <= REL, "first combination sums to {s}");
    // the switch-back sequence from every negligible item at its cheaper
    // choice, the largest single change first: the combinations before the
    // one run
    let mut x = with_edits(&m, &[]);
    for it in &a.items {
        let rich = it.verdict != Verdict::Negligible;
        if matches!(it.verdict, Verdict::Needed | Verdict::Negligible) {
            it.toggle.set(&mut x, rich);
        }
    }
    let rich_run = go(&rich_of(&m, r));
    let mut skipped = 0;
    while summed(&a, &x) > REL {
        // a skipped combination: out of 1e-2 of the richest by a direct run
        let c = advise::change(&go(&x), &rich_run).unwrap().max();
        assert!(c > REL, "a skipped combination is within: {c}");
        skipped += 1;
        let next = a
            .items
            .iter()
            .filter(|i| i.verdict == Verdict::Negligible && cheaper(i, &x))
            .max_by(|p, q| p.max_change.unwrap().total_cmp(&q.max_change.unwrap()))
            .unwrap();
        next.toggle.set(&mut x, true);
    }
    assert_eq!(skipped, 2);
    assert_eq!(x, first);
    // the one run is verified by a direct run
    let c = advise::change(&go(&first), &rich_run).unwrap().max();
    assert!(
        (c - r.max_change.unwrap()).abs() <= 1e-12 && c <= REL,
        "{c}"
    );
    // the same advice on one thread
    let b = advice(&m, 1);
    assert_eq!(b.recommended.tried, r.tried);
    assert_eq!(b.recommended.edits, r.edits);
}
