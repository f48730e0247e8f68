//! Accuracy-controlled runs: tolerance in, run out, with the achieved
//! error estimated and stated.
//!
//! Stage: analysis (no I/O). Local error control ([`crate::analysis::adaptive`])
//! does not bound the accumulated phase error of an oscillation, so the run
//! is made twice: at a local tolerance `τ` and at `τ/q`, the second with
//! its largest step shrunk by `q^⅓` too (where the tolerance does not
//! bind, the steps sit at the largest step; without it both runs would
//! take the same steps and estimate 0). The controller
//! bounds the error per step, so its steps scale as `τ^⅓` and the global
//! error of a second-order scheme as `τ^⅔`: the error ratio of the pair is
//! `ρ = q^⅔` (4 for the default `q = 8`, as a halved fixed step), and the
//! finer run's error per probe column is estimated as
//!
//! ```text
//! ê = max_t |f_τ − f_{τ/q}| / (ρ − 1)
//! ```
//!
//! relative to the column's peak ([`crate::analysis::study::scales`]). If the largest
//! `ê` exceeds the requested `REL`, the tolerance is tightened in proportion
//! and the pair continues with the finer run as the coarse one, up to
//! [`MAX_RUNS`] runs. The output is the finest run.
//!
//! The first pair's finer run gets `τ = (0.6 REL / K)^(3/2)` with
//! `K =` [`GLOBAL_PER_LOCAL`] (the same model), or, with
//! [`Plan::global_per_local`] `= 0`, `τ = REL · FIRST_TOLERANCE / q` (the
//! former rule).
use crate::analysis::accuracy_grid;
use crate::analysis::adaptive::{self, AdaptiveResult, AdaptiveSettings, StepStats};
use crate::analysis::failure::SetupError;
use crate::analysis::study;
use crate::analysis::transient::{LinkGrid, Observer, RunOptions, SimResult};
use crate::model::Mechanism;
use serde::Serialize;

/// Most runs one accuracy request may spend.
pub const MAX_RUNS: usize = 5;

/// Ratio `q` of the local tolerances of the first pair (steps ×2, error
/// ÷4). `q = 27` (a third of the steps) costs about as much per achieved
/// accuracy on the four-bar and its estimate was 2.3× optimistic on the
/// all-flexible four-bar at 1e-2 (true error 1.96e-2, BENCHMARKS.md): a
/// [`Plan`] option, not the default.
pub const PAIR_RATIO: f64 = 8.0;

/// `K` of the model `error = K · tol^⅔` for [`Plan::global_per_local`]
/// \[-\]: measured on the shipped files 7–11 (the released rod) and 26–30
/// (the four-bar after its snap-through). At `REL = 1e-3` it asks for
/// `τ ≈ 9e-8`; the one-step estimate had a floor near that on the
/// slider-crank (an unresolved mode's step-to-step alternation, not the
/// Newton tolerance: 1e-12 kept it), which the two-step estimate removes
/// ([`AdaptiveSettings::two_step_estimate`]).
pub const GLOBAL_PER_LOCAL: f64 = 30.0;

/// Local tolerance of the first run per unit of the requested accuracy
/// \[-\], when [`Plan::global_per_local`] is 0 (the former rule, linear in
/// `REL`: the four-bar's first pair missed every request by 2–4× and took
/// a third run).
pub const FIRST_TOLERANCE: f64 = 0.01;

/// Share of a finer run's steps that may be held at the minimum step
/// (accepted above the tolerance) before its pair's estimate counts only
/// as a lower bound \[-\]: the rod with a 80 ms largest step, 159 of 160
/// steps held, stated 1.4e-4 against a true 2.9e-3.
pub const FLOOR_SHARE: f64 = 0.1;

/// A pair still held at the minimum step after [`FLOOR_SHARE`]'s looser
/// pair is run once more with the minimum step, the node floor's and the
/// segments' sizing step divided by this \[-\]. When the held estimate (a
/// lower bound) already exceeds the request, the looser pair is skipped and
/// the lowered pair is the finer tolerance and a tightened one.
pub const MIN_STEP_LOWERING: f64 = 4.0;

/// Target of a tightened run, as a fraction of the request (margin for
/// the estimate's own error).
pub const TIGHTEN_TARGET: f64 = 0.6;

/// The temporal runs' grid (defect-form links): the requested intervals,
/// raised only to the λ-floor of the largest step divided by this \[-\].
pub const GRID_FLOOR_RANGE: f64 = 1.0;

/// Whether an accuracy run may take the requested grid under `scheme`
/// ([`Plan::requested_grid`]): energy–momentum (which conserves `K + V`)
/// and the schemes that damp the highest frequencies (generalized-α with
/// `ρ∞ < 1`, Newmark with `γ > ½`). An undamped one (the trapezoidal rule,
/// generalized-α at `ρ∞ = 1`) keeps a fixed step's λ-floor: measured on the
/// shipped slider-crank (trapezoidal, 2 s), fixed steps of 0.156 ms and
/// 78 µs on its 20 requested intervals fail at 1.98 s and 0.82 s where the
/// floored grid runs the 2 s, and a 3e-3 request on the requested grid
/// fails at 1.81 s where the floored one is met.
pub fn damps_or_conserves(scheme: &crate::model::Scheme) -> bool {
    use crate::model::Scheme;
    match *scheme {
        Scheme::EnergyMomentum => true,
        Scheme::Newmark { a1, .. } => a1 > 0.5 + 1e-9,
        Scheme::GeneralizedAlpha { rho_inf } => rho_inf < 1.0 - 1e-9,
    }
}

/// How an accuracy request spends its runs (the defaults are the
/// constants above; the benchmarks try others).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Local tolerance of the first run per unit of `REL` \[-\].
    pub first_tolerance: f64,
    /// When positive, `K` of the model `error = K · tol^⅔` of the first
    /// guess: the first pair's finer run gets `(tighten_target · REL / K)^(3/2)`
    /// and `first_tolerance` is not used \[-\].
    pub global_per_local: f64,
    /// Ratio `q` of the first pair's local tolerances \[-\].
    pub pair_ratio: f64,
    /// Target of a tightened run as a fraction of `REL` \[-\].
    pub tighten_target: f64,
    /// The step-size controller of every run.
    pub controller: adaptive::Controller,
    /// [`AdaptiveSettings::variable_predictor`] of every run.
    pub variable_predictor: bool,
    /// [`AdaptiveSettings::two_step_estimate`] of every run.
    pub two_step_estimate: bool,
    /// Run the spatial stage ([`crate::analysis::accuracy_grid::follow`])
    /// after the temporal runs (off: the time steps' cost alone, for the
    /// benchmarks).
    pub spatial: bool,
    /// [`AdaptiveSettings::requested_grid`] of every run: the defect-form
    /// links on the requested intervals, which the spatial stage checks
    /// and raises, where the scheme [`damps_or_conserves`] (off: the
    /// λ-floor of a fixed step, for the benchmarks).
    pub requested_grid: bool,
    /// With `requested_grid`, the requested intervals are raised to the
    /// λ-floor of the largest step divided by this \[-\]
    /// ([`GRID_FLOOR_RANGE`]).
    pub grid_floor_range: f64,
}

impl Default for Plan {
    fn default() -> Self {
        Plan {
            first_tolerance: FIRST_TOLERANCE,
            global_per_local: GLOBAL_PER_LOCAL,
            pair_ratio: PAIR_RATIO,
            tighten_target: TIGHTEN_TARGET,
            controller: adaptive::Controller::default(),
            variable_predictor: true,
            two_step_estimate: true,
            spatial: true,
            requested_grid: true,
            grid_floor_range: GRID_FLOOR_RANGE,
        }
    }
}

/// The achieved error estimate of one probe column.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ColumnAccuracy {
    /// `<probe>.<component>`.
    pub column: String,
    /// SI unit symbol.
    pub unit: &'static str,
    /// Estimated `max_t |error|` (SI).
    pub abs: f64,
    /// `abs` relative to the column's peak.
    pub rel: f64,
    /// Time of the largest difference \[s\].
    pub at: f64,
}

/// What an accuracy run requested, achieved and spent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyReport {
    /// Requested `REL` \[-\].
    pub requested: f64,
    /// Largest estimated relative error over the probe columns \[-\].
    pub achieved: f64,
    /// True when `achieved ≤ requested`.
    pub met: bool,
    /// Per probe column (energies and dimensionless columns excluded).
    pub columns: Vec<ColumnAccuracy>,
    /// How the estimate was made.
    pub method: String,
    /// Runs spent (each a full adaptive run).
    pub runs: usize,
    /// Local tolerance of every run, in order \[-\].
    pub tolerances: Vec<f64>,
    /// Accepted steps of every run, in order.
    pub run_steps: Vec<usize>,
    /// Shooting residual evaluations of all runs together (the request's
    /// work, rejected steps included).
    pub evaluations: usize,
    /// Step statistics of the output (finest) run.
    pub steps: StepStats,
    /// Why the request could not be met, when it was not.
    pub note: Option<String>,
    /// The grid's part, added to `columns` and `achieved`
    /// ([`crate::analysis::accuracy_grid`]).
    pub spatial: Option<crate::analysis::accuracy_grid::SpatialReport>,
}

/// The output run and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyRun {
    /// The finest run (rows at its accepted steps).
    pub result: SimResult,
    /// The report.
    pub report: AccuracyReport,
    /// The output run's grid, per link in model order (after the spatial
    /// stage's raise, if any).
    pub grid: Vec<LinkGrid>,
}

/// Run `mech` to the accuracy `rel` (relative, per probe column), with the
/// model's `step` as first and largest step.
pub fn run(
    mech: &Mechanism,
    rel: f64,
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<AccuracyRun, SetupError> {
    run_with(mech, rel, &Plan::default(), opts, observer)
}

/// [`run`] with the runs spent as `plan` says.
pub fn run_with(
    mech: &Mechanism,
    rel: f64,
    plan: &Plan,
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<AccuracyRun, SetupError> {
    let mut base = AdaptiveSettings {
        controller: plan.controller,
        variable_predictor: plan.variable_predictor,
        two_step_estimate: plan.two_step_estimate,
        ..AdaptiveSettings::new(mech, first_tolerance(plan, rel))
    };
    if plan.requested_grid && damps_or_conserves(&mech.sim.scheme) {
        base.requested_grid = Some(base.dt_max / plan.grid_floor_range);
    }
    let mut tolerances = vec![base.tol];
    let mut coarse = adaptive::run(mech, opts, &base, observer)?;
    let mut run_steps = vec![coarse.steps.accepted];
    let mut evaluations = coarse.result.stats.residual_evaluations;
    if stopped(&coarse) {
        let grid = accuracy_grid::grid_of(mech, &base);
        return Ok(unfinished(
            coarse,
            rel,
            tolerances,
            run_steps,
            evaluations,
            grid,
        ));
    }
    let mut q = plan.pair_ratio;
    let mut loosened = false;
    let mut lowered = false;
    // the held pair's output and estimate while its rerun with a lowered
    // minimum is on (reported if that rerun fails)
    let mut held_pair: Option<(AdaptiveResult, Vec<ColumnAccuracy>, Pair, AdaptiveSettings)> = None;
    loop {
        let tol = tolerances[tolerances.len() - 1] / q;
        tolerances.push(tol);
        let fine = adaptive::run(mech, opts, &scaled(&base, tol), observer)?;
        run_steps.push(fine.steps.accepted);
        evaluations += fine.result.stats.residual_evaluations;
        if stopped(&fine) {
            if let Some((out, columns, pair, before)) = held_pair.take() {
                let totals = Totals {
                    tolerances,
                    run_steps,
                    evaluations,
                };
                let mut run = report(rel, before.dt_min, out, columns, pair, totals);
                if let (Some(n), Some(f)) = (run.report.note.as_mut(), &fine.result.failure) {
                    n.push_str(&format!(
                        " (the pair with the minimum step lowered {MIN_STEP_LOWERING}× failed at \
                         t = {:.4e} s)",
                        f.t
                    ));
                }
                return follow(plan, mech, &before, run, opts, observer);
            }
            let grid = accuracy_grid::grid_of(mech, &base);
            return Ok(unfinished(
                fine,
                rel,
                tolerances,
                run_steps,
                evaluations,
                grid,
            ));
        }
        let columns = estimate(&coarse.result, &fine.result, q);
        let achieved = columns.iter().map(|c| c.rel).fold(0.0f64, f64::max);
        let floor = held(&fine) > FLOOR_SHARE;
        let runs = tolerances.len();
        // a finer run held at the minimum, its coarser partner not: the
        // pair once more a ratio looser, the unheld run its finer one (a
        // model whose error per tolerance is below the plan's `K`; the
        // looser run's largest step may then exceed the file's `step`, it
        // is not the output)
        // (only when the held estimate, a lower bound of the finer run's
        // error, is within the request: else the looser partner cannot meet
        // it either, and the run is spent on the lowered pair below)
        if floor && !loosened && runs < MAX_RUNS && held(&coarse) <= FLOOR_SHARE && achieved <= rel
        {
            loosened = true;
            let (tol_f, tol_c) = (tolerances[runs - 2], tolerances[runs - 2] * q);
            tolerances.push(tol_c);
            let looser = adaptive::run(mech, opts, &scaled(&base, tol_c), observer)?;
            run_steps.push(looser.steps.accepted);
            evaluations += looser.result.stats.residual_evaluations;
            if !stopped(&looser) {
                let columns = estimate(&looser.result, &coarse.result, q);
                let achieved = columns.iter().map(|c| c.rel).fold(0.0f64, f64::max);
                if achieved <= rel {
                    let pair = Pair {
                        coarse: tol_c,
                        fine: tol_f,
                        q,
                        floor: false,
                    };
                    let totals = Totals {
                        tolerances,
                        run_steps,
                        evaluations,
                    };
                    let run = report(rel, base.dt_min, coarse, columns, pair, totals);
                    return follow(plan, mech, &base, run, opts, observer);
                }
            }
        }
        // still held: the pair once more with the minimum step lowered,
        // the node floor and the shooting segments sized for it; when the
        // held estimate (a lower bound) already exceeds the request, the
        // lowered pair starts from the finer tolerance and is tightened as
        // a tightened run would be (the all-flexible four-bar at 1e-3: its
        // `K` ≈ 130 puts the model's first pair 2.6× above the request)
        if floor && held_pair.is_none() && !lowered && tolerances.len() + 2 <= MAX_RUNS {
            lowered = true;
            let held_tols = (tolerances[runs - 2], tolerances[runs - 1]);
            let (tol_c, tol_f) = if achieved > rel {
                (
                    held_tols.1,
                    held_tols.1 / tighten_ratio(achieved, rel, plan),
                )
            } else {
                held_tols
            };
            let low = AdaptiveSettings {
                dt_min: base.dt_min / MIN_STEP_LOWERING,
                size_nodes: base.size_nodes / MIN_STEP_LOWERING,
                size_segments: base.size_segments / MIN_STEP_LOWERING,
                ..base
            };
            tolerances.push(tol_c);
            let again = adaptive::run(mech, opts, &scaled(&low, tol_c), observer)?;
            run_steps.push(again.steps.accepted);
            evaluations += again.result.stats.residual_evaluations;
            if !stopped(&again) {
                let pair = Pair {
                    coarse: held_tols.0,
                    fine: held_tols.1,
                    q,
                    floor,
                };
                held_pair = Some((fine, columns, pair, base));
                base = low;
                coarse = again;
                q = tol_c / tol_f;
                continue;
            }
        }
        held_pair = None;
        // Steps held at the minimum do not shrink as τ^⅓, so there the
        // pair's difference understates the error: with more than
        // FLOOR_SHARE of them the estimate is a lower bound, not met.
        if achieved <= rel || runs >= MAX_RUNS || floor {
            let pair = Pair {
                coarse: tolerances[runs - 2],
                fine: tolerances[runs - 1],
                q,
                floor,
            };
            let totals = Totals {
                tolerances,
                run_steps,
                evaluations,
            };
            let run = report(rel, base.dt_min, fine, columns, pair, totals);
            return follow(plan, mech, &base, run, opts, observer);
        }
        q = tighten_ratio(achieved, rel, plan);
        coarse = fine;
    }
}

/// The spatial stage when `plan` asks for it.
fn follow(
    plan: &Plan,
    mech: &Mechanism,
    set: &AdaptiveSettings,
    run: AccuracyRun,
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<AccuracyRun, SetupError> {
    let mut run = run;
    run.grid = accuracy_grid::grid_of(mech, set);
    if plan.spatial {
        accuracy_grid::follow(mech, set, run, opts, observer)
    } else {
        Ok(run)
    }
}

/// Tolerance ratio of a tightened run: error ∝ tolerance^⅔, aimed at
/// `tighten_target · rel` from the estimate `achieved`, at least halving
/// the error \[-\].
fn tighten_ratio(achieved: f64, rel: f64, plan: &Plan) -> f64 {
    (achieved / (plan.tighten_target * rel))
        .powf(1.5)
        .max(2f64.powf(1.5))
}

/// A finer run's settings: steps shrunk by `(τ/τ₀)^⅓` where the
/// tolerance governs, its largest and first steps by as much, so that
/// steps capped at the largest step shrink too (else a run at the cap
/// twice would estimate 0).
fn scaled(base: &AdaptiveSettings, tol: f64) -> AdaptiveSettings {
    let k = (tol / base.tol).powf(1.0 / 3.0);
    AdaptiveSettings {
        tol,
        dt_first: base.dt_first * k,
        dt_max: (base.dt_max * k).max(base.dt_min),
        ..*base
    }
}

/// The pair an estimate came from.
struct Pair {
    /// Local tolerances of its coarser and finer run.
    coarse: f64,
    fine: f64,
    /// Their ratio `q`.
    q: f64,
    /// True when the finer run held more than [`FLOOR_SHARE`] of its steps
    /// at the minimum step (the estimate a lower bound).
    floor: bool,
}

/// What all runs of a request spent.
struct Totals {
    tolerances: Vec<f64>,
    run_steps: Vec<usize>,
    evaluations: usize,
}

/// Share of a run's accepted steps held at the minimum step \[-\].
fn held(r: &AdaptiveResult) -> f64 {
    r.steps.at_minimum as f64 / r.steps.accepted.max(1) as f64
}

/// The output run `fine` and its report from the pair's `columns`.
fn report(
    rel: f64,
    dt_min: f64,
    fine: AdaptiveResult,
    columns: Vec<ColumnAccuracy>,
    pair: Pair,
    totals: Totals,
) -> AccuracyRun {
    let achieved = columns.iter().map(|c| c.rel).fold(0.0f64, f64::max);
    let note = if pair.floor {
        Some(format!(
            "{} steps were accepted above the tolerance at the minimum step \
             ({:.3e} s, the largest step / {}): there the pair's difference \
             understates the error, so the estimate is a lower bound; give a smaller \
             `step` or a looser accuracy",
            fine.steps.at_minimum,
            dt_min,
            adaptive::MIN_STEP_RANGE
        ))
    } else {
        (achieved > rel).then(|| format!("not reached within {MAX_RUNS} runs"))
    };
    let Pair {
        coarse,
        fine: tol,
        q,
        floor,
    } = pair;
    let report = AccuracyReport {
        requested: rel,
        achieved,
        met: achieved <= rel && !floor,
        columns,
        method: format!(
            "two adaptive runs at local tolerances {coarse:.3e} and {tol:.3e}: error of the finer \
             = max_t |difference| / (q^(2/3) - 1), q = {q:.3} (global error \
             proportional to the local tolerance to the power 2/3)"
        ),
        runs: totals.tolerances.len(),
        tolerances: totals.tolerances,
        run_steps: totals.run_steps,
        evaluations: totals.evaluations,
        steps: fine.steps,
        note,
        spatial: None,
    };
    AccuracyRun {
        result: fine.result,
        report,
        grid: Vec::new(),
    }
}

/// Local tolerance of the first (coarser) run of the first pair.
fn first_tolerance(plan: &Plan, rel: f64) -> f64 {
    if plan.global_per_local > 0.0 {
        plan.pair_ratio * (plan.tighten_target * rel / plan.global_per_local).powf(1.5)
    } else {
        rel * plan.first_tolerance
    }
}

fn stopped(r: &AdaptiveResult) -> bool {
    r.result.failure.is_some() || r.result.interrupted
}

/// The report of a request whose run failed or was interrupted.
fn unfinished(
    r: AdaptiveResult,
    rel: f64,
    tolerances: Vec<f64>,
    run_steps: Vec<usize>,
    evaluations: usize,
    grid: Vec<LinkGrid>,
) -> AccuracyRun {
    let note = if r.result.interrupted {
        "interrupted".to_string()
    } else {
        "the run failed before the error could be estimated".to_string()
    };
    AccuracyRun {
        report: AccuracyReport {
            requested: rel,
            achieved: f64::NAN,
            met: false,
            columns: Vec::new(),
            method: "none (the run did not finish)".into(),
            runs: tolerances.len(),
            tolerances,
            run_steps,
            evaluations,
            steps: r.steps,
            note: Some(note),
            spatial: None,
        },
        result: r.result,
        grid,
    }
}

/// Per probe column of `fine`, `max_t |coarse − fine| / (q^⅔ − 1)` over
/// `coarse`'s times, relative to `fine`'s scale.
pub fn estimate(coarse: &SimResult, fine: &SimResult, q: f64) -> Vec<ColumnAccuracy> {
    let k = q.powf(2.0 / 3.0) - 1.0;
    let errs = study::column_errors(coarse, fine);
    study::probe_columns(fine)
        .into_iter()
        .map(|c| {
            let (abs, rel, at) = errs
                .get(c)
                .copied()
                .flatten()
                .map_or((f64::INFINITY, f64::INFINITY, 0.0), |e| {
                    (e.abs, e.rel, e.at)
                });
            ColumnAccuracy {
                column: fine.columns[c].name.clone(),
                unit: fine.columns[c].unit,
                abs: abs / k,
                rel: rel / k,
                at,
            }
        })
        .collect()
}
