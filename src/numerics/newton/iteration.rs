//! The damped Newton iteration: full steps first (the Jacobian skipped when
//! quadratic convergence predicts convergence), a backtracking line search
//! on `½‖r‖²` with quadratic interpolation otherwise, and the termination
//! tests (tolerance, roundoff floor, iteration limit, singular Jacobian,
//! failed evaluation). A system that iterates inner equations along
//! ([`System::settled`]) converges only once they have settled too.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::linear::Work;
use super::{
    Linear, LinearError, NewtonReport, NewtonSettings, System, Termination, CHORD_RATE,
    PREDICT_MARGIN,
};

/// Residual-only evaluations at one point, at most, for a system whose
/// inner equations have not settled when the residual meets the tolerance
/// (each is one more inner round; then Newton steps resume).
const MAX_REFRESHES: usize = 4;

/// Chord steps on carried factors ([`solve_carried`]) before a fresh
/// Jacobian, at most: the last one's trial is evaluated with it.
const CARRIED_CHORDS: usize = 1;

fn inf_norm(r: &[f64]) -> (f64, usize) {
    let mut m = 0.0;
    let mut w = 0;
    for (i, x) in r.iter().enumerate() {
        let a = x.abs();
        if a.is_nan() || a > m {
            m = a;
            w = i;
        }
    }
    (m, w)
}

/// The largest of `floor` and every `|x|` (NaN entries ignored, as
/// `f64::max` does), in four lanes.
fn abs_max(xs: &[f64], floor: f64) -> f64 {
    let mut lanes = [floor; 4];
    let mut chunks = xs.chunks_exact(4);
    for c in &mut chunks {
        for i in 0..4 {
            let a = c[i].abs();
            lanes[i] = if a > lanes[i] { a } else { lanes[i] };
        }
    }
    for (i, &x) in chunks.remainder().iter().enumerate() {
        let a = x.abs();
        lanes[i] = if a > lanes[i] { a } else { lanes[i] };
    }
    lanes.iter().fold(floor, |m, &x| if x > m { x } else { m })
}

/// `‖r‖∞` as [`inf_norm`] gives it (NaN when any entry is NaN), without
/// the index: four lanes of a branch-free max, and the exact fold only when
/// an entry is not finite (`x · 0` is then NaN).
fn max_norm(r: &[f64]) -> f64 {
    let (mut lanes, mut fin) = ([0.0f64; 4], [0.0f64; 4]);
    let mut chunks = r.chunks_exact(4);
    for c in &mut chunks {
        for i in 0..4 {
            let a = c[i].abs();
            lanes[i] = if a > lanes[i] { a } else { lanes[i] };
            fin[i] += c[i] * 0.0;
        }
    }
    for (i, &x) in chunks.remainder().iter().enumerate() {
        let a = x.abs();
        lanes[i] = if a > lanes[i] { a } else { lanes[i] };
        fin[i] += x * 0.0;
    }
    if fin.iter().sum::<f64>() != 0.0 {
        return inf_norm(r).0;
    }
    lanes.iter().fold(0.0f64, |m, &x| if x > m { x } else { m })
}

/// [`inf_norm`]'s value and index: the index that of the first largest
/// `|x|` (found after the four-lane max), the exact fold when the norm is
/// not finite.
fn norm_and_worst(r: &[f64]) -> (f64, usize) {
    let norm = max_norm(r);
    if !norm.is_finite() {
        return inf_norm(r);
    }
    let bits = norm.to_bits();
    (
        norm,
        r.iter()
            .position(|x| x.abs().to_bits() == bits)
            .unwrap_or(0),
    )
}

fn half_sq(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|x| x * x).sum::<f64>()
}

/// Solve `sys` from `z` (updated in place) by damped Newton.
pub fn solve(
    sys: &mut dyn System,
    lin: &mut Linear,
    pattern: &[(usize, usize)],
    z: &mut [f64],
    settings: &NewtonSettings,
) -> NewtonReport {
    solve_from(sys, lin, pattern, z, settings, false)
}

/// As [`solve`], starting with chord steps on the factors `lin` holds from
/// the last solve (simplified Newton across solves): residual-only
/// evaluations while each step contracts the residual by
/// [`CHORD_RATE`] or more, a fresh Jacobian when one does not (or when
/// `lin` holds no factors). Until a fresh factorisation, convergence needs
/// `‖r‖∞ ≤ PREDICT_MARGIN · tol`, so that a step ended by chord steps lies
/// as far below the tolerance as one ended by Newton's quadratic step.
pub fn solve_carried(
    sys: &mut dyn System,
    lin: &mut Linear,
    pattern: &[(usize, usize)],
    z: &mut [f64],
    settings: &NewtonSettings,
) -> NewtonReport {
    solve_from(sys, lin, pattern, z, settings, true)
}

fn solve_from(
    sys: &mut dyn System,
    lin: &mut Linear,
    pattern: &[(usize, usize)],
    z: &mut [f64],
    settings: &NewtonSettings,
    carried: bool,
) -> NewtonReport {
    // the work vectors `lin` keeps between solves (no allocation per step)
    let mut w = std::mem::take(&mut lin.work);
    w.fit(sys.dim(), pattern.len());
    let rep = iterate(sys, lin, z, settings, carried, &mut w);
    lin.work = w;
    rep
}

fn iterate(
    sys: &mut dyn System,
    lin: &mut Linear,
    z: &mut [f64],
    settings: &NewtonSettings,
    carried: bool,
    w: &mut Work,
) -> NewtonReport {
    let n = sys.dim();
    let Work {
        r,
        jac,
        zt,
        rt,
        jt,
        dz,
    } = w;
    // a failed first evaluation reports zeros, as a fresh vector would
    r.fill(0.0);
    let mut evaluations = 1;
    let report = |it, r: &[f64], evals, term| {
        let (norm, worst) = norm_and_worst(r);
        NewtonReport {
            iterations: it,
            residual_norm: norm,
            worst,
            evaluations: evals,
            termination: term,
        }
    };
    let first_jac = if carried { None } else { Some(&mut jac[..]) };
    if let Err(e) = sys.eval(z, r, first_jac) {
        return report(0, r, evaluations, Termination::EvalFailed(e));
    }
    // Measured: a residual-only evaluation (no sensitivities) costs ~2/3 of
    // a full one, too little for chord steps from the start to pay (the
    // rod: 35 ms full Newton vs 48 ms with chord steps; chord steps across
    // time steps with the last step's factors: 1.33 M instructions per rod
    // step instead of 0.99 M, up to 15 iterations), so every trial carries
    // the Jacobian — except a full step that quadratic convergence predicts
    // to land below the tolerance, or one chord step short of it (see
    // `PREDICT_MARGIN`): its Jacobian would never be used, and is evaluated
    // afterwards if the prediction fails. After such a step that
    // contracted the residual by `CHORD_RATE` or more, the next steps reuse
    // the factors (chord) while they keep contracting so: the rod at 1 ms
    // (residuals 0.8 → 1e-3 → 1e-7 → 2e-11) takes two factorisations and
    // two evaluations with sensitivities per step instead of three
    // (1.083 → 0.988 M instructions per step, issue 12).
    let mut jac_valid = !carried;
    // z was reached by a step without the Jacobian that contracted the
    // residual by at most CHORD_RATE: step from it with `lin`'s factors
    let mut chord = carried;
    // the factors are still the carried ones: converge with a margin
    let mut strict = carried;
    let mut carried_left = if carried { CARRIED_CHORDS } else { 0 };
    let mut prev_norm = f64::NAN;
    // `‖r‖∞` and `½‖r‖²` of the accepted trial, computed on it, while `r`
    // is that trial's residual (no evaluation into `r` since)
    let (mut r_norm, mut r_sq): (Option<f64>, Option<f64>) = (None, None);
    // residual-only evaluations at one z while its inner equations settle
    let mut refreshes = 0;
    for it in 0..=settings.max_iterations {
        let mut norm = r_norm.take().unwrap_or_else(|| max_norm(r));
        let tol = if strict {
            PREDICT_MARGIN * settings.tol
        } else {
            settings.tol
        };
        // converged outside, not yet inside (the system's inner equations
        // are iterated along, `System::settled`): evaluate again at z, each
        // evaluation one more inner round
        while norm <= tol && !sys.settled() && refreshes < MAX_REFRESHES {
            refreshes += 1;
            evaluations += 1;
            r_sq = None;
            if let Err(e) = sys.eval(z, r, None) {
                return report(it, r, evaluations, Termination::EvalFailed(e));
            }
            norm = max_norm(r);
        }
        if !norm.is_finite() {
            return report(
                it,
                r,
                evaluations,
                Termination::EvalFailed("non-finite residual".into()),
            );
        }
        if norm <= tol && sys.settled() {
            return report(it, r, evaluations, Termination::Converged);
        }
        if it == settings.max_iterations {
            return report(it, r, evaluations, Termination::MaxIterations);
        }
        if !jac_valid && !chord {
            evaluations += 1;
            r_sq = None;
            if let Err(e) = sys.eval(z, r, Some(&mut jac[..])) {
                return report(it, r, evaluations, Termination::EvalFailed(e));
            }
            jac_valid = true;
        }
        // quadratic convergence ‖r_{k+1}‖ ≈ C ‖r_k‖², C from the last step
        let predicted = norm / (prev_norm * prev_norm) * norm * norm;
        // a trial predicted to land where one chord step from it (at the
        // rate 2·predicted/norm of a Newton step's Jacobian change) meets
        // the tolerance needs no Jacobian either
        // the last carried chord step's trial carries the Jacobian that
        // the Newton step after it factors
        let last_carried = strict && chord && carried_left <= 1;
        let skip_jac = (chord && !last_carried)
            || (norm < prev_norm
                && (predicted <= PREDICT_MARGIN * settings.tol
                    || 2.0 * predicted / norm * predicted <= PREDICT_MARGIN * settings.tol));
        let newton_step = !chord;
        prev_norm = norm;
        if newton_step {
            strict = false;
            if let Err(e) = lin.factor(jac) {
                let term = match e {
                    LinearError::Singular { row, col } => Termination::Singular { row, col },
                    LinearError::StructurallySingular { rows, cols } => Termination::Singular {
                        row: rows.first().copied().unwrap_or(0),
                        col: cols.first().copied().unwrap_or(0),
                    },
                    e => Termination::EvalFailed(e.to_string()),
                };
                return report(it, r, evaluations, term);
            }
        }
        for (d, x) in dz.iter_mut().zip(r.iter()) {
            *d = -x;
        }
        if let Err(e) = lin.apply(dz) {
            if chord {
                // no factors to carry: a Newton step
                chord = false;
                jac_valid = false;
                continue;
            }
            return report(it, r, evaluations, Termination::EvalFailed(e.to_string()));
        }
        // A full step below roundoff of the scaled unknowns: the residual is
        // at its floor (e.g. large inertia terms cancelling at tiny Δt).
        let step = abs_max(dz, 0.0);
        let zmax = abs_max(z, 1.0);
        if step <= 1e-13 * zmax && norm <= 1e3 * settings.tol && sys.settled() {
            return report(it, r, evaluations, Termination::Converged);
        }
        let f0 = r_sq.take().unwrap_or_else(|| half_sq(r));
        // the full step first
        for i in 0..n {
            zt[i] = z[i] + dz[i];
        }
        evaluations += 1;
        let jt_opt = if skip_jac { None } else { Some(&mut jt[..]) };
        if sys.eval(zt, rt, jt_opt).is_ok() {
            let ft = half_sq(rt);
            if ft.is_finite() && ft <= (1.0 - 2e-4) * f0 {
                let trial_norm = skip_jac.then(|| max_norm(rt));
                chord = trial_norm.is_some_and(|t| t <= CHORD_RATE * norm);
                carried_left = carried_left.saturating_sub(1);
                z.copy_from_slice(zt);
                std::mem::swap(r, rt);
                (r_norm, r_sq) = (trial_norm, Some(ft));
                if !skip_jac {
                    std::mem::swap(jac, jt);
                }
                jac_valid = !skip_jac;
                continue;
            }
        }
        if !newton_step {
            // the chord step did not reduce the residual: a Newton step
            // from z (its Jacobian evaluated first)
            chord = false;
            jac_valid = false;
            continue;
        }
        if norm <= settings.floor {
            // at the roundoff floor: no progress is possible; leave the
            // system evaluated at z
            evaluations += 1;
            let _ = sys.eval(z, r, None);
            return report(it, r, evaluations, Termination::Converged);
        }
        let mut alpha = 0.5;
        let mut accepted = false;
        let mut last_err = None;
        while alpha >= 1.0 / 1024.0 {
            for i in 0..n {
                zt[i] = z[i] + alpha * dz[i];
            }
            evaluations += 1;
            match sys.eval(zt, rt, Some(&mut jt[..])) {
                Ok(()) => {
                    let ft = half_sq(rt);
                    if ft.is_finite() && ft <= (1.0 - 2e-4 * alpha) * f0 {
                        accepted = true;
                        break;
                    }
                    // quadratic model of φ(α) = ½‖r‖² with φ'(0) = −2 f0
                    let a_q = if ft.is_finite() {
                        f0 * alpha * alpha / (ft - f0 + 2.0 * f0 * alpha)
                    } else {
                        0.1 * alpha
                    };
                    alpha = a_q.clamp(0.1 * alpha, 0.5 * alpha);
                }
                Err(e) => {
                    last_err = Some(e);
                    alpha *= 0.25;
                }
            }
        }
        if !accepted {
            let term = match last_err {
                Some(e) if half_sq(rt).is_nan() => Termination::EvalFailed(e),
                _ => Termination::LineSearchFailed,
            };
            return report(it + 1, r, evaluations, term);
        }
        z.copy_from_slice(zt);
        std::mem::swap(r, rt);
        std::mem::swap(jac, jt);
    }
    report(
        settings.max_iterations,
        r,
        evaluations,
        Termination::MaxIterations,
    )
}

#[cfg(test)]
mod norm_tests {
    use super::{inf_norm, max_norm};

    #[test]
    fn norm_and_worst_is_inf_norm() {
        // ties (the first largest wins), all zeros, an inf, NaNs, empty
        let cases: [&[f64]; 6] = [
            &[0.5, -3.0, 2.0, 3.0, -3.0, 1.0, 0.25],
            &[0.0, -0.0, 0.0, 0.0, 0.0],
            &[1.0, f64::INFINITY, 2.0, -f64::INFINITY, 0.5],
            &[1.0, f64::NAN, 7.0, f64::NAN, 0.5],
            &[],
            &[-2.5],
        ];
        for r in cases {
            let (a, b) = (super::norm_and_worst(r), inf_norm(r));
            assert_eq!((a.0.to_bits(), a.1), (b.0.to_bits(), b.1), "{r:?}");
        }
    }

    #[test]
    fn abs_max_is_the_max_fold() {
        let r = [0.5, -3.0, f64::NAN, 2.0, -0.0, 7.5, -7.5, 1.0, 0.25];
        for n in 0..=r.len() {
            for floor in [0.0, 1.0] {
                let fold = r[..n].iter().fold(floor, |m: f64, d| m.max(d.abs()));
                assert_eq!(
                    super::abs_max(&r[..n], floor).to_bits(),
                    fold.to_bits(),
                    "n = {n}"
                );
            }
        }
    }

    #[test]
    fn max_norm_is_inf_norm_bit_for_bit() {
        // lengths around the four lanes, signs, zeros, an inf, a NaN
        let mut x = 0.37f64;
        for n in [0usize, 1, 3, 4, 5, 7, 150, 151] {
            let mut r: Vec<f64> = (0..n)
                .map(|i| {
                    x = (x * 3.9 * (1.0 - x)).clamp(1e-3, 0.999);
                    (x - 0.5) * 10f64.powi(i as i32 % 7 - 3)
                })
                .collect();
            assert_eq!(max_norm(&r).to_bits(), inf_norm(&r).0.to_bits(), "n = {n}");
            if n > 2 {
                r[n / 2] = -f64::INFINITY;
                assert_eq!(max_norm(&r).to_bits(), f64::INFINITY.to_bits(), "n = {n}");
                r[n - 1] = f64::NAN;
                assert!(max_norm(&r).is_nan() && inf_norm(&r).0.is_nan(), "n = {n}");
            }
        }
    }
}
