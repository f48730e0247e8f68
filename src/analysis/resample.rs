//! Rows and shapes on the user's clock: a run's output at uniform times,
//! by piecewise cubic Hermite interpolation between the recorded times.
//!
//! Stage: sim (no I/O). Used by `--output-every` so that plots and spectra
//! of an adaptive run do not see its step grid. The slopes at the recorded
//! times are the three-point (non-uniform) derivative, so the interpolant
//! is C¹ and third-order accurate on smooth data (second order at the two
//! ends); at the recorded times it is exact.

use crate::analysis::transient::{ShapeFrame, SimResult};

/// Slope at sample `i` of `(t, y)` from its neighbours (three-point
/// formula on a non-uniform grid; one-sided at the ends).
fn slope(t: &[f64], y: &dyn Fn(usize) -> f64, i: usize) -> f64 {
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

/// Value at `s` of the cubic Hermite interpolant of `(t, y)` on the interval
/// `[t_i, t_{i+1}]` containing `s`.
fn at(t: &[f64], y: &dyn Fn(usize) -> f64, i: usize, s: f64) -> f64 {
    let h = t[i + 1] - t[i];
    let x = (s - t[i]) / h;
    let (m0, m1) = (slope(t, y, i) * h, slope(t, y, i + 1) * h);
    let (x2, x3) = (x * x, x * x * x);
    (2.0 * x3 - 3.0 * x2 + 1.0) * y(i)
        + (x3 - 2.0 * x2 + x) * m0
        + (-2.0 * x3 + 3.0 * x2) * y(i + 1)
        + (x3 - x2) * m1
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
/// span; shapes too when they were recorded at every row (else kept as
/// they are). Everything else is `res`'s.
pub fn resample(res: &SimResult, every: f64) -> SimResult {
    let t = &res.times;
    let mut out = res.clone();
    if t.len() < 2 {
        return out;
    }
    let times = uniform_times(t[0], t[t.len() - 1], every);
    let ncol = res.columns.len();
    out.rows = times
        .iter()
        .map(|&s| {
            let i = interval(t, s);
            (0..ncol)
                .map(|c| at(t, &|k| res.rows[k][c], i, s))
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
        out.shapes = times
            .iter()
            .map(|&s| {
                let i = interval(t, s);
                let f0 = &res.shapes[i];
                let links = (0..f0.links.len())
                    .map(|l| {
                        (0..f0.links[l].len())
                            .map(|p| {
                                let c = |k: usize| {
                                    let v = |q: usize| res.shapes[q].links[l][p][k];
                                    at(t, &v, i, s)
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
                                    let v = |q: usize| res.shapes[q].resultants[l][p][k];
                                    at(t, &v, i, s)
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
                }
            })
            .collect();
    }
    out.times = times;
    out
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
    fn uniform_times_end_on_the_last_time() {
        let t = uniform_times(0.0, 1.0, 0.3);
        assert_eq!(t.len(), 5);
        assert!((t[3] - 0.9).abs() < 1e-15 && (t[4] - 1.0).abs() < 1e-15);
        assert_eq!(uniform_times(0.0, 1.0, 0.25).len(), 5);
    }
}
