//! The pattern-aware dense LU with partial pivoting behind Newton for
//! systems up to [`super::DENSE_MAX`] unknowns: bit-identical to the
//! textbook LU, at a cost linear in the number of blocks on chain patterns.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::LinearError;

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
    pub(super) n: usize,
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
    /// (See [`DenseLu::det_sign`] for the determinant's sign.)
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

    /// Sign of the determinant of the factored matrix (±1: the row
    /// permutation's parity times the signs of `U`'s diagonal), `None`
    /// before a successful factorisation. An equilibrium path's
    /// bifurcations are where it changes.
    pub fn det_sign(&self) -> Option<f64> {
        if !self.factored {
            return None;
        }
        let n = self.n;
        let mut sign = 1.0;
        for k in 0..n {
            if self.a[self.perm[k] * n + k] < 0.0 {
                sign = -sign;
            }
        }
        // parity of the permutation: n minus its number of cycles
        let mut seen = vec![false; n];
        for i in 0..n {
            if seen[i] {
                continue;
            }
            let mut j = i;
            let mut len = 0;
            while !seen[j] {
                seen[j] = true;
                j = self.perm[j];
                len += 1;
            }
            if len % 2 == 0 {
                sign = -sign;
            }
        }
        Some(sign)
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
