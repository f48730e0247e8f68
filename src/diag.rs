//! User-facing diagnostics of the front end (miette).
//!
//! Stage: shared by `syntax` and `check`. Errors carry only spans; the source
//! text is attached once, by [`Diagnostics`].

use crate::source::{SourceFile, Span};
use miette::{Diagnostic, NamedSource};
use std::sync::Arc;

/// One problem in a `.mech` file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Diagnostic)]
pub enum MechError {
    /// The text does not follow the grammar.
    #[error("{message}")]
    #[diagnostic(code(cmech::syntax::error))]
    Syntax {
        /// Plain-words message.
        message: String,
        /// Where.
        #[label("here")]
        at: Span,
    },
}

/// Every problem found in one file, with the file attached.
#[derive(Debug, Clone, thiserror::Error, Diagnostic)]
#[error("{} problem(s) in {}", items.len(), src.name())]
pub struct Diagnostics {
    /// The file.
    #[source_code]
    pub src: NamedSource<Arc<str>>,
    /// The problems, in source order.
    #[related]
    pub items: Vec<MechError>,
}

impl Diagnostics {
    /// Attach `items` to `src`.
    pub fn new(src: &SourceFile, items: Vec<MechError>) -> Self {
        Diagnostics {
            src: NamedSource::new(src.name.clone(), src.text.clone()),
            items,
        }
    }
}
