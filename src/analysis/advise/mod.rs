//! The model advisor: which effects does this scene need?
//!
//! For every link and effect ([`Effect`]: rigid ↔ flexible, Euler–Bernoulli
//! ↔ Timoshenko, inextensible ↔ extensible, rotary inertia off ↔ on) the
//! file's model is run with that one effect toggled, and every probe
//! component and energy is compared with the file's run ([`change`]: the
//! max-over-time difference relative to the column's peak). The file's
//! run's numerical error (its step, its grid) is estimated by Richardson's
//! formula from one cheaper run each (`numerics.rs`), so that a model change
//! can be weighed against it; such a run stops once its estimate exceeds
//! every item's change (a lower bound then, but above each of them).
//!
//! An item is `needed` when toggling it changes some column by more than
//! the accuracy `REL`, `negligible` otherwise (the cheaper choice is safe),
//! `skipped` when the alternative is not a model the mechanism can move
//! with ([`items::rigid_blocked`]), `failed` when the variant's run fails.
//! A toggled run stops once its change exceeds [`STOP_MARGIN`] · `REL`: it
//! is `needed` then, and its change (the run up to that time) is a lower
//! bound of the full run's, marked by `stopped_at` (not with
//! [`Options::full`]).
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
//! `jobs` at a time from one queue ([`runner`]): the file's run, the
//! richest model and the toggles the longest first, then the numerical
//! checks (their bound is read once every toggle is in). The
//! recommendation's first combination joins the queue as soon as one item
//! is known negligible, the items not judged yet guessed needed (`spec.rs`);
//! its run is used only if, every verdict in, it is a combination the
//! recommendation tries. If it guessed otherwise, the first combination
//! joins the queue once every verdict is in (beside the checks, not after
//! them). No I/O: the caller passes the clock.

use crate::analysis::failure::{SetupError, SimFailure};
use crate::analysis::transient::{self, SimResult};
use crate::model::{Mechanism, Theory};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::OnceLock;

mod compare;
pub mod items;
mod numerics;
mod recommend;
mod report;
pub mod runner;
mod spec;

pub use compare::{change, divisors, Change};
pub use items::{rigid_blocked, toggles, Effect, Toggle};
pub use numerics::{SPACE_ORDER, STEP_RATIO};
pub use recommend::edits;
pub use report::{bound, numerical_error_words, numerics_note, to_table, verdict_note};
pub use runner::{
    run_all, run_jobs, run_queue, Above, Against, Gate, Job, Later, Model, Outcome, Ready, Slots,
    Stop,
};

/// What the advisor is asked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative change `REL` below which an effect is negligible.
    pub accuracy: f64,
    /// Runs at a time (at least 1).
    pub jobs: usize,
    /// Run every variant to the end: every change exact, none a lower
    /// bound (more cost).
    pub full: bool,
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
    /// Wall time of the toggled run over the file's run (up to
    /// `stopped_at` when it was stopped there).
    pub cost_ratio: Option<f64>,
    /// Set when the toggled run was stopped at this time \[s\] once its
    /// change exceeded [`STOP_MARGIN`] · `REL`: then `change` is that of
    /// the run up to this time, a lower bound of the full run's change
    /// (its verdict, `needed`, is that of the full run).
    pub stopped_at: Option<f64>,
    /// The judgement.
    pub verdict: Verdict,
    /// Whether the change exceeds the estimated numerical error (a change
    /// below it is not resolved by these numerics; `None` for a lower
    /// bound below it: unknown).
    pub above_numerical_error: Option<bool>,
    /// Why skipped or failed.
    pub reason: Option<String>,
    /// The toggle (not serialised).
    #[serde(skip)]
    pub toggle: Toggle,
}

/// A numerical error estimate of the file's run (its step, its grid), by
/// Richardson's formula from one more run at another step or grid: with
/// the other run's step or interval length `s` times the file's and the
/// order `p`, the file's run's error is `max_t |f − f_s| / |sᵖ − 1|`
/// (`s = 1.5` for the step, a coarser grid for the nodes: cheaper runs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Numerical {
    /// `step` or `nodes`.
    pub setting: &'static str,
    /// The file's value (`5 ms`, `coupler 24`).
    pub current: String,
    /// The other run's value.
    pub alternative: String,
    /// Per column, the estimated error of the file's run relative to the
    /// column's peak: the other run's relative change times `factor`.
    pub change: BTreeMap<String, f64>,
    /// The column with the largest estimated error.
    pub largest: Option<String>,
    /// Its estimated error.
    pub max_change: Option<f64>,
    /// Richardson's `1/|sᵖ − 1|`.
    pub factor: f64,
    /// The order `p` assumed (the scheme's in time, 4 in space: RK4 and
    /// Hermite–Simpson collocation).
    pub order: f64,
    /// Wall time of the other run over the file's run.
    pub cost_ratio: Option<f64>,
    /// Why the other run failed, if it did.
    pub failure: Option<String>,
    /// Set when the other run was stopped at this time \[s\] once the
    /// estimate exceeded every item's change (not with [`Options::full`]):
    /// `change` is then the estimate up to this time, a lower bound of the
    /// whole run's.
    pub stopped_at: Option<f64>,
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
    /// Set when its run was stopped at this time \[s\] once its change
    /// exceeded [`STOP_MARGIN`] · `REL` (`max_change` is then a lower
    /// bound).
    pub stopped_at: Option<f64>,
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
    /// The step and grid error estimates.
    pub numerical: Vec<Numerical>,
    /// The largest estimated numerical error (what the model changes are
    /// weighed against).
    pub numerical_error: f64,
    /// True when `numerical_error` is a lower bound (a check was stopped
    /// once its estimate exceeded every item's change).
    pub numerical_error_bound: bool,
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

/// The outcome of a job the queue did not run (it always runs the ones
/// given a model).
fn not_run() -> Outcome {
    Outcome {
        result: Err(SetupError {
            message: "the run was not made".into(),
            origins: Vec::new(),
            hint: "report this as a bug".into(),
        }),
        wall: 0.0,
        stopped_at: None,
    }
}

fn ratio(wall: f64, base: f64) -> Option<f64> {
    (base > 0.0).then(|| wall / base)
}

/// An early-stopped run stops at the first row where its change exceeds
/// `STOP_MARGIN · REL`: there its verdict (`needed`, or a combination
/// rejected) can no longer change (1.25 before: BENCHMARKS.md, "Model
/// advisor").
pub const STOP_MARGIN: f64 = 1.0;

/// A run's expected cost, to start the longest first: the flexible links'
/// intervals (the unknowns), per unit of time step.
fn weight(m: &Mechanism) -> f64 {
    let unknowns: usize = transient::grid(m)
        .iter()
        .zip(&m.links)
        .filter(|(_, l)| l.fidelity.theory != Theory::Rigid)
        .map(|(g, _)| g.intervals + 1)
        .sum();
    (1 + unknowns) as f64 / m.sim.step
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
    let mut checks = numerics::checks(m);
    // per toggle: why it is not run, if it is not
    let blocked: Vec<Option<String>> = ts
        .iter()
        .map(|t| {
            (t.effect == Effect::Flexible && t.is_rich(m))
                .then(|| rigid_blocked(m, t.link))
                .flatten()
        })
        .collect();
    // the runs: the file's (index 0), the richest model as it will be
    // unless a variant fails (the recommendation reuses it), the toggles
    // (stopped once needed beyond doubt), the numerical checks
    let mut mechs = vec![m.clone()];
    let mut stops = vec![false];
    let mut rich_guess = m.clone();
    for (t, b) in ts.iter().zip(&blocked) {
        if b.is_none() {
            t.set(&mut rich_guess, true);
        }
    }
    let rich_pushed = rich_guess != *m;
    if rich_pushed {
        mechs.push(rich_guess);
        stops.push(false);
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
                stops.push(true);
            }
        }
    }
    // the numerical checks in the same queue, after the toggles: each
    // stops once its estimate exceeds every item's change (then the
    // numerical error is above each of them, whatever the rest of its run),
    // a bound known once every toggle's run is in
    let toggle_runs: Vec<usize> = runs
        .iter()
        .filter_map(|r| r.as_ref().ok().copied())
        .collect();
    let largest_cell: OnceLock<f64> = OnceLock::new();
    let largest_so = |slots: &Slots| -> Option<f64> {
        if let Some(&v) = largest_cell.get() {
            return Some(v);
        }
        // every toggle's run in before a change is computed (once)
        let base = slots.first()?.get()?.result.as_ref().ok()?;
        let ran: Vec<&Outcome> = toggle_runs
            .iter()
            .map(|&i| slots.get(i).and_then(OnceLock::get))
            .collect::<Option<_>>()?;
        let largest = ran
            .iter()
            .filter_map(|o| o.result.as_ref().ok().and_then(|r| change(r, base)))
            .fold(0.0f64, |l, c| l.max(c.max()));
        Some(*largest_cell.get_or_init(|| largest))
    };
    let check_bounds: Vec<Box<Later<'_>>> = checks
        .iter()
        .map(|c| {
            let f = c.factor;
            let b: Box<Later<'_>> = Box::new(move |slots: &Slots| {
                largest_so(slots).map(|l| if l > 0.0 { l / f } else { f64::INFINITY })
            });
            b
        })
        .collect();
    // the recommendation's first combination, started as soon as one
    // negligible item is known, with the items not yet judged guessed
    // needed (`spec.rs`); used only if it is the first combination
    let early_cell: OnceLock<Mechanism> = OnceLock::new();
    let verdicts = spec::Verdicts::new(&ts, &runs, rel);
    let rich_job = rich_pushed.then_some(1);
    let gate = |slots: &Slots| -> Ready<'_> {
        match rich_job {
            None => Ready::Skip,
            Some(_) => verdicts.gate(m, &mechs, slots, &early_cell),
        }
    };
    // the first combination as it is once every verdict is in, if the
    // early one guessed otherwise (in the pool, beside the checks)
    let late_cell: OnceLock<Mechanism> = OnceLock::new();
    let gate_late = |slots: &Slots| -> Ready<'_> {
        match rich_job {
            None => Ready::Skip,
            Some(_) => verdicts.gate_late(m, &mechs, slots, &late_cell, &early_cell),
        }
    };
    let stop = Stop {
        against: Against::Job(0),
        above: Above::Value(STOP_MARGIN * rel),
    };
    let mut jobs: Vec<Job<'_>> = mechs
        .iter()
        .zip(&stops)
        .map(|(mech, &st)| Job::new(mech, (st && !opts.full).then_some(stop)))
        .collect();
    let first_check = jobs.len();
    for (c, b) in checks.iter().zip(&check_bounds) {
        let stop = Stop {
            against: Against::Job(0),
            above: Above::Later(b.as_ref()),
        };
        jobs.push(Job::new(&c.mech, (!opts.full).then_some(stop)));
    }
    let early_job = jobs.len();
    let comb_stop = rich_job.filter(|_| !opts.full).map(|r| Stop {
        against: Against::Job(r),
        above: Above::Value(STOP_MARGIN * rel),
    });
    jobs.push(Job {
        mech: Model::When(&gate),
        stop: comb_stop,
    });
    let late_job = jobs.len();
    jobs.push(Job {
        mech: Model::When(&gate_late),
        stop: comb_stop,
    });
    // the file's run first (the stops compare with it), the early
    // combination (and the late one) whenever ready, the rest the longest
    // first, the checks last (their bound needs every toggle)
    let mut order: Vec<usize> = (1..mechs.len()).collect();
    order.sort_by(|&a, &b| weight(&mechs[b]).total_cmp(&weight(&mechs[a])));
    let mut by_weight: Vec<usize> = (first_check..early_job).collect();
    by_weight.sort_by(|&a, &b| {
        let w = |i: usize| weight(&checks[i - first_check].mech);
        w(b).total_cmp(&w(a))
    });
    let order: Vec<usize> = [0, early_job, late_job]
        .into_iter()
        .chain(order)
        .chain(by_weight)
        .collect();
    let mut all = run_queue(&jobs, &order, opts.jobs, clock);
    let late_out = all.pop().flatten();
    let early_out = all.pop().flatten();
    let mut check_out: Vec<Outcome> = all
        .drain(first_check..)
        .map(|o| o.unwrap_or_else(not_run))
        .collect();
    let out: Vec<Outcome> = all.into_iter().map(|o| o.unwrap_or_else(not_run)).collect();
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
            stopped_at: None,
            verdict: Verdict::Skipped,
            above_numerical_error: None,
            reason: None,
            toggle: *t,
        };
        match run {
            Err(why) => item.reason = Some(why.clone()),
            Ok(i) => {
                let o = &out[*i];
                let failed = failure_words(&o.result);
                let ch = o.result.as_ref().ok().and_then(|r| change(r, base));
                item.cost_ratio = ratio(o.wall, base_wall);
                item.stopped_at = o.stopped_at;
                if let Some(c) = &ch {
                    item.change = to_map(c);
                    item.largest = c.largest().map(|l| l.0.to_string());
                    item.max_change = Some(c.max());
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
    let largest_change = items
        .iter()
        .filter_map(|i| i.max_change)
        .fold(0.0f64, f64::max);
    let check_stop = |c: &numerics::Check| {
        (!opts.full && largest_change > 0.0).then_some(Stop {
            against: Against::Run(base),
            above: Above::Value(largest_change / c.factor),
        })
    };
    let early: Vec<(&Mechanism, Outcome)> = [
        early_cell.get().zip(early_out),
        late_cell.get().zip(late_out),
    ]
    .into_iter()
    .flatten()
    .collect();
    let (recommended, model) = recommend::recommend(m, &items, (&mechs, &out), early, opts, clock);
    // a step too long for the motion: the step halved instead
    if check_out.first().is_some_and(numerics::failed) {
        let half = numerics::step_check(m, 0.5);
        let job = Job::new(&half.mech, check_stop(&half));
        check_out[0] = run_jobs(&[job], &[0], 1, clock).remove(0);
        checks[0] = half;
    }
    let numerical: Vec<Numerical> = checks
        .iter()
        .zip(&check_out)
        .map(|(c, o)| numerics::estimate(c, o, base, base_wall))
        .collect();
    let numerical_error = numerical
        .iter()
        .filter_map(|n| n.max_change)
        .fold(0.0f64, f64::max);
    let numerical_error_bound = numerical.iter().any(|n| n.stopped_at.is_some());
    // a change is resolved when above it; a lower bound below it is unknown
    for it in &mut items {
        if let Some(c) = it.max_change {
            let above = c > numerical_error;
            it.above_numerical_error = (above || it.stopped_at.is_none()).then_some(above);
        }
    }
    Ok(Advice {
        accuracy: rel,
        reference,
        items,
        numerical,
        numerical_error,
        numerical_error_bound,
        recommended,
        wall: clock() - start,
        model,
    })
}
