//! Sparse direct solver for the Newton systems of the generalized shooting
//! method: square, nonsymmetric, structurally nonsingular matrices whose
//! graph is a chain of small dense blocks, possibly closed into a few loops.
//!
//! Stage: numerics (no I/O, no spans). Imports only `thiserror` (and
//! nalgebra's `Complex` for [`band_det`]).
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
//!
//! ## Files
//!
//! - [`ordering`]: the symbolic analysis: matching, Dulmage–Mendelsohn
//!   diagnosis, reverse Cuthill–McKee, band extent and permutations;
//! - [`band_qr`]: the numeric factorisation (equilibration, banded
//!   Householder QR) and the solve;
//! - [`band_det`]: the phase of a complex determinant on the same ordering
//!   (banded LU with partial pivoting), for eigenvalue counts.

pub mod band_det;
pub mod band_qr;
pub mod ordering;
#[cfg(test)]
mod tests;

use ordering::{band_of, inverse, max_matching, rcm, structural_error, Csr, Gather};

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
