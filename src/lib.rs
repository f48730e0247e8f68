//! cmech: a compiler and simulator for planar mechanisms with highly
//! compliant links.
//!
//! Data flows one way:
//! text → `syntax` (parse) → [`check`] (resolve, units, rules) →
//! [`model::Mechanism`] → `shooting` (unknowns and residuals) →
//! [`sim`] (Newmark/generalized-α stepping, Newton on the shooting problem)
//! → [`sim::SimResult`] → writers in the binary's `output` edge.
//!
//! Nothing in this library prints, reads files, the clock or the
//! environment; `main.rs` and the binary's `cli`/`output` own I/O.
#![deny(missing_debug_implementations, nonstandard_style)]
#![warn(rust_2018_idioms, unreachable_pub)]

pub mod check;
pub mod diag;
pub mod model;
pub mod numerics;
pub mod output;
pub mod shooting;
pub mod sim;
pub mod source;
pub mod stability;
pub mod study;
pub mod syntax;

pub use check::{check, Checked};
pub use source::SourceFile;
