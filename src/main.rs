//! The `cmech` command line.
fn main() {}
