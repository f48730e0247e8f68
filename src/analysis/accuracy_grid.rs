//! The spatial part of an accuracy run: the grid's error estimated,
//! stated, and the grid raised where it costs more than a tenth of the
//! request.
//!
//! Stage: analysis (no I/O). The temporal pair of [`crate::analysis::accuracy`]
//! runs both its runs on one grid, so its estimate is the time steps'
//! only. That grid is the file's requested intervals for every link in
//! the defect form, raised only to the λ-floor of the largest step and not
//! rounded to the segments ([`AdaptiveSettings::requested_grid`]): the run
//! measures its grid here instead of guessing it from the steps (the
//! four-bar's coupler: 20 intervals, where the floor sized for a quarter
//! of the largest step gave 44 and a fixed 0.3125 ms step's gives 88).
//! Here the output run's accepted step
//! sequence is *replayed* (the same times, no estimator, no rejections) on
//! a grid with every flexible link's intervals scaled: coarser by
//! [`CHECK_RATIO`] where every link changes and stays at or above its
//! λ-floor for the step the adaptive floor is sized for
//! ([`AdaptiveSettings::size_nodes`]), else finer by as much. Below that
//! floor the coarser grid leaves the boundary layers unresolved and its
//! difference grows faster than `hᵖ`: the rod's 20 intervals checked on 14
//! were estimated at 0.57–0.62 of their error against 160, on 30 at 1.01;
//! the four-bar's 20 at 0.93 and 1.00 (`examples/grid_check.rs`). The finer
//! check's factor `1/(1 − s⁻ᵖ)` hardly depends on the order (1.25 at
//! `p = 4`, 1.8 at `p = 2`), the coarser one's `1/(sᵖ − 1)` does (0.25
//! against 0.8), and where a raise follows the finer check is reused as
//! the raised grid. With the same steps the
//! difference is spatial only, and with the collocation's leading error
//! `C hᵖ` (`p =` [`SPACE_ORDER`], measured in `tests/accuracy_grid.rs`)
//! Richardson gives the output grid's error per probe column
//!
//! ```text
//! coarser check (h_c = s h):   ê = max_t |f − f_c| / (sᵖ − 1)
//! finer check   (h_f = h / s): ê = max_t |f − f_f| / (1 − s⁻ᵖ)
//! ```
//!
//! relative to the column's peak, `s` the smallest ratio among the links
//! (the largest factor). Where the largest `ê` exceeds [`SPATIAL_SHARE`]
//! of the request, every flexible link's intervals are raised by
//! `(ê / (RAISE_TARGET · SPATIAL_SHARE · REL))^(1/p)` (at least
//! [`CHECK_RATIO`]) and the steps replayed on that grid, which becomes the
//! output; its own error follows from the pair (old grid, raised grid) by
//! the same formula. The temporal error of a replay is that of the run
//! it replays (the grid changes it by `O(hᵖ Δt²)`), so the stated total
//! per column is the temporal estimate plus the spatial one. The grid's
//! error itself does depend on the steps (smaller steps resolve more of
//! what a grid gets wrong: on the rod 3.4× for a third of the step), so
//! the check replays the output's own steps and not the pair's coarser
//! run's (that estimate, half the replay's cost, was 0.1–0.33 of the
//! output's true grid error on the rod and the base-rotation arm;
//! `tests/accuracy_grid.rs`, BENCHMARKS.md).

use crate::analysis::accuracy::{AccuracyReport, AccuracyRun, ColumnAccuracy};
use crate::analysis::adaptive::AdaptiveSettings;
use crate::analysis::failure::{self, SetupError, Solve};
use crate::analysis::study;
use crate::analysis::transient::engine::Engine;
use crate::analysis::transient::{self, LinkGrid, Observer, RunOptions, SimResult};
use crate::model::{Mechanism, Theory};
use crate::numerics::scheme::SchemeParams;
use crate::shooting;
use serde::Serialize;

/// Spatial order `p` of the integrators (Hermite–Simpson collocation and
/// RK4: fourth order in the interval length; measured on the shipped
/// files, `tests/accuracy_grid.rs`).
pub const SPACE_ORDER: f64 = 4.0;

/// Share of the request the grid may cost \[-\].
pub const SPATIAL_SHARE: f64 = 0.1;

/// Interval-length ratio `s` of the check grid \[-\].
pub const CHECK_RATIO: f64 = 1.5;

/// A raised grid aims at this fraction of the share (margin for the
/// estimate's own error and the rounding of the counts) \[-\].
pub const RAISE_TARGET: f64 = 0.5;

/// Most raised grids one request may try.
pub const MAX_RAISES: usize = 2;

/// Halvings of a replayed step whose Newton solve fails.
const MAX_SPLITS: u32 = 4;

/// One link's intervals through the spatial stage.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LinkIntervals {
    /// Link name.
    pub link: String,
    /// Intervals of the temporal runs.
    pub before: usize,
    /// Intervals of the first check run.
    pub check: usize,
    /// Intervals of the output run.
    pub after: usize,
}

/// The spatial estimate and what it cost.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialReport {
    /// The output grid's estimated error per probe column (SI and
    /// relative to the column's peak).
    pub columns: Vec<ColumnAccuracy>,
    /// Largest relative estimate \[-\].
    pub achieved: f64,
    /// Largest relative estimate of the temporal runs' grid (before any
    /// raise) \[-\].
    pub file_grid: f64,
    /// The bound it was held to: [`SPATIAL_SHARE`] × requested \[-\].
    pub bound: f64,
    /// The temporal estimate alone (the total is `achieved` of the report).
    pub temporal: f64,
    /// How the estimate was made.
    pub method: String,
    /// Flexible links' intervals: before, check, after.
    pub links: Vec<LinkIntervals>,
    /// Whether the grid was raised (the output is a replay on it).
    pub raised: bool,
    /// Replays spent (each the output run's steps on another grid).
    pub replays: usize,
    /// Shooting residual evaluations of the replays.
    pub evaluations: usize,
    /// Steps a replay had to split (Newton failed at the replayed size).
    pub split_steps: usize,
    /// Why the bound was not met, or the estimate not made.
    pub note: Option<String>,
}

/// The grid of `m` as the adaptive runs of `set` size it.
pub fn grid_of(m: &Mechanism, set: &AdaptiveSettings) -> Vec<LinkGrid> {
    transient::grid_with(m, set.sizing())
}

/// `m` with every flexible link's requested intervals `f` times those of
/// `counts` (rounded up; the λ-floor may raise them).
fn scaled(m: &Mechanism, counts: &[(String, usize)], f: f64) -> Mechanism {
    let mut o = m.clone();
    for l in o.links.iter_mut() {
        if l.fidelity.theory == Theory::Rigid {
            continue;
        }
        if let Some((_, c)) = counts.iter().find(|(n, _)| *n == l.name) {
            let n = ((*c as f64 * f) - 1e-9).ceil().max(1.0);
            l.nodes = Some(n as u32);
        }
    }
    o
}

/// Each flexible link's λ-floor in link order: the intervals that keep
/// `λ·Δu` within the integrator's bound (collocation 1, RK4 ¼;
/// [`crate::shooting::NODES_PER_LAMBDA_COLLOCATION`]) at the step the node
/// floor of `set` is sized for. A coarser grid leaves the boundary layers
/// (width `L/λ`) unresolved, outside the range where the error is `C hᵖ`.
fn floors(m: &Mechanism, set: &AdaptiveSettings) -> Vec<(String, usize)> {
    let params = SchemeParams::from_scheme(&m.sim.scheme);
    let c = params.step(set.size_nodes, 0.0).c();
    m.links
        .iter()
        .filter(|l| l.fidelity.theory != Theory::Rigid)
        .map(|l| {
            let integrator = l.integrator.unwrap_or(m.sim.integrator);
            let per_lambda = if shooting::collocates(integrator, &m.sim.scheme) {
                shooting::NODES_PER_LAMBDA_COLLOCATION
            } else {
                shooting::NODES_PER_LAMBDA
            };
            let n = (per_lambda * shooting::growth(l, c)).ceil().max(1.0);
            (l.name.clone(), n as usize)
        })
        .collect()
}

/// Interval counts of the flexible links of `m` in `grid`, in link order.
fn flexible(m: &Mechanism, grid: &[LinkGrid]) -> Vec<(String, usize)> {
    m.links
        .iter()
        .filter(|l| l.fidelity.theory != Theory::Rigid)
        .filter_map(|l| {
            grid.iter()
                .find(|g| g.link == l.name)
                .map(|g| (l.name.clone(), g.intervals))
        })
        .collect()
}

/// Smallest ratio `b / a` of interval counts over the links (`a` and `b`
/// aligned), and whether every link changed.
fn ratio(a: &[(String, usize)], b: &[(String, usize)]) -> (f64, bool) {
    let mut s = f64::INFINITY;
    let mut all = !a.is_empty();
    for ((_, x), (_, y)) in a.iter().zip(b) {
        s = s.min(*y as f64 / *x as f64);
        all &= x != y;
    }
    (s, all)
}

/// Replay the times of `times` (from `times[0]`, the start) on `mech`'s
/// grid as `set` sizes it: one step per interval, halved up to
/// [`MAX_SPLITS`] times where Newton fails. Rows at `times` only; shapes
/// every `opts.shapes_every` rows. Returns the result and the steps split.
pub fn replay(
    mech: &Mechanism,
    set: &AdaptiveSettings,
    times: &[f64],
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<(SimResult, usize), SetupError> {
    let mut eng = Engine::sized(mech, set.sizing())?;
    eng.variable_predictor = set.variable_predictor;
    let (mut res, mut peaks) = match transient::begin(&mut eng, mech, opts) {
        Ok(started) => started,
        Err(failed) => return Ok((*failed, 0)),
    };
    let mut split = 0;
    let total = times.len().saturating_sub(1);
    'rows: for (k, &t1) in times.iter().enumerate().skip(1) {
        let t0 = eng.t;
        let mut pieces = 1u32;
        loop {
            let before = eng.snapshot();
            let h = (t1 - t0) / f64::from(pieces);
            let mut failed = None;
            for i in 1..=pieces {
                let ti = if i == pieces {
                    t1
                } else {
                    t0 + h * f64::from(i)
                };
                if let Err(rep) = eng.step_to(ti) {
                    failed = Some((rep, ti));
                    break;
                }
            }
            let Some((rep, ti)) = failed else { break };
            if pieces >= 1 << MAX_SPLITS {
                let worst = eng.residual_entry(rep.worst);
                let at = Solve::Step { t: ti, step: k };
                let mut f = failure::record(&eng, at, &rep, worst);
                f.hint = format!(
                    "the spatial check replays the accepted steps on another grid; {}",
                    f.hint
                );
                res.failure = Some(f);
                break 'rows;
            }
            eng.restore(before);
            pieces *= 2;
            split += 1;
        }
        transient::record(&mut res, &eng);
        peaks.record(&eng);
        if let Some(every) = opts.shapes_every {
            if every > 0 && (k.is_multiple_of(every) || k == total) {
                transient::record_shape(&mut res, &eng);
            }
        }
        if observer.on_step(k, total, eng.t).is_break() {
            res.interrupted = true;
            break;
        }
    }
    res.stats = eng.stats;
    res.peak_stress = peaks.finish();
    Ok((res, split))
}

/// Per probe column of `out`, `factor · max_t |out − other|`, relative to
/// `out`'s scale.
fn columns(out: &SimResult, other: &SimResult, factor: f64) -> Vec<ColumnAccuracy> {
    let errs = study::column_errors(other, out);
    study::probe_columns(out)
        .into_iter()
        .map(|c| {
            let e = errs.get(c).copied().flatten();
            let (abs, rel, at) = e.map_or((f64::INFINITY, f64::INFINITY, 0.0), |e| {
                (e.abs, e.rel, e.at)
            });
            ColumnAccuracy {
                column: out.columns[c].name.clone(),
                unit: out.columns[c].unit,
                abs: factor * abs,
                rel: factor * rel,
                at,
            }
        })
        .collect()
}

fn largest(c: &[ColumnAccuracy]) -> f64 {
    c.iter().map(|c| c.rel).fold(0.0f64, f64::max)
}

fn finished(r: &SimResult) -> bool {
    r.failure.is_none() && !r.interrupted
}

/// How an unfinished replay ended, for a note.
fn how_ended(r: &SimResult) -> String {
    if r.interrupted {
        "interrupted".to_string()
    } else {
        format!(
            "failed at t = {:.4e} s",
            r.failure.as_ref().map_or(f64::NAN, |f| f.t)
        )
    }
}

/// The spatial stage of the accuracy run `run` (its result on the grid of
/// `set`, `mech` the model): estimate, raise where needed, and the run
/// with the spatial part added to its report and, when raised, the raised
/// grid's result and [`AccuracyRun::grid`] (`run` unchanged when it did
/// not finish).
pub fn follow(
    mech: &Mechanism,
    set: &AdaptiveSettings,
    mut run: AccuracyRun,
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<AccuracyRun, SetupError> {
    if !finished(&run.result) {
        return Ok(run);
    }
    let rel = run.report.requested;
    let bound = SPATIAL_SHARE * rel;
    let g0 = grid_of(mech, set);
    let n0 = flexible(mech, &g0);
    let mut sp = SpatialReport {
        columns: Vec::new(),
        achieved: 0.0,
        file_grid: 0.0,
        bound,
        temporal: run.report.achieved,
        method: String::new(),
        links: n0
            .iter()
            .map(|(l, n)| LinkIntervals {
                link: l.clone(),
                before: *n,
                check: *n,
                after: *n,
            })
            .collect(),
        raised: false,
        replays: 0,
        evaluations: 0,
        split_steps: 0,
        note: None,
    };
    if n0.is_empty() {
        sp.method = "none: every link is rigid (no spatial grid)".into();
        return Ok(attach(run, sp));
    }
    let times = run.result.times.clone();
    let quiet = RunOptions { shapes_every: None };
    // coarser where every link changes and stays at or above its λ-floor,
    // else finer
    let coarse = scaled(mech, &n0, 1.0 / CHECK_RATIO);
    let nc = flexible(&coarse, &grid_of(&coarse, set));
    let (s_c, all_c) = ratio(&nc, &n0);
    let inside = nc
        .iter()
        .zip(floors(mech, set))
        .all(|((_, n), (_, f))| *n >= f);
    let (check_mech, finer) = if all_c && inside {
        (coarse, false)
    } else {
        (scaled(mech, &n0, CHECK_RATIO), true)
    };
    let n1 = flexible(&check_mech, &grid_of(&check_mech, set));
    for (li, (_, n)) in sp.links.iter_mut().zip(&n1) {
        li.check = *n;
    }
    let (check, split) = replay(
        &check_mech,
        set,
        &times,
        if finer { opts } else { &quiet },
        observer,
    )?;
    sp.replays += 1;
    sp.split_steps += split;
    sp.evaluations += check.stats.residual_evaluations;
    if !finished(&check) {
        sp.method = "none: the check replay did not finish".into();
        sp.note = Some(format!(
            "the spatial error was not estimated: the replay on a {} grid did not finish ({})",
            if finer { "finer" } else { "coarser" },
            how_ended(&check)
        ));
        sp.achieved = f64::NAN;
        sp.file_grid = f64::NAN;
        return Ok(attach(run, sp));
    }
    let p = SPACE_ORDER;
    let (s, factor) = if finer {
        let (s, _) = ratio(&n0, &n1);
        (s, 1.0 / (1.0 - s.powf(-p)))
    } else {
        (s_c, 1.0 / (s_c.powf(p) - 1.0))
    };
    sp.columns = columns(&run.result, &check, factor);
    sp.achieved = largest(&sp.columns);
    sp.file_grid = sp.achieved;
    sp.method = format!(
        "the output run's {} steps replayed on a {} grid (interval ratio {s:.3}): error = \
         max_t |difference| × {factor:.3} (Richardson, spatial order {p})",
        times.len() - 1,
        if finer { "finer" } else { "coarser" },
    );
    // every grid run so far (rows at the same times) and the output's index
    let mut done = vec![(run.result.clone(), n0, g0)];
    if finer {
        let g1 = grid_of(&check_mech, set);
        done.push((check, n1, g1));
    }
    let mut out = 0;
    let mut raises = 0;
    while sp.achieved > bound {
        if raises >= MAX_RAISES {
            sp.note = Some(format!(
                "the grid's estimate {:.2e} exceeds {:.2e} after {MAX_RAISES} raised grids",
                sp.achieved, bound
            ));
            break;
        }
        raises += 1;
        let target = RAISE_TARGET * bound;
        // a finer grid already run that is predicted to meet the target
        let reuse = done.iter().position(|(_, n, _)| {
            let (s, _) = ratio(&done[out].1, n);
            s > 1.0 && sp.achieved * s.powf(-p) <= target
        });
        let next = match reuse {
            Some(i) => i,
            None => {
                let need = (sp.achieved / target).powf(1.0 / p).max(CHECK_RATIO);
                let m1 = scaled(mech, &done[out].1, need);
                let nn = flexible(&m1, &grid_of(&m1, set));
                let (r, split) = replay(&m1, set, &times, opts, observer)?;
                sp.replays += 1;
                sp.split_steps += split;
                sp.evaluations += r.stats.residual_evaluations;
                if !finished(&r) {
                    sp.note = Some(format!(
                        "the replay on the raised grid did not finish ({}); the output stays \
                         on the previous grid",
                        how_ended(&r)
                    ));
                    break;
                }
                done.push((r, nn, grid_of(&m1, set)));
                done.len() - 1
            }
        };
        // its error from the nearest coarser grid (the closest pair: the
        // coarser one of a wide pair may be outside the asymptotic range)
        let Some((near, s)) = done
            .iter()
            .enumerate()
            .map(|(j, (_, n, _))| (j, ratio(n, &done[next].1).0))
            .filter(|&(_, s)| s > 1.0)
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        let k = 1.0 / (s.powf(p) - 1.0);
        sp.columns = columns(&done[next].0, &done[near].0, k);
        sp.achieved = largest(&sp.columns);
        sp.method = format!(
            "{}; raised (interval ratio {s:.3} to the nearest coarser grid run): error of the \
             raised grid = max_t |difference| × {k:.3}",
            sp.method
        );
        sp.raised = true;
        for (li, (_, n)) in sp.links.iter_mut().zip(&done[next].1) {
            li.after = *n;
        }
        out = next;
    }
    if sp.raised {
        let (result, _, grid) = done.swap_remove(out);
        run.result = result;
        run.grid = grid;
    }
    Ok(attach(run, sp))
}

/// `run` with `sp` in its report and added to the stated total.
fn attach(mut run: AccuracyRun, sp: SpatialReport) -> AccuracyRun {
    add(&mut run.report, &sp);
    run.report.spatial = Some(sp);
    run
}

fn add(rep: &mut AccuracyReport, sp: &SpatialReport) {
    for c in rep.columns.iter_mut() {
        if let Some(s) = sp.columns.iter().find(|s| s.column == c.column) {
            c.abs += s.abs;
            c.rel += s.rel;
        }
    }
    if !sp.columns.is_empty() {
        rep.achieved = rep.columns.iter().map(|c| c.rel).fold(0.0f64, f64::max);
    }
    rep.met = rep.met && rep.achieved <= rep.requested;
    rep.evaluations += sp.evaluations;
    if rep.note.is_none() {
        rep.note = if let Some(n) = &sp.note {
            Some(n.clone())
        } else if !rep.met {
            Some(format!(
                "the time steps' {:.2e} and the grid's {:.2e} together exceed the request",
                sp.temporal, sp.achieved
            ))
        } else {
            None
        };
    }
}
