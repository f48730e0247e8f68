//! The analysis layer: peer analyses over one compiled problem, each
//! returning data (no I/O).
//!
//! | module | holds |
//! |---|---|
//! | [`transient`] | the time-stepping run: [`transient::run`] → [`transient::SimResult`] |
//! | [`statics`] | the static initial state (load continuation, target finding) |
//! | [`path`] | equilibrium paths (`cmech static`): pseudo-arclength continuation of a swept load or a driven coordinate, limit points, bifurcations, branch switching |
//! | [`modes`] | natural frequencies and mode shapes about the initial state (preload held), critical load factors |
//! | [`study`] | the speed/accuracy study and the run's own error estimate |
//! | [`sweep`] | design sweeps: cases of a parameter grid, shards, the concurrent case runner, per-case rows |
//! | [`failure`] | the failure records every analysis returns, and the one function that turns a solver failure into one |
//! | [`adaptive`] | adaptive time steps: the local error estimate, the step-size controller with rejection, and the loop over the engine's steps |
//! | [`accuracy`] | accuracy-controlled runs: tolerance in, the achieved error estimated and stated |
//! | [`resample`] | a run's rows and shapes at uniform times (cubic Hermite with the scheme's slopes) |
//! | [`testing`] | builders of small mechanisms in code, for tests and benchmarks |
//!
//! Shared by every analysis (reuse these for a new one beside the others):
//! - the compiled problem and its state: [`transient::engine::Engine`]
//!   (layout, workspace, unknowns, Newton's linear solver and settings;
//!   [`transient::engine::Engine::new`] compiles a checked
//!   [`crate::model::Mechanism`] with [`crate::shooting`]);
//! - the solve service: [`crate::numerics::newton::solve`] on a
//!   [`crate::shooting::Problem`] over the engine's layout, with the
//!   engine's Newton settings and work counters;
//! - the failure records: [`failure::SetupError`] (before any solve) and
//!   [`failure::SimFailure`] built by [`failure::record`].

pub mod accuracy;
pub mod accuracy_grid;
pub mod adaptive;
pub mod advise;
mod branch;
pub mod failure;
pub mod modes;
pub mod path;
pub mod resample;
pub mod statics;
pub mod study;
pub mod sweep;
pub mod testing;
pub mod transient;
