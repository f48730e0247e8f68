//! The choice of linear solver behind Newton: the block LU on a chain's
//! staircase of 6×6 blocks, else the pattern-aware dense LU, guarded by the
//! banded QR of [`crate::numerics::sparse`] when its element growth is
//! large, or the banded QR alone for large systems.

use super::{BlockLu, DenseLu, LinearError};
use crate::numerics::sparse::SparseLu;

/// The linear solver behind Newton: for systems up to [`DENSE_MAX`]
/// unknowns the [`BlockLu`] when the pattern is a staircase of 6×6 blocks
/// and the factorisation succeeds with growth up to [`GROWTH_MAX`], else the
/// pattern-aware [`DenseLu`], guarded by the banded QR of
/// [`crate::numerics::sparse`] (backward stable unconditionally, analysed
/// when first needed) for a factorisation whose growth exceeds
/// [`GROWTH_MAX`]; the banded QR alone above. Both cost linear in the
/// number of links and segments on chain patterns.
#[derive(Debug)]
pub struct Linear {
    solver: Solver,
    /// Newton's vectors, kept between solves (no allocation per step).
    pub(super) work: Work,
}

/// Newton's work vectors: residuals and Jacobian values at the current
/// point and at the trial, the trial point and the step. Sized by
/// [`Work::fit`]; every entry is written before it is read (the residual
/// and the Jacobian by the system's evaluation, which fills every pattern
/// entry), so they are never zeroed.
#[derive(Debug, Default)]
pub(super) struct Work {
    pub(super) r: Vec<f64>,
    pub(super) jac: Vec<f64>,
    pub(super) zt: Vec<f64>,
    pub(super) rt: Vec<f64>,
    pub(super) jt: Vec<f64>,
    pub(super) dz: Vec<f64>,
}

impl Work {
    /// Size the vectors for `n` unknowns and `nnz` pattern entries.
    pub(super) fn fit(&mut self, n: usize, nnz: usize) {
        for v in [&mut self.r, &mut self.zt, &mut self.rt, &mut self.dz] {
            v.resize(n, 0.0);
        }
        self.jac.resize(nnz, 0.0);
        self.jt.resize(nnz, 0.0);
    }
}

#[derive(Debug)]
enum Solver {
    /// Pattern-aware dense LU with its QR fallback, behind the block LU
    /// when the pattern is a chain's staircase of 6×6 blocks.
    Dense {
        /// The block LU, `None` when the pattern does not fit it.
        block: Option<Box<BlockLu>>,
        /// Whether the block LU holds the current factorisation.
        use_block: bool,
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
            block: BlockLu::new(n, pattern).map(Box::new),
            use_block: false,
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
        let mut work = Work::default();
        work.fit(n, pattern.len());
        Linear { solver, work }
    }

    /// Whether the last factorisation fell back from the LU to the QR
    /// (growth above [`GROWTH_MAX`]); false on the sparse path.
    pub fn fell_back(&self) -> bool {
        matches!(self.solver, Solver::Dense { use_qr: true, .. })
    }

    /// Factor the Jacobian `values` (in pattern order).
    pub(super) fn factor(&mut self, values: &[f64]) -> Result<(), LinearError> {
        match &mut self.solver {
            Solver::Dense {
                block,
                use_block,
                lu,
                pattern,
                qr,
                use_qr,
            } => {
                *use_qr = false;
                // the block LU when it factors with small growth; the dense
                // LU names a singular pivot, the QR guards a large growth
                *use_block = block
                    .as_mut()
                    .is_some_and(|b| b.refactor(values) && b.growth() <= GROWTH_MAX);
                if *use_block {
                    return Ok(());
                }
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

    /// Overwrite `rhs` with the solution of the last factorisation.
    pub(super) fn apply(&mut self, rhs: &mut [f64]) -> Result<(), LinearError> {
        match &mut self.solver {
            Solver::Dense {
                qr: Some(Some(qr)),
                use_qr: true,
                ..
            } => qr.solve(rhs),
            Solver::Dense {
                block: Some(block),
                use_block: true,
                ..
            } => {
                if block.solve(rhs) {
                    Ok(())
                } else {
                    Err(LinearError::Dimension(format!(
                        "right-hand side of length {} for a {}×{} matrix",
                        rhs.len(),
                        block.n(),
                        block.n()
                    )))
                }
            }
            Solver::Dense { lu, .. } => lu.solve(rhs),
            Solver::Sparse(lu) => lu.solve(rhs),
        }
    }
}
