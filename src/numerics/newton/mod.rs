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
//!
//! ## The solve service
//!
//! One entry point for every analysis that solves `r(z) = 0` (a transient
//! step, the initial state, equilibrium paths, modes): implement
//! [`System`] (dimension, fixed Jacobian pattern, residuals and Jacobian
//! values in pattern order), build a [`Linear`] for the pattern once, and
//! call [`solve`] with [`NewtonSettings`]. It returns a [`NewtonReport`]
//! whose [`Termination`] says why it stopped; the system is left evaluated
//! at the returned `z`. Residuals are the system's own (scaled, so one
//! tolerance fits all); the service adds no units.
//!
//! - [`iteration`]: the damped Newton iteration, its line search and its
//!   termination tests;
//! - [`linear`]: the choice of linear solver behind it ([`Linear`]:
//!   pattern-aware LU, banded-QR fallback, sparse above [`DENSE_MAX`]);
//! - [`dense`]: the pattern-aware dense LU ([`DenseLu`]);
//! - [`block`]: the block LU for a chain's staircase of 6×6 blocks
//!   ([`BlockLu`]), tried before the dense LU.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

pub mod block;
pub mod dense;
pub mod iteration;
pub mod linear;
#[cfg(test)]
mod tests;

pub use crate::numerics::sparse::LinearError;
pub use block::BlockLu;
pub use dense::DenseLu;
pub use iteration::{solve, solve_carried};
pub use linear::{Linear, DENSE_MAX, GROWTH_MAX};

/// A square nonlinear system `r(z) = 0` with a fixed Jacobian pattern.
pub trait System {
    /// Number of unknowns (= residuals).
    fn dim(&self) -> usize;
    /// Jacobian pattern `(row, col)`; values come in this order.
    fn pattern(&self) -> Vec<(usize, usize)>;
    /// Residual at `z`, and the Jacobian values if `jac` is given.
    fn eval(&mut self, z: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> Result<(), String>;
    /// Whether the last evaluation solved its inner equations exactly; a
    /// system that iterates them with the outer Newton (the shooting
    /// problem's loose collocation) converges only when they have settled.
    fn settled(&self) -> bool {
        true
    }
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
