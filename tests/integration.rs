//! One integration-test binary; each area is a module.
mod diagnostics;
mod frontend_props;
mod mechanisms;
mod physics;
mod readme;
mod sparse;
mod units;
