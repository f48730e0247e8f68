//! Numerical building blocks: no I/O, no spans, no user strings.
//!
//! Stage: numerics. Imports only `crate::model` (for plain parameter types),
//! nalgebra and thiserror.

pub mod beam;
pub mod newton;
pub mod scheme;
pub mod sparse;
pub mod trig;
