//! One integration-test binary; each area is a module.
mod diagnostics;
mod frontend_props;
mod sparse;
mod units;
