//! One integration-test binary; each area is a module.
mod units;
mod diagnostics;
mod frontend_props;
