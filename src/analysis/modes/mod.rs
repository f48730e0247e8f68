//! Linearized analyses about an equilibrium: natural frequencies and mode
//! shapes with the preload held (geometric stiffness included), and the
//! critical load factor of a preload (linearized buckling).
//!
//! Stage: an analysis, a peer of [`crate::analysis::transient`] and
//! [`crate::analysis::statics`]. All share the compiled problem: the
//! engine ([`crate::analysis::transient::engine::Engine`]: the layout's
//! unknowns, joint and end conditions from [`crate::shooting`]), the link
//! equations and their tangent ([`crate::numerics::beam`]) and the
//! initial state the statics analysis solves for it. Returns data only;
//! the writers live in `output` and the CLI.
//!
//! Method: the link ODEs are discretised on the engine's grid by the same
//! Hermite–Simpson collocation the time steps use, written in separated
//! form (node and midpoint states unknown), so the linearized equations
//! are a sparse linear pencil `(A − ω² C) δ = 0` ([`linearize`]); the
//! eigenvalues nearest a shift come from shift-and-invert Arnoldi on the
//! banded factorisation ([`eigen`]: cost linear in the unknowns), and an
//! independent count by the argument principle checks that none was
//! missed or doubled (a deficit brings in another start vector; one left
//! is a warning in the result).

pub mod eigen;
pub mod linearize;
mod solve;

pub(crate) use solve::critical_mode;
pub use solve::{
    buckling, count_modes, modes, AnalysisError, Buckling, Mode, ModeCount, Modes, Shape,
};
