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
//! are a linear pencil `(A − ω² C) δ = 0` ([`linearize`]); its finite
//! eigenvalues come from one shifted Schur decomposition ([`eigen`]), which
//! counts every mode of the discrete problem once.

pub mod eigen;
pub mod linearize;
mod solve;

pub(crate) use solve::critical_mode;
pub use solve::{buckling, modes, AnalysisError, Buckling, Mode, ModeCount, Modes, Shape};
