//! Source text with a name, and spans into it.
//!
//! Stage: shared by every front-end stage. Imports only miette.

use std::sync::Arc;

/// A byte range in a source file (miette's span type).
pub type Span = miette::SourceSpan;

/// A named `.mech` text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceFile {
    /// Display name (usually the path as given).
    pub name: String,
    /// The whole text.
    pub text: Arc<str>,
}

impl SourceFile {
    /// A source named `name` holding `text`.
    pub fn new(name: impl Into<String>, text: impl Into<Arc<str>>) -> Self {
        SourceFile {
            name: name.into(),
            text: text.into(),
        }
    }
}
