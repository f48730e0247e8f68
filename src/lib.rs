//! cmech: a compiler and simulator for planar mechanisms with highly
//! compliant links.
//!
//! Data flows one way:
//! text → `syntax` (parse) → [`check`] (resolve, units, rules) →
//! [`model::Mechanism`] → `shooting` (unknowns and residuals) →
//! [`analysis`] (the transient run, statics, study: peers over one compiled
//! problem and one Newton service) → data such as
//! [`analysis::transient::SimResult`] → writers in `output` and the binary's
//! `cli` edge.
//!
//! Nothing in this library prints, reads files, the clock or the
//! environment; `main.rs` and the binary's `cli`/`output` own I/O.
#![deny(missing_debug_implementations, nonstandard_style)]
#![warn(rust_2018_idioms, unreachable_pub)]

pub mod analysis;
pub mod check;
pub mod diag;
pub mod model;
pub mod numerics;
pub mod output;
pub mod shooting;
pub mod source;
pub mod syntax;

pub use check::{check, Checked};
pub use source::SourceFile;
