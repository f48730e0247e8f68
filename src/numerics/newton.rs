//! Damped Newton with a backtracking line search on `½‖r‖²`, and a dense
//! LU that exploits the Jacobian's fixed pattern and names the pivot it
//! could not find.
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

/// Largest observed contraction `‖r_{k+1}‖/‖r_k‖` (∞-norms) after which
/// the next step reuses the factors of the last Jacobian (a chord step,
/// evaluated without the Jacobian) instead of evaluating a fresh one.
/// The chord converges linearly at about the rate of the step before it;
/// its step costs one residual-only evaluation, a fresh Newton step a full
/// evaluation, a factorisation and the evaluation after it (issue 12).
pub const CHORD_RATE: f64 = 0.25;

/// Dense LU with partial pivoting (`P A = L U`), row-major `n × n`, that
/// exploits the fixed sparsity pattern of the shooting Jacobians.
///
/// Every row keeps its nonzero column extent `[start, end)`: `start` is its
/// first pattern column (elimination never fills to its left), `end` grows
/// as the row picks up fill from the pivot rows that update it. Step `k`
/// looks only at the rows whose extent contains `k` and updates each only
/// over the pivot row's extent, contiguous slices of one row. On a chain of
/// `m` 6×6 blocks plus a few boundary or joint rows the work is about
/// `m · 6 · 9 · 8` flops instead of the `⅔ n³` of a full LU, while the pivot
/// choice, the multipliers and every floating-point operation on a nonzero
/// are those of the textbook right-looking LU with partial pivoting (first
/// largest `|a_ik|` in position order), so results are bit-identical to it
/// for finite values.
///
/// Rows are addressed through the row permutation and never moved; the
/// storage, the permutation and the extents are reused by
/// [`DenseLu::refactor`], which zeroes only the initial extents.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLu {
    n: usize,
    /// Row-major storage, row `r` = original residual `r`: multipliers of
    /// `L` left of the row's pivot column, `U` from it on.
    a: Vec<f64>,
    /// Original row at each pivot position.
    perm: Vec<usize>,
    /// First pattern column of each original row (`n` for an empty row).
    start: Vec<usize>,
    /// Pattern extent end (exclusive) of each original row.
    end0: Vec<usize>,
    /// Extent end after fill (exclusive) of each original row.
    end: Vec<usize>,
    /// Storage index of each pattern entry.
    slot: Vec<usize>,
    /// Rows in ascending order of `start` (ties by index).
    by_start: Vec<usize>,
    /// Pivot position of each original row (inverse of `perm`).
    pos: Vec<usize>,
    /// Work: the rows that may hold an entry in the current column.
    active: Vec<usize>,
    /// Work: the pivot row's `U` part during elimination.
    urow: Vec<f64>,
    /// A pattern entry outside `n × n`, reported by every factorisation.
    invalid: Option<String>,
    /// Whether the storage holds a successful factorisation.
    factored: bool,
    /// `max |U| / max |A|` of the last successful factorisation.
    growth: f64,
}

impl DenseLu {
    /// Prepare storage and row extents for the pattern of an `n × n`
    /// matrix (entries `(row, col)`, duplicates allowed). Never fails: an
    /// entry outside the matrix is reported by [`DenseLu::refactor`].
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Self {
        let mut start = vec![n; n];
        let mut end0 = vec![0; n];
        let mut invalid = None;
        for (k, &(r, c)) in pattern.iter().enumerate() {
            if r >= n || c >= n {
                invalid.get_or_insert_with(|| {
                    format!("pattern entry {k} is ({r}, {c}), outside a {n}×{n} matrix")
                });
                continue;
            }
            start[r] = start[r].min(c);
            end0[r] = end0[r].max(c + 1);
        }
        let slot = pattern
            .iter()
            .map(|&(r, c)| if r < n && c < n { r * n + c } else { 0 })
            .collect();
        let mut by_start: Vec<usize> = (0..n).collect();
        by_start.sort_by_key(|&r| start[r]);
        DenseLu {
            n,
            a: vec![0.0; n * n],
            perm: (0..n).collect(),
            pos: (0..n).collect(),
            by_start,
            active: Vec::with_capacity(n),
            end: end0.clone(),
            start,
            end0,
            slot,
            urow: vec![0.0; n],
            invalid,
            factored: false,
            growth: 1.0,
        }
    }

    /// Factor the matrix given as pattern/values (duplicates summed).
    ///
    /// Errors as [`DenseLu::refactor`].
    pub fn factor(
        n: usize,
        pattern: &[(usize, usize)],
        values: &[f64],
    ) -> Result<Self, LinearError> {
        let mut lu = DenseLu::new(n, pattern);
        lu.refactor(values)?;
        Ok(lu)
    }

    /// Factor new values, in the order of the pattern given to
    /// [`DenseLu::new`] (duplicates summed).
    ///
    /// Errors: [`LinearError::Dimension`] for a pattern entry outside the
    /// matrix or a value count other than the pattern length;
    /// [`LinearError::Singular`] when at step `k` no remaining row has an
    /// entry in column `k` above `1e-14` times the largest entry of the
    /// matrix, or the entry at pivot position `k` is NaN: `col = k` is the
    /// unknown (original index), `row` the original residual holding the
    /// largest remaining entry (the one at pivot position `k` if all are
    /// zero). After an error, [`DenseLu::solve`] refuses to run until a
    /// factorisation succeeds.
    pub fn refactor(&mut self, values: &[f64]) -> Result<(), LinearError> {
        self.factored = false;
        if let Some(msg) = &self.invalid {
            return Err(LinearError::Dimension(msg.clone()));
        }
        if values.len() != self.slot.len() {
            return Err(LinearError::Dimension(format!(
                "{} values for a pattern of {} entries",
                values.len(),
                self.slot.len()
            )));
        }
        let n = self.n;
        let a = &mut self.a;
        let (start, end) = (&self.start, &mut self.end);
        for r in 0..n {
            if start[r] < self.end0[r] {
                a[r * n + start[r]..r * n + self.end0[r]].fill(0.0);
            }
            end[r] = self.end0[r];
        }
        for (&s, &v) in self.slot.iter().zip(values) {
            a[s] += v;
        }
        let mut lanes = [0.0f64; 4];
        for r in 0..n {
            if start[r] < end[r] {
                abs_max(&mut lanes, &a[r * n + start[r]..r * n + end[r]]);
            }
        }
        let amax = lanes.iter().fold(0.0f64, |m, &x| m.max(x));
        let tiny = 1e-14 * amax.max(f64::MIN_POSITIVE);
        let (perm, pos) = (&mut self.perm, &mut self.pos);
        for k in 0..n {
            perm[k] = k;
            pos[k] = k;
        }
        // Unpivoted rows whose extent may contain the current column, in
        // no particular order: a row joins at its first column and leaves
        // when pivoted or when its extent ends.
        let active = &mut self.active;
        active.clear();
        let mut joined = 0;
        let urow = &mut self.urow;
        for k in 0..n {
            while joined < n && start[self.by_start[joined]] <= k {
                active.push(self.by_start[joined]);
                joined += 1;
            }
            // The pivot is the first largest |a_ik| in position order; a
            // NaN at position k is reported, other NaNs are passed over.
            let rk = perm[k];
            if start[rk] <= k && k < end[rk] && a[rk * n + k].is_nan() {
                return Err(LinearError::Singular { row: rk, col: k });
            }
            let (mut p, mut best) = (k, 0.0f64);
            for &r in active.iter() {
                if k < end[r] {
                    let x = a[r * n + k].abs();
                    if x > best || (x >= best && pos[r] < p) {
                        best = x;
                        p = pos[r];
                    }
                }
            }
            if best <= tiny {
                return Err(LinearError::Singular {
                    row: perm[p],
                    col: k,
                });
            }
            perm.swap(p, k);
            pos[perm[p]] = p;
            pos[perm[k]] = k;
            let pr = perm[k];
            let piv = a[pr * n + k];
            let ek = end[pr];
            urow[k + 1..ek].copy_from_slice(&a[pr * n + k + 1..pr * n + ek]);
            let u = &urow[k + 1..ek];
            let mut kept = 0;
            for idx in 0..active.len() {
                let r = active[idx];
                if r == pr || end[r] <= k {
                    continue;
                }
                let row = &mut a[r * n..(r + 1) * n];
                let x = row[k];
                if x != 0.0 {
                    let l = x / piv;
                    row[k] = l;
                    if end[r] < ek {
                        row[end[r]..ek].fill(0.0);
                        end[r] = ek;
                    }
                    // rank-one update over the pivot row's extent (vectorised)
                    for (y, &v) in row[k + 1..ek].iter_mut().zip(u) {
                        *y -= l * v;
                    }
                }
                if end[r] > k + 1 {
                    active[kept] = r;
                    kept += 1;
                }
            }
            active.truncate(kept);
        }
        let mut lanes = [0.0f64; 4];
        for (i, &r) in perm.iter().enumerate() {
            abs_max(&mut lanes, &a[r * n + i..r * n + end[r]]);
        }
        let umax = lanes.iter().fold(0.0f64, |m, &x| m.max(x));
        self.growth = if amax > 0.0 { umax / amax } else { 1.0 };
        self.factored = true;
        Ok(())
    }

    /// Growth factor of the last successful factorisation \[-\]: the
    /// largest `|U_ij|` over the largest `|A_ij|`. Partial pivoting keeps
    /// it at 1 to a few hundred on these Jacobians, but it can grow
    /// exponentially with the number of shooting segments on adversarial
    /// block chains (Wright 1993), when the solve loses `log10(growth)`
    /// digits.
    pub fn growth(&self) -> f64 {
        self.growth
    }

    /// Solve `A x = b` in place (`rhs` = `b` becomes `x`) with the last
    /// factorisation.
    ///
    /// Errors: [`LinearError::Dimension`] if `rhs.len() != n` or the last
    /// [`DenseLu::refactor`] failed.
    pub fn solve(&self, rhs: &mut [f64]) -> Result<(), LinearError> {
        let n = self.n;
        if !self.factored {
            return Err(LinearError::Dimension(
                "solve needs a successful factorisation first".into(),
            ));
        }
        if rhs.len() != n {
            return Err(LinearError::Dimension(format!(
                "right-hand side of length {} for a {n}×{n} matrix",
                rhs.len()
            )));
        }
        let mut y: Vec<f64> = self.perm.iter().map(|&p| rhs[p]).collect();
        // forward: L has a unit diagonal, row i's multipliers span
        // [start, i); subtracting in ascending column order, as a column
        // sweep would
        for i in 0..n {
            let r = self.perm[i];
            let s = self.start[r].min(i);
            let row = &self.a[r * n + s..r * n + i];
            let mut yi = y[i];
            for (l, yj) in row.iter().zip(&y[s..i]) {
                yi -= l * yj;
            }
            y[i] = yi;
        }
        // backward: U row i spans [i, end), descending column order
        for i in (0..n).rev() {
            let r = self.perm[i];
            let e = self.end[r].max(i + 1);
            let row = &self.a[r * n + i + 1..r * n + e];
            let mut yi = y[i];
            for (u, xj) in row.iter().zip(&y[i + 1..e]).rev() {
                yi -= u * xj;
            }
            y[i] = yi / self.a[r * n + i];
        }
        rhs.copy_from_slice(&y);
        Ok(())
    }
}

/// Fold the largest `|x|` of `xs` into four lanes (NaN skipped, as by
/// `f64::max`): independent lanes, since one serial max chain costs its
/// latency per entry.
fn abs_max(lanes: &mut [f64; 4], xs: &[f64]) {
    let fold = |m: &mut f64, x: f64| {
        let x = x.abs();
        if x > *m {
            *m = x;
        }
    };
    let mut chunks = xs.chunks_exact(4);
    for c in &mut chunks {
        for (m, &x) in lanes.iter_mut().zip(c) {
            fold(m, x);
        }
    }
    for (m, &x) in lanes.iter_mut().zip(chunks.remainder()) {
        fold(m, x);
    }
}

/// The linear solver behind Newton: the pattern-aware [`DenseLu`] for
/// systems up to [`DENSE_MAX`] unknowns, guarded by the banded QR of
/// [`crate::numerics::sparse`] (backward stable unconditionally, analysed
/// when first needed) for a factorisation whose growth exceeds
/// [`GROWTH_MAX`]; the banded QR alone above. Both cost linear in the
/// number of links and segments on chain patterns.
#[derive(Debug)]
pub struct Linear {
    solver: Solver,
}

#[derive(Debug)]
enum Solver {
    /// Pattern-aware dense LU with its QR fallback.
    Dense {
        lu: Box<DenseLu>,
        /// The pattern, for the fallback's analysis.
        pattern: Vec<(usize, usize)>,
        /// The fallback, analysed when first needed (`None` inside if the
        /// pattern is structurally singular).
        qr: Option<Option<Box<SparseLu>>>,
        /// Whether the QR holds the current factorisation.
        use_qr: bool,
    },
    /// Sparse factorisation with a fixed pattern.
    Sparse(Box<SparseLu>),
}

/// Largest system solved by [`DenseLu`] \[unknowns\]; its storage is
/// `n²` values (8 MB at the limit, touched only within the row extents).
/// On the chain patterns of shooting its cost is linear in `n`, like the
/// banded QR's, and well below it. Measured per factorisation (release,
/// Jacobians of the shipped runs): n = 48 (rod, 1 ms) 2.8 µs LU vs 10 µs
/// banded QR, n = 96 (four-bar, 1 ms) 6.0 vs 23 µs, n = 150 (rod, 0.1 ms)
/// 10 vs 37 µs; whole runs, LU vs QR: four-bar 1 ms (n = 96) 0.30 vs
/// 0.40 s, rod 0.1 ms (n = 150) 0.99 vs 1.29 s, flexure 0.02 ms (n = 198)
/// 0.64 vs 0.85 s, rod 0.02 ms (n = 324) 0.66 vs 0.84 s, rod 0.005 ms
/// (n = 648) 5.1 vs 6.6 s. The limit bounds the storage, and the cost of a
/// pattern far from a chain (up to `⅔ n³`).
pub const DENSE_MAX: usize = 1000;

/// Growth factor ([`DenseLu::growth`]) above which [`Linear`] refactors
/// with the banded QR \[-\]: the LU solve would lose more than 6 digits.
/// The shipped mechanisms' Jacobians show growth 1.0–1.13.
pub const GROWTH_MAX: f64 = 1e6;

impl Linear {
    /// Choose a solver for a system of size `n` with this pattern.
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Self {
        let dense = || Solver::Dense {
            lu: Box::new(DenseLu::new(n, pattern)),
            pattern: pattern.to_vec(),
            qr: None,
            use_qr: false,
        };
        let solver = if n <= DENSE_MAX {
            dense()
        } else {
            match SparseLu::analyse(n, pattern) {
                Ok(lu) => Solver::Sparse(Box::new(lu)),
                // a structurally singular pattern: the dense factorisation
                // names the pivot it cannot find
                Err(_) => dense(),
            }
        };
        Linear { solver }
    }

    /// Whether the last factorisation fell back from the LU to the QR
    /// (growth above [`GROWTH_MAX`]); false on the sparse path.
    pub fn fell_back(&self) -> bool {
        matches!(self.solver, Solver::Dense { use_qr: true, .. })
    }

    fn factor(&mut self, values: &[f64]) -> Result<(), LinearError> {
        match &mut self.solver {
            Solver::Dense {
                lu,
                pattern,
                qr,
                use_qr,
            } => {
                *use_qr = false;
                lu.refactor(values)?;
                if lu.growth() > GROWTH_MAX {
                    let qr = qr
                        .get_or_insert_with(|| SparseLu::analyse(lu.n, pattern).ok().map(Box::new));
                    // a QR that fails (its pivot threshold is relative to
                    // the equilibrated matrix) leaves the LU in charge
                    *use_qr = qr.as_mut().is_some_and(|qr| qr.factor(values).is_ok());
                }
                Ok(())
            }
            Solver::Sparse(lu) => lu.factor(values),
        }
    }

    fn apply(&self, rhs: &mut [f64]) -> Result<(), LinearError> {
        match &self.solver {
            Solver::Dense {
                qr: Some(Some(qr)),
                use_qr: true,
                ..
            } => qr.solve(rhs),
            Solver::Dense { lu, .. } => lu.solve(rhs),
            Solver::Sparse(lu) => lu.solve(rhs),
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
    // a full one, too little for chord steps from the start to pay (the
    // rod: 35 ms full Newton vs 48 ms with chord steps), so every trial
    // carries the Jacobian — except a full step that quadratic convergence
    // predicts to land below the tolerance, or one chord step short of it
    // (see `PREDICT_MARGIN`): its Jacobian would never be used, and is
    // evaluated afterwards if the prediction fails. After such a step that
    // contracted the residual by `CHORD_RATE` or more, the next steps reuse
    // the factors (chord) while they keep contracting so: the rod at 1 ms
    // (residuals 0.8 → 1e-3 → 1e-7 → 2e-11) takes two factorisations and
    // two evaluations with sensitivities per step instead of three
    // (1.083 → 0.988 M instructions per step, issue 12).
    let mut jac_valid = true;
    // z was reached by a step without the Jacobian that contracted the
    // residual by at most CHORD_RATE: step from it with `lin`'s factors
    let mut chord = false;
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
        if !jac_valid && !chord {
            evaluations += 1;
            if let Err(e) = sys.eval(z, &mut r, Some(&mut jac)) {
                return report(it, &r, evaluations, Termination::EvalFailed(e));
            }
            jac_valid = true;
        }
        // quadratic convergence ‖r_{k+1}‖ ≈ C ‖r_k‖², C from the last step
        let predicted = norm / (prev_norm * prev_norm) * norm * norm;
        // a trial predicted to land where one chord step from it (at the
        // rate 2·predicted/norm of a Newton step's Jacobian change) meets
        // the tolerance needs no Jacobian either
        let skip_jac = chord
            || (norm < prev_norm
                && (predicted <= PREDICT_MARGIN * settings.tol
                    || 2.0 * predicted / norm * predicted <= PREDICT_MARGIN * settings.tol));
        let newton_step = !chord;
        prev_norm = norm;
        if newton_step {
            if let Err(e) = lin.factor(&jac) {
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
                chord = skip_jac && inf_norm(&rt).0 <= CHORD_RATE * norm;
                z.copy_from_slice(&zt);
                std::mem::swap(&mut r, &mut rt);
                if !skip_jac {
                    std::mem::swap(&mut jac, &mut jt);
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
        lu.solve(&mut b).unwrap();
        assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14);
        assert!((b[2] - 2.0).abs() < 1e-14);
        // rows 0 and 1 are parallel: after pivoting on row 1, row 0 is left
        // with nothing in column 1
        let err = DenseLu::factor(3, &p, &[1.0, 1.0, 2.0, 2.0, 4.0]).unwrap_err();
        assert_eq!(err, LinearError::Singular { row: 0, col: 1 });
    }

    /// The textbook right-looking LU with partial pivoting (column-major,
    /// every column updated: the implementation `DenseLu` replaced), with
    /// its solve; the reference the pattern-aware one must match bit for
    /// bit.
    fn textbook(
        n: usize,
        pattern: &[(usize, usize)],
        values: &[f64],
        b: &[f64],
    ) -> Result<Vec<f64>, LinearError> {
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
                if a[k * n + i].abs() > best {
                    best = a[k * n + i].abs();
                    p = i;
                }
            }
            if best.is_nan() || best <= tiny {
                return Err(LinearError::Singular {
                    row: perm[p],
                    col: k,
                });
            }
            perm.swap(p, k);
            for c in 0..n {
                a.swap(c * n + p, c * n + k);
            }
            let piv = a[k * n + k];
            for i in k + 1..n {
                a[k * n + i] /= piv;
            }
            for c in k + 1..n {
                let akc = a[c * n + k];
                if akc != 0.0 {
                    for i in k + 1..n {
                        a[c * n + i] -= a[k * n + i] * akc;
                    }
                }
            }
        }
        let mut y: Vec<f64> = perm.iter().map(|&p| b[p]).collect();
        for c in 0..n {
            for i in c + 1..n {
                y[i] -= a[c * n + i] * y[c];
            }
        }
        for c in (0..n).rev() {
            y[c] /= a[c * n + c];
            for i in 0..c {
                y[i] -= a[c * n + i] * y[c];
            }
        }
        Ok(y)
    }

    /// SplitMix64 in [-1, 1).
    struct Rng(u64);
    impl Rng {
        fn sym(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// A multiple-shooting Jacobian: `m` segments of 6 unknowns, continuity
    /// rows `[G_j | −I]` with dense `G_j` scaled by `gain` (the growth of a
    /// stiff segment), 3 base rows on segment 0 and 3 tip rows on segment
    /// m−1 placed after the continuity rows (as the shooting layout does);
    /// with `ring` the base and tip rows couple segment 0 and m−1 instead,
    /// a closed loop. Rows are renamed by `r ↦ 7r mod n` if `shuffle`.
    fn chain(m: usize, gain: f64, ring: bool, shuffle: bool, seed: u64) -> Sys {
        let n = 6 * m;
        let mut rng = Rng(seed);
        let (mut pattern, mut values) = (Vec::new(), Vec::new());
        for j in 0..m - 1 {
            for i in 0..6 {
                for k in 0..6 {
                    pattern.push((6 * j + i, 6 * j + k));
                    values.push(gain * rng.sym());
                }
                pattern.push((6 * j + i, 6 * (j + 1) + i));
                values.push(-1.0);
            }
        }
        let base = 6 * (m - 1);
        for i in 0..3 {
            for k in [0, 2, 4] {
                pattern.push((base + i, k + (i % 2)));
                values.push(rng.sym());
            }
            for k in 0..6 {
                pattern.push((base + 3 + i, n - 6 + k));
                values.push(rng.sym());
                if ring {
                    pattern.push((base + 3 + i, k));
                    values.push(rng.sym());
                }
            }
        }
        // a duplicate entry (summed)
        pattern.push((0, 0));
        values.push(0.25);
        if shuffle && !n.is_multiple_of(7) {
            for e in &mut pattern {
                e.0 = (7 * e.0) % n;
            }
        }
        Sys { n, pattern, values }
    }

    struct Sys {
        n: usize,
        pattern: Vec<(usize, usize)>,
        values: Vec<f64>,
    }

    #[test]
    fn pattern_lu_is_bit_identical_to_the_textbook_lu() {
        for (m, gain, ring, shuffle) in [
            (1, 1.0, false, false),
            (4, 1.0, false, false),
            (8, 30.0, false, false),
            (8, 1.0, true, false),
            (9, 5.0, false, true),
            (13, 1.0, true, true),
        ] {
            let sys = chain(m, gain, ring, shuffle, m as u64);
            let b: Vec<f64> = (0..sys.n).map(|k| (k as f64 * 0.7).sin()).collect();
            let want = textbook(sys.n, &sys.pattern, &sys.values, &b).unwrap();
            let mut lu = DenseLu::new(sys.n, &sys.pattern);
            // refactor twice: the second must not see the fill of the first
            let other: Vec<f64> = sys.values.iter().map(|v| v * 1.5 - 0.1).collect();
            lu.refactor(&other).unwrap();
            lu.refactor(&sys.values).unwrap();
            let mut x = b.clone();
            lu.solve(&mut x).unwrap();
            for (k, (x, w)) in x.iter().zip(&want).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    w.to_bits(),
                    "m {m} ring {ring}: x[{k}] {x} vs {w}"
                );
            }
            // and it solves: ‖A x − b‖∞ at roundoff of ‖A‖‖x‖
            let mut ax = vec![0.0; sys.n];
            for (&(r, c), &v) in sys.pattern.iter().zip(&sys.values) {
                ax[r] += v * x[c];
            }
            let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = ax
                .iter()
                .zip(&b)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(err < 1e-12 * gain * xmax.max(1.0), "m {m}: residual {err}");
        }
    }

    #[test]
    fn pattern_lu_names_the_same_singular_pivot_as_the_textbook_lu() {
        let b = vec![1.0; 48];
        // a tip row that repeats another one: dependent rows
        let mut sys = chain(8, 2.0, false, false, 3);
        let tip0: Vec<usize> = (0..sys.pattern.len())
            .filter(|&e| sys.pattern[e].0 == 45)
            .collect();
        let tip1: Vec<usize> = (0..sys.pattern.len())
            .filter(|&e| sys.pattern[e].0 == 46)
            .collect();
        for (&e0, &e1) in tip0.iter().zip(&tip1) {
            sys.values[e1] = 2.0 * sys.values[e0];
        }
        // a zero column (unknown 9) and a zero residual (row 3)
        let mut zero_col = chain(8, 2.0, false, false, 4);
        for (e, &(r, c)) in zero_col.pattern.iter().enumerate() {
            if c == 9 || r == 3 {
                zero_col.values[e] = 0.0;
            }
        }
        // an all-zero residual row, and a NaN entry
        let mut zero_row = chain(8, 2.0, true, true, 5);
        let mut nan = chain(8, 2.0, false, false, 6);
        for (e, &(r, _)) in zero_row.pattern.iter().enumerate() {
            if r == 17 {
                zero_row.values[e] = 0.0;
            }
        }
        for (e, &(r, c)) in nan.pattern.iter().enumerate() {
            if (r, c) == (7, 7) {
                nan.values[e] = f64::NAN;
            }
        }
        for sys in [sys, zero_col, zero_row, nan] {
            let want = textbook(sys.n, &sys.pattern, &sys.values, &b).unwrap_err();
            let got = DenseLu::factor(sys.n, &sys.pattern, &sys.values).unwrap_err();
            assert_eq!(got, want);
            assert!(matches!(got, LinearError::Singular { .. }), "{got:?}");
        }
    }

    #[test]
    fn dense_lu_refuses_bad_sizes_and_stale_solves() {
        let mut lu = DenseLu::new(2, &[(0, 0), (1, 2)]);
        assert!(matches!(
            lu.refactor(&[1.0, 1.0]),
            Err(LinearError::Dimension(_))
        ));
        let mut lu = DenseLu::new(2, &[(0, 0), (1, 1)]);
        assert!(matches!(
            lu.refactor(&[1.0]),
            Err(LinearError::Dimension(_))
        ));
        let mut b = [1.0, 2.0];
        assert!(matches!(lu.solve(&mut b), Err(LinearError::Dimension(_))));
        lu.refactor(&[2.0, 4.0]).unwrap();
        assert!(matches!(
            lu.solve(&mut [1.0]),
            Err(LinearError::Dimension(_))
        ));
        lu.solve(&mut b).unwrap();
        // x = (1/2, 2/4), exact in binary
        assert_eq!(b.map(f64::to_bits), [0.5f64.to_bits(); 2]);
        // a failed factorisation invalidates the last one
        assert!(lu.refactor(&[2.0, 0.0]).is_err());
        assert!(matches!(lu.solve(&mut b), Err(LinearError::Dimension(_))));
    }

    #[test]
    fn large_growth_falls_back_to_the_qr() {
        // Wilkinson's matrix: 1 on the diagonal and in the last column, −1
        // below the diagonal. Partial pivoting does not swap, and the last
        // column doubles at every step: U_{n−1,n−1} = 2^{n−1}, growth
        // 2^{n−1} exactly (Higham 2002, §9.4). With x = (1, …, 1),
        // b_i = 2 − i for i < n−1 and b_{n−1} = 2 − n.
        let n = 60;
        let mut pattern = Vec::new();
        let mut values = Vec::new();
        for i in 0..n {
            for j in 0..i {
                pattern.push((i, j));
                values.push(-1.0);
            }
            pattern.push((i, i));
            values.push(1.0);
            if i + 1 < n {
                pattern.push((i, n - 1));
                values.push(1.0);
            }
        }
        let b: Vec<f64> = (0..n)
            .map(|i| {
                if i + 1 < n {
                    2.0 - i as f64
                } else {
                    2.0 - n as f64
                }
            })
            .collect();
        let lu = DenseLu::factor(n, &pattern, &values).unwrap();
        assert_eq!(lu.growth().to_bits(), 2f64.powi(n as i32 - 1).to_bits());
        let mut lin = Linear::new(n, &pattern);
        lin.factor(&values).unwrap();
        assert!(lin.fell_back());
        let mut x = b.clone();
        lin.apply(&mut x).unwrap();
        let err = x.iter().fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
        assert!(err < 1e-12, "QR error {err}");
        // the LU alone loses the solution (2^59 ε ≫ 1)
        let mut y = b;
        lu.solve(&mut y).unwrap();
        let err_lu = y.iter().fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
        assert!(err_lu > 1e-3, "LU error {err_lu}");
        // a benign chain stays with the LU
        let sys = chain(8, 3.0, true, true, 9);
        let mut lin = Linear::new(sys.n, &sys.pattern);
        lin.factor(&sys.values).unwrap();
        assert!(!lin.fell_back());
    }
}
