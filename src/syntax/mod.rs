//! Parsing `.mech` text into the [`ast`].
//!
//! Stage: syntax. Imports `source` and `diag`. pest stops at the first syntax
//! error, so a file yields at most one syntax diagnostic; the checker then
//! reports every semantic problem.

pub mod ast;
pub mod edit;
mod parser;

use crate::diag::MechError;

/// Parse a whole `.mech` text.
pub fn parse(text: &str) -> Result<ast::File, MechError> {
    parser::parse_file(text)
}
