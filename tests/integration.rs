//! One integration-test binary; each area is a module.
mod extremes;
mod mechanisms;
mod physics;
mod study;
mod units;
