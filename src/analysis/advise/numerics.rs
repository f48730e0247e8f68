//! The numerical error of the file's run, each part from one more run and
//! Richardson's formula (no refined runs: those cost twice a run each).
//!
//! With the other run at `s` times the file's step (or interval length)
//! and a leading error `C hᵖ`, `f_s − f = C hᵖ (sᵖ − 1)`, so the file's
//! run's error is `|f − f_s| / |sᵖ − 1|`:
//!
//! - step: `s = 1.5` ([`STEP_RATIO`]), `p` the scheme's order (2): the
//!   difference over 1.25 (2/3 of the steps). If that run fails (a step
//!   too long for the motion), the step halved instead (`s = ½`: × 4/3).
//!   The other run sizes its own grid for its step, as any run does.
//! - nodes: every flexible link's intervals halved as requested (each
//!   link's floor then raises some: the four-bar's coupler 24 → 18), `s`
//!   the smallest ratio among the links coarsened (the largest factor),
//!   `p = 4` (RK4 and Hermite–Simpson collocation); where no link can be
//!   coarsened, the intervals doubled (`s = ½`: × 16/15).
//!
//! A check's run stops once its estimate exceeds every item's change (not
//! with `--full`): the numerical error is then above each of them whatever
//! the rest of the run, so no item's comparison with it can change; the
//! estimate up to there is a lower bound (`stopped_at`). On the four-bar
//! the step check stops at the snap-through (0.345 s of 1.5 s).
//!
//! Outside the asymptotic range (the four-bar's snap-through at 5 ms) the
//! estimate is rough; measured against converged runs in `tests/advise.rs`.

use super::{change, failure_words, ratio, to_map, Numerical};
use crate::analysis::study::scheme_order;
use crate::analysis::transient::{self, SimResult};
use crate::model::{Mechanism, Theory};

use super::runner::Outcome;

/// The step of the other run over the file's step.
pub const STEP_RATIO: f64 = 1.5;

/// Spatial order of the integrators (RK4, Hermite–Simpson).
pub const SPACE_ORDER: f64 = 4.0;

/// One numerical check: the other run's model and how its change scales to
/// the file's run's error.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Check {
    pub setting: &'static str,
    pub current: String,
    pub alternative: String,
    pub mech: Mechanism,
    pub factor: f64,
    pub order: f64,
}

fn ms(dt: f64) -> String {
    format!("{} ms", dt * 1e3)
}

/// The step check at `s` times the file's step.
pub(super) fn step_check(m: &Mechanism, s: f64) -> Check {
    let p = scheme_order(&m.sim.scheme);
    let mut other = m.clone();
    other.sim.step = m.sim.step * s;
    Check {
        setting: "step",
        current: ms(m.sim.step),
        alternative: ms(other.sim.step),
        mech: other,
        factor: 1.0 / (s.powf(p) - 1.0).abs(),
        order: p,
    }
}

/// The grid check: coarser where a link can be coarsened, else finer.
pub(super) fn grid_check(m: &Mechanism) -> Check {
    let grid = transient::grid(m);
    let with = |k: fn(usize) -> usize| {
        let mut o = m.clone();
        for (l, g) in o.links.iter_mut().zip(&grid) {
            if l.fidelity.theory != Theory::Rigid {
                l.nodes = Some(k(g.intervals).max(1) as u32);
            }
        }
        let now = transient::grid(&o);
        (o, now)
    };
    let (mut other, mut now) = with(|n| n / 2);
    // interval length over the file's, per flexible link changed
    let lengths = |now: &[transient::LinkGrid]| -> Vec<f64> {
        grid.iter()
            .zip(now)
            .zip(&m.links)
            .filter(|((a, b), l)| l.fidelity.theory != Theory::Rigid && a.intervals != b.intervals)
            .map(|((a, b), _)| a.intervals as f64 / b.intervals as f64)
            .collect()
    };
    let mut s = lengths(&now).into_iter().fold(f64::INFINITY, f64::min);
    if !s.is_finite() {
        (other, now) = with(|n| 2 * n);
        s = lengths(&now).into_iter().fold(0.5f64, f64::max);
    }
    let words = |g: &[transient::LinkGrid]| -> String {
        g.iter()
            .zip(&m.links)
            .filter(|(_, l)| l.fidelity.theory != Theory::Rigid)
            .map(|(g, _)| format!("{} {}", g.link, g.intervals))
            .collect::<Vec<_>>()
            .join(", ")
    };
    Check {
        setting: "nodes",
        current: words(&grid),
        alternative: words(&now),
        mech: other,
        factor: 1.0 / (s.powf(SPACE_ORDER) - 1.0).abs(),
        order: SPACE_ORDER,
    }
}

/// The checks of `m` as first run: the step at [`STEP_RATIO`], the grid.
pub(super) fn checks(m: &Mechanism) -> Vec<Check> {
    vec![step_check(m, STEP_RATIO), grid_check(m)]
}

/// Whether a check's run failed (then the step check is redone at ½); a
/// run stopped by its [`super::Stop`] did not.
pub(super) fn failed(o: &Outcome) -> bool {
    let stopped = o.stopped_at.is_some();
    !matches!(&o.result, Ok(r) if r.failure.is_none() && (stopped || !r.interrupted))
}

/// The estimate of `c` from its run `o` against the file's run `base`.
pub(super) fn estimate(c: &Check, o: &Outcome, base: &SimResult, base_wall: f64) -> Numerical {
    let ch = o.result.as_ref().ok().and_then(|r| change(r, base));
    let mut est = ch.as_ref().map(to_map).unwrap_or_default();
    for v in est.values_mut() {
        *v *= c.factor;
    }
    let largest = est
        .iter()
        .fold(None, |best: Option<(&String, f64)>, (k, &v)| match best {
            Some((_, b)) if b >= v => best,
            _ => Some((k, v)),
        });
    Numerical {
        setting: c.setting,
        current: c.current.clone(),
        alternative: c.alternative.clone(),
        largest: largest.map(|l| l.0.clone()),
        max_change: largest.map(|l| l.1),
        change: est,
        factor: c.factor,
        order: c.order,
        cost_ratio: ratio(o.wall, base_wall),
        failure: failure_words(&o.result),
        stopped_at: o.stopped_at,
    }
}
