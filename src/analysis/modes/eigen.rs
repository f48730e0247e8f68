//! Finite eigenvalues of a real matrix pencil `A v = λ C v` with a
//! singular `C`, by a shift-and-invert standard eigenproblem.
//!
//! With `K = A − σ C` regular, `A v = λ C v` ⇔ `K⁻¹ C v = μ v`,
//! `μ = 1/(λ − σ)`: the infinite eigenvalues (the null space of `C`:
//! midpoint and constraint unknowns without inertia) become `μ = 0` and
//! drop out, every finite one is a nonzero `μ`. All eigenvalues of the
//! dense `K⁻¹ C` come from one real Schur decomposition, so none is
//! missed or counted twice (there is no root search that could skip one);
//! a real `λ` is one whose `μ` has an imaginary part below
//! [`REAL_TOLERANCE`] of `|μ|`. The shift `σ` must not be an eigenvalue
//! itself (a zero-stiffness mechanism motion at `σ = 0`): callers take it
//! below the spectrum they look for.

use nalgebra::{DMatrix, DVector};

/// `|Im μ| ≤ REAL_TOLERANCE |μ|` counts as real.
pub const REAL_TOLERANCE: f64 = 1e-6;

/// `|μ| ≤ INFINITE_TOLERANCE max |μ|` counts as an infinite eigenvalue.
/// The zero eigenvalue of `(A − σC)⁻¹C` is defective (Jordan blocks from
/// the massless unknowns), so rounding scatters it into a cloud of radius
/// `ε^{1/k} ‖·‖`; measured on the 20-interval cantilever, the cloud's
/// largest `|μ|` is 3e-13 of the fundamental's, the 20th bending mode's
/// 2.6e-4. The bound keeps every mode with `λ − σ < 1e7 (λ₁ − σ)`.
pub const INFINITE_TOLERANCE: f64 = 1e-7;

/// Largest relative residual `‖(A − λC)v‖∞ / ((‖A‖∞ + |λ|‖C‖∞)‖v‖∞)`
/// of an accepted eigenpair (genuine pairs after the inverse iteration:
/// 1e-16–1e-12).
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;

/// One eigenpair.
#[derive(Debug, Clone, PartialEq)]
pub struct Eigenpair {
    /// `λ`.
    pub value: f64,
    /// `v` (unit ∞-norm, largest entry positive).
    pub vector: DVector<f64>,
}

/// Why the eigenproblem failed.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenError(pub String);

/// The real finite eigenvalues of `A v = λ C v` that `keep` accepts,
/// ascending, the first `count` with eigenvectors, and how many complex
/// finite eigenvalues have a real part below the last one returned (high
/// discrete modes of the collocated, non-symmetric pencil may pair up as
/// complex; among the returned range there should be none).
pub fn smallest(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    sigma: f64,
    count: usize,
    keep: impl Fn(f64) -> bool,
) -> Result<(Vec<Eigenpair>, usize), EigenError> {
    let k = a - c * sigma;
    let lu = k.clone().lu();
    let t = lu.solve(c).ok_or_else(|| {
        EigenError(format!(
            "the shifted matrix A − σC (σ = {sigma:e}) is singular: σ is an eigenvalue"
        ))
    })?;
    if t.iter().any(|x| !x.is_finite()) {
        return Err(EigenError("non-finite entries in (A − σC)⁻¹C".into()));
    }
    let mu = t.complex_eigenvalues();
    let big = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut real = Vec::new();
    let mut complex = Vec::new();
    for z in mu.iter() {
        if z.norm() <= INFINITE_TOLERANCE * big {
            continue;
        }
        if z.im.abs() <= REAL_TOLERANCE * z.norm() {
            let lam = sigma + 1.0 / z.re;
            if keep(lam) {
                real.push(lam);
            }
        } else {
            complex.push(sigma + (1.0 / *z).re);
        }
    }
    real.sort_by(f64::total_cmp);
    let top = real
        .get(count.min(real.len()).saturating_sub(1))
        .copied()
        .unwrap_or(f64::NEG_INFINITY);
    let complex = complex.iter().filter(|&&x| x <= top).count();
    let mut out = Vec::new();
    let norm = |m: &DMatrix<f64>| {
        m.row_iter()
            .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let (na, nc) = (norm(a), norm(c));
    for &lam in &real {
        if out.len() == count {
            break;
        }
        // a value from the rounding cloud of the infinite eigenvalues has
        // no eigenvector: inverse iteration lands on another eigenvalue's
        // (or on C's null space), and the residual shows it
        let v = vector(a, c, lam, sigma.abs())?;
        let r = (a * &v - c * &v * lam).amax() / ((na + lam.abs() * nc) * v.amax());
        if r <= RESIDUAL_TOLERANCE {
            out.push(Eigenpair {
                value: lam,
                vector: v,
            });
        }
    }
    Ok((out, complex))
}

/// An eigenvector of `λ` by inverse iteration on `A − (λ + δ) C`,
/// `δ = 1e-9 (|λ| + scale)`.
fn vector(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    lam: f64,
    scale: f64,
) -> Result<DVector<f64>, EigenError> {
    let n = a.nrows();
    let shift = lam + 1e-9 * (lam.abs() + scale);
    let lu = (a - c * shift).lu();
    let mut x = DVector::from_fn(n, |i, _| 1.0 + 0.1 * ((i * 7919 % 17) as f64 / 17.0));
    for _ in 0..4 {
        let y = lu
            .solve(&(c * &x))
            .ok_or_else(|| EigenError("inverse iteration hit a singular matrix".into()))?;
        let m = y.amax();
        if !(m.is_finite() && m > 0.0) {
            return Err(EigenError("inverse iteration did not converge".into()));
        }
        x = y / m;
    }
    let (imax, _) =
        x.iter().enumerate().fold(
            (0, 0.0),
            |(bi, bv), (i, v)| if v.abs() > bv { (i, v.abs()) } else { (bi, bv) },
        );
    if x[imax] < 0.0 {
        x = -x;
    }
    Ok(x)
}
