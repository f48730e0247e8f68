//! Finite eigenvalues of a real sparse pencil `A v = λ C v` with a
//! singular `C`, nearest a shift, by shift-and-invert Arnoldi; and their
//! count in a disk by the argument principle.
//!
//! With `K = A − σ C` regular, `A v = λ C v` ⇔ `K⁻¹ C v = μ v`,
//! `μ = 1/(λ − σ)`: the infinite eigenvalues (the null space of `C`:
//! midpoint and constraint unknowns without inertia) become `μ = 0`, the
//! eigenvalues nearest `σ` the largest `|μ|`, which a Krylov space of
//! `K⁻¹C` finds first. `K` is factored once by the sparse banded QR
//! ([`crate::numerics::sparse`]), so one Arnoldi step costs a sparse
//! product and a banded solve: linear in the unknowns. The Krylov space
//! grows until the wanted Ritz values agree between two sizes to
//! [`RITZ_TOLERANCE`] (or it spans everything, when they are exact);
//! each eigenvector then comes from inverse iteration on the pencil and
//! is accepted on its residual ([`RESIDUAL_TOLERANCE`]).
//!
//! An iteration cannot prove it missed nothing, so [`count_in_disk`]
//! counts independently: the eigenvalues inside a circle are the winding
//! number of `det(A − zC)` along it (argument principle), each
//! determinant's phase from a banded LU of the complex matrix
//! ([`crate::numerics::sparse::SparseLu::determinant_phase`]). The caller
//! compares the count with what it found.

use super::linearize::Sparse;
use crate::numerics::sparse::SparseLu;
use nalgebra::{Complex, DMatrix};

/// `|Im μ| ≤ REAL_TOLERANCE |μ|` counts as real.
pub const REAL_TOLERANCE: f64 = 1e-6;

/// `|μ| ≤ INFINITE_TOLERANCE max |μ|` counts as an infinite eigenvalue
/// (the defective zero eigenvalue of `K⁻¹C` scatters into a rounding
/// cloud of this order; on the 20-interval cantilever 3e-13 of the
/// fundamental's `|μ|`, the 20th bending mode's 2.6e-4).
pub const INFINITE_TOLERANCE: f64 = 1e-7;

/// Largest relative residual `‖(A − λC)v‖∞ / ((‖A‖∞ + |λ|‖C‖∞)‖v‖∞)`
/// of an accepted eigenpair (genuine pairs after the inverse iteration:
/// 1e-16–1e-12).
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;

/// Two Krylov sizes agree on a wanted Ritz value `μ` when it moved by
/// less than this times the largest `|μ|`.
pub const RITZ_TOLERANCE: f64 = 1e-13;

/// Krylov vectors added between two convergence checks.
const KRYLOV_STEP: usize = 10;

/// One eigenpair.
#[derive(Debug, Clone, PartialEq)]
pub struct Eigenpair {
    /// `λ`.
    pub value: f64,
    /// `v` (unit ∞-norm, largest entry positive).
    pub vector: Vec<f64>,
}

/// What [`smallest`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The accepted eigenpairs, ascending.
    pub pairs: Vec<Eigenpair>,
    /// Complex finite eigenvalues with a real part below the last pair's
    /// (high discrete modes of the collocated, non-symmetric pencil may
    /// pair up as complex; among the wanted range there should be none).
    pub complex: usize,
    /// Radius of the disk about `σ` whose every eigenvalue was found
    /// (half-way to the next one beyond), for [`count_in_disk`].
    pub radius: f64,
    /// Finite eigenvalues (real or complex, kept or not) found in that
    /// disk.
    pub in_disk: usize,
    /// Finite eigenvalues in that disk by the argument principle
    /// ([`count_in_disk`]): equal to `in_disk` unless one was missed.
    pub counted: usize,
    /// Vectors of the search space.
    pub krylov: usize,
    /// Start vectors used (one, and one more each time the count showed
    /// an eigenvalue missing).
    pub seeds: usize,
}

/// Why the eigenproblem failed.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenError(pub String);

/// `A − z C` in the pattern `A ∪ C` (A's entries first).
fn pattern(a: &Sparse, c: &Sparse) -> Vec<(usize, usize)> {
    a.entries
        .iter()
        .chain(&c.entries)
        .map(|&(r, k, _)| (r, k))
        .collect()
}

fn shifted(a: &Sparse, c: &Sparse, z: f64) -> Vec<f64> {
    a.entries
        .iter()
        .map(|e| e.2)
        .chain(c.entries.iter().map(|e| -z * e.2))
        .collect()
}

/// Start vectors beyond the first tried when the count exceeds what was
/// found (each adds a Krylov sequence: a `k`-fold eigenvalue needs `k`).
const MAX_SEEDS: usize = 4;

/// The `k`-th fixed pseudo-random start vector.
fn seed(n: usize, k: usize) -> Vec<f64> {
    let p = [7919, 104729, 1299709, 15485863, 179424673][k % 5];
    (0..n)
        .map(|i| 1.0 + 0.5 * (((i + 1) * p % 1009) as f64 / 1009.0 - 0.5))
        .collect()
}

/// An orthonormal search space `V`, the operator's images `T V` and the
/// projection `B = Vᵀ T V` (Rayleigh–Ritz: any subspace, so that new start
/// vectors can join one Krylov sequence).
#[derive(Debug, Default)]
struct Subspace {
    basis: Vec<Vec<f64>>,
    images: Vec<Vec<f64>>,
    /// `b[i][j] = v_i · T v_j` for the vectors with images.
    b: Vec<Vec<f64>>,
}

impl Subspace {
    /// Orthogonalize `w` against the basis (twice) and add it; `false`
    /// when nothing of it is left (the space is invariant).
    fn add(&mut self, w: &[f64]) -> bool {
        let n0 = dot(w, w).sqrt();
        let mut w = w.to_vec();
        for _ in 0..2 {
            for b in &self.basis {
                let d = dot(&w, b);
                w.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
            }
        }
        let norm = dot(&w, &w).sqrt();
        if !(norm.is_finite() && norm > 1e-12 * n0) {
            return false;
        }
        w.iter_mut().for_each(|x| *x /= norm);
        self.basis.push(w);
        true
    }

    /// Extend `b` to the images present.
    fn project(&mut self) {
        let m = self.images.len();
        for row in self.b.iter_mut() {
            row.resize(m, 0.0);
        }
        for i in 0..m {
            if self.b.len() <= i {
                self.b.push(vec![0.0; m]);
            }
        }
        let j = m - 1;
        for i in 0..m {
            self.b[i][j] = dot(&self.basis[i], &self.images[j]);
            self.b[j][i] = dot(&self.basis[j], &self.images[i]);
        }
    }

    /// The Ritz values (see [`ritz`]).
    fn ritz(&self, sigma: f64) -> Vec<(Complex<f64>, Complex<f64>)> {
        let m = self.images.len();
        ritz(&DMatrix::from_fn(m, m, |i, j| self.b[i][j]), sigma)
    }
}

/// Radius of the disk about `σ` holding the first `m` of `values` (the
/// `count` wanted and the one beyond; half-way between those two), and
/// how many of `values` lie inside it.
fn disk(
    values: &[(Complex<f64>, Complex<f64>)],
    m: usize,
    sigma: f64,
    count: usize,
    keep: &impl Fn(f64) -> bool,
) -> (f64, usize) {
    let dist = |i: usize| (values[i].1 - sigma).norm();
    let reals = values[..m]
        .iter()
        .filter(|v| v.0.im.abs() <= REAL_TOLERANCE * v.0.norm() && keep(v.1.re))
        .count();
    // with fewer eigenvalues than asked (the space exhausted), beyond them all
    let radius = if reals == count + 1 && m >= 2 {
        0.5 * (dist(m - 2) + dist(m - 1))
    } else if m > 0 {
        2.0 * dist(m - 1)
    } else {
        0.0
    };
    let inside = values
        .iter()
        .filter(|v| (v.1 - sigma).norm() < radius)
        .count();
    (radius, inside)
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// The finite eigenvalues of `K⁻¹C` that are not rounding noise, as
/// `(μ, λ = σ + 1/μ)`, nearest `σ` first.
fn ritz(b: &DMatrix<f64>, sigma: f64) -> Vec<(Complex<f64>, Complex<f64>)> {
    let mu = b.complex_eigenvalues();
    let big = mu.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut out: Vec<_> = mu
        .iter()
        .filter(|z| z.norm() > INFINITE_TOLERANCE * big)
        .map(|&z| (z, Complex::new(sigma, 0.0) + Complex::new(1.0, 0.0) / z))
        .collect();
    out.sort_by(|a, b| {
        b.0.norm()
            .total_cmp(&a.0.norm())
            .then(a.0.im.total_cmp(&b.0.im))
    });
    out
}

/// Every value of `new` within `tol` of one of `old`.
fn settled(
    new: &[(Complex<f64>, Complex<f64>)],
    old: &[(Complex<f64>, Complex<f64>)],
    tol: f64,
) -> bool {
    new.iter()
        .all(|x| old.iter().any(|y| (x.0 - y.0).norm() <= tol))
}

/// How many of the nearest Ritz values (in `ritz` order) are wanted: up
/// to and including the `count + 1`-th real one `keep` accepts (the one
/// beyond bounds the disk), or all.
fn wanted(r: &[(Complex<f64>, Complex<f64>)], count: usize, keep: &impl Fn(f64) -> bool) -> usize {
    let mut kept = 0;
    for (i, (mu, lam)) in r.iter().enumerate() {
        if mu.im.abs() <= REAL_TOLERANCE * mu.norm() && keep(lam.re) {
            kept += 1;
            if kept == count + 1 {
                return i + 1;
            }
        }
    }
    r.len()
}

/// The `count` lowest real finite eigenvalues of `A v = λ C v` that
/// `keep` accepts, among those nearest `σ` (take `σ` below the spectrum
/// looked for, and not an eigenvalue itself: a zero-stiffness motion at
/// `σ = 0`), with eigenvectors.
pub fn smallest(
    a: &Sparse,
    c: &Sparse,
    sigma: f64,
    count: usize,
    keep: impl Fn(f64) -> bool,
) -> Result<Found, EigenError> {
    let n = a.n;
    let pat = pattern(a, c);
    let singular = |e| {
        EigenError(format!(
            "the shifted matrix A − σC (σ = {sigma:e}) is singular: σ is an eigenvalue ({e})"
        ))
    };
    let mut k = SparseLu::analyse(n, &pat).map_err(singular)?;
    k.factor(&shifted(a, c, sigma)).map_err(singular)?;
    let mut tmp = vec![0.0; n];
    let mut op = |x: &[f64], y: &mut Vec<f64>| -> Result<(), EigenError> {
        c.mul(x, &mut tmp);
        y.clone_from(&tmp);
        k.solve(y)
            .map_err(|e| EigenError(format!("solving with A − σC: {e}")))
    };
    let mut space = Subspace::default();
    let mut w = vec![0.0; n];
    let mut seeds = 0;
    let mut check = (2 * count + 20).min(n);
    let mut previous: Option<Vec<(Complex<f64>, Complex<f64>)>> = None;
    // start in the range of K⁻¹C (purges the infinite eigenvalues' part)
    op(&seed(n, 0), &mut w)?;
    if !space.add(&w) {
        return Err(EigenError("the mass matrix C is zero".into()));
    }
    let counted;
    let values = loop {
        // grow the Krylov sequence of the last vector until the wanted
        // Ritz values settle, or the space is invariant
        let j = space.basis.len() - 1;
        op(&space.basis[j], &mut w)?;
        let image = w.clone();
        let grew = space.add(&w);
        space.images.push(image);
        space.project();
        let size = space.images.len();
        let exhausted = !grew || size == n;
        if size < check && !exhausted {
            continue;
        }
        let r = space.ritz(sigma);
        let m = wanted(&r, count, &keep);
        let big = r.first().map_or(0.0, |z| z.0.norm());
        let converged = previous.as_ref().is_some_and(|p| {
            m == wanted(p, count, &keep)
                && m < r.len()
                && settled(&r[..m], &p[..m], RITZ_TOLERANCE * big)
        });
        if !(converged || exhausted) {
            previous = Some(r);
            check = (check + KRYLOV_STEP).min(n);
            continue;
        }
        // the independent count: an eigenvalue a single Krylov sequence
        // cannot see (a double one) shows as a deficit, met by a new seed
        let (radius, in_disk) = disk(&r, m, sigma, count, &keep);
        let inside = if radius > 0.0 {
            count_in_disk(a, c, sigma, radius)?
        } else {
            0
        };
        if inside == in_disk || seeds == MAX_SEEDS || size >= n {
            counted = inside;
            break r;
        }
        seeds += 1;
        if grew {
            // drop the pending Krylov vector: the new seed continues
            space.basis.pop();
        }
        op(&seed(n, seeds), &mut w)?;
        if !space.add(&w) {
            counted = inside;
            break r;
        }
        previous = None;
        check = (space.basis.len() + 2 * count + 20).min(n);
    };
    let dim = space.images.len();
    let m = wanted(&values, count, &keep);
    let (radius, in_disk) = disk(&values, m, sigma, count, &keep);
    let mut real: Vec<f64> = Vec::new();
    let mut complex = Vec::new();
    for (mu, lam) in &values[..m] {
        if mu.im.abs() <= REAL_TOLERANCE * mu.norm() {
            if keep(lam.re) {
                real.push(lam.re);
            }
        } else {
            complex.push(lam.re);
        }
    }
    real.sort_by(f64::total_cmp);
    real.truncate(count);
    let top = real.last().copied().unwrap_or(f64::NEG_INFINITY);
    let complex = complex.iter().filter(|&&x| x <= top).count();
    let (na, nc) = (a.norm_inf(), c.norm_inf());
    let mut pairs = Vec::new();
    let mut lu = SparseLu::analyse(n, &pat).map_err(singular)?;
    lu.set_pivot_tolerance(0.0);
    for (i, &lam) in real.iter().enumerate() {
        // a repeated value's vectors: independent ones of its eigenspace
        let twins: Vec<&[f64]> = pairs
            .iter()
            .filter(|p: &&Eigenpair| (p.value - lam).abs() <= 1e-8 * (lam.abs() + sigma.abs()))
            .map(|p| p.vector.as_slice())
            .collect();
        let v = vector(a, c, &mut lu, lam, sigma.abs(), i, &twins)?;
        let mut av = vec![0.0; n];
        let mut cv = vec![0.0; n];
        a.mul(&v, &mut av);
        c.mul(&v, &mut cv);
        let res = av
            .iter()
            .zip(&cv)
            .map(|(x, y)| (x - lam * y).abs())
            .fold(0.0, f64::max);
        let vmax = v.iter().map(|x| x.abs()).fold(0.0, f64::max);
        if res / ((na + lam.abs() * nc) * vmax) <= RESIDUAL_TOLERANCE {
            pairs.push(Eigenpair {
                value: lam,
                vector: v,
            });
        }
    }
    Ok(Found {
        pairs,
        complex,
        radius,
        in_disk,
        counted,
        krylov: dim,
        seeds: seeds + 1,
    })
}

/// An eigenvector of `λ` by inverse iteration on `A − (λ + δ) C`,
/// `δ = 1e-9 (|λ| + scale)`, factored in `lu` (the pattern `A ∪ C`), from
/// start vector `k`, kept free of the `twins` already found for the same
/// (repeated) value: the iteration stays in the eigenspace, so another
/// vector of it comes out.
#[allow(clippy::too_many_arguments)]
fn vector(
    a: &Sparse,
    c: &Sparse,
    lu: &mut SparseLu,
    lam: f64,
    scale: f64,
    k: usize,
    twins: &[&[f64]],
) -> Result<Vec<f64>, EigenError> {
    let n = a.n;
    let shift = lam + 1e-9 * (lam.abs() + scale);
    lu.factor(&shifted(a, c, shift))
        .map_err(|e| EigenError(format!("inverse iteration at λ = {lam:e}: {e}")))?;
    let mut x = seed(n, k);
    let mut y = vec![0.0; n];
    // twins orthonormalized, to project them out
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for t in twins {
        let mut u = t.to_vec();
        for b in &basis {
            let d = dot(&u, b);
            u.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
        }
        let nu = dot(&u, &u).sqrt();
        if nu > 0.0 {
            u.iter_mut().for_each(|x| *x /= nu);
            basis.push(u);
        }
    }
    for _ in 0..4 {
        c.mul(&x, &mut y);
        lu.solve(&mut y)
            .map_err(|e| EigenError(format!("inverse iteration at λ = {lam:e}: {e}")))?;
        for b in &basis {
            let d = dot(&y, b);
            y.iter_mut().zip(b).for_each(|(x, v)| *x -= d * v);
        }
        let m = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if !(m.is_finite() && m > 0.0) {
            return Err(EigenError("inverse iteration did not converge".into()));
        }
        x.iter_mut().zip(&y).for_each(|(a, b)| *a = b / m);
    }
    let imax = (0..n).fold(0, |b, i| if x[i].abs() > x[b].abs() { i } else { b });
    if x[imax] < 0.0 {
        x.iter_mut().for_each(|v| *v = -*v);
    }
    Ok(x)
}

/// Samples of the half circle to start the winding count with.
const COUNT_SAMPLES: usize = 48;

/// Largest phase change accepted between two samples (rad); a larger one
/// is bisected.
const COUNT_STEP: f64 = std::f64::consts::FRAC_PI_4;

/// Determinants allowed per count.
const COUNT_BUDGET: usize = 4000;

/// The number of finite eigenvalues of `A v = λ C v` inside the circle
/// `|z − centre| = radius`: the winding number of `det(A − zC)` along it.
/// `A` and `C` are real, so `det(A − z̄C)` is the conjugate of
/// `det(A − zC)` and the upper half circle, traced from `centre + radius`
/// to `centre − radius`, turns the phase by `π` per eigenvalue. The
/// circle must pass between eigenvalues (`radius` half-way between two).
pub fn count_in_disk(
    a: &Sparse,
    c: &Sparse,
    centre: f64,
    radius: f64,
) -> Result<usize, EigenError> {
    let pat = pattern(a, c);
    let lu = SparseLu::analyse(a.n, &pat).map_err(|e| EigenError(format!("count: {e}")))?;
    let mut evaluations = 0;
    let mut phase = |theta: f64| -> Result<f64, EigenError> {
        evaluations += 1;
        if evaluations > COUNT_BUDGET {
            return Err(EigenError(format!(
                "count: the phase of det(A − zC) did not settle in {COUNT_BUDGET} evaluations \
                 (an eigenvalue on the circle |z − {centre:e}| = {radius:e})"
            )));
        }
        let z = Complex::new(centre, 0.0) + Complex::from_polar(radius, theta);
        let values: Vec<Complex<f64>> = a
            .entries
            .iter()
            .map(|e| Complex::new(e.2, 0.0))
            .chain(c.entries.iter().map(|e| -z * e.2))
            .collect();
        lu.determinant_phase(&values)
            .map(|p| p.0)
            .map_err(|e| EigenError(format!("count: det(A − zC) at z = {z}: {e}")))
    };
    let wrap = |d: f64| d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
    let pi = std::f64::consts::PI;
    let mut total = 0.0;
    let mut stack: Vec<(f64, f64, f64, f64)> = Vec::new();
    let mut t0 = 0.0;
    let mut p0 = phase(0.0)?;
    for i in 1..=COUNT_SAMPLES {
        let t1 = pi * i as f64 / COUNT_SAMPLES as f64;
        let p1 = phase(t1)?;
        stack.push((t0, p0, t1, p1));
        while let Some((ta, pa, tb, pb)) = stack.pop() {
            let d = wrap(pb - pa);
            if d.abs() <= COUNT_STEP {
                total += d;
                continue;
            }
            let tm = 0.5 * (ta + tb);
            let pm = phase(tm)?;
            // the later half first onto the stack: the earlier is summed next
            stack.push((tm, pm, tb, pb));
            stack.push((ta, pa, tm, pm));
        }
        (t0, p0) = (t1, p1);
    }
    let turns = total / pi;
    let k = turns.round();
    if (turns - k).abs() > 0.1 || k < 0.0 {
        return Err(EigenError(format!(
            "count: the phase of det(A − zC) turned by {turns:.3} π, not a whole number"
        )));
    }
    Ok(k as usize)
}
