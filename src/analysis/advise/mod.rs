//! The model advisor: which effects does this scene need?
//!
//! For every link and effect ([`Effect`]: rigid ↔ flexible, Euler–Bernoulli
//! ↔ Timoshenko, inextensible ↔ extensible, rotary inertia off ↔ on) the
//! file's model is run with that one effect toggled, and every probe
//! component and energy is compared with the file's run ([`change`]: the
//! max-over-time difference relative to the column's peak). The same is
//! done for the numerics — the step halved and every link's grid doubled —
//! so that a model change can be weighed against the numerical error.
//!
//! An item is `needed` when toggling it changes some column by more than
//! the accuracy `REL`, `negligible` otherwise (the cheaper choice is safe),
//! `skipped` when the alternative is not a model the mechanism can move
//! with ([`items::rigid_blocked`]), `failed` when the variant's run fails.
//!
//! The recommended model takes the cheaper choice of every negligible item
//! and the richer one of every needed item, and is *run*: its change
//! against the richest model (every item at its richer choice) must stay
//! within `REL` (effects interact, near a snap-through most of all). If it
//! does not, the negligible item with the largest single change is switched
//! back to its richer choice and the combination is run again, until it
//! does.
//!
//! Variants are independent runs of clones of the one checked model, run
//! `jobs` at a time ([`runner`]). No I/O: the caller passes the clock.

use crate::analysis::failure::{SetupError, SimFailure};
use crate::analysis::transient::{self, SimResult};
use crate::model::{Mechanism, Theory};
use serde::Serialize;
use std::collections::BTreeMap;

mod compare;
pub mod items;
mod report;
pub mod runner;

pub use compare::{change, Change};
pub use items::{rigid_blocked, toggles, Effect, Toggle};
pub use report::to_table;
pub use runner::{run_all, Outcome};

/// What the advisor is asked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative change `REL` below which an effect is negligible.
    pub accuracy: f64,
    /// Runs at a time (at least 1).
    pub jobs: usize,
}

/// An item's judgement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Toggling changes some column by more than `REL`: keep the richer
    /// choice (or switch it on).
    Needed,
    /// Within `REL`: the cheaper choice is safe.
    Negligible,
    /// The alternative was not run (see the item's `reason`).
    Skipped,
    /// The alternative's run failed (see the item's `reason`).
    Failed,
}

/// The settings of one link.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LinkChoice {
    /// Link name.
    pub link: String,
    /// `rigid`, `euler_bernoulli` or `timoshenko`.
    pub model: &'static str,
    /// Axial strain modelled.
    pub extensible: bool,
    /// Rotary inertia modelled.
    pub rotary_inertia: bool,
}

/// The links' settings of `m`.
pub fn choices(m: &Mechanism) -> Vec<LinkChoice> {
    m.links
        .iter()
        .map(|l| LinkChoice {
            link: l.name.clone(),
            model: items::theory_word(l.fidelity.theory),
            extensible: l.fidelity.extensible,
            rotary_inertia: l.fidelity.rotary_inertia,
        })
        .collect()
}

/// The file's model and its run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reference {
    /// Per link, as written.
    pub links: Vec<LinkChoice>,
    /// Time step \[s\].
    pub step: f64,
    /// Spatial intervals per link as solved.
    pub intervals: Vec<(String, usize)>,
    /// Wall time of the run \[s\].
    pub wall: f64,
    /// Time steps.
    pub steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
}

/// One link's effect toggled.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Item {
    /// Link name.
    pub link: String,
    /// The effect.
    pub effect: Effect,
    /// The file's choice.
    pub current: &'static str,
    /// The toggled choice.
    pub alternative: &'static str,
    /// Per column, the relative change of the toggled run (empty when not
    /// run).
    pub change: BTreeMap<String, f64>,
    /// The column that changes most.
    pub largest: Option<String>,
    /// Its change.
    pub max_change: Option<f64>,
    /// Wall time of the toggled run over the file's run.
    pub cost_ratio: Option<f64>,
    /// The judgement.
    pub verdict: Verdict,
    /// Whether the change exceeds the measured numerical error (a change
    /// below it is not resolved by these numerics).
    pub above_numerical_error: Option<bool>,
    /// Why skipped or failed.
    pub reason: Option<String>,
    /// The toggle (not serialised).
    #[serde(skip)]
    pub toggle: Toggle,
}

/// A numerical refinement (step halved, grid doubled).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Numerical {
    /// `step` or `nodes`.
    pub setting: &'static str,
    /// The file's value (`5 ms`, `coupler 24`).
    pub current: String,
    /// The refined value.
    pub alternative: String,
    /// Per column, the relative change of the refined run.
    pub change: BTreeMap<String, f64>,
    /// The column that changes most.
    pub largest: Option<String>,
    /// Its change.
    pub max_change: Option<f64>,
    /// Wall time of the refined run over the file's run.
    pub cost_ratio: Option<f64>,
    /// Why the refined run failed, if it did.
    pub failure: Option<String>,
}

/// A model setting the recommendation changes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Edit {
    /// Link name.
    pub link: String,
    /// The `.mech` property (`model`, `extensible`, `rotary_inertia`).
    pub key: &'static str,
    /// The file's value.
    pub from: &'static str,
    /// The recommended value.
    pub to: &'static str,
}

/// One combination the recommendation tried.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attempt {
    /// What it changes against the file.
    pub edits: Vec<Edit>,
    /// Its largest change against the richest model (`None`: its run or
    /// the richest one failed).
    pub max_change: Option<f64>,
    /// The column of that change.
    pub largest: Option<String>,
}

/// The recommended model and its verification run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recommended {
    /// Per link, the recommended settings.
    pub links: Vec<LinkChoice>,
    /// What changes against the file.
    pub edits: Vec<Edit>,
    /// Per column, the measured relative change against the richest model.
    pub change: BTreeMap<String, f64>,
    /// The column that changes most.
    pub largest: Option<String>,
    /// Its change.
    pub max_change: Option<f64>,
    /// True when the run stays within `REL` of the richest model.
    pub verified: bool,
    /// Wall time over the file's run.
    pub cost_ratio: Option<f64>,
    /// The richest model it was verified against.
    pub richest: Vec<LinkChoice>,
    /// The richest model's wall time over the file's run.
    pub richest_cost_ratio: Option<f64>,
    /// Combinations run until one was within `REL` (1: the first).
    pub rounds: usize,
    /// Every combination tried, in order, with its measured change against
    /// the richest model.
    pub tried: Vec<Attempt>,
    /// Why it is not verified, if it is not.
    pub note: Option<String>,
}

/// Everything the advisor found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Advice {
    /// `REL`.
    pub accuracy: f64,
    /// The file's model.
    pub reference: Reference,
    /// Every link's effects.
    pub items: Vec<Item>,
    /// The step and grid refinements.
    pub numerical: Vec<Numerical>,
    /// The largest change of a numerical refinement (the numerical error
    /// the model changes are weighed against).
    pub numerical_error: f64,
    /// The recommendation.
    pub recommended: Recommended,
    /// Total wall time of the advice \[s\].
    pub wall: f64,
    /// The recommended model (not serialised).
    #[serde(skip)]
    pub model: Mechanism,
}

/// Why there is no advice.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AdviseError {
    /// The file's model cannot be set up.
    #[error("{0}")]
    Setup(SetupError),
    /// The file's own run fails: there is nothing to compare against.
    #[error("the file's own run fails at t = {:.4} s: {}", .0.t, .0.reason)]
    Failed(Box<SimFailure>),
}

fn to_map(c: &Change) -> BTreeMap<String, f64> {
    c.columns.iter().cloned().collect()
}

fn failure_words(r: &Result<SimResult, SetupError>) -> Option<String> {
    match r {
        Err(e) => Some(format!("cannot be set up: {e}")),
        Ok(r) => r
            .failure
            .as_ref()
            .map(|f| format!("fails at t = {:.4} s: {}", f.t, f.reason)),
    }
}

fn ratio(wall: f64, base: f64) -> Option<f64> {
    (base > 0.0).then(|| wall / base)
}

/// The numerical refinements of `m`: the step halved, and every link's
/// grid as solved doubled.
fn refinements(m: &Mechanism) -> Vec<(&'static str, String, String, Mechanism)> {
    let mut fine_t = m.clone();
    fine_t.sim.step = m.sim.step / 2.0;
    let mut fine_x = m.clone();
    let grid = transient::grid(m);
    let mut now = Vec::new();
    let mut then = Vec::new();
    for (l, g) in fine_x.links.iter_mut().zip(&grid) {
        if l.fidelity.theory != Theory::Rigid {
            l.nodes = Some(2 * g.intervals as u32);
            now.push(format!("{} {}", g.link, g.intervals));
            then.push(format!("{} {}", g.link, 2 * g.intervals));
        }
    }
    vec![
        (
            "step",
            format!("{} ms", m.sim.step * 1e3),
            format!("{} ms", fine_t.sim.step * 1e3),
            fine_t,
        ),
        ("nodes", now.join(", "), then.join(", "), fine_x),
    ]
}

/// Advise on `m` (see the module doc). `clock` returns seconds.
pub fn advise(
    m: &Mechanism,
    opts: &Options,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Result<Advice, AdviseError> {
    let start = clock();
    let rel = opts.accuracy;
    let ts = toggles(m);
    let refine = refinements(m);
    let mut mechs = vec![m.clone()];
    mechs.extend(refine.iter().map(|r| r.3.clone()));
    // per toggle: why it is not run, if it is not
    let blocked: Vec<Option<String>> = ts
        .iter()
        .map(|t| {
            (t.effect == Effect::Flexible && t.is_rich(m))
                .then(|| rigid_blocked(m, t.link))
                .flatten()
        })
        .collect();
    // the richest model as it will be unless a variant fails: run with the
    // others (the recommendation reuses it), among the first as it is the
    // most expensive
    let mut rich_guess = m.clone();
    for (t, b) in ts.iter().zip(&blocked) {
        if b.is_none() {
            t.set(&mut rich_guess, true);
        }
    }
    if !mechs.contains(&rich_guess) {
        mechs.push(rich_guess);
    }
    // per toggle: the index of its run, or why it was not run
    let mut runs: Vec<Result<usize, String>> = Vec::new();
    for (t, b) in ts.iter().zip(blocked) {
        if let Some(why) = b {
            runs.push(Err(why));
            continue;
        }
        let mut v = m.clone();
        t.set(&mut v, !t.is_rich(m));
        match mechs.iter().position(|x| *x == v) {
            Some(i) => runs.push(Ok(i)),
            None => {
                runs.push(Ok(mechs.len()));
                mechs.push(v);
            }
        }
    }
    let out = run_all(&mechs, opts.jobs, clock);
    let base = match &out[0].result {
        Err(e) => return Err(AdviseError::Setup(e.clone())),
        Ok(r) => match &r.failure {
            Some(f) => return Err(AdviseError::Failed(Box::new(f.clone()))),
            None => r,
        },
    };
    let base_wall = out[0].wall;
    let grid = transient::grid(m);
    let reference = Reference {
        links: choices(m),
        step: m.sim.step,
        intervals: grid.iter().map(|g| (g.link.clone(), g.intervals)).collect(),
        wall: base_wall,
        steps: base.stats.steps,
        newton_iterations: base.stats.newton_iterations,
    };
    let measure = |o: &Outcome| -> (Option<Change>, Option<String>) {
        let failed = failure_words(&o.result);
        let ch = o.result.as_ref().ok().and_then(|r| change(r, base));
        (ch, failed)
    };
    let numerical: Vec<Numerical> = refine
        .iter()
        .enumerate()
        .map(|(k, (setting, current, alternative, _))| {
            let o = &out[1 + k];
            let (ch, failure) = measure(o);
            Numerical {
                setting,
                current: current.clone(),
                alternative: alternative.clone(),
                change: ch.as_ref().map(to_map).unwrap_or_default(),
                largest: ch
                    .as_ref()
                    .and_then(|c| c.largest().map(|l| l.0.to_string())),
                max_change: ch.as_ref().map(Change::max),
                cost_ratio: ratio(o.wall, base_wall),
                failure,
            }
        })
        .collect();
    let numerical_error = numerical
        .iter()
        .filter_map(|n| n.max_change)
        .fold(0.0f64, f64::max);
    let mut items = Vec::new();
    for (t, run) in ts.iter().zip(&runs) {
        let rich = t.is_rich(m);
        let mut item = Item {
            link: m.links[t.link].name.clone(),
            effect: t.effect,
            current: t.word(rich),
            alternative: t.word(!rich),
            change: BTreeMap::new(),
            largest: None,
            max_change: None,
            cost_ratio: None,
            verdict: Verdict::Skipped,
            above_numerical_error: None,
            reason: None,
            toggle: *t,
        };
        match run {
            Err(why) => item.reason = Some(why.clone()),
            Ok(i) => {
                let (ch, failed) = measure(&out[*i]);
                item.cost_ratio = ratio(out[*i].wall, base_wall);
                if let Some(c) = &ch {
                    item.change = to_map(c);
                    item.largest = c.largest().map(|l| l.0.to_string());
                    item.max_change = Some(c.max());
                    item.above_numerical_error = Some(c.max() > numerical_error);
                }
                item.verdict = match (&failed, ch) {
                    (Some(_), _) | (None, None) => Verdict::Failed,
                    (None, Some(c)) if c.max() > rel => Verdict::Needed,
                    (None, Some(_)) => Verdict::Negligible,
                };
                item.reason = failed;
            }
        }
        items.push(item);
    }
    let (recommended, model) = recommend(m, &items, &mechs, &out, opts, clock);
    Ok(Advice {
        accuracy: rel,
        reference,
        items,
        numerical,
        numerical_error,
        recommended,
        wall: clock() - start,
        model,
    })
}

/// The richest model: every judged item at its richer choice (a skipped or
/// failed item keeps the file's choice).
fn richest(m: &Mechanism, items: &[Item]) -> Mechanism {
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
fn first_guess(m: &Mechanism, items: &[Item]) -> Mechanism {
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

/// Run `m` unless an identical model was already run in `mechs`.
fn run_or_reuse(
    m: &Mechanism,
    mechs: &[Mechanism],
    out: &[Outcome],
    clock: &(dyn Fn() -> f64 + Sync),
) -> Outcome {
    match mechs.iter().position(|x| x == m) {
        Some(i) => out[i].clone(),
        None => run_all(std::slice::from_ref(m), 1, clock).remove(0),
    }
}

fn recommend(
    m: &Mechanism,
    items: &[Item],
    mechs: &[Mechanism],
    out: &[Outcome],
    opts: &Options,
    clock: &(dyn Fn() -> f64 + Sync),
) -> (Recommended, Mechanism) {
    let base_wall = out[0].wall;
    let rich = richest(m, items);
    let mut rec = first_guess(m, items);
    // the richest and the first guess together, reusing earlier runs
    let (rich_out, mut rec_out) = {
        let fresh: Vec<Mechanism> = [&rich, &rec]
            .into_iter()
            .filter(|x| !mechs.contains(x))
            .cloned()
            .collect();
        let mut ran = run_all(&fresh, opts.jobs, clock).into_iter();
        let mut pick = |x: &Mechanism| match mechs.iter().position(|y| y == x) {
            Some(i) => out[i].clone(),
            None => ran
                .next()
                .unwrap_or_else(|| run_or_reuse(x, mechs, out, clock)),
        };
        let a = pick(&rich);
        let b = if rec == rich { a.clone() } else { pick(&rec) };
        (a, b)
    };
    let mut rounds = 1;
    let mut promoted: Vec<usize> = Vec::new();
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
        });
        // the next negligible item to switch back: the largest single change
        let next = items
            .iter()
            .enumerate()
            .filter(|(k, it)| {
                it.verdict == Verdict::Negligible
                    && !promoted.contains(k)
                    && !it.toggle.is_rich(&rec)
                    && (it.toggle.effect == Effect::Flexible
                        || rec.links[it.toggle.link].fidelity.theory != Theory::Rigid)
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
                run_or_reuse(&rec, mechs, out, clock)
            };
            rounds += 1;
        }
    }
}
