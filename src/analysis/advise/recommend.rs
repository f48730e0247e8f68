//! The recommended model: the cheaper choice of every negligible item and
//! the richer of every needed one, run and compared with the richest model
//! (every judged item at its richer choice); while it is not within `REL`,
//! the negligible item with the largest single change is switched back and
//! the combination run again. The first combination run is the first of
//! that sequence whose single changes, summed per column over the items at
//! their cheaper choice, stay within `REL` ([`within_sum`]): the ones
//! before it are likely out (on every shipped file they were) and are not
//! run. A combination's run stops once its change
//! exceeds [`STOP_MARGIN`] · `REL` (it is rejected then: its change is a
//! lower bound); the one accepted ran to the end.

use super::runner::{run_jobs, Above, Against, Job, Outcome, Stop};
use super::{
    change, choices, failure_words, items, ratio, to_map, Attempt, Change, Edit, Effect, Item,
    Options, Recommended, Toggle, Verdict, STOP_MARGIN,
};
use crate::model::{Mechanism, Theory};
use std::collections::BTreeMap;

/// The richest model: every judged item at its richer choice (a skipped or
/// failed item keeps the file's choice).
pub(super) fn richest(m: &Mechanism, items: &[Item]) -> Mechanism {
    let mut r = m.clone();
    for it in items {
        if matches!(it.verdict, Verdict::Needed | Verdict::Negligible) {
            it.toggle.set(&mut r, true);
        }
    }
    r
}

/// The first guess: the cheaper choice of every negligible item, the richer
/// of every needed one.
pub(super) fn first_guess(m: &Mechanism, items: &[Item]) -> Mechanism {
    let mut r = m.clone();
    for it in items {
        match it.verdict {
            Verdict::Needed => it.toggle.set(&mut r, true),
            Verdict::Negligible => it.toggle.set(&mut r, false),
            Verdict::Skipped | Verdict::Failed => {}
        }
    }
    r
}

/// The first combination's budget: starting from `rec` (every item of
/// `cands` — negligible items, each `(toggle, per-column change)` — at its
/// cheaper choice), switch back to the richer choice the item with the
/// largest single change, while some column's changes summed over the
/// items left at their cheaper choice exceed `rel`. A sum within `rel` is
/// what the single changes allow if the effects added up (the triangle
/// inequality, each step taken as the single toggle's change); a sum above
/// it makes that combination's rejection likely, so it is not run.
/// Returns the switched items (indices into `cands`), in order.
pub(super) fn within_sum(
    rec: &mut Mechanism,
    cands: &[(Toggle, &[(String, f64)])],
    rel: f64,
) -> Vec<usize> {
    let mut promoted = Vec::new();
    loop {
        let left: Vec<usize> = (0..cands.len())
            .filter(|k| !promoted.contains(k) && cheaper_in(&cands[*k].0, rec))
            .collect();
        let mut sums: BTreeMap<&str, f64> = BTreeMap::new();
        for &k in &left {
            for (c, v) in cands[k].1 {
                *sums.entry(c.as_str()).or_insert(0.0) += v;
            }
        }
        if sums.values().all(|&s| s <= rel) {
            return promoted;
        }
        let largest = |k: &usize| cands[*k].1.iter().map(|c| c.1).fold(0.0f64, f64::max);
        let Some(k) = left
            .iter()
            .copied()
            .max_by(|a, b| largest(a).total_cmp(&largest(b)))
        else {
            return promoted;
        };
        cands[k].0.set(rec, true);
        promoted.push(k);
    }
}

/// Whether `rec` takes the cheaper choice of `t` where it matters (an
/// effect of a link `rec` makes rigid does not).
pub(super) fn cheaper_in(t: &Toggle, rec: &Mechanism) -> bool {
    !t.is_rich(rec)
        && (t.effect == Effect::Flexible || rec.links[t.link].fidelity.theory != Theory::Rigid)
}

/// The settings `to` changes against `from`; a link rigid in `to` lists
/// only its `model`.
pub fn edits(from: &Mechanism, to: &Mechanism) -> Vec<Edit> {
    let word = |b: bool| if b { "on" } else { "off" };
    let mut out = Vec::new();
    for (a, b) in from.links.iter().zip(&to.links) {
        let (fa, fb) = (a.fidelity, b.fidelity);
        if fa.theory != fb.theory {
            out.push(Edit {
                link: a.name.clone(),
                key: "model",
                from: items::theory_word(fa.theory),
                to: items::theory_word(fb.theory),
            });
        }
        if fb.theory == Theory::Rigid {
            continue;
        }
        if fa.extensible != fb.extensible {
            out.push(Edit {
                link: a.name.clone(),
                key: "extensible",
                from: word(fa.extensible),
                to: word(fb.extensible),
            });
        }
        if fa.rotary_inertia != fb.rotary_inertia {
            out.push(Edit {
                link: a.name.clone(),
                key: "rotary_inertia",
                from: word(fa.rotary_inertia),
                to: word(fb.rotary_inertia),
            });
        }
    }
    out
}

/// An earlier complete run of `m` in `mechs`.
fn reuse(m: &Mechanism, mechs: &[Mechanism], out: &[Outcome]) -> Option<Outcome> {
    mechs
        .iter()
        .position(|x| x == m)
        .filter(|&i| out[i].stopped_at.is_none())
        .map(|i| out[i].clone())
}

/// The outcome of `m`: an earlier complete run of the same model in
/// `mechs`, or a new run with `stop`.
fn run_or_reuse(
    m: &Mechanism,
    mechs: &[Mechanism],
    out: &[Outcome],
    stop: Option<Stop<'_>>,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Outcome {
    reuse(m, mechs, out).unwrap_or_else(|| run_jobs(&[Job::new(m, stop)], &[0], 1, clock).remove(0))
}

/// The recommendation (module doc) and its model. `early` are runs of
/// combinations made in the pool (the early guess beside the verdicts'
/// runs; the first combination once every verdict is in, if the guess was
/// another), stopped like any combination against the run of `mechs[1]`
/// (the richest model as guessed before the verdicts): each used as the
/// run of whichever combination it turns out to be, if the guess is the
/// richest model; otherwise left unused.
pub(super) fn recommend(
    m: &Mechanism,
    items: &[Item],
    (mechs, out): (&[Mechanism], &[Outcome]),
    early: Vec<(&Mechanism, Outcome)>,
    opts: &Options,
    clock: &(dyn Fn() -> f64 + Sync),
) -> (Recommended, Mechanism) {
    let base_wall = out[0].wall;
    let rich = richest(m, items);
    let mut rec = first_guess(m, items);
    // the first combination within the budget of the summed single changes
    let negligible: Vec<usize> = (0..items.len())
        .filter(|&k| items[k].verdict == Verdict::Negligible)
        .collect();
    let columns: Vec<Vec<(String, f64)>> = negligible
        .iter()
        .map(|&k| items[k].change.clone().into_iter().collect())
        .collect();
    let cands: Vec<(Toggle, &[(String, f64)])> = negligible
        .iter()
        .zip(&columns)
        .map(|(&k, c)| (items[k].toggle, c.as_slice()))
        .collect();
    let mut promoted: Vec<usize> = within_sum(&mut rec, &cands, opts.accuracy)
        .into_iter()
        .map(|j| negligible[j])
        .collect();
    // with `full`, a bound no change reaches: no run stops
    let above = if opts.full {
        f64::INFINITY
    } else {
        STOP_MARGIN * opts.accuracy
    };
    let done = |r: &Outcome| {
        r.result
            .as_ref()
            .ok()
            .filter(|r| r.failure.is_none())
            .cloned()
    };
    let rich_out = reuse(&rich, mechs, out)
        .unwrap_or_else(|| run_jobs(&[Job::new(&rich, None)], &[0], 1, clock).remove(0));
    let early: &[(&Mechanism, Outcome)] = if mechs.get(1) == Some(&rich) {
        &early
    } else {
        &[]
    };
    let early_for = |rec: &Mechanism| {
        early
            .iter()
            .find(|(e, _)| *e == rec)
            .map(|(_, o)| o.clone())
    };
    let first = early_for(&rec);
    let reference = done(&rich_out);
    let stop = reference.as_ref().map(|r| Stop {
        against: Against::Run(r),
        above: Above::Value(above),
    });
    let mut rec_out = match first {
        Some(f) => f,
        None if rec == rich => rich_out.clone(),
        None => run_or_reuse(&rec, mechs, out, stop, clock),
    };
    let mut rounds = 1;
    let mut tried = Vec::new();
    let rich_failed = failure_words(&rich_out.result);
    loop {
        let rec_failed = failure_words(&rec_out.result);
        let ch = match (&rich_out.result, &rec_out.result) {
            (Ok(a), Ok(b)) if rich_failed.is_none() && rec_failed.is_none() => change(b, a),
            _ => None,
        };
        let within = ch.as_ref().is_some_and(|c| c.max() <= opts.accuracy);
        tried.push(Attempt {
            edits: edits(m, &rec),
            max_change: ch.as_ref().map(Change::max),
            largest: ch
                .as_ref()
                .and_then(|c| c.largest().map(|l| l.0.to_string())),
            stopped_at: rec_out.stopped_at,
        });
        // the next negligible item to switch back: the largest single change
        let next = items
            .iter()
            .enumerate()
            .filter(|(k, it)| {
                it.verdict == Verdict::Negligible
                    && !promoted.contains(k)
                    && cheaper_in(&it.toggle, &rec)
            })
            .max_by(|a, b| {
                let (x, y) = (a.1.max_change.unwrap_or(0.0), b.1.max_change.unwrap_or(0.0));
                x.total_cmp(&y)
            })
            .map(|(k, _)| k);
        if within || rich_failed.is_some() || next.is_none() {
            let note = if let Some(f) = &rich_failed {
                Some(format!("the richest model {f}: nothing to verify against"))
            } else if let Some(f) = rec_failed {
                Some(format!("the recommended model {f}"))
            } else if !within {
                Some(format!(
                    "no combination stays within {:.1e} of the richest model",
                    opts.accuracy
                ))
            } else {
                None
            };
            let rec_rec = Recommended {
                links: choices(&rec),
                edits: edits(m, &rec),
                change: ch.as_ref().map(to_map).unwrap_or_default(),
                largest: ch
                    .as_ref()
                    .and_then(|c| c.largest().map(|l| l.0.to_string())),
                max_change: ch.as_ref().map(Change::max),
                verified: within && note.is_none(),
                cost_ratio: ratio(rec_out.wall, base_wall),
                richest: choices(&rich),
                richest_cost_ratio: ratio(rich_out.wall, base_wall),
                rounds,
                tried,
                note,
            };
            return (rec_rec, rec);
        }
        if let Some(k) = next {
            promoted.push(k);
            items[k].toggle.set(&mut rec, true);
            rec_out = if rec == rich {
                rich_out.clone()
            } else {
                early_for(&rec).unwrap_or_else(|| run_or_reuse(&rec, mechs, out, stop, clock))
            };
            rounds += 1;
        }
    }
}
