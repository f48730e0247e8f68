//! One integration-test binary; each area is a module.
mod mechanisms;
mod physics;
mod study;
mod units;
