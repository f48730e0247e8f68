//! The checker's shared context: the [`Ck`] state (the problem sink, the
//! name tables of libraries, materials, sections, links, joints, loads and
//! probes, the link-end owners and the used-name set), the per-declaration
//! records ([`LinkInfo`], [`JointInfo`], resolved `Mat`/`Sec` in SI) and
//! the name helpers every pass shares.
//!
//! Raises: `DuplicateName` (via `dup`), `UnknownName` / `UnknownProbeTarget`
//! for link and joint names and link ends, `WrongValue` for a path that is
//! not a link end, and the `Suspicious` warnings for materials and sections
//! that nothing uses.

use crate::check::materials::MaterialSpec;
use crate::check::suggest;
use crate::check::values::Sink;
use crate::check::LibraryLoader;
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, PathPart};
use std::collections::HashMap;

/// Resolved material properties (SI).
#[derive(Debug, Clone, Copy)]
pub(super) struct Mat {
    pub(super) e: f64,
    pub(super) g: f64,
    pub(super) rho: f64,
}

/// Resolved section (SI).
#[derive(Debug, Clone, Copy)]
pub(super) struct Sec {
    pub(super) a: f64,
    pub(super) i: f64,
    pub(super) kappa: f64,
    /// Extreme-fibre distance `c` \[m\] (`None`: explicit without `c`).
    pub(super) c: Option<f64>,
    /// `τ_max / (Q/A)` (`None`: explicit without `shear_peak`).
    pub(super) shear_peak: Option<f64>,
    /// The shape call, for diagnostics about the section.
    pub(super) at: Span,
}

/// A link as checked so far.
#[derive(Debug)]
pub(crate) struct LinkInfo {
    pub(crate) name: String,
    pub(crate) span: Span,
    pub(crate) name_span: Span,
    pub(crate) link: Option<Link>,
    /// `angle = ...` written on the link.
    pub(crate) angle: Option<(f64, Span)>,
    /// Where the link's section shape is written (its own or the named
    /// section's declaration).
    pub(crate) section_at: Option<Span>,
    /// Where `integrator = ...` is written on the link.
    pub(crate) integrator_at: Option<Span>,
}

/// A joint as checked so far.
#[derive(Debug)]
pub(crate) struct JointInfo {
    pub(crate) name: String,
    pub(crate) span: Span,
    pub(crate) kind: Option<JointKind>,
    pub(crate) ends: Vec<(LinkEnd, Span)>,
    /// Written position of the joint (`at`).
    pub(crate) at: Option<[f64; 2]>,
    /// Angle of the held links written on a ground clamp or slider.
    pub(crate) angle: Option<(f64, Span)>,
}

/// The checker state.
pub(crate) struct Ck<'a> {
    pub(crate) s: Sink,
    pub(super) libs: &'a dyn LibraryLoader,
    pub(super) libraries: HashMap<String, (Option<Vec<MaterialSpec>>, Span)>,
    pub(super) builtin: Option<Option<Vec<MaterialSpec>>>,
    pub(super) materials: HashMap<String, (Option<Mat>, Span)>,
    pub(super) sections: HashMap<String, (Option<Sec>, Span)>,
    pub(crate) links: Vec<LinkInfo>,
    pub(super) link_ids: HashMap<String, usize>,
    pub(crate) joints: Vec<JointInfo>,
    pub(super) joint_ids: HashMap<String, usize>,
    pub(super) end_owner: HashMap<(usize, bool), Span>,
    pub(super) load_names: HashMap<String, Span>,
    pub(super) probe_names: HashMap<String, Span>,
    pub(super) used: std::collections::HashSet<String>,
}

pub(super) fn dup(
    s: &mut Sink,
    map: &HashMap<String, Span>,
    kind: &str,
    name: &ast::Ident,
) -> bool {
    if let Some(first) = map.get(&name.name) {
        s.err(MechError::DuplicateName {
            kind: kind.to_string(),
            name: name.name.clone(),
            at: name.span,
            first: *first,
            help: Some("rename one of them".into()),
        });
        true
    } else {
        false
    }
}

pub(super) fn single(p: &ast::Path) -> Option<&ast::Ident> {
    match p.parts.as_slice() {
        [PathPart::Name(i)] => Some(i),
        _ => None,
    }
}

impl Ck<'_> {
    pub(super) fn used_material(&mut self, name: &str) -> Option<&(Option<Mat>, Span)> {
        self.used.insert(format!("material {name}"));
        self.materials.get(name)
    }

    pub(super) fn used_section(&mut self, name: &str) -> Option<&(Option<Sec>, Span)> {
        self.used.insert(format!("section {name}"));
        self.sections.get(name)
    }

    /// Warn about materials and sections that nothing uses.
    pub(super) fn unused_warnings(&mut self) {
        let mut unused: Vec<(Span, String)> = Vec::new();
        for (kind, names) in [
            (
                "material",
                self.materials
                    .iter()
                    .map(|(k, v)| (k.clone(), v.1))
                    .collect::<Vec<_>>(),
            ),
            (
                "section",
                self.sections
                    .iter()
                    .map(|(k, v)| (k.clone(), v.1))
                    .collect(),
            ),
        ] {
            for (name, span) in names {
                if !self.used.contains(&format!("{kind} {name}")) {
                    unused.push((span, format!("{kind} `{name}` is never used")));
                }
            }
        }
        unused.sort_by_key(|u| u.0.offset());
        for (at, message) in unused {
            self.s.warns.push(MechError::Suspicious {
                message,
                at,
                label: "declared here".into(),
                help: Some("use it in a link, or remove it".into()),
            });
        }
    }

    /// Resolve a link name.
    pub(super) fn link_id(&mut self, id: &ast::Ident, probe: bool) -> Option<usize> {
        if let Some(&i) = self.link_ids.get(&id.name) {
            return Some(i);
        }
        let mut cands: Vec<&str> = self.link_ids.keys().map(String::as_str).collect();
        cands.sort_unstable();
        let help = suggest::help(&id.name, &cands, "link");
        if probe {
            self.s.err(MechError::UnknownProbeTarget {
                target: id.name.clone(),
                at: id.span,
                kind: "link".into(),
                help,
            });
        } else {
            self.s.err(MechError::UnknownName {
                kind: "link".into(),
                name: id.name.clone(),
                at: id.span,
                help,
            });
        }
        None
    }

    /// Resolve a joint name.
    pub(super) fn joint_id(&mut self, id: &ast::Ident, probe: bool) -> Option<usize> {
        if let Some(&i) = self.joint_ids.get(&id.name) {
            return Some(i);
        }
        let mut cands: Vec<&str> = self.joint_ids.keys().map(String::as_str).collect();
        cands.sort_unstable();
        let help = suggest::help(&id.name, &cands, "joint");
        if probe {
            self.s.err(MechError::UnknownProbeTarget {
                target: id.name.clone(),
                at: id.span,
                kind: "joint".into(),
                help,
            });
        } else {
            self.s.err(MechError::UnknownName {
                kind: "joint".into(),
                name: id.name.clone(),
                at: id.span,
                help,
            });
        }
        None
    }

    /// `link.start` / `link.end` → (link index, is_end).
    pub(super) fn link_end(&mut self, p: &ast::Path, probe: bool) -> Option<(usize, bool)> {
        let (head, rest) = match p.parts.split_first() {
            Some((PathPart::Name(h), rest)) => (h, rest),
            _ => return None,
        };
        let link = self.link_id(head, probe)?;
        match rest {
            [PathPart::Name(e)] if e.name == "start" => Some((link, false)),
            [PathPart::Name(e)] if e.name == "end" => Some((link, true)),
            [PathPart::Name(e)] => {
                self.s.err(MechError::UnknownName {
                    kind: "link end".into(),
                    name: e.name.clone(),
                    at: e.span,
                    help: suggest::help(&e.name, &["start", "end"], "end")
                        .or(Some("a link end is `.start` or `.end`".into())),
                });
                None
            }
            _ => {
                self.s.wrong_value_at(
                    p.span,
                    format!(
                        "expected a link end such as `{0}.start` or `{0}.end`",
                        head.name
                    ),
                    "which end?",
                );
                None
            }
        }
    }
}

impl Sink {
    pub(crate) fn wrong_value_at(&mut self, at: Span, message: String, label: &str) {
        self.err(MechError::WrongValue {
            message,
            at,
            label: label.to_string(),
            help: None,
        });
    }
}
