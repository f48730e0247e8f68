//! Damped Newton with a backtracking line search on `½‖r‖²`, and a small
//! dense LU that names the pivot it could not find.
//!
//! Stage: numerics. The problem supplies a fixed Jacobian sparsity pattern
//! once and then fills values in pattern order (duplicates summed), so a
//! dense or a sparse factorisation can sit behind the same interface.
//!
//! ## Reference
//! Dennis, J. E., Schnabel, R. B. (1996), *Numerical Methods for
//! Unconstrained Optimization and Nonlinear Equations*, SIAM, ch. 6.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

pub use crate::numerics::sparse::LinearError;
use crate::numerics::sparse::SparseLu;

/// A square nonlinear system `r(z) = 0` with a fixed Jacobian pattern.
pub trait System {
    /// Number of unknowns (= residuals).
    fn dim(&self) -> usize;
    /// Jacobian pattern `(row, col)`; values come in this order.
    fn pattern(&self) -> Vec<(usize, usize)>;
    /// Residual at `z`, and the Jacobian values if `jac` is given.
    fn eval(&mut self, z: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> Result<(), String>;
}

/// Why Newton stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Termination {
    /// `‖r‖∞ ≤ tol`.
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// No step along the Newton direction reduced `½‖r‖²`.
    LineSearchFailed,
    /// The Jacobian is singular at the pivot for unknown `col` (original
    /// index), the largest remaining entry being in residual `row`.
    Singular {
        /// Residual index.
        row: usize,
        /// Unknown index.
        col: usize,
    },
    /// The residual could not be evaluated (e.g. overload, NaN).
    EvalFailed(String),
}

/// Outcome of a Newton solve (argmin-style report).
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonReport {
    /// Iterations (Jacobian factorisations) spent.
    pub iterations: usize,
    /// Final residual ∞-norm.
    pub residual_norm: f64,
    /// Index of the largest residual.
    pub worst: usize,
    /// Residual evaluations.
    pub evaluations: usize,
    /// Why it stopped.
    pub termination: Termination,
}

/// Newton settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Tolerance on `‖r‖∞` (scaled residuals).
    pub tol: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Roundoff floor of the residual: a point with `‖r‖∞ ≤ floor` where the
    /// line search can make no progress counts as converged.
    pub floor: f64,
}

/// A full Newton step is evaluated without the Jacobian when quadratic
/// convergence, with the constant `C = ‖r_k‖/‖r_{k−1}‖²` of the last step,
/// predicts `‖r_{k+1}‖ ≤ PREDICT_MARGIN · tol`. Measured on the slider-crank
/// (trapezoidal, 5 ms): residuals 5e-3 → 1e-7 → 3e-13 (tol 1e-10), the
/// prediction for the third evaluation ≈ 1e-17.
pub const PREDICT_MARGIN: f64 = 1e-2;

/// Dense LU with partial pivoting, column-major `n × n`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLu {
    n: usize,
    a: Vec<f64>,
    perm: Vec<usize>,
}

impl DenseLu {
    /// Factor the matrix given as pattern/values (duplicates summed).
    pub fn factor(
        n: usize,
        pattern: &[(usize, usize)],
        values: &[f64],
    ) -> Result<Self, LinearError> {
        let mut a = vec![0.0; n * n];
        for (&(r, c), &v) in pattern.iter().zip(values) {
            a[c * n + r] += v;
        }
        let amax = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let tiny = 1e-14 * amax.max(f64::MIN_POSITIVE);
        let mut perm: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let (mut p, mut best) = (k, a[k * n + k].abs());
            for i in k + 1..n {
                let x = a[k * n + i].abs();
                if x > best {
                    best = x;
                    p = i;
                }
            }
            if best.is_nan() || best <= tiny {
                return Err(LinearError::Singular {
                    row: perm[p],
                    col: k,
                });
            }
            if p != k {
                perm.swap(p, k);
                for c in 0..n {
                    a.swap(c * n + p, c * n + k);
                }
            }
            let piv = a[k * n + k];
            let (left, right) = a.split_at_mut((k + 1) * n);
            let col_k = &mut left[k * n + k + 1..];
            for x in col_k.iter_mut() {
                *x /= piv;
            }
            // rank-one update of the trailing columns (slices: vectorised)
            for col_c in right.chunks_exact_mut(n) {
                let akc = col_c[k];
                if akc != 0.0 {
                    for (x, l) in col_c[k + 1..].iter_mut().zip(col_k.iter()) {
                        *x -= l * akc;
                    }
                }
            }
        }
        Ok(DenseLu { n, a, perm })
    }

    /// Solve in place.
    pub fn solve(&self, rhs: &mut [f64]) {
        let n = self.n;
        let mut y: Vec<f64> = self.perm.iter().map(|&p| rhs[p]).collect();
        for c in 0..n {
            let yc = y[c];
            for i in c + 1..n {
                y[i] -= self.a[c * n + i] * yc;
            }
        }
        for c in (0..n).rev() {
            y[c] /= self.a[c * n + c];
            let yc = y[c];
            for i in 0..c {
                y[i] -= self.a[c * n + i] * yc;
            }
        }
        rhs.copy_from_slice(&y);
    }
}

/// The linear solver behind Newton: dense for small systems, the sparse
/// banded QR of [`crate::numerics::sparse`] (analysed once per pattern) for
/// larger ones, so the cost grows linearly with links and segments.
#[derive(Debug)]
pub enum Linear {
    /// Dense LU; holds the last factorisation.
    Dense(Option<DenseLu>),
    /// Sparse factorisation with a fixed pattern.
    Sparse(Box<SparseLu>),
}

/// Largest system solved densely. Measured (release, whole runs): the paper's
/// four-bar at 1 ms, n = 24, 531 ms dense vs 792 ms sparse; the rod at
/// Δt = 1e-4 s, n = 78, 852 vs 880 ms; above this size the banded QR's
/// linear cost wins.
pub const DENSE_MAX: usize = 80;

impl Linear {
    /// Choose a solver for a system of size `n` with this pattern.
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Self {
        if n <= DENSE_MAX {
            return Linear::Dense(None);
        }
        match SparseLu::analyse(n, pattern) {
            Ok(lu) => Linear::Sparse(Box::new(lu)),
            // a structurally singular pattern: the dense factorisation
            // names the pivot it cannot find
            Err(_) => Linear::Dense(None),
        }
    }

    fn factor(
        &mut self,
        n: usize,
        pattern: &[(usize, usize)],
        values: &[f64],
    ) -> Result<(), LinearError> {
        match self {
            Linear::Dense(f) => {
                *f = None;
                *f = Some(DenseLu::factor(n, pattern, values)?);
                Ok(())
            }
            Linear::Sparse(lu) => lu.factor(values),
        }
    }

    fn apply(&self, rhs: &mut [f64]) -> Result<(), LinearError> {
        match self {
            Linear::Dense(Some(lu)) => {
                lu.solve(rhs);
                Ok(())
            }
            Linear::Dense(None) => Err(LinearError::Dimension("no factorisation".into())),
            Linear::Sparse(lu) => lu.solve(rhs),
        }
    }
}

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
    let n = sys.dim();
    let mut r = vec![0.0; n];
    let mut jac = vec![0.0; pattern.len()];
    let mut evaluations = 1;
    let report = |it, r: &[f64], evals, term| {
        let (norm, worst) = inf_norm(r);
        NewtonReport {
            iterations: it,
            residual_norm: norm,
            worst,
            evaluations: evals,
            termination: term,
        }
    };
    if let Err(e) = sys.eval(z, &mut r, Some(&mut jac)) {
        return report(0, &r, evaluations, Termination::EvalFailed(e));
    }
    let mut zt = vec![0.0; n];
    let mut rt = vec![0.0; n];
    let mut jt = vec![0.0; pattern.len()];
    let mut dz = vec![0.0; n];
    // Measured: a residual-only evaluation (no sensitivities) costs ~2/3 of
    // a full one, too little for chord steps to pay (the rod: 35 ms full
    // Newton vs 48 ms with chord steps), so every trial carries the
    // Jacobian — except a full step that quadratic convergence predicts to
    // land below the tolerance (see `PREDICT_MARGIN`): its Jacobian would
    // never be used, and is evaluated afterwards if the prediction fails.
    let mut jac_valid = true;
    let mut prev_norm = f64::NAN;
    for it in 0..=settings.max_iterations {
        let (norm, _) = inf_norm(&r);
        if !norm.is_finite() {
            return report(
                it,
                &r,
                evaluations,
                Termination::EvalFailed("non-finite residual".into()),
            );
        }
        if norm <= settings.tol {
            return report(it, &r, evaluations, Termination::Converged);
        }
        if it == settings.max_iterations {
            return report(it, &r, evaluations, Termination::MaxIterations);
        }
        if !jac_valid {
            evaluations += 1;
            if let Err(e) = sys.eval(z, &mut r, Some(&mut jac)) {
                return report(it, &r, evaluations, Termination::EvalFailed(e));
            }
            jac_valid = true;
        }
        // quadratic convergence ‖r_{k+1}‖ ≈ C ‖r_k‖², C from the last step
        let predicted = norm / (prev_norm * prev_norm) * norm * norm;
        let skip_jac = predicted <= PREDICT_MARGIN * settings.tol && norm < prev_norm;
        prev_norm = norm;
        if let Err(e) = lin.factor(n, pattern, &jac) {
            let term = match e {
                LinearError::Singular { row, col } => Termination::Singular { row, col },
                LinearError::StructurallySingular { rows, cols } => Termination::Singular {
                    row: rows.first().copied().unwrap_or(0),
                    col: cols.first().copied().unwrap_or(0),
                },
                e => Termination::EvalFailed(e.to_string()),
            };
            return report(it, &r, evaluations, term);
        }
        for (d, x) in dz.iter_mut().zip(&r) {
            *d = -x;
        }
        if let Err(e) = lin.apply(&mut dz) {
            return report(it, &r, evaluations, Termination::EvalFailed(e.to_string()));
        }
        // A full step below roundoff of the scaled unknowns: the residual is
        // at its floor (e.g. large inertia terms cancelling at tiny Δt).
        let step = dz.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let zmax = z.iter().fold(1.0f64, |m, d| m.max(d.abs()));
        if step <= 1e-13 * zmax && norm <= 1e3 * settings.tol {
            return report(it, &r, evaluations, Termination::Converged);
        }
        let f0 = half_sq(&r);
        // the full step first
        for i in 0..n {
            zt[i] = z[i] + dz[i];
        }
        evaluations += 1;
        let jt_opt = if skip_jac { None } else { Some(&mut jt[..]) };
        if sys.eval(&zt, &mut rt, jt_opt).is_ok() {
            let ft = half_sq(&rt);
            if ft.is_finite() && ft <= (1.0 - 2e-4) * f0 {
                z.copy_from_slice(&zt);
                std::mem::swap(&mut r, &mut rt);
                std::mem::swap(&mut jac, &mut jt);
                jac_valid = !skip_jac;
                continue;
            }
        }
        if norm <= settings.floor {
            // at the roundoff floor: no progress is possible; leave the
            // system evaluated at z
            evaluations += 1;
            let _ = sys.eval(z, &mut r, None);
            return report(it, &r, evaluations, Termination::Converged);
        }
        let mut alpha = 0.5;
        let mut accepted = false;
        let mut last_err = None;
        while alpha >= 1.0 / 1024.0 {
            for i in 0..n {
                zt[i] = z[i] + alpha * dz[i];
            }
            evaluations += 1;
            match sys.eval(&zt, &mut rt, Some(&mut jt)) {
                Ok(()) => {
                    let ft = half_sq(&rt);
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
                Some(e) if half_sq(&rt).is_nan() => Termination::EvalFailed(e),
                _ => Termination::LineSearchFailed,
            };
            return report(it + 1, &r, evaluations, term);
        }
        z.copy_from_slice(&zt);
        std::mem::swap(&mut r, &mut rt);
        std::mem::swap(&mut jac, &mut jt);
    }
    report(
        settings.max_iterations,
        &r,
        evaluations,
        Termination::MaxIterations,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Rosen;
    impl System for Rosen {
        fn dim(&self) -> usize {
            2
        }
        fn pattern(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (1, 0), (1, 1)]
        }
        fn eval(&mut self, z: &[f64], r: &mut [f64], j: Option<&mut [f64]>) -> Result<(), String> {
            r[0] = 1.0 - z[0];
            r[1] = 10.0 * (z[1] - z[0] * z[0]);
            if let Some(j) = j {
                j[0] = -1.0;
                j[1] = -20.0 * z[0];
                j[2] = 10.0;
            }
            Ok(())
        }
    }

    #[test]
    fn newton_solves_rosenbrock_residuals() {
        let mut s = Rosen;
        let p = s.pattern();
        let mut lin = Linear::new(2, &p);
        let mut z = [-1.2, 1.0];
        let rep = solve(
            &mut s,
            &mut lin,
            &p,
            &mut z,
            &NewtonSettings {
                tol: 1e-12,
                max_iterations: 30,
                floor: 0.0,
            },
        );
        assert_eq!(rep.termination, Termination::Converged);
        assert!((z[0] - 1.0).abs() < 1e-12 && (z[1] - 1.0).abs() < 1e-12);
        assert!(rep.iterations <= 30, "{}", rep.iterations);
    }

    #[test]
    fn dense_lu_solves_and_names_singular_pivot() {
        let p = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)];
        let lu = DenseLu::factor(3, &p, &[2.0, 1.0, 1.0, 3.0, 4.0]).unwrap();
        let mut b = [3.0, 4.0, 8.0];
        lu.solve(&mut b);
        assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14);
        assert!((b[2] - 2.0).abs() < 1e-14);
        // rows 0 and 1 are parallel: after pivoting on row 1, row 0 is left
        // with nothing in column 1
        let err = DenseLu::factor(3, &p, &[1.0, 1.0, 2.0, 2.0, 4.0]).unwrap_err();
        assert_eq!(err, LinearError::Singular { row: 0, col: 1 });
    }
}
