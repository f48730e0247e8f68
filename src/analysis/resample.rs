//! Rows and shapes on the user's clock: a run's output at uniform times,
//! by piecewise cubic Hermite interpolation between the recorded times.
//!
//! Stage: sim (no I/O). Used by `--output-every` so that plots and spectra
//! of an adaptive run do not see its step grid. On every interval between
//! two recorded times the value is the cubic with the recorded values and
//! slopes at both ends, so it is exact at the recorded times and C¹.
//!
//! The slopes ([`Slopes::Scheme`], the default) are the scheme's own where
//! it carries one: the Newmark velocities of the probes' positions and
//! angles and of the shape nodes' `x, y, ψ`
//! ([`crate::analysis::transient::rates`]). For the trapezoidal rule this
//! cubic is the step's own motion (constant mean acceleration: the
//! quadratic through `z₀, ż₀` reaching `z₁, ż₁`). Forces, moments,
//! stresses and energies have no Newmark rate; there the slope is the
//! three-point (non-uniform) difference of the recorded values
//! ([`Slopes::ThreePoint`], which the interpolant used everywhere before).
//!
//! Measured on the rod (`tests/resample.rs`): between two recorded times
//! with the scheme's slopes the interpolation error falls ≈ 16× per
//! halving of the step (fourth order), with three-point slopes on a record
//! of uneven steps ≈ 8× (third order).

use crate::analysis::transient::{ShapeFrame, SimResult};

/// Where the interpolant's slopes come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Slopes {
    /// The scheme's rates where recorded, three-point elsewhere.
    #[default]
    Scheme,
    /// Three-point differences of the recorded values everywhere.
    ThreePoint,
}

/// Slope at sample `i` of `(t, y)` from its neighbours (three-point
/// formula on a non-uniform grid; one-sided at the ends).
fn three_point(t: &[f64], y: &dyn Fn(usize) -> f64, i: usize) -> f64 {
    let n = t.len();
    if n < 2 {
        return 0.0;
    }
    if i == 0 {
        return (y(1) - y(0)) / (t[1] - t[0]);
    }
    if i == n - 1 {
        return (y(n - 1) - y(n - 2)) / (t[n - 1] - t[n - 2]);
    }
    let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
    let (d0, d1) = ((y(i) - y(i - 1)) / h0, (y(i + 1) - y(i)) / h1);
    (h1 * d0 + h0 * d1) / (h0 + h1)
}

/// A recorded series: times, values and the scheme's rates (`None`: none).
struct Series<'a> {
    t: &'a [f64],
    y: &'a dyn Fn(usize) -> f64,
    rate: &'a dyn Fn(usize) -> Option<f64>,
}

impl Series<'_> {
    fn slope(&self, i: usize) -> f64 {
        (self.rate)(i).unwrap_or_else(|| three_point(self.t, self.y, i))
    }

    /// Value at `s` of the cubic Hermite on the interval `[t_i, t_{i+1}]`.
    fn at(&self, i: usize, s: f64) -> f64 {
        let t = self.t;
        let h = t[i + 1] - t[i];
        let x = (s - t[i]) / h;
        let (m0, m1) = (self.slope(i) * h, self.slope(i + 1) * h);
        let (x2, x3) = (x * x, x * x * x);
        (2.0 * x3 - 3.0 * x2 + 1.0) * (self.y)(i)
            + (x3 - 2.0 * x2 + x) * m0
            + (-2.0 * x3 + 3.0 * x2) * (self.y)(i + 1)
            + (x3 - x2) * m1
    }
}

/// Value at `s` of the three-point interpolant of `(t, y)` on `[t_i, t_{i+1}]`.
#[cfg(test)]
fn at(t: &[f64], y: &dyn Fn(usize) -> f64, i: usize, s: f64) -> f64 {
    Series {
        t,
        y,
        rate: &|_| None,
    }
    .at(i, s)
}

/// Uniform times `0, Δ, 2Δ, …` within `[t0, t_end]`, and `t_end` itself
/// when it is not on the grid (within 1e-9 Δ).
pub fn uniform_times(t0: f64, t_end: f64, every: f64) -> Vec<f64> {
    let mut out = Vec::new();
    if !(every > 0.0 && every.is_finite() && t_end >= t0) {
        return out;
    }
    let n = ((t_end - t0) / every + 1e-9).floor() as usize;
    out.extend((0..=n).map(|k| t0 + k as f64 * every));
    if t_end - out[out.len() - 1] > 1e-9 * every {
        out.push(t_end);
    }
    out
}

/// Index `i` of the interval `[t_i, t_{i+1}]` holding `s` (`t` sorted,
/// at least two samples).
fn interval(t: &[f64], s: f64) -> usize {
    t.partition_point(|&x| x <= s).clamp(1, t.len() - 1) - 1
}

/// `res` with rows at uniform times `every` \[s\] apart over its recorded
/// span, interpolated with the scheme's slopes ([`Slopes::Scheme`]);
/// shapes too when they were recorded at every row (else kept as they
/// are). Everything else is `res`'s.
pub fn resample(res: &SimResult, every: f64) -> SimResult {
    let t = &res.times;
    match (t.first(), t.last()) {
        (Some(&a), Some(&b)) if t.len() >= 2 => {
            interpolate(res, &uniform_times(a, b, every), Slopes::Scheme)
        }
        _ => res.clone(),
    }
}

/// `res` with rows (and shapes, when recorded at every row) at `times`
/// \[s\] (sorted, within the recorded span) by the cubic Hermite with
/// `slopes`. The result carries no rates.
pub fn interpolate(res: &SimResult, times: &[f64], slopes: Slopes) -> SimResult {
    let t = &res.times;
    let mut out = res.clone();
    out.rates = Vec::new();
    if t.len() < 2 {
        return out;
    }
    let ncol = res.columns.len();
    let scheme = slopes == Slopes::Scheme && res.rates.len() == t.len();
    let rate = |k: usize, c: usize| -> Option<f64> {
        if scheme {
            res.rates[k].get(c).copied().flatten()
        } else {
            None
        }
    };
    out.rows = times
        .iter()
        .map(|&s| {
            let i = interval(t, s);
            (0..ncol)
                .map(|c| {
                    Series {
                        t,
                        y: &|k| res.rows[k][c],
                        rate: &|k| rate(k, c),
                    }
                    .at(i, s)
                })
                .collect()
        })
        .collect();
    let shapes_at_rows = res.shapes.len() == t.len()
        && res
            .shapes
            .iter()
            .zip(t)
            .all(|(f, &tt)| (f.t - tt).abs() <= 1e-12 * (1.0 + tt.abs()));
    if shapes_at_rows {
        let rated = slopes == Slopes::Scheme
            && res.shapes.iter().all(|f| {
                f.rates.len() == f.links.len()
                    && f.rates
                        .iter()
                        .zip(&f.links)
                        .all(|(r, l)| r.len() == l.len())
            });
        out.shapes = times
            .iter()
            .map(|&s| shape_at(res, rated, interval(t, s), s))
            .collect();
    }
    out.times = times.to_vec();
    out
}

/// The shape frame at `s` in the interval `[t_i, t_{i+1}]`: `x, y, ψ`
/// with the frames' rates when `rated` (every frame has them, one per
/// node), `M, N, Q` with three-point slopes.
fn shape_at(res: &SimResult, rated: bool, i: usize, s: f64) -> ShapeFrame {
    let t = &res.times;
    let f0 = &res.shapes[i];
    let links = (0..f0.links.len())
        .map(|l| {
            (0..f0.links[l].len())
                .map(|p| {
                    let c = |k: usize| {
                        Series {
                            t,
                            y: &|q| res.shapes[q].links[l][p][k],
                            rate: &|q| rated.then(|| res.shapes[q].rates[l][p][k]),
                        }
                        .at(i, s)
                    };
                    [c(0), c(1)]
                })
                .collect()
        })
        .collect();
    let resultants = (0..f0.resultants.len())
        .map(|l| {
            (0..f0.resultants[l].len())
                .map(|p| {
                    let c = |k: usize| {
                        Series {
                            t,
                            y: &|q| res.shapes[q].resultants[l][p][k],
                            // ψ has the scheme's rate; M, N, Q none
                            rate: &|q| (rated && k == 0).then(|| res.shapes[q].rates[l][p][2]),
                        }
                        .at(i, s)
                    };
                    [c(0), c(1), c(2), c(3)]
                })
                .collect()
        })
        .collect();
    ShapeFrame {
        t: s,
        links,
        resultants,
        rates: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_third_order_on_a_nonuniform_grid() {
        // y = sin t on a grid with alternating steps h, 2h: the interpolant's
        // largest error between the samples falls ≈ 8× per halving of h
        let err = |h: f64| {
            let mut t = vec![0.0];
            let mut k = 0;
            while t[t.len() - 1] < 3.0 {
                let last = t[t.len() - 1];
                t.push(last + if k % 2 == 0 { h } else { 2.0 * h });
                k += 1;
            }
            let y = |i: usize| t[i].sin();
            let mut e = 0.0f64;
            for s in uniform_times(0.5, 2.5, 0.013) {
                let i = interval(&t, s);
                e = e.max((at(&t, &y, i, s) - s.sin()).abs());
            }
            e
        };
        let ratio = err(0.02) / err(0.01);
        assert!((6.0..10.0).contains(&ratio), "ratio {ratio}");
        // exact at the samples
        let t = [0.0, 0.3, 0.5, 1.1];
        let y = |i: usize| [1.0, 2.0, -1.0, 4.0][i];
        for i in 0..3 {
            assert!((at(&t, &y, i, t[i]) - y(i)).abs() < 1e-14);
            assert!((at(&t, &y, i, t[i + 1]) - y(i + 1)).abs() < 1e-14);
        }
    }

    #[test]
    fn given_slopes_reproduce_a_cubic_and_missing_ones_fall_back() {
        // y = t³ − 2t with its exact slope on an uneven grid: the cubic
        // Hermite is exact; with the slope missing at one end the
        // three-point slope is used there (exact at the samples still)
        let t = [0.0, 0.3, 0.5, 1.1, 1.2];
        let f = |s: f64| s * s * s - 2.0 * s;
        let y = |i: usize| f(t[i]);
        let exact = Series {
            t: &t,
            y: &y,
            rate: &|i| Some(3.0 * t[i] * t[i] - 2.0),
        };
        for s in [0.1, 0.45, 0.8, 1.15] {
            let i = interval(&t, s);
            assert!((exact.at(i, s) - f(s)).abs() < 1e-14, "{s}");
        }
        let partial = Series {
            t: &t,
            y: &y,
            rate: &|i| (i != 3).then(|| 3.0 * t[i] * t[i] - 2.0),
        };
        assert!((partial.at(2, 0.8) - f(0.8)).abs() > 1e-6);
        assert!((partial.at(2, 0.8) - at(&t, &y, 2, 0.8)).abs() > 1e-6);
        assert!((partial.at(2, 1.1) - f(1.1)).abs() < 1e-14);
    }

    #[test]
    fn uniform_times_end_on_the_last_time() {
        let t = uniform_times(0.0, 1.0, 0.3);
        assert_eq!(t.len(), 5);
        assert!((t[3] - 0.9).abs() < 1e-15 && (t[4] - 1.0).abs() < 1e-15);
        assert_eq!(uniform_times(0.0, 1.0, 0.25).len(), 5);
    }
}
