//! The checking passes: names, materials, sections, links, joints, loads,
//! initial state, simulation settings and probes → the SI [`Mechanism`].
//!
//! Every pass pushes its problems and carries on, so one run reports all of
//! them; the model is returned only when there is no error.
//!
//! This module holds the driver ([`lower`] and the pass order: declare
//! names, read bodies, check topology, read loads/initial/simulate/probes,
//! place, assemble); each declaration kind has its own room over the shared
//! [`context::Ck`]: `materials`, `sections`, `links`, `joints` (and
//! grounds), `loads`, `initial`, `simulate`, `probes`, `path`.
//!
//! Raises itself: `NoGround`, `UnconnectedLink`, `DuplicateName` (a second
//! `initial`, `simulate` or `gravity`), `MissingProperty` (no `simulate`)
//! and `Internal`.

pub(crate) mod context;
mod initial;
mod joints;
mod links;
mod loads;
mod materials;
mod path;
mod probes;
mod sections;
mod simulate;

use crate::check::place;
use crate::check::units::Dim;
use crate::check::values::Sink;
use crate::check::{LibraryLoader, SpanTable};
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, Item};
pub(crate) use context::Ck;
use context::{dup, JointInfo, LinkInfo};
use std::collections::HashMap;

/// Check a parsed file.
pub(crate) fn lower(
    file: &ast::File,
    libs: &dyn LibraryLoader,
    sets: &[crate::check::ParamSet],
) -> (Option<(Mechanism, SpanTable)>, Sink) {
    let mut s = Sink::default();
    // Parameters first: the passes read the tree with every use replaced.
    let file = &crate::check::params::bind(file, sets, &mut s);
    let mut ck = Ck {
        s,
        libs,
        libraries: HashMap::new(),
        builtin: None,
        materials: HashMap::new(),
        sections: HashMap::new(),
        links: Vec::new(),
        link_ids: HashMap::new(),
        joints: Vec::new(),
        joint_ids: HashMap::new(),
        end_owner: HashMap::new(),
        load_names: HashMap::new(),
        probe_names: HashMap::new(),
        used: std::collections::HashSet::new(),
    };
    let model = ck.run(file);
    (model, ck.s)
}

impl Ck<'_> {
    fn run(&mut self, file: &ast::File) -> Option<(Mechanism, SpanTable)> {
        // Pass 1: libraries, materials, sections (in source order).
        for item in &file.items {
            match item {
                Item::Library {
                    name,
                    path,
                    path_span,
                    ..
                } => self.library(name, path, *path_span),
                Item::Material {
                    name,
                    base,
                    props,
                    span,
                } => self.material(name, base.as_ref(), props, *span),
                Item::Section { name, shape, .. } => {
                    let sec = self.section(shape);
                    let spans: HashMap<String, Span> = self
                        .sections
                        .iter()
                        .map(|(k, v)| (k.clone(), v.1))
                        .collect();
                    if !dup(&mut self.s, &spans, "section", name) {
                        self.sections.insert(name.name.clone(), (sec, name.span));
                    }
                }
                _ => {}
            }
        }
        // Pass 2: declare links and joints (so order does not matter).
        for item in &file.items {
            match item {
                Item::Link { name, span, .. } => {
                    let spans: HashMap<String, Span> = self
                        .links
                        .iter()
                        .map(|l| (l.name.clone(), l.name_span))
                        .collect();
                    if !dup(&mut self.s, &spans, "link", name) {
                        self.link_ids.insert(name.name.clone(), self.links.len());
                    }
                    self.links.push(LinkInfo {
                        name: name.name.clone(),
                        span: *span,
                        name_span: name.span,
                        link: None,
                        angle: None,
                        section_at: None,
                        integrator_at: None,
                    });
                }
                Item::Joint { name, span, .. } | Item::Ground { name, span, .. } => {
                    let spans: HashMap<String, Span> = self
                        .joint_ids
                        .iter()
                        .map(|(k, &i)| (k.clone(), self.joints[i].span))
                        .collect();
                    if !dup(&mut self.s, &spans, "joint", name) {
                        self.joint_ids.insert(name.name.clone(), self.joints.len());
                    }
                    self.joints.push(JointInfo {
                        name: name.name.clone(),
                        span: *span,
                        kind: None,
                        ends: Vec::new(),
                        at: None,
                        angle: None,
                    });
                }
                _ => {}
            }
        }
        // Pass 3: link bodies, joint bodies.
        let mut li = 0;
        let mut ji = 0;
        for item in &file.items {
            match item {
                Item::Link { name, props, span } => {
                    self.link_body(li, name, props, *span);
                    li += 1;
                }
                Item::Joint { kind, at, .. } => {
                    self.joint_body(ji, kind, at.as_ref());
                    ji += 1;
                }
                Item::Ground {
                    kind, opts, span, ..
                } => {
                    self.ground_body(ji, kind, opts, *span);
                    ji += 1;
                }
                _ => {}
            }
        }
        let topology_errors = self.s.errs.len();
        // Topology.
        if !self
            .joints
            .iter()
            .any(|j| j.kind.as_ref().is_some_and(JointKind::is_ground))
            && !file.items.iter().any(|i| matches!(i, Item::Ground { .. }))
        {
            self.s.err(MechError::NoGround {
                name: file.name.name.clone(),
                at: file.name.span,
            });
        }
        for (i, l) in self.links.iter().enumerate() {
            if self.link_ids.get(&l.name) != Some(&i) {
                continue; // a duplicate, already reported
            }
            if !self.end_owner.contains_key(&(i, false)) && !self.end_owner.contains_key(&(i, true))
            {
                self.s.err(MechError::UnconnectedLink {
                    link: l.name.clone(),
                    at: l.name_span,
                });
            }
        }
        // Pass 4: loads, initial, simulate, probes, gravity.
        let mut loads = Vec::new();
        let mut load_spans = Vec::new();
        let mut initial: Option<(Initial, Span)> = None;
        let mut sim: Option<(SimSettings, Span)> = None;
        let mut sim_seen: Option<Span> = None;
        let mut probes = Vec::new();
        let mut probe_spans = Vec::new();
        let mut gravity: Option<Span> = None;
        let mut g = [0.0, 0.0];
        let mut path: Option<(Option<EquilibriumPath>, Span)> = None;
        for item in &file.items {
            match item {
                Item::Input(l) => {
                    if let Some(load) = self.load(l, false, &mut Vec::new()) {
                        loads.push(load);
                        load_spans.push(l.span);
                    }
                }
                Item::Initial(init) => {
                    if let Some(first) = initial.as_ref().map(|x| x.1) {
                        self.s.err(MechError::DuplicateName {
                            kind: "block".into(),
                            name: "initial".into(),
                            at: init.span(),
                            first,
                            help: Some("remove one of them".into()),
                        });
                        continue;
                    }
                    let v = self.initial(init).unwrap_or(Initial::Straight);
                    initial = Some((v, init.span()));
                }
                Item::Simulate {
                    props,
                    keyword,
                    span,
                } => {
                    if let Some(first) = sim_seen {
                        self.s.err(MechError::DuplicateName {
                            kind: "block".into(),
                            name: "simulate".into(),
                            at: *keyword,
                            first,
                            help: Some("remove one of them".into()),
                        });
                        continue;
                    }
                    sim_seen = Some(*keyword);
                    if let Some(v) = self.simulate(props, *keyword) {
                        sim = Some((v, *span));
                    }
                }
                Item::Probe { name, what, span } => {
                    let names = self.probe_names.clone();
                    if dup(&mut self.s, &names, "probe", name) {
                        continue;
                    }
                    self.probe_names.insert(name.name.clone(), name.span);
                    if let Some(kind) = self.probe(what) {
                        probes.push(Probe {
                            name: name.name.clone(),
                            kind,
                        });
                        probe_spans.push(*span);
                    }
                }
                Item::Path(d) => {
                    if let Some((_, first)) = path {
                        self.s.err(MechError::DuplicateName {
                            kind: "block".into(),
                            name: "path".into(),
                            at: d.keyword,
                            first,
                            help: Some("a file declares one path: remove one of them".into()),
                        });
                        continue;
                    }
                    path = Some((self.path(d), d.keyword));
                }
                Item::Gravity { value, span } => {
                    if let Some(first) = gravity {
                        self.s.err(MechError::DuplicateName {
                            kind: "declaration".into(),
                            name: "gravity".into(),
                            at: *span,
                            first,
                            help: Some("remove one of them".into()),
                        });
                        continue;
                    }
                    gravity = Some(*span);
                    let x = self.s.val_qty(&value.x, Dim::ACCELERATION);
                    let y = self.s.val_qty(&value.y, Dim::ACCELERATION);
                    g = [x.unwrap_or(0.0), y.unwrap_or(0.0)];
                }
                _ => {}
            }
        }
        if sim_seen.is_none() {
            self.s.missing(
                &format!("mechanism `{}`", file.name.name),
                "simulate",
                file.name.span,
                Some("add `simulate { duration = 1 s; step = 1 ms }`".into()),
            );
        }
        // Placement (only on a sound topology, to avoid follow-on noise).
        if self.s.errs.len() == topology_errors {
            place::place(self);
        }
        if !self.s.errs.is_empty() {
            return None;
        }
        self.unused_warnings();
        let links: Option<Vec<Link>> = self.links.iter().map(|l| l.link.clone()).collect();
        let joints: Option<Vec<Joint>> = self
            .joints
            .iter()
            .map(|j| {
                j.kind.clone().map(|kind| Joint {
                    name: j.name.clone(),
                    kind,
                    ends: j.ends.iter().map(|e| e.0).collect(),
                })
            })
            .collect();
        let (Some(links), Some(joints), Some((sim, sim_span))) = (links, joints, sim) else {
            self.s.err(MechError::Internal {
                message: "a declaration failed without a diagnostic".into(),
            });
            return None;
        };
        let spans = SpanTable {
            links: self.links.iter().map(|l| l.span).collect(),
            joints: self.joints.iter().map(|j| j.span).collect(),
            loads: load_spans,
            probes: probe_spans,
            initial: initial.as_ref().map(|x| x.1),
            simulate: Some(sim_span),
        };
        Some((
            Mechanism {
                name: file.name.name.clone(),
                title: file.title.clone(),
                links,
                joints,
                loads,
                gravity: g,
                initial: initial.map_or(Initial::Straight, |x| x.0),
                sim,
                probes,
                path: path.and_then(|p| p.0),
            },
            spans,
        ))
    }
}
