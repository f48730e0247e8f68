//! Semantic checking: names, units, rules; produces the SI [`Mechanism`].
//!
//! Stage: check. Imports `syntax`, `model`, `source`, `diag`. No I/O: YAML
//! material libraries named by a file are handed in by a [`LibraryLoader`].
//!
//! CONTRACT (used by the solver and the CLI; the front end fills it in):
//! `check(&SourceFile, &dyn LibraryLoader) -> Result<Checked, Diagnostics>`.

mod lower;
pub mod materials;
pub mod params;
mod place;
mod profile;
mod profile_domain;
mod suggest;
mod suspicious;
pub mod units;
mod values;

use crate::diag::Diagnostics;
use crate::model::{Mechanism, Origin};
use crate::source::{SourceFile, Span};
pub use params::ParamSet;

/// Resolves a material library named in a `.mech` file to its YAML text.
pub trait LibraryLoader {
    /// Text of the library `name` as written in the source (a path relative
    /// to the `.mech` file), or a plain-words error.
    fn load(&self, name: &str) -> Result<String, String>;
}

/// A loader that knows no files (only the built-in library is available).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoLibraries;

impl LibraryLoader for NoLibraries {
    fn load(&self, name: &str) -> Result<String, String> {
        Err(format!(
            "no library files are available here (asked for `{name}`)"
        ))
    }
}

/// Source spans of every declaration, to point solver messages at the source.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SpanTable {
    /// Per link, its declaration.
    pub links: Vec<Span>,
    /// Per joint, its declaration.
    pub joints: Vec<Span>,
    /// Per load, its declaration.
    pub loads: Vec<Span>,
    /// Per probe, its declaration.
    pub probes: Vec<Span>,
    /// The `initial` block.
    pub initial: Option<Span>,
    /// The `simulate` block.
    pub simulate: Option<Span>,
}

impl SpanTable {
    /// The span of the declaration an entry came from.
    pub fn span(&self, origin: Origin) -> Option<Span> {
        match origin {
            Origin::Link(id) => self.links.get(id.index()).copied(),
            Origin::Joint(id) => self.joints.get(id.index()).copied(),
            Origin::Load(i) => self.loads.get(i).copied(),
            Origin::Probe(i) => self.probes.get(i).copied(),
            Origin::Initial => self.initial,
            Origin::Simulate => self.simulate,
        }
    }
}

/// A model that passed every check, with its spans and warnings.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The mechanism in SI.
    pub model: Mechanism,
    /// Where each declaration is.
    pub spans: SpanTable,
    /// Warnings (the model is usable).
    pub warnings: Option<Diagnostics>,
}

/// Parse and check a `.mech` source: every semantic problem is reported
/// (a syntax error stops at the first); warnings ride along on success.
pub fn check(src: &SourceFile, libs: &dyn LibraryLoader) -> Result<Checked, Diagnostics> {
    check_with(src, libs, &[])
}

/// [`check`] with the file's parameters set from outside (`--set`, a sweep
/// case): each must name a `param` of the file and have its dimension.
pub fn check_with(
    src: &SourceFile,
    libs: &dyn LibraryLoader,
    sets: &[ParamSet],
) -> Result<Checked, Diagnostics> {
    let file = crate::syntax::parse(&src.text).map_err(|e| Diagnostics::new(src, vec![e]))?;
    let (model, mut sink) = lower::lower(&file, libs, sets);
    // Profiles not finite in the run, implausible values (issue 18): read
    // off the file with its parameters bound, as `lower` saw it (binding
    // again raises nothing new: `lower` reported its problems already).
    if let (Some((m, _)), true) = (&model, sink.errs.is_empty()) {
        let bound = params::bind(&file, sets, &mut values::Sink::default());
        sink.errs = profile_domain::audit(&bound, m.sim.duration, m.sim.step);
        sink.warns.extend(suspicious::audit(&bound));
    }
    match model {
        Some((model, spans)) if sink.errs.is_empty() => Ok(Checked {
            model,
            spans,
            warnings: (!sink.warns.is_empty()).then(|| Diagnostics::new(src, sink.warns)),
        }),
        _ => {
            let mut items = sink.errs;
            items.extend(sink.warns);
            Err(Diagnostics::new(src, items))
        }
    }
}
