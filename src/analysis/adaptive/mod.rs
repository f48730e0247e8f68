//! Adaptive time steps: a local error estimate per step, a step-size
//! controller with rejection, and the time loop that uses them.
//!
//! Stage: sim (no I/O). Reuses the engine's stepping ([`Engine::step_to`],
//! any step size: the Newmark history `z, ż, z̈, X` does not depend on Δt,
//! the step's coefficients are recomputed from it on every step) and undoes
//! a rejected step from an [`Snapshot`].
//!
//! ## The estimate (Zienkiewicz & Xie 1991)
//! Newmark's displacement update `z₁ = z₀ + Δt ż₀ + Δt²((½ − β) z̈₀ + β z̈₁)`
//! differs from the Taylor series of the exact motion by
//! `(β − 1/6) Δt³ z⃛ + O(Δt⁴)`; with `z⃛ ≈ (z̈₁ − z̈₀)/Δt` the local error
//! of a node's position is
//!
//! ```text
//! e = |β − 1/6| Δt² |z̈_{n+1} − z̈_n|        [m]
//! ```
//!
//! evaluated at every node of every link (`x` and `y`). The generalized-α
//! and energy–momentum steps use the same update with their own `β`, and
//! the first step after a released preload that of Newmark `(½, 1)`.
//! By default `z⃛` is taken over the last two steps,
//! `(z̈_{n+1} − z̈_{n−1}) / (Δt_n + Δt_{n−1})` ([`local_error_two_step`]):
//! the same for a smooth motion, blind to the step-to-step alternation of
//! a mode the step does not resolve. The one-step difference sees that
//! alternation at any step size (`e` independent of `Δt`): on the
//! slider-crank (trapezoidal rule) it held `e ≈ 6e-8 L` from 1.9 ms down
//! to 0.12 ms, so a tolerance below it drove the steps to the minimum.
//!
//! ## The controller (error per step)
//! A step is accepted when `r = max e / (tol · L) ≤ 1` (`L` the longest
//! link). Since `e ∝ Δt³`, the steps scale as `tol^⅓` and the global error
//! (second order) as `tol^⅔`. Per step, not per unit step: a mode left
//! unresolved by a step (`ωΔt ≳ 1`) shows an estimate of the order of its
//! amplitude, which bounds its global error too, so modes below the
//! tolerance do not force small steps (per unit step, the released rod's
//! highest modes held the steps at 0.2 ms for any tolerance). The next
//! step is `Δt · clamp(safety · r^(−⅓), shrink, grow)`; no growth right
//! after a rejection ([`Controller`] also offers the error per unit step
//! and a PI controller: on the four-bar both took more steps for the same
//! error, the PI controller cut the rod's rejections 3× for no net gain,
//! BENCHMARKS.md). Within 20 accepted steps after a rejection, a
//! proposal within ×0.9…×1.3 of the step keeps the step
//! ([`Controller::hold`]): the controller stops chasing the released rod's
//! highest modes, and equal steps reuse the last step's factors. A step of
//! a new size is predicted by the quadratic through the last three states
//! at their own times.
//!
//! The release step of a preload is not estimated (its jump in
//! acceleration is physical: a delta at the loaded end); when the step
//! after it needs less than half its size, the run restarts from `t = 0`
//! with the release step at that size. A Newton failure rejects the step
//! and quarters it; below [`AdaptiveSettings::dt_min`] the run fails as a
//! fixed-step run does (the time and the residual named). Every
//! `piecewise` boundary, ramp end and table point of a load or drive is a
//! step boundary.
//!
//! ## Reference
//! Zienkiewicz, O. C., Xie, Y. M. (1991), Earthquake Eng. Struct. Dyn. 20,
//! 871–887.

use crate::analysis::failure::{self, SetupError, Solve};
use crate::analysis::transient::engine::{Engine, Sizing};
use crate::analysis::transient::{self, Observer, PeakTracker, RunOptions, SimResult};
use crate::model::{JointKind, Load, Mechanism, Profile};
use crate::numerics::scheme::PointHistory;
use serde::Serialize;

mod hooks;
pub use hooks::Snapshot;

/// Step-size limits and the local tolerance of an adaptive run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Local tolerance `tol` \[-\]: the local error of a step relative to
    /// the longest link (module doc).
    pub tol: f64,
    /// First step \[s\].
    pub dt_first: f64,
    /// Largest step \[s\].
    pub dt_max: f64,
    /// Smallest step \[s\]: a step that must be smaller fails the run.
    pub dt_min: f64,
    /// Step the node floor is sized for \[s\] ([`Engine::sized`]).
    pub size_nodes: f64,
    /// Step the shooting segments are sized for \[s\].
    pub size_segments: f64,
    /// `Some(dt)`: defect-form links on their requested intervals, raised
    /// only to the λ-floor of the step `dt` \[s\] and not rounded to the
    /// segments ([`Sizing::requested`]; accuracy runs, whose spatial stage
    /// checks the grid). `None` in [`AdaptiveSettings::new`].
    pub requested_grid: Option<f64>,
    /// The step-size controller.
    pub controller: Controller,
    /// Predict each step by the quadratic through the last three states
    /// at their times (else linear after a change of step size).
    pub variable_predictor: bool,
    /// Estimate `z⃛` over the last two steps ([`local_error_two_step`]),
    /// blind to an unresolved mode's step-to-step alternation (else over
    /// the last step, [`local_error`]).
    pub two_step_estimate: bool,
}

/// The shooting segments of an adaptive run are sized for
/// `dt_max / SEGMENT_RANGE` (then [`crate::analysis::transient::engine::SEGMENT_HALVINGS`] more
/// halvings): steps down to `dt_max / MIN_STEP_RANGE` keep the growth per
/// segment within its design value (sized for `dt_max / 4` only, the
/// released rod's Newton failed at `dt_max / 64`).
pub const SEGMENT_RANGE: f64 = 16.0;

/// The node floor of an adaptive run is sized for `dt_max / NODE_RANGE`:
/// collocation intervals sized for `dt_max` did not converge below
/// `dt_max / 64` (coupler of the four-bar, the released rod).
pub const NODE_RANGE: f64 = 4.0;

/// Restarts of a released run with a smaller release step.
const MAX_RESTARTS: usize = 8;

/// `dt_max / dt_min` of [`AdaptiveSettings::new`].
pub const MIN_STEP_RANGE: f64 = 64.0;

impl AdaptiveSettings {
    /// Settings for tolerance `tol` with the model's `step` as first and
    /// largest step.
    pub fn new(m: &Mechanism, tol: f64) -> Self {
        let dt_max = m.sim.step.min(m.sim.duration.max(f64::MIN_POSITIVE));
        AdaptiveSettings {
            tol,
            dt_first: dt_max,
            dt_max,
            dt_min: dt_max / MIN_STEP_RANGE,
            size_nodes: dt_max / NODE_RANGE,
            size_segments: dt_max / SEGMENT_RANGE,
            requested_grid: None,
            controller: Controller::default(),
            variable_predictor: true,
            two_step_estimate: true,
        }
    }

    /// How the runs of `self` size their grid.
    pub fn sizing(&self) -> Sizing {
        Sizing {
            dt_nodes: self.size_nodes,
            dt_segments: self.size_segments,
            requested: self.requested_grid,
        }
    }

    /// Fixed steps `dt` on the grid of `self` (every step accepted): the
    /// reference runs of the accuracy tests and benchmarks.
    pub fn fixed(&self, dt: f64) -> Self {
        AdaptiveSettings {
            tol: f64::INFINITY,
            dt_first: dt,
            dt_max: dt,
            dt_min: dt,
            ..*self
        }
    }
}

/// The step-size controller.
///
/// The error ratio of a step `Δt` is `r = e / (tol · L) · (dt_max / Δt)^θ`
/// (`θ = 0`: error per step; `θ = 1`: error per unit step, relative to
/// the largest step), so `r ∝ Δt^k` with `k = 3 − θ`. The next step is
/// `Δt · clamp(safety · r_n^(−k_I/k) · (r_{n−1}/r_n)^(k_P/k), shrink, grow)`
/// (Gustafsson's PI controller; `k_P = 0` the plain one), the proportional
/// term only after an accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    /// Factor on the optimal step \[-\].
    pub safety: f64,
    /// Largest growth of one step \[-\].
    pub grow: f64,
    /// Smallest factor of a step after a rejection \[-\].
    pub shrink: f64,
    /// Weight `θ ∈ [0, 1]` of the error per unit step \[-\].
    pub unit_step: f64,
    /// Integral gain `k_I` \[-\].
    pub k_i: f64,
    /// Proportional gain `k_P` \[-\].
    pub k_p: f64,
    /// Dead band `[lo, hi]` of the step ratio \[-\]: after an accepted
    /// step, a proposed step within `lo·Δt … hi·Δt` keeps `Δt` unchanged
    /// ([`Controller::hold`]), so that the next step may start from the
    /// last step's factors (the defect form's carried chord, valid at an
    /// unchanged step only). `[1, 1]`: no band. Default `[0.9, 1.3]` with
    /// [`Controller::hold_window`] 20: the released rod's request 1.93 →
    /// 1.39× (1e-2) and 1.96 → 1.73× (3e-3) the fixed step's instructions
    /// at equal error, the four-bar unchanged (1.78, 1.01); always on, the
    /// band cost the four-bar 20–60 % (BENCHMARKS.md).
    pub hold: [f64; 2],
    /// When positive, the dead band applies only within this many
    /// accepted steps after a rejected one (where the controller
    /// oscillates) \[-\]; 0: always.
    pub hold_window: usize,
}

impl Default for Controller {
    fn default() -> Self {
        Controller {
            safety: 0.85,
            grow: 2.0,
            shrink: 0.2,
            unit_step: 0.0,
            k_i: 1.0,
            k_p: 0.0,
            hold: [0.9, 1.3],
            hold_window: 20,
        }
    }
}

impl Controller {
    /// The error ratio of a step `dt` with local error `e` against the
    /// bound `bound` (`tol · L`) and the largest step `dt_max`.
    pub fn ratio(&self, e: f64, bound: f64, dt: f64, dt_max: f64) -> f64 {
        if self.unit_step == 0.0 {
            e / bound
        } else {
            e / bound * (dt_max / dt).powf(self.unit_step)
        }
    }

    /// The next step after a step `dt` with error ratio `r` (accept when
    /// `r ≤ 1`); `may_grow` false right after a rejection.
    pub fn next(&self, dt: f64, r: f64, may_grow: bool) -> f64 {
        self.next_pi(dt, r, None, may_grow)
    }

    /// The step after an accepted step `dt` whose controller proposes
    /// `proposed`: `dt` itself when `proposed / dt` lies in the dead band
    /// [`Controller::hold`] (with `lo ≥ safety`, a kept step's error ratio
    /// was at most `(safety / lo)³ ≤ 1`: it was accepted with margin).
    pub fn hold(&self, dt: f64, proposed: f64) -> f64 {
        let f = proposed / dt;
        if f >= self.hold[0] && f <= self.hold[1] {
            dt
        } else {
            proposed
        }
    }

    /// As [`Controller::next`], with the ratio `r_prev` of the last
    /// accepted step before it (the PI controller's memory; `None` after a
    /// rejection or at the start).
    pub fn next_pi(&self, dt: f64, r: f64, r_prev: Option<f64>, may_grow: bool) -> f64 {
        let k = 3.0 - self.unit_step;
        let f = if r > 0.0 {
            let p = match r_prev {
                Some(rp) if rp > 0.0 && self.k_p != 0.0 => (rp / r).powf(self.k_p / k),
                _ => 1.0,
            };
            self.safety * r.powf(-self.k_i / k) * p
        } else {
            self.grow
        };
        let hi = if may_grow { self.grow } else { 1.0 };
        dt * f.clamp(self.shrink, hi)
    }
}

/// Step statistics of an adaptive run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (error too large or Newton failed).
    pub rejected: usize,
    /// Of the rejected, those whose Newton solve failed.
    pub newton_rejected: usize,
    /// Smallest accepted step \[s\].
    pub smallest: f64,
    /// Largest accepted step \[s\].
    pub largest: f64,
    /// Steps accepted above the tolerance because they were at the
    /// smallest step.
    pub at_minimum: usize,
}

/// An adaptive run's result and its steps.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveResult {
    /// Rows at the accepted steps.
    pub result: SimResult,
    /// Step statistics.
    pub steps: StepStats,
}

/// Zienkiewicz–Xie local error \[m\] of the step from `before` to the
/// engine's state, with Newmark `beta` and step `dt`: the largest
/// `|β − 1/6| Δt² |z̈_{n+1} − z̈_n|` over the nodes' `x` and `y`.
pub fn local_error(before: &Snapshot, eng: &Engine<'_>, beta: f64, dt: f64) -> f64 {
    let k = (beta - 1.0 / 6.0).abs() * dt * dt;
    let mut e = 0.0f64;
    for (a, b) in before.node_history().iter().zip(eng.node_history()) {
        for (p, q) in a.iter().zip(b) {
            for c in 0..2 {
                e = e.max((q[c].a - p[c].a).abs());
            }
        }
    }
    k * e
}

/// As [`local_error`] with `z⃛ ≈ (z̈_{n+1} − z̈_{n−1}) / (Δt + Δt_back)`:
/// `back` the node history one accepted step before `before` and
/// `dt_back` that step's size. Second order as the one-step difference for
/// a smooth motion, it cancels the step-to-step alternation `(+A, −A, …)`
/// of a mode the step does not resolve (trapezoidal rule: no decay; the
/// one-step difference sees `2A` at any step, a floor the controller
/// chases down to the minimum step).
pub fn local_error_two_step(
    back: &[Vec<[PointHistory; 2]>],
    dt_back: f64,
    eng: &Engine<'_>,
    beta: f64,
    dt: f64,
) -> f64 {
    let k = (beta - 1.0 / 6.0).abs() * dt * dt * dt / (dt + dt_back);
    let mut e = 0.0f64;
    for (a, b) in back.iter().zip(eng.node_history()) {
        for (p, q) in a.iter().zip(b) {
            for c in 0..2 {
                e = e.max((q[c].a - p[c].a).abs());
            }
        }
    }
    k * e
}

/// Times in `(0, duration)` where a load or drive profile has a kink or a
/// jump (`piecewise` boundaries, ramp ends, table points), sorted, unique.
pub fn breakpoints(m: &Mechanism) -> Vec<f64> {
    let mut out = Vec::new();
    let mut add = |p: &Profile| match p {
        Profile::Piecewise(pieces) => {
            for pc in pieces {
                out.push(pc.from);
                out.push(pc.to);
            }
        }
        Profile::Ramp { t0, t1, .. } => {
            out.push(*t0);
            out.push(*t1);
        }
        Profile::Table(points) => out.extend(points.iter().map(|p| p.0)),
        Profile::Constant(_) | Profile::Expr(_) | Profile::Sine { .. } => {}
    };
    for l in &m.loads {
        match l {
            Load::Torque { value, .. } => add(value),
            Load::Force { fx, fy, .. } => {
                add(fx);
                add(fy);
            }
        }
    }
    for j in &m.joints {
        if let JointKind::GroundClamp { rotation, .. } = &j.kind {
            add(rotation);
        }
    }
    let d = m.sim.duration;
    out.retain(|t| t.is_finite() && *t > 0.0 && *t < d * (1.0 - 1e-12));
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * d);
    out
}

/// Simulate `mech` with adaptive steps: rows at the accepted steps. As
/// [`crate::analysis::transient::run`] otherwise (a failure is in [`SimResult::failure`]; shapes
/// every `opts.shapes_every` accepted steps).
pub fn run(
    mech: &Mechanism,
    opts: &RunOptions,
    set: &AdaptiveSettings,
    observer: &mut dyn Observer,
) -> Result<AdaptiveResult, SetupError> {
    let mut eng = Engine::sized(mech, set.sizing())?;
    eng.variable_predictor = set.variable_predictor;
    let mut steps = StepStats {
        smallest: f64::INFINITY,
        ..StepStats::default()
    };
    let (mut res, mut peaks) = match transient::begin(&mut eng, mech, opts) {
        Ok(started) => started,
        Err(failed) => {
            return Ok(AdaptiveResult {
                result: *failed,
                steps: finish(steps),
            })
        }
    };
    let duration = mech.sim.duration;
    let bps = breakpoints(mech);
    let length = mech
        .links
        .iter()
        .map(|l| l.length)
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let ctl = set.controller;
    let mut r_prev: Option<f64> = None;
    let scheme_beta = eng.scheme_params().beta;
    let mut dt = set.dt_first.min(set.dt_max);
    let mut may_grow = true;
    // accepted steps since the last rejection (the dead band's window)
    let mut since_reject = usize::MAX / 2;
    let end_tol = 1e-9 * set.dt_min;
    // A released preload: the release step is not estimated (its jump in
    // acceleration is physical); the step after it is, and when that step
    // needs less than half the release step, the run restarts with the
    // release step at that size.
    let start = eng.release_pending().then(|| eng.snapshot());
    let mut release_dt = dt;
    let mut restarts = 0;
    // node history one accepted step back and that step's size
    let mut back: Option<(Vec<Vec<[PointHistory; 2]>>, f64)> = None;
    while eng.t < duration - end_tol {
        let t0 = eng.t;
        // the next boundary: a breakpoint or the end
        let next_bp = bps
            .iter()
            .copied()
            .find(|&b| b > t0 + end_tol)
            .unwrap_or(duration);
        let mut t1 = t0 + dt;
        if t1 >= next_bp - 0.1 * dt {
            t1 = next_bp;
        } else if t1 > next_bp - dt {
            // two near-equal steps to the boundary, not a sliver
            t1 = t0 + 0.5 * (next_bp - t0);
        }
        let h = t1 - t0;
        let releasing = eng.release_pending();
        let before = eng.snapshot();
        match eng.step_to(t1) {
            Ok(_) => {
                let r = if releasing {
                    release_dt = h;
                    1.0
                } else {
                    let e = match back.as_ref().filter(|_| set.two_step_estimate) {
                        Some((nh, hb)) => local_error_two_step(nh, *hb, &eng, scheme_beta, h),
                        None => local_error(&before, &eng, scheme_beta, h),
                    };
                    ctl.ratio(e, set.tol * length, h, set.dt_max)
                };
                if r > 1.0 && h > set.dt_min * (1.0 + 1e-9) {
                    eng.restore(before);
                    eng.stats.steps -= 1;
                    steps.rejected += 1;
                    since_reject = 0;
                    dt = ctl.next(h, r, false).max(set.dt_min);
                    may_grow = false;
                    r_prev = None;
                    if let Some(s0) = start.as_ref().filter(|_| steps.accepted == 1) {
                        if dt < 0.5 * release_dt && restarts < MAX_RESTARTS {
                            restarts += 1;
                            eng.restore(s0.clone());
                            res.times.truncate(1);
                            res.rows.truncate(1);
                            res.rates.truncate(1);
                            res.shapes.truncate(1);
                            steps.accepted = 0;
                            steps.smallest = f64::INFINITY;
                            steps.largest = 0.0;
                            peaks = PeakTracker::new(mech);
                            peaks.record(&eng);
                            back = None;
                        }
                    }
                    continue;
                }
                steps.accepted += 1;
                if r > 1.0 {
                    steps.at_minimum += 1;
                }
                steps.smallest = steps.smallest.min(h);
                steps.largest = steps.largest.max(h);
                transient::record(&mut res, &eng);
                peaks.record(&eng);
                let done = eng.t >= duration - end_tol;
                if let Some(k) = opts.shapes_every {
                    if k > 0 && (steps.accepted.is_multiple_of(k) || done) {
                        transient::record_shape(&mut res, &eng);
                    }
                }
                let proposed = ctl.next_pi(h, r, r_prev, may_grow);
                let banded = ctl.hold_window == 0 || since_reject < ctl.hold_window;
                since_reject += 1;
                dt = if releasing || !banded {
                    proposed
                } else {
                    ctl.hold(h, proposed)
                }
                .min(set.dt_max)
                .max(set.dt_min);
                may_grow = true;
                r_prev = (!releasing).then_some(r);
                // the release step's jump in acceleration is physical
                back =
                    (set.two_step_estimate && !releasing).then(|| (before.into_node_history(), h));
                let total = estimate_total(steps.accepted, eng.t, duration);
                if observer.on_step(steps.accepted, total, eng.t).is_break() {
                    res.interrupted = true;
                    break;
                }
            }
            Err(rep) => {
                eng.restore(before);
                if h <= set.dt_min * (1.0 + 1e-9) {
                    let worst = eng.residual_entry(rep.worst);
                    let at = Solve::Step {
                        t: t1,
                        step: steps.accepted + 1,
                    };
                    let mut f = failure::record(&eng, at, &rep, worst);
                    f.hint = format!(
                        "the adaptive step reached its minimum ({:.3e} s) here; {}",
                        set.dt_min, f.hint
                    );
                    res.failure = Some(f);
                    break;
                }
                steps.rejected += 1;
                steps.newton_rejected += 1;
                dt = (0.25 * h).max(set.dt_min);
                may_grow = false;
                r_prev = None;
            }
        }
    }
    res.stats = eng.stats;
    res.peak_stress = peaks.finish();
    Ok(AdaptiveResult {
        result: res,
        steps: finish(steps),
    })
}

/// `smallest` is 0 for a run without accepted steps.
fn finish(mut s: StepStats) -> StepStats {
    if !s.smallest.is_finite() {
        s.smallest = 0.0;
    }
    s
}

/// Steps to the end at the mean rate so far (progress display only).
fn estimate_total(done: usize, t: f64, duration: f64) -> usize {
    if t > 0.0 {
        ((done as f64 * duration / t).ceil() as usize).max(done)
    } else {
        done
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_shrinks_on_rejection_and_grows_within_limits() {
        let c = Controller::default();
        // r = 8: optimal factor ½, times safety
        assert!((c.next(1.0, 8.0, true) - 0.5 * c.safety).abs() < 1e-15);
        // tiny error: growth capped
        assert!((c.next(1.0, 1e-12, true) - c.grow).abs() < 1e-15);
        assert!((c.next(1.0, 1e-12, false) - 1.0).abs() < 1e-15);
        // huge error: shrink floor
        assert!((c.next(1.0, 1e6, true) - c.shrink).abs() < 1e-15);
    }

    #[test]
    fn dead_band_keeps_the_step_and_only_inside_it() {
        let c = Controller {
            hold: [0.9, 1.3],
            ..Controller::default()
        };
        // proposed within ×0.9 … ×1.3 of the step: the step kept, bit for bit
        assert_eq!(c.hold(1e-3, 0.91e-3).to_bits(), 1e-3f64.to_bits());
        assert_eq!(c.hold(1e-3, 1.25e-3).to_bits(), 1e-3f64.to_bits());
        // outside: the proposal
        assert_eq!(c.hold(1e-3, 0.85e-3).to_bits(), 0.85e-3f64.to_bits());
        assert_eq!(c.hold(1e-3, 1.4e-3).to_bits(), 1.4e-3f64.to_bits());
        // a kept step had r ≤ (safety / lo)³ < 1: accepted with margin
        let r_kept = (c.safety / c.hold[0]).powi(3);
        assert!(r_kept < 1.0);
        assert!((c.next(1.0, r_kept, true) - 0.9).abs() < 1e-12);
        // no band when [1, 1]
        let d = Controller {
            hold: [1.0, 1.0],
            ..Controller::default()
        };
        assert_eq!(d.hold(1e-3, 1.1e-3).to_bits(), 1.1e-3f64.to_bits());
    }

    #[test]
    fn pi_controller_follows_the_trend_of_the_error() {
        let c = Controller {
            k_i: 0.7,
            k_p: 0.4,
            ..Controller::default()
        };
        // a steady error: the integral term alone, safety · r^(−0.7/3)
        let steady = c.next_pi(1.0, 0.5, Some(0.5), true);
        assert!((steady - c.safety * 0.5f64.powf(-0.7 / 3.0)).abs() < 1e-15);
        // a falling error grows the step more, a rising one less
        assert!(c.next_pi(1.0, 0.5, Some(1.0), true) > steady);
        assert!(c.next_pi(1.0, 0.5, Some(0.25), true) < steady);
        // per unit step (θ = 1): r ∝ Δt², the exponent ½
        let u = Controller {
            unit_step: 1.0,
            ..Controller::default()
        };
        assert!((u.next(1.0, 4.0, true) - 0.5 * u.safety).abs() < 1e-15);
        assert!((u.ratio(1.0, 2.0, 0.25, 1.0) - 2.0).abs() < 1e-15);
    }
}
