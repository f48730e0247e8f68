//! The speed/accuracy study: run one mechanism over a ladder of settings
//! (time step, nodes, shooting segments, scheme), measure each run's error
//! against the finest run and by Richardson extrapolation, and find the
//! Pareto front of error against cost.
//!
//! Stage: study (above `sim`). No I/O and no clock: the caller passes a
//! clock closure returning seconds (the CLI and the benchmark read a real
//! clock; tests may pass a fake one), and every run also reports its work
//! counters ([`crate::sim::SimStats`]).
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

use crate::model::{Mechanism, Scheme, Theory};
use crate::sim::{self, RunOptions, SetupError, SimResult, SimStats};
use serde::Serialize;

/// The paper's trapezoidal Newmark rule `(a1, a2) = (½, ½)`.
pub const TRAPEZOIDAL: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };

/// One point of the ladder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Setting {
    /// Time step `Δt` \[s\].
    pub step: f64,
    /// Spatial intervals per flexible link (per-link overrides in the model
    /// are scaled by the same factor).
    pub nodes: u32,
    /// Shooting segments per flexible link; `None` keeps the model's choice
    /// (the solver's growth rule unless the link sets it).
    pub segments: Option<u32>,
    /// Time integration scheme.
    pub scheme: Scheme,
}

impl Setting {
    /// The setting a mechanism already has.
    pub fn of(m: &Mechanism) -> Setting {
        Setting {
            step: m.sim.step,
            nodes: m.sim.nodes,
            segments: None,
            scheme: m.sim.scheme,
        }
    }

    /// `m` with this setting applied: `sim.nodes = nodes` (a link that
    /// overrides the global count is scaled by `nodes / m.sim.nodes`). The
    /// solver still raises a link's count to resolve its boundary layers at
    /// small steps (`shooting::NODES_PER_LAMBDA`); [`RunRecord::intervals_used`]
    /// says what was used.
    pub fn apply(&self, m: &Mechanism) -> Mechanism {
        let mut out = m.clone();
        let base = m.sim.nodes.max(1);
        let n = self.nodes.max(1);
        out.sim.step = self.step;
        out.sim.nodes = n;
        out.sim.scheme = self.scheme;
        for l in &mut out.links {
            if l.fidelity.theory == Theory::Rigid {
                continue;
            }
            if let Some(k) = l.nodes {
                let scaled = (u64::from(k) * u64::from(n)).div_ceil(u64::from(base));
                l.nodes = Some(u32::try_from(scaled.max(1)).unwrap_or(u32::MAX));
            }
            if let Some(s) = self.segments {
                l.segments = Some(s.max(1));
            }
        }
        out
    }

    /// Short label, e.g. `dt=0.005 n=40 seg=auto ga(0.90)`.
    pub fn label(&self) -> String {
        format!(
            "dt={} n={} seg={} {}",
            fmt_g(self.step),
            self.nodes,
            self.segments.map_or("auto".to_string(), |s| s.to_string()),
            scheme_label(&self.scheme)
        )
    }
}

/// Short name of a scheme: `trap`, `newmark(γ,2β)`, `ga(ρ∞)`.
pub fn scheme_label(s: &Scheme) -> String {
    match *s {
        Scheme::Newmark { a1, a2 } if (a1 - 0.5).abs() < 1e-12 && (a2 - 0.5).abs() < 1e-12 => {
            "trap".into()
        }
        Scheme::Newmark { a1, a2 } => format!("newmark({a1},{a2})"),
        Scheme::GeneralizedAlpha { rho_inf } => format!("ga({rho_inf:.2})"),
        Scheme::EnergyMomentum => "em".into(),
    }
}

fn fmt_g(x: f64) -> String {
    let s = format!("{x}");
    if s.len() > 10 {
        format!("{x:.3e}")
    } else {
        s
    }
}

/// The settings to run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ladder {
    /// Runs, in the order they are made.
    pub settings: Vec<Setting>,
}

impl Ladder {
    /// Every combination of the given values (a full grid).
    pub fn grid(
        steps: &[f64],
        nodes: &[u32],
        segments: &[Option<u32>],
        schemes: &[Scheme],
    ) -> Ladder {
        let mut settings = Vec::new();
        for &scheme in schemes {
            for &seg in segments {
                for &n in nodes {
                    for &step in steps {
                        settings.push(Setting {
                            step,
                            nodes: n,
                            segments: seg,
                            scheme,
                        });
                    }
                }
            }
        }
        Ladder { settings }
    }

    /// The default ladder for `m`. Full: steps `2Δt … Δt/4`, nodes
    /// `n/2, n, 2n`, the model's scheme plus the trapezoidal rule,
    /// generalized-α with ρ∞ = 0.9 and 0.6 and the energy–momentum scheme
    /// (a grid). Quick: one factor at a
    /// time around the model's setting (steps `Δt, Δt/2, Δt/4`; nodes
    /// `n/2, n, 2n`), enough for one Richardson order per factor.
    pub fn default_for(m: &Mechanism, quick: bool) -> Ladder {
        let base = Setting::of(m);
        let n = base.nodes.max(2);
        let nodes = [n.div_ceil(2), n, 2 * n];
        if quick {
            let mut settings = Vec::new();
            for k in 0..3 {
                settings.push(Setting {
                    step: base.step / f64::from(1u32 << k),
                    ..base
                });
            }
            for &nn in &[nodes[0], nodes[2]] {
                settings.push(Setting { nodes: nn, ..base });
            }
            return Ladder { settings };
        }
        let steps: Vec<f64> = [2.0, 1.0, 0.5, 0.25]
            .iter()
            .map(|f| base.step * f)
            .collect();
        let mut schemes = vec![base.scheme];
        for s in [
            TRAPEZOIDAL,
            Scheme::GeneralizedAlpha { rho_inf: 0.9 },
            Scheme::GeneralizedAlpha { rho_inf: 0.6 },
            Scheme::EnergyMomentum,
        ] {
            if !schemes.contains(&s) {
                schemes.push(s);
            }
        }
        Ladder::grid(&steps, &nodes, &[None], &schemes)
    }
}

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

/// Error of one column against a reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ColumnError {
    /// `max_t |f − g|` in the column's SI unit.
    pub abs: f64,
    /// `abs / max_t |g|` (see [`scales`] for columns that stay near 0).
    pub rel: f64,
    /// Time of the largest difference \[s\].
    pub at: f64,
}

/// Per column of `r`, the scale relative errors divide by: the peak
/// `max_t |g|`, but at least 1e-6 of the largest peak among columns of the
/// same unit (a column that stays at round-off, like a slider's `y`, would
/// otherwise give huge meaningless ratios).
pub fn scales(r: &SimResult) -> Vec<f64> {
    let peaks: Vec<f64> = (0..r.columns.len())
        .map(|c| r.rows.iter().map(|row| row[c].abs()).fold(0.0f64, f64::max))
        .collect();
    (0..r.columns.len())
        .map(|c| {
            let unit_max = (0..r.columns.len())
                .filter(|&k| r.columns[k].unit == r.columns[c].unit)
                .map(|k| peaks[k])
                .fold(0.0f64, f64::max);
            peaks[c].max(1e-6 * unit_max)
        })
        .collect()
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

/// Indices of the columns whose errors are measured: every probe column
/// except energies (the run's four `energy.*` columns come last and are
/// diagnostics, as are `energy` probes, unit `J`) and dimensionless ones
/// (unit `-`: a stress probe's `at`, where along the link the peak is, jumps
/// between grid points and is no smooth function of time).
pub fn probe_columns(r: &SimResult) -> Vec<usize> {
    let n = r.columns.len().saturating_sub(4);
    (0..n)
        .filter(|&c| !matches!(r.columns[c].unit, "J" | "-"))
        .collect()
}

/// Shooting segments and RK4 intervals the solver uses for `m` at its
/// step, summed over links (as the engine chooses them; `(0, 0)` if the
/// layout cannot be built).
pub fn discretisation(m: &Mechanism) -> (usize, usize) {
    let g = crate::sim::grid(m);
    (
        g.iter().map(|l| l.segments).sum(),
        g.iter().map(|l| l.intervals).sum(),
    )
}

/// Value of column `c` of `r` at time `t` by cubic Lagrange interpolation
/// on the four nearest samples (exact at the samples; error `O(Δt⁴)`).
/// `None` outside the recorded times.
pub fn interpolate(r: &SimResult, c: usize, t: f64) -> Option<f64> {
    let times = &r.times;
    let n = times.len();
    if n == 0 {
        return None;
    }
    let tol = 1e-9 * (times[n - 1].abs() + 1.0);
    if t < times[0] - tol || t > times[n - 1] + tol {
        return None;
    }
    if n == 1 {
        return Some(r.rows[0][c]);
    }
    let i = times.partition_point(|&x| x <= t).clamp(1, n - 1);
    // exact hit (within round-off of the accumulated time)
    for j in [i - 1, i] {
        if (times[j] - t).abs() <= 1e-12 * (t.abs() + 1.0) {
            return Some(r.rows[j][c]);
        }
    }
    let lo = i.saturating_sub(2).min(n.saturating_sub(4));
    let hi = (lo + 4).min(n);
    let mut v = 0.0;
    for j in lo..hi {
        let mut w = 1.0;
        for k in lo..hi {
            if k != j {
                w *= (t - times[k]) / (times[j] - times[k]);
            }
        }
        v += w * r.rows[j][c];
    }
    Some(v)
}

/// `max_t |a − b|` of column `c` over `a`'s times within both runs, with the
/// time of the maximum, and `max_t |b|` over the same times.
fn difference(a: &SimResult, b: &SimResult, c: usize) -> Option<(f64, f64, f64)> {
    let mut worst = (0.0f64, 0.0f64);
    let mut peak = 0.0f64;
    let mut any = false;
    for (k, &t) in a.times.iter().enumerate() {
        let Some(g) = interpolate(b, c, t) else {
            continue;
        };
        let d = (a.rows[k][c] - g).abs();
        if !d.is_finite() {
            return None;
        }
        any = true;
        if d > worst.0 {
            worst = (d, t);
        }
        peak = peak.max(g.abs());
    }
    any.then_some((worst.0, worst.1, peak))
}

/// Error of every column of `run` against `reference`, aligned with
/// `reference.columns` (`None` where the runs do not overlap in time or a
/// value is not finite).
pub fn column_errors(run: &SimResult, reference: &SimResult) -> Vec<Option<ColumnError>> {
    let n = reference.columns.len().min(run.columns.len());
    let sc = scales(reference);
    (0..n)
        .map(|c| {
            difference(run, reference, c).map(|(abs, at, _)| ColumnError {
                abs,
                rel: if sc[c] > 0.0 { abs / sc[c] } else { abs },
                at,
            })
        })
        .collect()
}

/// Richardson-extrapolated reference on `coarse`'s times: with `fine` at
/// step `h/r` and `coarse` at step `h`, both with leading error `C hᵖ`,
/// `g = f_fine + (f_fine − f_coarse)/(rᵖ − 1)` removes that term. Times of
/// `coarse` beyond `fine`'s end are dropped; other fields are `fine`'s.
pub fn extrapolate(fine: &SimResult, coarse: &SimResult, ratio: f64, order: f64) -> SimResult {
    let k = 1.0 / (ratio.powf(order) - 1.0);
    let n = fine.columns.len().min(coarse.columns.len());
    let mut times = Vec::new();
    let mut rows = Vec::new();
    for (i, &t) in coarse.times.iter().enumerate() {
        let row: Option<Vec<f64>> = (0..n)
            .map(|c| interpolate(fine, c, t).map(|f| f + (f - coarse.rows[i][c]) * k))
            .collect();
        if let Some(row) = row {
            times.push(t);
            rows.push(row);
        }
    }
    SimResult {
        columns: fine.columns[..n].to_vec(),
        times,
        rows,
        shapes: Vec::new(),
        found_load: fine.found_load,
        stats: fine.stats,
        failure: fine.failure.clone(),
        interrupted: fine.interrupted,
        peak_stress: Vec::new(),
    }
}

/// Observed order and finest-level error from three levels with ratio `r`
/// and differences `d1 = ‖f₁ − f₂‖`, `d2 = ‖f₂ − f₃‖`. `None` when the
/// differences do not shrink (not in the asymptotic range) or `d2` is at
/// round-off (`floor`).
pub fn richardson(d1: f64, d2: f64, r: f64, floor: f64) -> Option<(f64, f64)> {
    if !(d1.is_finite() && d2.is_finite()) || d2 <= floor || d1 <= d2 || r <= 1.0 {
        return None;
    }
    let p = (d1 / d2).ln() / r.ln();
    Some((p, d2 / (r.powf(p) - 1.0)))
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
        let r = sim::run(&mi, &RunOptions::default(), &mut ())?;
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

/// A cheap error estimate for an ordinary run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorEstimate {
    /// Per probe column (energies excluded), in output order.
    pub columns: Vec<ProbeError>,
    /// The order assumed for the step (2 for every Newmark/generalized-α
    /// scheme cmech offers with second-order parameters; 1 otherwise).
    pub order: f64,
    /// Work counters of the extra run at `Δt/2`.
    pub extra_stats: SimStats,
    /// Set when the extra run failed; then the estimate covers only the
    /// times it reached.
    pub extra_failure: Option<String>,
}

/// The estimated temporal error of one probe column of the ordinary run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeError {
    /// `<probe>.<component>`.
    pub column: String,
    /// SI unit symbol.
    pub unit: &'static str,
    /// Estimated `max_t |error|` of the run at `Δt` (SI):
    /// `‖f_Δt − f_Δt/2‖ · 2^p/(2^p − 1)`.
    pub abs: f64,
    /// `abs / max_t |f|` (floored as in [`scales`]).
    pub rel: f64,
    /// Time of the largest difference \[s\].
    pub at: f64,
}

/// Temporal order of a scheme: 2 when `γ = ½ + α_f − α_m` (second-order
/// accurate), else 1.
pub fn scheme_order(s: &Scheme) -> f64 {
    if *s == Scheme::EnergyMomentum {
        // mean-value (midpoint) rule: second order
        return 2.0;
    }
    let p = crate::numerics::scheme::SchemeParams::from_scheme(s);
    if (p.gamma - (0.5 + p.alpha_f - p.alpha_m)).abs() < 1e-12 {
        2.0
    } else {
        1.0
    }
}

/// Estimate the temporal error of each probe of `m` by one extra run at
/// `Δt/2` and Richardson's formula with the scheme's order. Runs `m` itself
/// too; use [`estimate_error_with`] to reuse a run already made.
pub fn estimate_error(m: &Mechanism) -> Result<(SimResult, ErrorEstimate), SetupError> {
    let base = sim::run(m, &RunOptions::default(), &mut ())?;
    let est = estimate_error_with(m, &base, &mut ())?;
    Ok((base, est))
}

/// As [`estimate_error`], for a result `base` of `m` already computed; only
/// the `Δt/2` run is made (with `observer`).
pub fn estimate_error_with(
    m: &Mechanism,
    base: &SimResult,
    observer: &mut dyn sim::Observer,
) -> Result<ErrorEstimate, SetupError> {
    let mut fine = m.clone();
    fine.sim.step = m.sim.step / 2.0;
    let r = sim::run(&fine, &RunOptions::default(), observer)?;
    let p = scheme_order(&m.sim.scheme);
    let factor = 2f64.powf(p) / (2f64.powf(p) - 1.0);
    let measured = probe_columns(base);
    let sc = scales(base);
    let mut columns = Vec::with_capacity(measured.len());
    for c in measured {
        let (abs, at, _) = difference(base, &r, c).unwrap_or((f64::INFINITY, 0.0, 0.0));
        let peak = sc[c];
        let abs = abs * factor;
        columns.push(ProbeError {
            column: base.columns[c].name.clone(),
            unit: base.columns[c].unit,
            abs,
            rel: if peak > 0.0 { abs / peak } else { abs },
            at,
        });
    }
    Ok(ErrorEstimate {
        columns,
        order: p,
        extra_stats: r.stats,
        extra_failure: r.failure.map(|f| format!("t = {:.6} s: {}", f.t, f.reason)),
    })
}

/// The study as CSV: one row per run.
pub fn to_csv(s: &Study) -> String {
    let mut out = String::from(
        "step_s,nodes,segments,segments_used,intervals_used,scheme,wall_s,steps,newton_iterations,max_newton_per_step,residual_evaluations,rel_error,reference,pareto,failure",
    );
    for c in &s.columns {
        out.push_str(&format!(",{c}.abs_error,{c}.rel_error"));
    }
    out.push('\n');
    for (i, r) in s.runs.iter().enumerate() {
        let st = &r.setting;
        out.push_str(&format!(
            "{},{},{},{},{},{},{:.6e},{},{},{},{},{},{},{},{}",
            st.step,
            st.nodes,
            st.segments.map_or("auto".into(), |x| x.to_string()),
            r.segments_used,
            r.intervals_used,
            scheme_label(&st.scheme),
            r.wall,
            r.stats.steps,
            r.stats.newton_iterations,
            r.stats.max_newton_per_step,
            r.stats.residual_evaluations,
            r.error.map_or(String::new(), |e| format!("{e:.6e}")),
            r.is_reference,
            s.pareto.contains(&i),
            r.failure.as_deref().map_or(String::new(), csv_quote),
        ));
        for k in 0..s.columns.len() {
            match r.errors.get(k).copied().flatten() {
                Some(e) => out.push_str(&format!(",{:.6e},{:.6e}", e.abs, e.rel)),
                None => out.push_str(",,"),
            }
        }
        out.push('\n');
    }
    out
}

fn csv_quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// The study as a plain-text table (what `cmech study` prints).
pub fn to_table(s: &Study) -> String {
    let mut out = format!(
        "{:>10} {:>5} {:>5} {:>4} {:>10} {:>10} {:>7} {:>6} {:>11}  {}\n",
        "dt [s]", "nodes", "used", "seg", "scheme", "wall [s]", "newton", "max/st", "rel error", ""
    );
    for (i, r) in s.runs.iter().enumerate() {
        let st = &r.setting;
        let err = if r.is_reference {
            "reference".to_string()
        } else {
            r.error.map_or("-".into(), |e| format!("{e:.3e}"))
        };
        let mark = if s.pareto.contains(&i) {
            "pareto"
        } else if r.failure.is_some() {
            "FAILED"
        } else {
            ""
        };
        out.push_str(&format!(
            "{:>10} {:>5} {:>5} {:>4} {:>10} {:>10.4} {:>7} {:>6} {:>11}  {}\n",
            fmt_g(st.step),
            st.nodes,
            r.intervals_used,
            r.segments_used,
            scheme_label(&st.scheme),
            r.wall,
            r.stats.newton_iterations,
            r.stats.max_newton_per_step,
            err,
            mark
        ));
        if let Some(f) = &r.failure {
            out.push_str(&format!("{:>12}{f}\n", ""));
        }
    }
    if !s.richardson.is_empty() {
        out.push_str("\nRichardson (three levels of one parameter, the others fixed):\n");
        for rc in &s.richardson {
            out.push_str(&format!(
                "  {:<6} {:<22} levels {} {} {}: order {}, finest-level error {}\n",
                rc.parameter,
                rc.column,
                fmt_g(rc.levels[0]),
                fmt_g(rc.levels[1]),
                fmt_g(rc.levels[2]),
                rc.order.map_or("n/a".into(), |p| format!("{p:.2}")),
                rc.error_estimate
                    .map_or("n/a".into(), |e| format!("{e:.3e}")),
            ));
        }
    }
    out
}

/// A log–log SVG of relative error against wall time: every successful run
/// as a dot, the Pareto front as a line.
pub fn pareto_svg(s: &Study, title: &str) -> String {
    let pts: Vec<(usize, f64, f64)> = s
        .runs
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r.error {
            Some(e) if e > 0.0 && r.wall > 0.0 => Some((i, r.wall, e)),
            _ => None,
        })
        .collect();
    let (w, h, ml, mr, mt, mb) = (640.0, 440.0, 70.0, 20.0, 40.0, 50.0);
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n",
        w / 2.0,
        xml_escape(title)
    );
    if pts.is_empty() {
        svg.push_str("<text x=\"320\" y=\"220\" text-anchor=\"middle\">no run with a measured error</text>\n</svg>\n");
        return svg;
    }
    let lg = |x: f64| x.log10();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(_, x, y) in &pts {
        x0 = x0.min(lg(x));
        x1 = x1.max(lg(x));
        y0 = y0.min(lg(y));
        y1 = y1.max(lg(y));
    }
    let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let px = |x: f64| ml + (lg(x) - x0) / (x1 - x0) * (w - ml - mr);
    let py = |y: f64| h - mb - (lg(y) - y0) / (y1 - y0) * (h - mt - mb);
    svg.push_str(&format!(
        "<rect x=\"{ml}\" y=\"{mt}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n",
        w - ml - mr,
        h - mt - mb
    ));
    for d in (x0 as i32)..=(x1 as i32) {
        let x = px(10f64.powi(d));
        svg.push_str(&format!(
            "<line x1=\"{x:.1}\" y1=\"{mt}\" x2=\"{x:.1}\" y2=\"{}\" stroke=\"#ddd\"/><text x=\"{x:.1}\" y=\"{}\" text-anchor=\"middle\">1e{d}</text>\n",
            h - mb,
            h - mb + 16.0
        ));
    }
    for d in (y0 as i32)..=(y1 as i32) {
        let y = py(10f64.powi(d));
        svg.push_str(&format!(
            "<line x1=\"{ml}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">1e{d}</text>\n",
            w - mr,
            ml - 6.0,
            y + 4.0
        ));
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">wall time [s]</text>\n<text x=\"16\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {})\">relative error</text>\n",
        (ml + w - mr) / 2.0,
        h - 12.0,
        (mt + h - mb) / 2.0,
        (mt + h - mb) / 2.0
    ));
    let front: Vec<(f64, f64)> = s
        .pareto
        .iter()
        .filter_map(|&i| pts.iter().find(|p| p.0 == i).map(|p| (px(p.1), py(p.2))))
        .collect();
    if front.len() > 1 {
        let path: Vec<String> = front
            .iter()
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect();
        svg.push_str(&format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"#c03\" stroke-width=\"2\"/>\n",
            path.join(" ")
        ));
    }
    for &(i, x, y) in &pts {
        let on = s.pareto.contains(&i);
        svg.push_str(&format!(
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{}\" fill=\"{}\"><title>{}</title></circle>\n",
            px(x),
            py(y),
            if on { 4 } else { 3 },
            if on { "#c03" } else { "#369" },
            xml_escape(&s.runs[i].setting.label())
        ));
    }
    svg.push_str("</svg>\n");
    svg
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Column;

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
        let mut m = crate::sim::testing::steel_rod(1e-2, 0.1, TRAPEZOIDAL, 40);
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
