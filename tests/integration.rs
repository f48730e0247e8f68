//! One integration-test binary; each area is a module.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod cli;
mod common;
mod diagnostics;
mod elastica;
mod energy_momentum;
mod extremes;
mod frontend_props;
mod mechanisms;
mod modes;
mod moments;
mod physics;
mod readme;
mod sparse;
mod stress;
mod study;
mod units;
