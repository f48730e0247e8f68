//! Sparse direct solver for the Newton systems of the generalized shooting
//! method: square, nonsymmetric, structurally nonsingular matrices whose
//! graph is a chain of small dense blocks, possibly closed into a few loops.
//!
//! Stage: numerics (no I/O, no spans). Imports only `thiserror`.
//!
//! Newton uses it above [`crate::numerics::newton::DENSE_MAX`] unknowns
//! and, below, where the pattern-aware LU shows large element growth
//! ([`crate::numerics::newton::GROWTH_MAX`]).
//!
//! ## Method
//!
//! [`SparseLu::analyse`] works on the pattern only, once per pattern:
//!
//! 1. **Maximum bipartite matching** rows ↔ columns (Hopcroft–Karp,
//!    O(nnz·√n), after a greedy start). Residual rows and unknown columns
//!    have no natural pairing, so the diagonal of the raw matrix is mostly
//!    structurally zero; matching row `r` to column `c` puts `r` at the
//!    diagonal position of `c`. An imperfect matching means the matrix is
//!    singular for every choice of values: the error names the rows and
//!    columns of the Dulmage–Mendelsohn over- and underdetermined parts
//!    (everything reachable by alternating paths from an unmatched row or
//!    column).
//! 2. **Reverse Cuthill–McKee** on the symmetrised pattern of the matched
//!    matrix (pseudo-peripheral start node per connected component, by
//!    George–Liu), applied symmetrically. A chain of blocks gets a bandwidth
//!    of about one block pair, a ring of blocks about two, independent of
//!    the number of blocks. Of the ordering and its reverse, the one with
//!    the smaller lower bandwidth `kl` is kept (factor cost grows like
//!    `(kl+1)·(kl+ku+1)`).
//! 3. The band storage of the factor (LAPACK `dgbtrf` layout, upper
//!    bandwidth `kl+ku` for the fill) and the map from each pattern entry
//!    to its storage slot.
//!
//! [`SparseLu::factor`] (every Newton iteration) scatters the values, sums
//! duplicates, equilibrates rows and columns by powers of two (Ruiz
//! iteration; exact, no rounding) and computes a **banded Householder QR**
//! factorisation `A = Q R`: the reflector of column `j` spans the `kl + 1`
//! rows of the band, `R` has upper bandwidth `kl + ku`, exactly the fill of
//! LU with partial pivoting. QR costs about twice the flops of banded LU
//! (≈ 4·n·(kl+1)·(kl+ku+1)) but is backward stable unconditionally, while
//! partial pivoting can show exponential element growth on exactly this
//! class of matrices (block-bidiagonal multiple-shooting matrices: Wright
//! 1993). Cost is linear in `n` for a fixed band, with no allocation.
//! QR needs no pivoting, so a matched diagonal entry that is numerically
//! zero is harmless: the matching only places rows near their columns
//! (bandwidth) and diagnoses structural singularity.
//! [`SparseLu::solve`] applies `Qᵀ` and back-substitutes, O(n·(2kl+ku)),
//! and permutes in place along precomputed cycles, so it allocates nothing
//! either.
//!
//! ## Reference
//! Hopcroft, J. E., Karp, R. M. (1973), SIAM J. Comput. 2, 225–231.
//! George, A., Liu, J. W. H. (1981), *Computer Solution of Large Sparse
//! Positive Definite Systems*, Prentice-Hall (RCM, pseudo-peripheral nodes).
//! Pothen, A., Fan, C.-J. (1990), ACM TOMS 16, 303–324 (Dulmage–Mendelsohn).
//! Anderson, E. et al. (1999), *LAPACK Users' Guide*, SIAM (`dgbtrf`,
//! `dlarfg`).
//! Wright, S. J. (1993), SIAM J. Sci. Comput. 14, 231–238 (growth of
//! partial pivoting on multiple-shooting matrices).
//! Ruiz, D. (2001), RAL-TR-2001-034 (row and column equilibration).

/// Default relative pivot threshold of [`SparseLu::factor`] \[-\]. After
/// rows and columns are scaled so that every row's and column's largest
/// entry has magnitude in [½, 2), the factorisation reports
/// [`LinearError::Singular`] when a diagonal entry of `R` is below this
/// value, i.e. when a column lies this close to the span of the columns
/// ordered before it.
pub const DEFAULT_PIVOT_TOLERANCE: f64 = 1e-13;

/// Cap on Ruiz equilibration sweeps (each halves the log-imbalance of the
/// row and column maxima; 30 sweeps cover any finite scaling).
const MAX_EQUILIBRATION_SWEEPS: usize = 30;

/// Largest band storage [`SparseLu::analyse`] accepts (`f64` entries,
/// 1 GiB): beyond it the pattern is far from chain-like and the
/// factorisation would not fit anyway.
pub const MAX_BAND_ENTRIES: usize = 1 << 27;

/// Marker for "no partner" in matchings.
const NONE: usize = usize::MAX;

/// Errors of the sparse solver. Indices are original (unpermuted) row and
/// column indices of the matrix, or positions in the value / right-hand-side
/// slice.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearError {
    /// No row/column pairing exists: these rows and columns (original indices) are involved.
    ///
    /// `rows` and `cols` (sorted) are the union of the Dulmage–Mendelsohn
    /// overdetermined part (rows reachable by alternating paths from an
    /// unmatched row, with their columns) and underdetermined part (columns
    /// reachable from an unmatched column, with their rows).
    #[error("structurally singular matrix: rows {rows:?} and columns {cols:?} cannot be paired")]
    StructurallySingular {
        /// Original row indices involved (sorted, without duplicates).
        rows: Vec<usize>,
        /// Original column indices involved (sorted, without duplicates).
        cols: Vec<usize>,
    },
    /// A pivot vanished (|pivot| below a relative threshold) at this original row and column.
    ///
    /// An all-zero row is reported with the column it was matched to, an
    /// all-zero column with the row matched to it; otherwise `col` is the
    /// first column (in elimination order) that is numerically dependent
    /// on the columns before it, and `row` the row matched to it.
    #[error("singular matrix: pivot vanished at row {row}, column {col}")]
    Singular {
        /// Original row index.
        row: usize,
        /// Original column index.
        col: usize,
    },
    /// Sizes or indices do not fit.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// NaN or infinity in the values.
    ///
    /// `index` is the position in the value slice of [`SparseLu::factor`]
    /// or in the right-hand side of [`SparseLu::solve`].
    #[error("non-finite value at index {index}")]
    NonFinite {
        /// Position of the offending value.
        index: usize,
    },
}

/// Sparse direct factorisation (banded QR after matching and RCM; the
/// name is historical) of a square matrix with a fixed pattern: the
/// symbolic analysis ([`SparseLu::analyse`]) is done once per pattern, the
/// numeric factorisation ([`SparseLu::factor`]) and [`SparseLu::solve`]
/// as often as the values change. See the module documentation for the
/// method.
///
/// # Example
/// ```
/// use cmech::numerics::sparse::SparseLu;
/// // [[0, 2], [4, 1]] x = (2, 6): x = (1.25, 1). The diagonal entry (0, 0)
/// // is structurally zero; the matching pairs row 0 with column 1.
/// let pattern = [(0, 1), (1, 0), (1, 1)];
/// let mut lu = SparseLu::analyse(2, &pattern)?;
/// lu.factor(&[2.0, 4.0, 1.0])?; // every Newton iteration
/// let mut b = [2.0, 6.0];
/// lu.solve(&mut b)?;
/// assert!((b[0] - 1.25).abs() < 1e-15 && (b[1] - 1.0).abs() < 1e-15);
/// # Ok::<(), cmech::numerics::sparse::LinearError>(())
/// ```
#[derive(Debug, Clone)]
pub struct SparseLu {
    /// Matrix dimension.
    n: usize,
    /// Lower bandwidth of the ordered matrix.
    kl: usize,
    /// Upper bandwidth of the ordered matrix.
    ku: usize,
    /// Upper bandwidth of `U` (`min(kl+ku, n-1)`).
    kv: usize,
    /// Leading dimension of the band storage (`kl + kv + 1`).
    ldab: usize,
    /// Storage slot of each pattern entry (in pattern order).
    slot: Vec<usize>,
    /// Distinct storage slots, ascending, with their (row, column)
    /// positions.
    uniq: Vec<(usize, usize, usize)>,
    /// Original row at each diagonal position (its matched column is `col_at`).
    row_at: Vec<usize>,
    /// Original column at each position.
    col_at: Vec<usize>,
    /// `y[k] = b[row_at[k]]`, in place.
    gather_rows: Gather,
    /// `x[j] = y[pos_of_col[j]]`, in place.
    gather_cols: Gather,
    /// Band storage, column-major: `A(i, j)` at `j·ldab + kv + i − j`.
    ab: Vec<f64>,
    /// Householder scalars `τ_j` (`H_j = I − τ_j v_j v_jᵀ`, `v_j[0] = 1`).
    tau: Vec<f64>,
    /// Row scale factors by position (powers of two).
    row_scale: Vec<f64>,
    /// Column scale factors by position (powers of two).
    col_scale: Vec<f64>,
    /// Work: row maxima during equilibration.
    work_r: Vec<f64>,
    /// Work: column maxima during equilibration.
    work_c: Vec<f64>,
    /// Relative pivot threshold.
    pivot_tolerance: f64,
    /// Whether `ab`/`tau` hold a valid factorisation.
    factored: bool,
    /// `min |R_jj| / max |R_jj|` of the last factorisation.
    diag_ratio: f64,
    /// Equilibration sweeps of the last factorisation.
    sweeps: usize,
}

impl SparseLu {
    /// Analyse a pattern of (row, col) entries of an n×n matrix (duplicates allowed, summed in factor).
    ///
    /// Errors: [`LinearError::Dimension`] for an index `≥ n` or a band
    /// storage above [`MAX_BAND_ENTRIES`], [`LinearError::StructurallySingular`]
    /// when no perfect row/column matching exists.
    pub fn analyse(n: usize, pattern: &[(usize, usize)]) -> Result<SparseLu, LinearError> {
        if let Some((k, &(r, c))) = pattern
            .iter()
            .enumerate()
            .find(|(_, &(r, c))| r >= n || c >= n)
        {
            return Err(LinearError::Dimension(format!(
                "pattern entry {k} is ({r}, {c}), outside a {n}×{n} matrix"
            )));
        }
        let by_row = Csr::from_pairs(n, pattern.iter().copied());
        let (match_row, match_col) = max_matching(&by_row, n);
        if match_row.contains(&NONE) {
            return Err(structural_error(
                &by_row, pattern, n, &match_row, &match_col,
            ));
        }

        // Symmetrised graph of the matched matrix: node = column; row r sits
        // at the node of its matched column.
        let graph = Csr::from_pairs(
            n,
            pattern
                .iter()
                .filter(|&&(r, c)| match_row[r] != c)
                .flat_map(|&(r, c)| [(match_row[r], c), (c, match_row[r])]),
        );
        let mut order = rcm(&graph, n);
        let mut pos_of_col = inverse(&order);
        let (mut kl, mut ku) = band_of(pattern, &match_row, &pos_of_col);
        if kl > ku {
            order.reverse();
            pos_of_col = inverse(&order);
            std::mem::swap(&mut kl, &mut ku);
        }
        let row_at: Vec<usize> = order.iter().map(|&c| match_col[c]).collect();
        let col_at = order;

        let kv = (kl + ku).min(n.saturating_sub(1));
        let ldab = kl + kv + 1;
        if ldab.checked_mul(n).is_none_or(|e| e > MAX_BAND_ENTRIES) {
            return Err(LinearError::Dimension(format!(
                "band storage of {ldab}×{n} entries exceeds the limit of {MAX_BAND_ENTRIES} \
                 (bandwidth ({kl}, {ku}) after ordering: the pattern is not chain-like)"
            )));
        }
        let slot: Vec<usize> = pattern
            .iter()
            .map(|&(r, c)| {
                let (i, j) = (pos_of_col[match_row[r]], pos_of_col[c]);
                j * ldab + kv + i - j
            })
            .collect();
        let mut uniq = slot.clone();
        uniq.sort_unstable();
        uniq.dedup();
        let uniq = uniq
            .into_iter()
            .map(|s| {
                let j = s / ldab;
                (s, s % ldab + j - kv, j)
            })
            .collect();

        Ok(SparseLu {
            n,
            kl,
            ku,
            kv,
            ldab,
            slot,
            uniq,
            gather_rows: Gather::new(row_at.clone()),
            gather_cols: Gather::new(pos_of_col),
            row_at,
            col_at,
            ab: vec![0.0; ldab * n],
            tau: vec![0.0; n],
            row_scale: vec![1.0; n],
            col_scale: vec![1.0; n],
            work_r: vec![0.0; n],
            work_c: vec![0.0; n],
            pivot_tolerance: DEFAULT_PIVOT_TOLERANCE,
            factored: false,
            diag_ratio: 0.0,
            sweeps: 0,
        })
    }

    /// Numeric factorisation with values given in pattern order.
    ///
    /// Errors: [`LinearError::Dimension`] if `values.len()` differs from the
    /// pattern length, [`LinearError::NonFinite`] for NaN/∞ (also for a sum
    /// of duplicates that overflows), [`LinearError::Singular`] for an
    /// all-zero row or column or a pivot below the relative threshold
    /// ([`SparseLu::pivot_tolerance`]). After an error, [`SparseLu::solve`]
    /// refuses to run until a factorisation succeeds.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), LinearError> {
        self.factored = false;
        if values.len() != self.slot.len() {
            return Err(LinearError::Dimension(format!(
                "{} values for a pattern of {} entries",
                values.len(),
                self.slot.len()
            )));
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(LinearError::NonFinite { index });
        }
        let (n, kl, kv, ldab) = (self.n, self.kl, self.kv, self.ldab);
        let ab = &mut self.ab;
        ab.fill(0.0);
        for (&s, &v) in self.slot.iter().zip(values) {
            ab[s] += v;
        }

        // All-zero rows and columns, non-finite sums.
        let (rmax, cmax) = (&mut self.work_r, &mut self.work_c);
        rmax.fill(0.0);
        cmax.fill(0.0);
        for &(s, i, j) in &self.uniq {
            let a = ab[s];
            if !a.is_finite() {
                let index = self.slot.iter().position(|&t| t == s).unwrap_or(0);
                return Err(LinearError::NonFinite { index });
            }
            rmax[i] = rmax[i].max(a.abs());
            cmax[j] = cmax[j].max(a.abs());
        }
        let zero = |m: &[f64], at: &[usize]| {
            (0..n)
                .filter(|&i| m[i] < f64::MIN_POSITIVE)
                .min_by_key(|&i| at[i])
        };
        if let Some(i) = zero(rmax, &self.row_at) {
            return Err(LinearError::Singular {
                row: self.row_at[i],
                col: self.col_at[i],
            });
        }
        if let Some(j) = zero(cmax, &self.col_at) {
            return Err(LinearError::Singular {
                row: self.row_at[j],
                col: self.col_at[j],
            });
        }

        // Ruiz equilibration by powers of two (exact): scale rows and
        // columns by 1/√max until every row and column maximum lies in
        // [½, 2). Householder QR is invariant under column scaling but not
        // under row scaling; this removes the effect of mixed units.
        let (rs, cs) = (&mut self.row_scale, &mut self.col_scale);
        rs.fill(1.0);
        cs.fill(1.0);
        for sweep in 0..MAX_EQUILIBRATION_SWEEPS {
            self.sweeps = sweep + 1;
            if sweep > 0 {
                rmax.fill(0.0);
                cmax.fill(0.0);
                for &(s, i, j) in &self.uniq {
                    let a = ab[s].abs() * rs[i] * cs[j];
                    rmax[i] = rmax[i].max(a);
                    cmax[j] = cmax[j].max(a);
                }
            }
            let mut changed = false;
            for (r, &m) in rs.iter_mut().zip(rmax.iter()) {
                let e = rsqrt_exponent(m);
                changed |= e != 0;
                *r *= pow2(e);
            }
            for (c, &m) in cs.iter_mut().zip(cmax.iter()) {
                let e = rsqrt_exponent(m);
                changed |= e != 0;
                *c *= pow2(e);
            }
            if !changed {
                break;
            }
        }
        for &(s, i, j) in &self.uniq {
            ab[s] *= rs[i] * cs[j];
        }

        // Banded Householder QR (LAPACK dlarfg/dlarf conventions): the
        // reflector of column j acts on rows j..=j+km and on the columns
        // j+1..=j+kv that those rows can reach.
        let tol = self.pivot_tolerance;
        let (mut dmin, mut dmax) = (f64::INFINITY, 0.0f64);
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let base = j * ldab + kv;
            let (left, right) = ab.split_at_mut((j + 1) * ldab);
            let x = &mut left[base..=base + km];
            let alpha = x[0];
            let sigma: f64 = x[1..].iter().map(|v| v * v).sum();
            let norm = (alpha * alpha + sigma).sqrt();
            if norm.is_nan() || norm < tol {
                return Err(LinearError::Singular {
                    row: self.row_at[j],
                    col: self.col_at[j],
                });
            }
            dmin = dmin.min(norm);
            dmax = dmax.max(norm);
            if sigma == 0.0 {
                self.tau[j] = 0.0;
                continue;
            }
            let beta = if alpha >= 0.0 { -norm } else { norm };
            let tau = (beta - alpha) / beta;
            let scale = 1.0 / (alpha - beta);
            x[0] = beta;
            for v in &mut x[1..] {
                *v *= scale;
            }
            self.tau[j] = tau;
            let v = &x[1..];
            let jc = (j + kv).min(n - 1);
            for c in j + 1..=jc {
                let top = (c - j - 1) * ldab + kv + j - c;
                let col = &mut right[top..=top + km];
                let w = col[0] + col[1..].iter().zip(v).map(|(a, v)| a * v).sum::<f64>();
                let tw = tau * w;
                col[0] -= tw;
                for (a, &v) in col[1..].iter_mut().zip(v) {
                    *a -= tw * v;
                }
            }
        }
        self.diag_ratio = if n == 0 { 1.0 } else { dmin / dmax };
        self.factored = true;
        Ok(())
    }

    /// Solve A x = b in place (b becomes x), using the last factorisation.
    ///
    /// Errors: [`LinearError::Dimension`] if `rhs.len() != n` or no
    /// factorisation succeeded yet, [`LinearError::NonFinite`] for NaN/∞ in
    /// `rhs`.
    pub fn solve(&self, rhs: &mut [f64]) -> Result<(), LinearError> {
        if !self.factored {
            return Err(LinearError::Dimension(
                "solve needs a successful factor first".to_string(),
            ));
        }
        let (n, kl, kv, ldab) = (self.n, self.kl, self.kv, self.ldab);
        if rhs.len() != n {
            return Err(LinearError::Dimension(format!(
                "right-hand side of length {} for a {n}×{n} matrix",
                rhs.len()
            )));
        }
        if let Some(index) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(LinearError::NonFinite { index });
        }
        let ab = &self.ab;
        self.gather_rows.apply(rhs);
        for (y, &s) in rhs.iter_mut().zip(&self.row_scale) {
            *y *= s;
        }
        // y ← Qᵀ y, one reflector at a time.
        for k in 0..n {
            let tau = self.tau[k];
            if tau == 0.0 {
                continue;
            }
            let km = kl.min(n - 1 - k);
            let base = k * ldab + kv;
            let v = &ab[base + 1..=base + km];
            let y = &mut rhs[k..=k + km];
            let tw = tau * (y[0] + y[1..].iter().zip(v).map(|(a, v)| a * v).sum::<f64>());
            y[0] -= tw;
            for (a, &v) in y[1..].iter_mut().zip(v) {
                *a -= tw * v;
            }
        }
        // Backward: R with upper bandwidth kv, column by column.
        for k in (0..n).rev() {
            let base = k * ldab + kv;
            let yk = rhs[k] / ab[base];
            rhs[k] = yk;
            let m = kv.min(k);
            for (y, &u) in rhs[k - m..k].iter_mut().zip(&ab[base - m..base]) {
                *y -= u * yk;
            }
        }
        for (y, &s) in rhs.iter_mut().zip(&self.col_scale) {
            *y *= s;
        }
        self.gather_cols.apply(rhs);
        Ok(())
    }

    /// (lower, upper) bandwidth after ordering, for reports and benchmarks.
    ///
    /// These are the bandwidths of the matched and RCM-ordered matrix; the
    /// factor `R` has upper bandwidth `min(lower + upper, n − 1)`.
    pub fn bandwidth(&self) -> (usize, usize) {
        (self.kl, self.ku)
    }

    /// Matrix dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of pattern entries (with duplicates), i.e. the expected
    /// length of the value slice of [`SparseLu::factor`].
    pub fn pattern_len(&self) -> usize {
        self.slot.len()
    }

    /// Floating-point operations of one [`SparseLu::factor`] QR sweep
    /// (upper estimate, `4·n·(kl+1)·(kv+1)` with `kv = min(kl+ku, n−1)`),
    /// for reports.
    pub fn factor_flops(&self) -> usize {
        4 * self.n * (self.kl + 1) * (self.kv + 1)
    }

    /// `min_j |R_jj| / max_j |R_jj|` of the last successful factorisation
    /// of the equilibrated matrix (1 for n = 0) \[-\]. Since the singular
    /// values of `R` bracket its diagonal, `1/ratio` is a **lower bound** on
    /// the 2-norm condition number of the equilibrated matrix: a cheap
    /// warning sign for nearly singular Jacobians.
    pub fn diagonal_ratio(&self) -> f64 {
        self.diag_ratio
    }

    /// Relative pivot threshold in use (default [`DEFAULT_PIVOT_TOLERANCE`]).
    pub fn pivot_tolerance(&self) -> f64 {
        self.pivot_tolerance
    }

    /// Set the relative pivot threshold (see [`DEFAULT_PIVOT_TOLERANCE`]);
    /// non-finite or negative values are replaced by the default. Takes
    /// effect at the next [`SparseLu::factor`].
    pub fn set_pivot_tolerance(&mut self, tol: f64) {
        self.pivot_tolerance = if tol.is_finite() && tol >= 0.0 {
            tol
        } else {
            DEFAULT_PIVOT_TOLERANCE
        };
    }
}

/// `e = −⌊log2(m)/2 + ½⌋` for a positive finite `m`, so that `2^e ≈ 1/√m`
/// and `4^e·m ∈ [½, 2)`; zero exactly when `m ∈ [½, 2)`. Read off the
/// binary exponent `E` of `m = f·2^E` (`f ∈ [1, 2)`): `e = −⌈E/2⌉`.
///
/// Rounding half up (not half away from zero, as `f64::round` would)
/// matters: an entry that is the maximum of both its row and its column
/// and is scaled to exactly 2 would otherwise flip between 2 and ½ forever,
/// since both scalings act on it at once (measured: the rod's Jacobian at
/// Δt = 1 ms ran all 30 sweeps, flipping one tip row, instead of 6).
fn rsqrt_exponent(m: f64) -> i32 {
    // biased exponent; subnormals count as the smallest normal exponent
    let biased = ((m.to_bits() >> 52) & 0x7ff).max(1) as i32;
    let e2 = biased - 1023;
    -((e2 + 1) >> 1).clamp(-500, 500)
}

/// `2^e`, exact, for `|e| ≤ 1000`.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e.clamp(-1000, 1000)) as u64) << 52)
}

/// In-place gather `v[k] ← v[map[k]]` along the cycles of a permutation.
#[derive(Debug, Clone)]
struct Gather {
    /// The permutation.
    map: Vec<usize>,
    /// One element of every cycle of length ≥ 2.
    leaders: Vec<usize>,
}

impl Gather {
    fn new(map: Vec<usize>) -> Self {
        let mut seen = vec![false; map.len()];
        let mut leaders = Vec::new();
        for k in 0..map.len() {
            if seen[k] || map[k] == k {
                continue;
            }
            leaders.push(k);
            let mut i = k;
            while !seen[i] {
                seen[i] = true;
                i = map[i];
            }
        }
        Gather { map, leaders }
    }

    fn apply(&self, v: &mut [f64]) {
        for &k0 in &self.leaders {
            let first = v[k0];
            let mut k = k0;
            loop {
                let next = self.map[k];
                if next == k0 {
                    v[k] = first;
                    break;
                }
                v[k] = v[next];
                k = next;
            }
        }
    }
}

/// Compressed adjacency lists (sorted, no duplicates).
#[derive(Debug, Clone)]
struct Csr {
    start: Vec<usize>,
    idx: Vec<usize>,
}

impl Csr {
    fn from_pairs(n: usize, pairs: impl Iterator<Item = (usize, usize)> + Clone) -> Csr {
        let mut count = vec![0usize; n + 1];
        for (a, _) in pairs.clone() {
            count[a + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut idx = vec![0usize; count[n]];
        for (a, b) in pairs {
            idx[fill[a]] = b;
            fill[a] += 1;
        }
        // Sort and deduplicate each list, compacting in place.
        let mut start = vec![0usize; n + 1];
        let mut w = 0;
        for a in 0..n {
            let (lo, hi) = (count[a], count[a + 1]);
            idx[lo..hi].sort_unstable();
            for k in lo..hi {
                if k == lo || idx[k] != idx[k - 1] {
                    idx[w] = idx[k];
                    w += 1;
                }
            }
            start[a + 1] = w;
        }
        idx.truncate(w);
        Csr { start, idx }
    }

    fn row(&self, a: usize) -> &[usize] {
        &self.idx[self.start[a]..self.start[a + 1]]
    }

    fn degree(&self, a: usize) -> usize {
        self.start[a + 1] - self.start[a]
    }
}

/// Maximum matching of rows to columns (Hopcroft–Karp with a greedy start).
/// Returns (`match_row[r]` = column or NONE, `match_col[c]` = row or NONE).
fn max_matching(by_row: &Csr, n: usize) -> (Vec<usize>, Vec<usize>) {
    let mut match_row = vec![NONE; n];
    let mut match_col = vec![NONE; n];
    for (r, mr) in match_row.iter_mut().enumerate() {
        if let Some(&c) = by_row.row(r).iter().find(|&&c| match_col[c] == NONE) {
            *mr = c;
            match_col[c] = r;
        }
    }
    let mut dist = vec![usize::MAX; n];
    let mut queue = Vec::with_capacity(n);
    let mut next = vec![0usize; n];
    let mut stack: Vec<usize> = Vec::new();
    loop {
        // BFS layers from the free rows.
        queue.clear();
        for r in 0..n {
            if match_row[r] == NONE {
                dist[r] = 0;
                queue.push(r);
            } else {
                dist[r] = usize::MAX;
            }
        }
        let mut found = false;
        let mut head = 0;
        while head < queue.len() {
            let r = queue[head];
            head += 1;
            for &c in by_row.row(r) {
                let r2 = match_col[c];
                if r2 == NONE {
                    found = true;
                } else if dist[r2] == usize::MAX {
                    dist[r2] = dist[r] + 1;
                    queue.push(r2);
                }
            }
        }
        if !found {
            break;
        }
        // Iterative DFS along the layers from every free row.
        next.copy_from_slice(&by_row.start[..n]);
        for root in 0..n {
            if match_row[root] != NONE {
                continue;
            }
            stack.clear();
            stack.push(root);
            while let Some(&r) = stack.last() {
                if next[r] == by_row.start[r + 1] {
                    dist[r] = usize::MAX;
                    stack.pop();
                    continue;
                }
                let c = by_row.idx[next[r]];
                next[r] += 1;
                let r2 = match_col[c];
                if r2 == NONE {
                    // Augment along the stack: each row takes the column
                    // that led to the row above it.
                    let mut col = c;
                    for &s in stack.iter().rev() {
                        let prev = match_row[s];
                        match_row[s] = col;
                        match_col[col] = s;
                        col = prev;
                    }
                    break;
                } else if dist[r2] != usize::MAX && dist[r2] == dist[r] + 1 {
                    stack.push(r2);
                }
            }
        }
    }
    (match_row, match_col)
}

/// The Dulmage–Mendelsohn over- and underdetermined parts of a
/// structurally singular pattern, as an error.
fn structural_error(
    by_row: &Csr,
    pattern: &[(usize, usize)],
    n: usize,
    match_row: &[usize],
    match_col: &[usize],
) -> LinearError {
    let by_col = Csr::from_pairs(n, pattern.iter().map(|&(r, c)| (c, r)));
    let mut row_in = vec![false; n];
    let mut col_in = vec![false; n];
    let mut queue = Vec::new();
    // Overdetermined: alternate row → (any edge) column → (matching) row.
    for r in (0..n).filter(|&r| match_row[r] == NONE) {
        row_in[r] = true;
        queue.push(r);
    }
    while let Some(r) = queue.pop() {
        for &c in by_row.row(r) {
            if !col_in[c] {
                col_in[c] = true;
                let r2 = match_col[c];
                if r2 != NONE && !row_in[r2] {
                    row_in[r2] = true;
                    queue.push(r2);
                }
            }
        }
    }
    // Underdetermined: column → (any edge) row → (matching) column.
    let mut col_u = vec![false; n];
    let mut row_u = vec![false; n];
    for c in (0..n).filter(|&c| match_col[c] == NONE) {
        col_u[c] = true;
        queue.push(c);
    }
    while let Some(c) = queue.pop() {
        for &r in by_col.row(c) {
            if !row_u[r] {
                row_u[r] = true;
                let c2 = match_row[r];
                if c2 != NONE && !col_u[c2] {
                    col_u[c2] = true;
                    queue.push(c2);
                }
            }
        }
    }
    LinearError::StructurallySingular {
        rows: (0..n).filter(|&r| row_in[r] || row_u[r]).collect(),
        cols: (0..n).filter(|&c| col_in[c] || col_u[c]).collect(),
    }
}

/// Breadth-first level structure from `root`, in `queue` (BFS order);
/// returns (eccentricity, index in `queue` where the last level starts).
fn bfs_levels(
    g: &Csr,
    root: usize,
    mark: &mut [u32],
    stamp: u32,
    level: &mut [usize],
    queue: &mut Vec<usize>,
) -> (usize, usize) {
    queue.clear();
    queue.push(root);
    mark[root] = stamp;
    level[root] = 0;
    let mut head = 0;
    let mut last_start = 0;
    while head < queue.len() {
        let v = queue[head];
        head += 1;
        for &w in g.row(v) {
            if mark[w] != stamp {
                mark[w] = stamp;
                level[w] = level[v] + 1;
                if level[w] > level[queue[last_start]] {
                    last_start = queue.len();
                }
                queue.push(w);
            }
        }
    }
    (level[queue[last_start]], last_start)
}

/// Reverse Cuthill–McKee ordering: `order[k]` is the node at position `k`.
fn rcm(g: &Csr, n: usize) -> Vec<usize> {
    let mut order = Vec::with_capacity(n);
    let mut placed = vec![false; n];
    let mut mark = vec![0u32; n];
    let mut level = vec![0usize; n];
    let mut queue = Vec::new();
    let mut stamp = 0u32;
    let min_degree = |nodes: &[usize]| {
        nodes
            .iter()
            .copied()
            .min_by_key(|&v| (g.degree(v), v))
            .unwrap_or(0)
    };
    for s0 in 0..n {
        if placed[s0] {
            continue;
        }
        // Start at a pseudo-peripheral node of this component (George–Liu).
        stamp = stamp.wrapping_add(1);
        bfs_levels(g, s0, &mut mark, stamp, &mut level, &mut queue);
        let mut root = min_degree(&queue);
        stamp = stamp.wrapping_add(1);
        let (mut ecc, mut last) = bfs_levels(g, root, &mut mark, stamp, &mut level, &mut queue);
        loop {
            let cand = min_degree(&queue[last..]);
            stamp = stamp.wrapping_add(1);
            let (e2, l2) = bfs_levels(g, cand, &mut mark, stamp, &mut level, &mut queue);
            if e2 > ecc {
                root = cand;
                ecc = e2;
                last = l2;
            } else {
                break;
            }
        }
        // Cuthill–McKee from the root: neighbours by ascending degree.
        placed[root] = true;
        let mut head = order.len();
        order.push(root);
        while head < order.len() {
            let v = order[head];
            head += 1;
            let first_new = order.len();
            for &w in g.row(v) {
                if !placed[w] {
                    placed[w] = true;
                    order.push(w);
                }
            }
            order[first_new..].sort_unstable_by_key(|&w| (g.degree(w), w));
        }
    }
    order.reverse();
    order
}

/// Inverse of a permutation.
fn inverse(p: &[usize]) -> Vec<usize> {
    let mut inv = vec![0; p.len()];
    for (k, &v) in p.iter().enumerate() {
        inv[v] = k;
    }
    inv
}

/// (lower, upper) bandwidth of the matched matrix under a column ordering.
fn band_of(
    pattern: &[(usize, usize)],
    match_row: &[usize],
    pos_of_col: &[usize],
) -> (usize, usize) {
    let mut kl = 0;
    let mut ku = 0;
    for &(r, c) in pattern {
        let (i, j) = (pos_of_col[match_row[r]], pos_of_col[c]);
        if i > j {
            kl = kl.max(i - j);
        } else {
            ku = ku.max(j - i);
        }
    }
    (kl, ku)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense product `A x` for a pattern/value list.
    fn apply(n: usize, pattern: &[(usize, usize)], values: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; n];
        for (&(r, c), &v) in pattern.iter().zip(values) {
            y[r] += v * x[c];
        }
        y
    }

    #[test]
    fn permutation_matrix_with_zero_diagonal() {
        // A = [[0, 2, 0], [0, 0, 3], [4, 0, 0]]: x = (b2/4, b0/2, b1/3).
        let pattern = [(0, 1), (1, 2), (2, 0)];
        let mut lu = SparseLu::analyse(3, &pattern).unwrap();
        lu.factor(&[2.0, 3.0, 4.0]).unwrap();
        let mut b = [1.0, 2.0, 3.0];
        lu.solve(&mut b).unwrap();
        let want = [0.75, 0.5, 2.0 / 3.0];
        for (x, w) in b.iter().zip(want) {
            assert!((x - w).abs() < 1e-15, "{x} vs {w}");
        }
    }

    #[test]
    fn numerically_zero_matched_diagonal() {
        // Full 2×2 pattern, A = [[0, 1], [1, 0]]: the greedy matching pairs
        // row i with column i, whose values are 0. QR does not pivot on the
        // diagonal, so this is fine: x = (b1, b0).
        let pattern = [(0, 0), (0, 1), (1, 0), (1, 1)];
        let mut lu = SparseLu::analyse(2, &pattern).unwrap();
        lu.factor(&[0.0, 1.0, 1.0, 0.0]).unwrap();
        let mut b = [3.0, -5.0];
        lu.solve(&mut b).unwrap();
        assert!(
            (b[0] + 5.0).abs() < 1e-15 && (b[1] - 3.0).abs() < 1e-15,
            "{b:?}"
        );
    }

    #[test]
    fn gather_matches_definition() {
        let map = vec![3, 0, 2, 4, 1, 5];
        let g = Gather::new(map.clone());
        let orig: Vec<f64> = (0..6).map(|k| k as f64 * 1.5).collect();
        let mut v = orig.clone();
        g.apply(&mut v);
        for k in 0..6 {
            assert_eq!(v[k].to_bits(), orig[map[k]].to_bits());
        }
    }

    #[test]
    fn matching_is_perfect_when_it_must_be() {
        // Greedy takes (0,0) then row 1 only has column 0: needs augmenting.
        let pattern = [(0, 0), (0, 1), (1, 0), (2, 1), (2, 2)];
        let csr = Csr::from_pairs(3, pattern.iter().copied());
        let (mr, mc) = max_matching(&csr, 3);
        assert!(!mr.contains(&NONE));
        for r in 0..3 {
            assert_eq!(mc[mr[r]], r);
            assert!(pattern.contains(&(r, mr[r])));
        }
    }

    #[test]
    fn pow2_scale_is_exact_power() {
        let boundaries = [0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
        for m in [1e-300, 3.0e-5, 0.7, 1.0, 1.5, 1.999_999, 6.0, 1e200, 1e-310]
            .into_iter()
            .chain(boundaries)
        {
            let e = rsqrt_exponent(m);
            let s = pow2(e);
            let f = s * s * m;
            if m > f64::MIN_POSITIVE {
                // 4^e·m ∈ [½, 2), and e is −⌊log2(m)/2 + ½⌋ (log2 is exact
                // on powers of two, and far from the boundaries elsewhere)
                assert!((0.5..2.0).contains(&f), "{m} {s} {f}");
                assert_eq!(e, -(m.log2() / 2.0 + 0.5).floor() as i32, "{m}");
            }
            assert_eq!(s.to_bits() & ((1u64 << 52) - 1), 0);
        }
    }

    #[test]
    fn equilibration_settles_on_entries_that_are_powers_of_two() {
        // An entry that is the largest of its row and its column is scaled
        // by both at once (×4^e): 2 → ½ must stay, not flip back to 2.
        // The 1×1 block 2 and the 2×2 block [[8, 1], [1, 8]]: x = b / A.
        let pattern = [(0, 0), (1, 1), (1, 2), (2, 1), (2, 2)];
        let mut lu = SparseLu::analyse(3, &pattern).unwrap();
        lu.factor(&[2.0, 8.0, 1.0, 1.0, 8.0]).unwrap();
        assert!(lu.sweeps <= 3, "{} sweeps", lu.sweeps);
        let mut b = [1.0, 9.0, 9.0];
        lu.solve(&mut b).unwrap();
        for (x, w) in b.iter().zip([0.5, 1.0, 1.0]) {
            assert!((x - w).abs() < 1e-15, "{b:?}");
        }
    }

    #[test]
    fn tridiagonal_residual() {
        // Shuffled tridiagonal with diagonal dominance: backward error of
        // Householder QR is O(n ε).
        let n = 50;
        let mut pattern = Vec::new();
        let mut values = Vec::new();
        for i in 0..n {
            let r = (i * 7) % n; // row permutation
            pattern.push((r, i));
            values.push(4.0 + i as f64 * 0.01);
            if i + 1 < n {
                pattern.push((r, i + 1));
                values.push(-1.0);
            }
            if i > 0 {
                pattern.push((r, i - 1));
                values.push(-1.5);
            }
        }
        let mut lu = SparseLu::analyse(n, &pattern).unwrap();
        let (kl, ku) = lu.bandwidth();
        // Every row couples columns i-1..=i+1 and is matched to one of them.
        assert!(kl + ku <= 4, "bandwidth {kl} {ku}");
        lu.factor(&values).unwrap();
        let b: Vec<f64> = (0..n).map(|k| (k as f64).sin()).collect();
        let mut x = b.clone();
        lu.solve(&mut x).unwrap();
        let ax = apply(n, &pattern, &values, &x);
        let err: f64 = ax
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-14, "{err}");
    }
}
