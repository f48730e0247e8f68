//! A run's own error estimate: one extra run at half the time step and the
//! scheme's order give each probe column's error by Richardson's formula.

use super::*;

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
    let base = transient::run(m, &RunOptions::default(), &mut ())?;
    let est = estimate_error_with(m, &base, &mut ())?;
    Ok((base, est))
}

/// As [`estimate_error`], for a result `base` of `m` already computed; only
/// the `Δt/2` run is made (with `observer`).
pub fn estimate_error_with(
    m: &Mechanism,
    base: &SimResult,
    observer: &mut dyn transient::Observer,
) -> Result<ErrorEstimate, SetupError> {
    let mut fine = m.clone();
    fine.sim.step = m.sim.step / 2.0;
    let r = transient::run(&fine, &RunOptions::default(), observer)?;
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
