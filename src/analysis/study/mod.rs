//! The speed/accuracy study: run one mechanism over a ladder of settings
//! (time step, nodes, shooting segments, scheme), measure each run's error
//! against the finest run and by Richardson extrapolation, and find the
//! Pareto front of error against cost.
//!
//! Stage: study analysis (above [`crate::analysis::transient`]). No I/O and no clock: the caller passes a
//! clock closure returning seconds (the CLI and the benchmark read a real
//! clock; tests may pass a fake one), and every run also reports its work
//! counters ([`crate::analysis::transient::SimStats`]).
//!
//! ## Error measures
//!
//! For a probe column `f` and a reference column `g` (the finest successful
//! run, cubic-interpolated onto the coarser run's times):
//!
//! ```text
//! abs error  = max_t |f(t) − g(t)|                      (SI units of the column)
//! rel error  = abs error / max_t |g(t)|                  (peak-normalised)
//! ```
//!
//! (the peak floored at 1e-6 of the largest peak among columns of the same
//! unit, so a column that stays at round-off does not divide by ~0).
//!
//! A run's error is the largest relative error over its probe columns (the
//! energy columns are diagnostics and are not counted).
//!
//! Richardson (three levels `h, h/r, h/r²` of one parameter, the others
//! fixed): with `d₁ = ‖f_h − f_{h/r}‖`, `d₂ = ‖f_{h/r} − f_{h/r²}‖`, the
//! observed order is `p = log(d₁/d₂)/log r` and the finest level's error is
//! about `d₂/(r^p − 1)`.
//!
//! ## Reference
//! Richardson, L. F. (1911), Phil. Trans. R. Soc. A 210, 307–357;
//! Roache, P. J. (1998), *Verification and Validation in Computational
//! Science and Engineering*, Hermosa, ch. 5 (observed order of accuracy).

use crate::analysis::failure::SetupError;
use crate::analysis::transient::{self, RunOptions, SimResult, SimStats};
use crate::model::{Mechanism, Scheme, Theory};
use serde::Serialize;

mod estimate;
mod ladder;
mod measure;
mod report;

pub use estimate::{estimate_error, estimate_error_with, scheme_order, ErrorEstimate, ProbeError};
use ladder::fmt_g;
pub use ladder::{discretisation, scheme_label, Ladder, Setting, TRAPEZOIDAL};
use measure::difference;
pub use measure::{
    column_errors, extrapolate, interpolate, probe_columns, richardson, scales, ColumnError,
};
pub use report::{to_csv, to_table};

/// One run of the ladder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// Its setting.
    pub setting: Setting,
    /// Wall time from the caller's clock \[s\].
    pub wall: f64,
    /// Work counters.
    pub stats: SimStats,
    /// Shooting segments actually used, summed over links.
    pub segments_used: usize,
    /// RK4 intervals actually used, summed over links.
    pub intervals_used: usize,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
    /// Per probe column, error against the reference (`None` for a failed
    /// run or the reference itself).
    pub errors: Vec<Option<ColumnError>>,
    /// Largest relative error over the probe columns (`None` if unknown).
    pub error: Option<f64>,
    /// True for the run used as the reference.
    pub is_reference: bool,
}

/// Richardson estimate along one parameter for one column.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Richardson {
    /// `"step"` or `"nodes"`.
    pub parameter: &'static str,
    /// Column name.
    pub column: String,
    /// The three levels (Δt in s, or RK4 intervals used), coarse to fine.
    pub levels: [f64; 3],
    /// Refinement ratio `r` between levels.
    pub ratio: f64,
    /// Observed order `p` (`None` when the differences do not shrink, or
    /// are at round-off).
    pub order: Option<f64>,
    /// Estimated error of the finest level (same units as the column;
    /// `None` without an order).
    pub error_estimate: Option<f64>,
    /// `max_t |f_h − f_{h/r}|` and `max_t |f_{h/r} − f_{h/r²}|`.
    pub differences: [f64; 2],
}

/// The result of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// Probe columns (names) the errors refer to, in order.
    pub columns: Vec<String>,
    /// Every run, in ladder order.
    pub runs: Vec<RunRecord>,
    /// Index of the reference run in `runs`.
    pub reference: usize,
    /// Richardson estimates found in the ladder.
    pub richardson: Vec<Richardson>,
    /// Indices of the Pareto-optimal runs (error vs wall time), cheapest
    /// first; the reference is not a candidate.
    pub pareto: Vec<usize>,
}

impl Study {
    /// The cheapest (by wall time) successful run whose error is at most
    /// `tol` (relative).
    pub fn cheapest(&self, tol: f64) -> Option<&RunRecord> {
        self.runs
            .iter()
            .filter(|r| r.error.is_some_and(|e| e <= tol))
            .min_by(|a, b| a.wall.total_cmp(&b.wall))
    }
}

/// Why a study could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// The mechanism cannot be set up.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// No run of the ladder completed, so there is nothing to compare with.
    #[error("no run of the ladder completed; first failure: {0}")]
    NoReference(String),
    /// The ladder is empty.
    #[error("the ladder has no settings")]
    EmptyLadder,
}

/// Run `m` at every setting of `ladder`; `clock` returns seconds (any
/// origin), read just before and after each run.
pub fn study(
    m: &Mechanism,
    ladder: &Ladder,
    clock: &mut dyn FnMut() -> f64,
    observer: &mut dyn FnMut(usize, &RunRecord),
) -> Result<Study, StudyError> {
    if ladder.settings.is_empty() {
        return Err(StudyError::EmptyLadder);
    }
    let mut results = Vec::with_capacity(ladder.settings.len());
    let mut runs = Vec::with_capacity(ladder.settings.len());
    for (i, s) in ladder.settings.iter().enumerate() {
        let mi = s.apply(m);
        let t0 = clock();
        let r = transient::run(&mi, &RunOptions::default(), &mut ())?;
        let wall = clock() - t0;
        let failure = r.failure.as_ref().map(|f| {
            format!(
                "t = {:.6} s: {}{}",
                f.t,
                f.reason,
                f.worst_residual
                    .as_ref()
                    .map_or(String::new(), |w| format!(" (largest residual: {w})"))
            )
        });
        let (segments_used, intervals_used) = discretisation(&mi);
        let rec = RunRecord {
            setting: *s,
            wall: wall.max(0.0),
            stats: r.stats,
            segments_used,
            intervals_used,
            failure,
            errors: Vec::new(),
            error: None,
            is_reference: false,
        };
        observer(i, &rec);
        runs.push(rec);
        results.push(r);
    }
    // the reference: the finest successful run (smallest step, then most
    // nodes, then the most segments)
    let reference = (0..runs.len())
        .filter(|&i| runs[i].failure.is_none())
        .min_by(|&a, &b| {
            let (sa, sb) = (&runs[a].setting, &runs[b].setting);
            sa.step
                .total_cmp(&sb.step)
                .then(sb.nodes.cmp(&sa.nodes))
                .then(runs[b].segments_used.cmp(&runs[a].segments_used))
        })
        .ok_or_else(|| {
            StudyError::NoReference(
                runs.iter()
                    .find_map(|r| r.failure.clone())
                    .unwrap_or_default(),
            )
        })?;
    let refr = &results[reference];
    let measured = probe_columns(refr);
    let columns: Vec<String> = measured
        .iter()
        .map(|&c| refr.columns[c].name.clone())
        .collect();
    for (i, rec) in runs.iter_mut().enumerate() {
        rec.is_reference = i == reference;
        if i == reference || rec.failure.is_some() {
            rec.errors = vec![None; measured.len()];
            continue;
        }
        let all = column_errors(&results[i], refr);
        rec.errors = measured
            .iter()
            .map(|&c| all.get(c).copied().flatten())
            .collect();
        rec.error = rec
            .errors
            .iter()
            .map(|e| e.map(|e| e.rel))
            .try_fold(0.0f64, |acc, e| e.map(|e| acc.max(e)));
    }
    let richardson = richardson_in(&runs, &results, &measured, &columns);
    let pareto = pareto_front(&runs);
    Ok(Study {
        columns,
        runs,
        reference,
        richardson,
        pareto,
    })
}

/// Indices of the non-dominated runs (less wall time and less error),
/// cheapest first; the reference and failed runs are not candidates.
pub fn pareto_front(runs: &[RunRecord]) -> Vec<usize> {
    let mut c: Vec<usize> = (0..runs.len())
        .filter(|&i| !runs[i].is_reference && runs[i].error.is_some())
        .collect();
    c.sort_by(|&a, &b| {
        runs[a].wall.total_cmp(&runs[b].wall).then(
            runs[a]
                .error
                .unwrap_or(f64::INFINITY)
                .total_cmp(&runs[b].error.unwrap_or(f64::INFINITY)),
        )
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in c {
        let e = runs[i].error.unwrap_or(f64::INFINITY);
        if e < best {
            best = e;
            front.push(i);
        }
    }
    front
}

fn richardson_in(
    runs: &[RunRecord],
    results: &[SimResult],
    measured: &[usize],
    columns: &[String],
) -> Vec<Richardson> {
    let mut out = Vec::new();
    for param in ["step", "nodes"] {
        // families: successful runs equal in everything but `param`
        let key = |s: &Setting| {
            let other = if param == "step" {
                f64::from(s.nodes)
            } else {
                s.step
            };
            (scheme_label(&s.scheme), s.segments, other.to_bits())
        };
        // levels as mesh sizes (finest smallest): Δt, or 1/intervals used
        let level_of = |r: &RunRecord| {
            if param == "step" {
                r.setting.step
            } else {
                1.0 / (r.intervals_used.max(1) as f64)
            }
        };
        let mut families: Vec<(_, Vec<usize>)> = Vec::new();
        for (i, r) in runs.iter().enumerate() {
            if r.failure.is_some() {
                continue;
            }
            let k = key(&r.setting);
            match families.iter_mut().find(|f| f.0 == k) {
                Some(f) => f.1.push(i),
                None => families.push((k, vec![i])),
            }
        }
        for (_, mut fam) in families {
            // finest first
            fam.sort_by(|&a, &b| level_of(&runs[a]).total_cmp(&level_of(&runs[b])));
            fam.dedup_by(|a, b| level_of(&runs[*a]).to_bits() == level_of(&runs[*b]).to_bits());
            // the finest three consecutive levels with a constant ratio
            let Some(w) = fam.windows(3).find(|w| {
                let (c, b, a) = (
                    level_of(&runs[w[0]]),
                    level_of(&runs[w[1]]),
                    level_of(&runs[w[2]]),
                );
                let (r1, r2) = (a / b, b / c);
                r1 > 1.01 && (r1 / r2 - 1.0).abs() < 1e-6
            }) else {
                continue;
            };
            let (c, b, a) = (w[0], w[1], w[2]);
            let lv = |i: usize| {
                if param == "step" {
                    runs[i].setting.step
                } else {
                    runs[i].intervals_used as f64
                }
            };
            let ratio = level_of(&runs[a]) / level_of(&runs[b]);
            let sc = scales(&results[c]);
            for (&k, name) in measured.iter().zip(columns) {
                let (Some(d1), Some(d2)) = (
                    difference(&results[a], &results[b], k),
                    difference(&results[b], &results[c], k),
                ) else {
                    continue;
                };
                // differences at round-off of the column's scale carry no order
                let floor = 1e-10 * sc[k];
                let est = richardson(d1.0, d2.0, ratio, floor);
                out.push(Richardson {
                    parameter: param,
                    column: name.clone(),
                    levels: [lv(a), lv(b), lv(c)],
                    ratio,
                    order: est.map(|e| e.0),
                    error_estimate: est.map(|e| e.1),
                    differences: [d1.0, d2.0],
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::transient::Column;

    fn result(dt: f64, f: impl Fn(f64) -> f64, n: usize) -> SimResult {
        let times: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
        SimResult {
            columns: vec![
                Column {
                    name: "p.x".into(),
                    unit: "m",
                },
                Column {
                    name: "energy.kinetic".into(),
                    unit: "J",
                },
            ],
            rows: times.iter().map(|&t| vec![f(t), 0.0]).collect(),
            times,
            rates: Vec::new(),
            shapes: Vec::new(),
            found_load: None,
            stats: SimStats::default(),
            failure: None,
            interrupted: false,
            peak_stress: Vec::new(),
        }
    }

    #[test]
    fn interpolation_is_exact_for_cubics() {
        let f = |t: f64| 1.0 + t - 2.0 * t * t + 0.5 * t * t * t;
        let r = result(0.1, f, 10);
        for t in [0.0, 0.05, 0.33, 0.71, 0.99, 1.0] {
            let v = interpolate(&r, 0, t).unwrap();
            assert!((v - f(t)).abs() < 1e-13, "{t}: {v} vs {}", f(t));
        }
        assert!(interpolate(&r, 0, 1.5).is_none());
    }

    #[test]
    fn column_error_is_peak_normalised() {
        // f = sin, g = sin + 0.01 t: max diff 0.01 at t = 1, peak |g| ≈ 0.85
        let a = result(0.01, f64::sin, 100);
        let b = result(0.005, |t| t.sin() + 0.01 * t, 200);
        let e = column_errors(&a, &b);
        assert_eq!(e.len(), 2);
        let e = e[0].unwrap();
        assert!((e.abs - 0.01).abs() < 1e-12);
        assert!((e.at - 1.0).abs() < 1e-9);
        assert!((e.rel - 0.01 / (1f64.sin() + 0.01)).abs() < 1e-9);
    }

    #[test]
    fn measured_columns_skip_energies_and_peak_locations() {
        let mut r = result(0.1, f64::sin, 3);
        let col = |name: &str, unit| Column {
            name: name.into(),
            unit,
        };
        r.columns = vec![
            col("s.max", "Pa"),
            col("s.at", "-"),
            col("s.shear", "Pa"),
            col("e.kinetic", "J"),
            col("energy.kinetic", "J"),
            col("energy.strain", "J"),
            col("energy.work", "J"),
            col("energy.dissipated", "J"),
        ];
        assert_eq!(probe_columns(&r), [0, 2]);
    }

    #[test]
    fn extrapolation_removes_the_leading_term() {
        // f_h(t) = sin t + 0.3 h cos t (first order in h): from h = 0.02
        // and 0.01 the first-order extrapolation gives sin t back.
        let fh = |h: f64| move |t: f64| t.sin() + 0.3 * h * t.cos();
        let coarse = result(0.02, fh(0.02), 50);
        let fine = result(0.01, fh(0.01), 100);
        let g = extrapolate(&fine, &coarse, 2.0, 1.0);
        assert_eq!(g.times.len(), coarse.times.len());
        for (t, row) in g.times.iter().zip(&g.rows) {
            assert!((row[0] - t.sin()).abs() < 1e-9, "{t}: {}", row[0]);
        }
    }

    #[test]
    fn richardson_recovers_a_known_order() {
        // f_h = f + C h^p: d1 = C h^p (1 − r^-p), d2 = d1 r^-p
        for p in [1.0, 2.0, 4.0] {
            let (c, h, r) = (3.0, 0.1, 2.0);
            let fh = |h: f64| c * f64::powf(h, p);
            let d1 = fh(h) - fh(h / r);
            let d2 = fh(h / r) - fh(h / (r * r));
            let (po, e) = richardson(d1, d2, r, 0.0).unwrap();
            assert!((po - p).abs() < 1e-12);
            assert!((e / fh(h / (r * r)) - 1.0).abs() < 1e-12);
        }
        // not converging: refused
        assert!(richardson(1.0, 2.0, 2.0, 0.0).is_none());
        assert!(richardson(1.0, 0.0, 2.0, 0.0).is_none());
    }

    fn rec(wall: f64, error: Option<f64>) -> RunRecord {
        RunRecord {
            setting: Setting {
                step: 1e-3,
                nodes: 10,
                segments: None,
                scheme: TRAPEZOIDAL,
            },
            wall,
            stats: SimStats::default(),
            segments_used: 1,
            intervals_used: 10,
            failure: None,
            errors: Vec::new(),
            error,
            is_reference: false,
        }
    }

    #[test]
    fn pareto_front_keeps_only_non_dominated_runs() {
        let runs = vec![
            rec(1.0, Some(1e-2)),
            rec(2.0, Some(1e-1)), // dominated by 0
            rec(3.0, Some(1e-3)),
            rec(0.5, Some(5e-2)),
            rec(4.0, None),
            rec(5.0, Some(1e-4)),
        ];
        assert_eq!(pareto_front(&runs), vec![3, 0, 2, 5]);
    }

    #[test]
    fn apply_scales_link_overrides_and_sets_segments() {
        let mut m = crate::analysis::testing::steel_rod(1e-2, 0.1, TRAPEZOIDAL, 40);
        m.links[0].nodes = Some(20);
        let s = Setting {
            step: 5e-3,
            nodes: 80,
            segments: Some(3),
            scheme: Scheme::GeneralizedAlpha { rho_inf: 0.8 },
        };
        let mm = s.apply(&m);
        assert_eq!(mm.links[0].nodes, Some(40));
        assert_eq!(mm.links[0].segments, Some(3));
        assert_eq!(mm.sim.nodes, 80);
        assert!((mm.sim.step - 5e-3).abs() < 1e-18);
        // 40 intervals over 3 segments: 14 per segment
        assert_eq!(discretisation(&mm), (3, 42));
        m.links[0].nodes = None;
        assert_eq!(s.apply(&m).links[0].nodes, None);
    }

    #[test]
    fn scheme_orders() {
        assert!((scheme_order(&TRAPEZOIDAL) - 2.0).abs() < 1e-15);
        let o = scheme_order(&Scheme::GeneralizedAlpha { rho_inf: 0.6 });
        assert!((o - 2.0).abs() < 1e-15);
        let o = scheme_order(&Scheme::Newmark { a1: 0.6, a2: 0.605 });
        assert!((o - 1.0).abs() < 1e-15);
    }
}
