//! Error measures between runs: peak-normalised column errors against a
//! reference run (cubic interpolation onto the run's times), Richardson
//! extrapolation and the observed order. See the module doc of [`super`].

use super::*;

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
pub(super) fn difference(a: &SimResult, b: &SimResult, c: usize) -> Option<(f64, f64, f64)> {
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
        rates: Vec::new(),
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
