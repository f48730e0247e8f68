//! One integration-test binary; each area is a module.
mod diagnostics;
mod extremes;
mod frontend_props;
mod mechanisms;
mod physics;
mod sparse;
mod study;
mod units;
