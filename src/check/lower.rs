//! The checking passes: names, materials, sections, links, joints, loads,
//! initial state, simulation settings and probes → the SI [`Mechanism`].
//!
//! Every pass pushes its problems and carries on, so one run reports all of
//! them; the model is returned only when there is no error.

use super::materials::{self, MaterialSpec};
use super::place;
use super::suggest;
use super::units::Dim;
use super::values::{as_ident, num, Sink};
use super::{LibraryLoader, SpanTable};
use crate::diag::MechError;
use crate::model::*;
use crate::numerics::scheme::SchemeParams;
use crate::source::Span;
use crate::syntax::ast::{self, GroundOpt, Item, PathPart, Value, ValueKind};
use std::collections::HashMap;

/// Resolved material properties (SI).
#[derive(Debug, Clone, Copy)]
struct Mat {
    e: f64,
    g: f64,
    rho: f64,
}

/// Resolved section (SI).
#[derive(Debug, Clone, Copy)]
struct Sec {
    a: f64,
    i: f64,
    kappa: f64,
    /// Extreme-fibre distance `c` \[m\] (`None`: explicit without `c`).
    c: Option<f64>,
    /// `τ_max / (Q/A)` (`None`: explicit without `shear_peak`).
    shear_peak: Option<f64>,
    /// The shape call, for diagnostics about the section.
    at: Span,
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

/// Shear factor of a rectangle: 5/6 (Timoshenko 1921; Cowper 1966 gives
/// 10(1+ν)/(12+11ν) ≈ 0.850 at ν = 0.3).
pub(crate) const KAPPA_RECT: f64 = 5.0 / 6.0;
/// Shear factor of a solid circle: 9/10 (Timoshenko; Cowper 1966 gives
/// 6(1+ν)/(7+6ν) ≈ 0.886 at ν = 0.3).
pub(crate) const KAPPA_CIRCLE: f64 = 0.9;

/// Peak-to-mean shear stress `τ_max/(Q/A)` of a rectangle (Jourawski).
pub(crate) const SHEAR_PEAK_RECT: f64 = 1.5;
/// Peak-to-mean shear stress of a solid circle (Jourawski, at the neutral
/// axis; the elasticity solution at ν = 0.3 gives 1.38).
pub(crate) const SHEAR_PEAK_CIRCLE: f64 = 4.0 / 3.0;

/// Peak-to-mean shear stress of a tube with `m = inner/outer` (Jourawski
/// at the neutral axis): `4/3 (1 + m + m²)/(1 + m²)`, from 4/3 (solid) to 2
/// (thin wall).
pub(crate) fn shear_peak_tube(m: f64) -> f64 {
    4.0 / 3.0 * (1.0 + m + m * m) / (1.0 + m * m)
}

/// Shear factor of a tube with `m = inner/outer`, Cowper (1966) eq. for a
/// hollow circle at ν = 0.3:
/// κ = 6(1+ν)(1+m²)² / ((7+6ν)(1+m²)² + (20+12ν)m²).
pub(crate) fn kappa_tube(m: f64) -> f64 {
    let nu = 0.3;
    let q = (1.0 + m * m).powi(2);
    6.0 * (1.0 + nu) * q / ((7.0 + 6.0 * nu) * q + (20.0 + 12.0 * nu) * m * m)
}

const MATERIAL_KEYS: &super::values::Keys = &[
    ("E", &["youngs_modulus"]),
    ("G", &["shear_modulus"]),
    ("nu", &["poisson_ratio", "ν"]),
    ("rho", &["density", "ρ"]),
];

const LINK_KEYS: &super::values::Keys = &[
    ("length", &["L"]),
    ("material", &[]),
    ("section", &[]),
    ("model", &["theory"]),
    ("extensible", &[]),
    ("rotary_inertia", &[]),
    ("damping", &["sigma"]),
    ("angle", &[]),
    ("nodes", &[]),
    ("segments", &[]),
    ("integrator", &[]),
];

const SIM_KEYS: &super::values::Keys = &[
    ("duration", &["t_end"]),
    ("step", &["dt"]),
    ("scheme", &[]),
    ("nodes", &[]),
    ("tolerance", &["newton_tol", "tol"]),
    ("max_iterations", &[]),
    ("integrator", &[]),
];

/// The checker state.
pub(crate) struct Ck<'a> {
    pub(crate) s: Sink,
    libs: &'a dyn LibraryLoader,
    libraries: HashMap<String, (Option<Vec<MaterialSpec>>, Span)>,
    builtin: Option<Option<Vec<MaterialSpec>>>,
    materials: HashMap<String, (Option<Mat>, Span)>,
    sections: HashMap<String, (Option<Sec>, Span)>,
    pub(crate) links: Vec<LinkInfo>,
    link_ids: HashMap<String, usize>,
    pub(crate) joints: Vec<JointInfo>,
    joint_ids: HashMap<String, usize>,
    end_owner: HashMap<(usize, bool), Span>,
    load_names: HashMap<String, Span>,
    probe_names: HashMap<String, Span>,
    used: std::collections::HashSet<String>,
}

/// Check a parsed file.
pub(crate) fn lower(
    file: &ast::File,
    libs: &dyn LibraryLoader,
) -> (Option<(Mechanism, SpanTable)>, Sink) {
    let mut ck = Ck {
        s: Sink::default(),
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

fn dup(s: &mut Sink, map: &HashMap<String, Span>, kind: &str, name: &ast::Ident) -> bool {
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
            },
            spans,
        ))
    }

    // ------------------------------------------------------------ materials

    fn used_material(&mut self, name: &str) -> Option<&(Option<Mat>, Span)> {
        self.used.insert(format!("material {name}"));
        self.materials.get(name)
    }

    fn used_section(&mut self, name: &str) -> Option<&(Option<Sec>, Span)> {
        self.used.insert(format!("section {name}"));
        self.sections.get(name)
    }

    /// Warn about materials and sections that nothing uses.
    fn unused_warnings(&mut self) {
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

    fn library(&mut self, name: &ast::Ident, path: &str, at: Span) {
        if name.name == "library" {
            self.s.invalid(
                name.span,
                "`library` is the name of the built-in library".into(),
                "reserved",
                Some("choose another name, e.g. `library shop = \"shop.yaml\"`".into()),
            );
            return;
        }
        let spans: HashMap<String, Span> = self
            .libraries
            .iter()
            .map(|(k, v)| (k.clone(), v.1))
            .collect();
        if dup(&mut self.s, &spans, "library", name) {
            return;
        }
        let specs = match self.libs.load(path) {
            Err(msg) => {
                self.s.err(MechError::Library {
                    message: format!("cannot read material library `{path}`: {msg}"),
                    at,
                    help: Some("the path is relative to the .mech file".into()),
                });
                None
            }
            Ok(text) => match materials::parse_library(&text) {
                Ok(specs) => Some(specs),
                Err(e) => {
                    let where_ = e
                        .offset
                        .map(|o| format!(" (at byte {o})"))
                        .unwrap_or_default();
                    self.s.err(MechError::Library {
                        message: format!(
                            "material library `{path}` is not valid: {}{where_}",
                            e.message
                        ),
                        at,
                        help: e.help,
                    });
                    None
                }
            },
        };
        self.libraries.insert(name.name.clone(), (specs, name.span));
    }

    /// A built-in material whose name resembles or contains `name`.
    fn builtin_like(&mut self, name: &str) -> Option<String> {
        let specs = self.builtin_specs()?;
        let names: Vec<&str> = specs.iter().map(|m| m.name.as_str()).collect();
        if let Some(c) = suggest::closest(name, names.iter().copied()) {
            return Some(format!("library.{c}"));
        }
        let lower = name.to_lowercase();
        if lower.len() < 3 {
            return None;
        }
        let mut hits: Vec<&str> = names
            .iter()
            .copied()
            .filter(|n| {
                n.contains(lower.as_str())
                    || n.split('_')
                        .any(|seg| suggest::closest(&lower, [seg]).is_some())
            })
            .collect();
        hits.sort_by_key(|n| n.len());
        hits.truncate(3);
        (!hits.is_empty()).then(|| {
            hits.iter()
                .map(|h| format!("library.{h}"))
                .collect::<Vec<_>>()
                .join("`, `")
        })
    }

    /// The built-in library, loaded once.
    fn builtin_specs(&mut self) -> Option<Vec<MaterialSpec>> {
        if self.builtin.is_none() {
            let b = match materials::builtin() {
                Ok(v) => Some(v),
                Err(e) => {
                    self.s.err(MechError::Internal {
                        message: format!("built-in material library: {}", e.message),
                    });
                    None
                }
            };
            self.builtin = Some(b);
        }
        self.builtin.clone().flatten()
    }

    /// Look a material up by path: `name` (declared) or `lib.name`.
    fn lookup_material(&mut self, path: &ast::Path) -> Option<(f64, f64, f64, f64)> {
        let names: Vec<&ast::Ident> = path
            .parts
            .iter()
            .filter_map(|p| match p {
                PathPart::Name(i) => Some(i),
                PathPart::AtU(..) => None,
            })
            .collect();
        match names.as_slice() {
            [one] => {
                match self.used_material(&one.name) {
                    Some((Some(m), _)) => Some((m.e, m.g, m.e / (2.0 * m.g) - 1.0, m.rho)),
                    Some((None, _)) => None,
                    None => {
                        let lib_match = self.builtin_like(&one.name);
                        let mut cands: Vec<&str> =
                            self.materials.keys().map(String::as_str).collect();
                        cands.sort_unstable();
                        let help = match (suggest::closest(&one.name, cands.iter().copied()), lib_match) {
                        (None, Some(l)) => Some(format!("did you mean `{l}` from the built-in library?")),
                        _ => suggest::help(&one.name, &cands, "material").map(|h| {
                            format!("{h} (library materials are written `library.structural_steel`)")
                        }),
                    };
                        self.s.err(MechError::UnknownName {
                            kind: "material".into(),
                            name: one.name.clone(),
                            at: one.span,
                            help,
                        });
                        None
                    }
                }
            }
            [lib, mat] => {
                let specs = if lib.name == "library" {
                    self.builtin_specs()
                } else {
                    match self.libraries.get(&lib.name) {
                        Some((specs, _)) => specs.clone(),
                        None => {
                            let mut cands: Vec<&str> =
                                self.libraries.keys().map(String::as_str).collect();
                            cands.push("library");
                            self.s.err(MechError::UnknownName {
                                kind: "library".into(),
                                name: lib.name.clone(),
                                at: lib.span,
                                help: suggest::help(&lib.name, &cands, "library"),
                            });
                            return None;
                        }
                    }
                }?;
                match specs.iter().find(|m| m.name == mat.name) {
                    Some(m) => Some((m.youngs_modulus, m.shear(), m.poisson(), m.density)),
                    None => {
                        let cands: Vec<&str> = specs.iter().map(|m| m.name.as_str()).collect();
                        self.s.err(MechError::UnknownName {
                            kind: if lib.name == "library" {
                                "library material".to_string()
                            } else {
                                format!("material of library `{}`", lib.name)
                            },
                            name: mat.name.clone(),
                            at: mat.span,
                            help: suggest::help(&mat.name, &cands, "material"),
                        });
                        None
                    }
                }
            }
            _ => {
                self.s.invalid(
                    path.span,
                    "a material is a name or `library.name`".into(),
                    "not a material",
                    None,
                );
                None
            }
        }
    }

    /// A material from a base (optional) and properties (overrides).
    fn make_material(
        &mut self,
        base: Option<&ast::Path>,
        props: &[ast::Property],
        at: Span,
        owner: &str,
    ) -> Option<Mat> {
        let base_vals = match base {
            Some(p) => Some(self.lookup_material(p)?),
            None => None,
        };
        let m = self.s.props(props, MATERIAL_KEYS, "a material");
        let e = m
            .get("E")
            .map(|v| self.s.named_qty(v, Dim::PRESSURE, "Young's modulus"));
        let g = m
            .get("G")
            .map(|v| self.s.named_qty(v, Dim::PRESSURE, "the shear modulus"));
        let nu = m
            .get("nu")
            .map(|v| self.s.named_qty(v, Dim::DIMENSIONLESS, "Poisson's ratio"));
        let rho = m
            .get("rho")
            .map(|v| self.s.named_qty(v, Dim::DENSITY, "the density"));
        let mut ok = true;
        for (key, val, what) in [
            ("E", &e, "Young's modulus"),
            ("G", &g, "the shear modulus"),
            ("rho", &rho, "the density"),
        ] {
            if let (Some(Some(x)), Some(v)) = (val, m.get(key)) {
                if *x <= 0.0 {
                    let help = match key {
                        "E" => "typical values: steel 200 GPa, aluminium 69 GPa, PLA 3.5 GPa",
                        "rho" => "typical values: steel 7850 kg/m^3, PLA 1240 kg/m^3",
                        _ => "G = E / (2(1 + ν)); steel: 80 GPa",
                    };
                    self.s.out_of_range(
                        v.span,
                        format!("{what} must be positive"),
                        &format!("{key} ≤ 0"),
                        Some(help),
                    );
                    ok = false;
                }
            }
        }
        if let (Some(Some(x)), Some(v)) = (&nu, m.get("nu")) {
            if !(*x > -1.0 && *x < 0.5) {
                self.s.out_of_range(
                    v.span,
                    format!("Poisson's ratio must lie in (−1, 0.5), found {}", num(*x)),
                    "outside (−1, 0.5)",
                    Some("typical values: metals 0.3, rubber-like polymers up to 0.49"),
                );
                ok = false;
            }
        }
        let any_failed = [&e, &g, &nu, &rho].iter().any(|x| matches!(x, Some(None)));
        if any_failed || !ok {
            return None;
        }
        let (e, g, nu, rho) = (e.flatten(), g.flatten(), nu.flatten(), rho.flatten());
        let (be, bnu, brho) = match base_vals {
            Some((be, _bg, bnu, brho)) => (Some(be), Some(bnu), Some(brho)),
            None => (None, None, None),
        };
        let e_final = e.or(be);
        let rho_final = rho.or(brho);
        let nu_final = nu.or(bnu);
        let mut missing = false;
        if e_final.is_none() {
            self.s.missing(
                owner,
                "E",
                at,
                Some("add Young's modulus, e.g. `E = 200 GPa`".into()),
            );
            missing = true;
        }
        if rho_final.is_none() {
            self.s.missing(
                owner,
                "rho",
                at,
                Some("add the density, e.g. `rho = 7850 kg/m^3`".into()),
            );
            missing = true;
        }
        if g.is_none() && nu_final.is_none() {
            self.s.missing(
                owner,
                "G",
                at,
                Some("give the shear modulus `G = 80 GPa` or Poisson's ratio `nu = 0.3`".into()),
            );
            missing = true;
        }
        if missing {
            return None;
        }
        let e_final = e_final?;
        let g_final = match (g, nu_final) {
            (Some(g), Some(_)) => {
                if let Some(nu_v) = nu {
                    let implied = e_final / (2.0 * g) - 1.0;
                    if (implied - nu_v).abs() > 0.02 * (1.0 + nu_v.abs()) {
                        if let Some(v) = m.get("nu") {
                            self.s.warns.push(MechError::Suspicious {
                                message: format!(
                                    "E, G and ν disagree: E/(2G) − 1 = {} but ν = {}",
                                    num(implied),
                                    num(nu_v)
                                ),
                                at: v.span,
                                label: "G is used; ν is ignored".into(),
                                help: Some("give either G or ν".into()),
                            });
                        }
                    }
                }
                g
            }
            (Some(g), None) => g,
            (None, Some(nu)) => e_final / (2.0 * (1.0 + nu)),
            (None, None) => return None,
        };
        Some(Mat {
            e: e_final,
            g: g_final,
            rho: rho_final?,
        })
    }

    fn material(
        &mut self,
        name: &ast::Ident,
        base: Option<&ast::Path>,
        props: &[ast::Property],
        _span: Span,
    ) {
        let owner = format!("material `{}`", name.name);
        let m = self.make_material(base, props, name.span, &owner);
        let spans: HashMap<String, Span> = self
            .materials
            .iter()
            .map(|(k, v)| (k.clone(), v.1))
            .collect();
        if !dup(&mut self.s, &spans, "material", name) {
            self.materials.insert(name.name.clone(), (m, name.span));
        }
    }

    /// A material value on a link: `steel`, `library.x`, `steel { E = ... }`.
    fn material_value(&mut self, v: &Value, link: &str) -> Option<Mat> {
        match &v.kind {
            ValueKind::Path(p, overrides) => {
                let props = overrides.as_deref().unwrap_or(&[]);
                if props.is_empty() {
                    let (e, g, _nu, rho) = self.lookup_material(p)?;
                    return Some(Mat { e, g, rho });
                }
                self.make_material(
                    Some(p),
                    props,
                    v.span,
                    &format!("the material of link `{link}`"),
                )
            }
            _ => {
                self.s.wrong_value(
                    v,
                    "a material name",
                    Some("declare `material steel { E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }` and write `material = steel`".into()),
                );
                None
            }
        }
    }

    // ------------------------------------------------------------ sections

    fn section(&mut self, c: &ast::Call) -> Option<Sec> {
        const SHAPES: &[&str] = &["rect", "circle", "tube", "explicit"];
        let name = c.name.name.as_str();
        let keys: &super::values::Keys = match name {
            "rect" => &[
                ("width", &["w", "b"]),
                ("thickness", &["t", "h"]),
                ("kappa", &["shear_factor"]),
            ],
            "circle" => &[("d", &["diameter"]), ("kappa", &["shear_factor"])],
            "tube" => &[
                ("outer", &["D"]),
                ("inner", &["d"]),
                ("kappa", &["shear_factor"]),
            ],
            "explicit" => &[
                ("A", &["area"]),
                ("I", &["second_moment"]),
                ("kappa", &["shear_factor"]),
                ("c", &["fibre_distance"]),
                ("shear_peak", &[]),
            ],
            _ => {
                self.s.err(MechError::UnknownName {
                    kind: "section shape".into(),
                    name: name.to_string(),
                    at: c.name.span,
                    help: suggest::help(name, SHAPES, "shape"),
                });
                return None;
            }
        };
        let owner = format!("`{name}`");
        let a = self.s.args(c, keys, &owner);
        let get = |ck: &mut Self, key: &'static str, dim: Dim, what: &str| -> Option<f64> {
            match a.get(key) {
                Some(v) => ck.s.positive(v, dim, what),
                None => {
                    let help = match name {
                        "rect" => "write `rect(width = 12.7 mm, thickness = 3.2 mm)`",
                        "circle" => "write `circle(d = 10 mm)`",
                        "tube" => "write `tube(outer = 20 mm, inner = 16 mm)`",
                        _ => "write `explicit(A = 7.854e-5 m^2, I = 4.909e-10 m^4, kappa = 0.9)`",
                    };
                    ck.s.missing(&format!("section {owner}"), key, c.span, Some(help.into()));
                    None
                }
            }
        };
        let kappa = match a.get("kappa") {
            Some(v) => Some(self.s.positive(v, Dim::DIMENSIONLESS, "the shear factor")),
            None => None,
        };
        // explicit only (other shapes reject the keys): stresses need them
        let fibre = a.get("c").map(|v| {
            self.s
                .positive(v, Dim::LENGTH, "the extreme-fibre distance")
        });
        let shear_peak = a.get("shear_peak").map(|v| {
            self.s
                .positive(v, Dim::DIMENSIONLESS, "the peak shear ratio")
        });
        if matches!(fibre, Some(None)) || matches!(shear_peak, Some(None)) {
            return None;
        }
        let (fibre, shear_peak) = (fibre.flatten(), shear_peak.flatten());
        let sec = match name {
            "rect" => {
                let w = get(self, "width", Dim::LENGTH, "the width");
                let t = get(self, "thickness", Dim::LENGTH, "the thickness");
                let (w, t) = (w?, t?);
                Sec {
                    a: w * t,
                    i: w * t.powi(3) / 12.0,
                    kappa: KAPPA_RECT,
                    c: Some(0.5 * t),
                    shear_peak: Some(SHEAR_PEAK_RECT),
                    at: c.span,
                }
            }
            "circle" => {
                let d = get(self, "d", Dim::LENGTH, "the diameter")?;
                Sec {
                    a: std::f64::consts::PI * d * d / 4.0,
                    i: std::f64::consts::PI * d.powi(4) / 64.0,
                    kappa: KAPPA_CIRCLE,
                    c: Some(0.5 * d),
                    shear_peak: Some(SHEAR_PEAK_CIRCLE),
                    at: c.span,
                }
            }
            "tube" => {
                let o = get(self, "outer", Dim::LENGTH, "the outer diameter");
                let i = get(self, "inner", Dim::LENGTH, "the inner diameter");
                let (o, i) = (o?, i?);
                if i >= o {
                    if let Some(v) = a.get("inner") {
                        self.s.out_of_range(
                            v.span,
                            "the inner diameter must be smaller than the outer".into(),
                            "inner ≥ outer",
                            None,
                        );
                    }
                    return None;
                }
                Sec {
                    a: std::f64::consts::PI * (o * o - i * i) / 4.0,
                    i: std::f64::consts::PI * (o.powi(4) - i.powi(4)) / 64.0,
                    kappa: kappa_tube(i / o),
                    c: Some(0.5 * o),
                    shear_peak: Some(shear_peak_tube(i / o)),
                    at: c.span,
                }
            }
            _ => {
                let ar = get(self, "A", Dim::AREA, "the area");
                let i = get(self, "I", Dim::SECOND_MOMENT, "the second moment");
                if !a.contains_key("kappa") {
                    get(self, "kappa", Dim::DIMENSIONLESS, "the shear factor");
                }
                Sec {
                    a: ar?,
                    i: i?,
                    kappa: 1.0,
                    c: fibre,
                    shear_peak,
                    at: c.span,
                }
            }
        };
        match kappa {
            Some(Some(k)) => Some(Sec { kappa: k, ..sec }),
            Some(None) => None,
            None if name == "explicit" => None,
            None => Some(sec),
        }
    }

    // ------------------------------------------------------------ links

    fn link_body(&mut self, idx: usize, name: &ast::Ident, props: &[ast::Property], span: Span) {
        let owner = format!("link `{}`", name.name);
        let m = self.s.props(props, LINK_KEYS, "a link");
        let length = match m.get("length") {
            Some(v) => self.s.positive(v, Dim::LENGTH, "the length"),
            None => {
                self.s.missing(
                    &owner,
                    "length",
                    name.span,
                    Some("add e.g. `length = 1 m`".into()),
                );
                None
            }
        };
        let mat = match m.get("material") {
            Some(v) => self.material_value(v, &name.name),
            None => {
                self.s.missing(
                    &owner,
                    "material",
                    name.span,
                    Some("add e.g. `material = library.structural_steel`".into()),
                );
                None
            }
        };
        let sec = match m.get("section") {
            Some(v) => match &v.kind {
                ValueKind::Call(c) => self.section(c),
                _ => match as_ident(v) {
                    Some(id) => match self.used_section(&id.name) {
                        Some((s, _)) => *s,
                        None => {
                            let mut cands: Vec<&str> =
                                self.sections.keys().map(String::as_str).collect();
                            cands.sort_unstable();
                            self.s.err(MechError::UnknownName {
                                kind: "section".into(),
                                name: id.name.clone(),
                                at: id.span,
                                help: suggest::help(&id.name, &cands, "section"),
                            });
                            None
                        }
                    },
                    None => {
                        self.s.wrong_value(v, "a section", Some("write e.g. `section = circle(d = 10 mm)` or a declared section's name".into()));
                        None
                    }
                },
            },
            None => {
                self.s.missing(
                    &owner,
                    "section",
                    name.span,
                    Some("add e.g. `section = rect(width = 10 mm, thickness = 1 mm)`".into()),
                );
                None
            }
        };
        let theory = match m.get("model") {
            None => Some(Theory::Timoshenko),
            Some(v) => match as_ident(v).map(|i| i.name.as_str()) {
                Some("rigid") => Some(Theory::Rigid),
                Some("euler_bernoulli") => Some(Theory::EulerBernoulli),
                Some("timoshenko") => Some(Theory::Timoshenko),
                Some(other) => {
                    let id = as_ident(v).map_or(v.span, |i| i.span);
                    self.s.err(MechError::UnknownName {
                        kind: "model".into(),
                        name: other.to_string(),
                        at: id,
                        help: suggest::help(
                            other,
                            &["rigid", "euler_bernoulli", "timoshenko"],
                            "model",
                        ),
                    });
                    None
                }
                None => {
                    self.s
                        .wrong_value(v, "`rigid`, `euler_bernoulli` or `timoshenko`", None);
                    None
                }
            },
        };
        let extensible = m.get("extensible").map_or(Some(false), |v| self.s.flag(v));
        let rotary = m
            .get("rotary_inertia")
            .map_or(Some(true), |v| self.s.flag(v));
        let damping = match m.get("damping") {
            None => Some(0.0),
            Some(v) => {
                let d = self
                    .s
                    .named_qty(v, Dim::FREQUENCY, "mass-proportional damping");
                if let Some(x) = d {
                    if x < 0.0 {
                        self.s.out_of_range(
                            v.span,
                            "damping must not be negative".into(),
                            "σ < 0",
                            Some("σ is in 1/s, e.g. `damping = 0.5 1/s`"),
                        );
                    }
                }
                d.filter(|x| *x >= 0.0)
            }
        };
        let angle = m
            .get("angle")
            .and_then(|v| self.s.val_qty(v, Dim::ANGLE).map(|a| (a, v.span)));
        let nodes = match m.get("nodes") {
            None => Some(None),
            Some(v) => self.s.int(v, 2, "`nodes`").map(Some),
        };
        let segments = match m.get("segments") {
            None => Some(None),
            Some(v) => self.s.int(v, 1, "`segments`").map(Some),
        };
        let integrator = match m.get("integrator") {
            None => Some(None),
            Some(v) => {
                self.links[idx].integrator_at = Some(v.span);
                self.integrator_name(v).map(Some)
            }
        };
        self.links[idx].angle = angle;
        self.links[idx].section_at = sec.map(|s| s.at);
        let (
            Some(length),
            Some(mat),
            Some(sec),
            Some(theory),
            Some(extensible),
            Some(rotary),
            Some(damping),
            Some(nodes),
            Some(segments),
            Some(integrator),
        ) = (
            length, mat, sec, theory, extensible, rotary, damping, nodes, segments, integrator,
        )
        else {
            return;
        };
        let _ = span;
        self.links[idx].link = Some(Link {
            name: name.name.clone(),
            length,
            youngs_modulus: mat.e,
            shear_modulus: mat.g,
            density: mat.rho,
            area: sec.a,
            second_moment: sec.i,
            shear_factor: sec.kappa,
            fidelity: Fidelity {
                theory,
                extensible,
                rotary_inertia: rotary,
            },
            damping,
            placement: Placement {
                start: [0.0, 0.0],
                angle: 0.0,
            },
            nodes,
            segments,
            integrator,
            fibre_distance: sec.c,
            shear_peak: sec.shear_peak,
        });
    }

    /// Resolve a link name.
    fn link_id(&mut self, id: &ast::Ident, probe: bool) -> Option<usize> {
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
    fn joint_id(&mut self, id: &ast::Ident, probe: bool) -> Option<usize> {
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
    fn link_end(&mut self, p: &ast::Path, probe: bool) -> Option<(usize, bool)> {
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

    /// Record that a joint holds an end; report an end held twice.
    fn hold(&mut self, ji: usize, p: &ast::Path) {
        if let Some((l, is_end)) = self.link_end(p, false) {
            if let Some(first) = self.end_owner.get(&(l, is_end)) {
                self.s.err(MechError::EndInTwoJoints {
                    end: format!(
                        "{}.{}",
                        self.links[l].name,
                        if is_end { "end" } else { "start" }
                    ),
                    at: p.span,
                    first: *first,
                });
                return;
            }
            self.end_owner.insert((l, is_end), p.span);
            self.joints[ji].ends.push((
                LinkEnd {
                    link: LinkId(l as u32),
                    end: if is_end { End::End } else { End::Start },
                },
                p.span,
            ));
        }
    }

    fn point(&mut self, v: &ast::Vector) -> Option<[f64; 2]> {
        let x = self.s.val_qty(&v.x, Dim::LENGTH);
        let y = self.s.val_qty(&v.y, Dim::LENGTH);
        Some([x?, y?])
    }

    fn joint_body(&mut self, ji: usize, kind: &ast::Call, at: Option<&ast::Vector>) {
        let k = match kind.name.name.as_str() {
            "pin" => Some(JointKind::Pin),
            "clamp" => Some(JointKind::Clamp),
            other => {
                let help = if matches!(other, "revolute" | "slider" | "prismatic") {
                    Some(format!(
                        "joints to ground are written `ground NAME = {other} ... holds LINK.END`"
                    ))
                } else {
                    suggest::help(other, &["pin", "clamp"], "joint type")
                };
                self.s.err(MechError::UnknownName {
                    kind: "joint type".into(),
                    name: other.to_string(),
                    at: kind.name.span,
                    help,
                });
                None
            }
        };
        for a in &kind.args {
            if a.key.is_some() {
                self.s.invalid(
                    a.span,
                    "joint ends are written without names".into(),
                    "write just `link.end`",
                    None,
                );
                continue;
            }
            match &a.value.kind {
                ValueKind::Path(p, None) => self.hold(ji, p),
                _ => self
                    .s
                    .wrong_value(&a.value, "a link end such as `crank.end`", None),
            }
        }
        if kind.args.len() < 2 && k.is_some() {
            self.s.invalid(
                kind.span,
                format!("a {} joins two or more link ends", kind.name.name),
                "only one end",
                Some("an end with no joint is free; a joint to ground is written `ground NAME = ...`".into()),
            );
        }
        self.joints[ji].at = at.and_then(|v| self.point(v));
        self.joints[ji].kind = k;
    }

    fn ground_body(&mut self, ji: usize, kind: &ast::Ident, opts: &[GroundOpt], span: Span) {
        const KINDS: &[&str] = &["revolute", "clamp", "slider"];
        let kname = kind.name.as_str();
        if !KINDS.contains(&kname) {
            let help = if kname == "pin" {
                Some("a pin to ground is `revolute`".to_string())
            } else if kname == "prismatic" {
                Some("a prismatic joint to ground is `slider`".to_string())
            } else {
                suggest::help(kname, KINDS, "ground joint type")
            };
            self.s.err(MechError::UnknownName {
                kind: "ground joint type".into(),
                name: kname.to_string(),
                at: kind.span,
                help,
            });
        }
        let mut seen: HashMap<&'static str, Span> = HashMap::new();
        let mut at = None;
        let mut angle = None;
        let mut along = None;
        let mut through = None;
        let mut rotation = None;
        let mut clamped = false;
        let mut holds = false;
        for o in opts {
            let (key, allowed): (&'static str, &[&str]) = match o {
                GroundOpt::Holds(..) => ("holds", KINDS),
                GroundOpt::At(..) => ("at", KINDS),
                GroundOpt::Angle(..) => ("angle", &["clamp", "slider"]),
                GroundOpt::Along(..) => ("along", &["slider"]),
                GroundOpt::Through(..) => ("through", &["slider"]),
                GroundOpt::Rotation(..) => ("rotation", &["clamp"]),
                GroundOpt::Clamped(..) => ("clamped", &["slider"]),
            };
            if let Some(first) = seen.get(key) {
                self.s.err(MechError::DuplicateName {
                    kind: "option".into(),
                    name: key.into(),
                    at: o.span(),
                    first: *first,
                    help: Some("remove one of them".into()),
                });
                continue;
            }
            seen.insert(key, o.span());
            if KINDS.contains(&kname) && !allowed.contains(&kname) {
                self.s.invalid(
                    o.span(),
                    format!("`{key}` does not apply to a ground {kname}"),
                    "not an option here",
                    Some(format!("`{key}` belongs to: {}", allowed.join(", "))),
                );
                continue;
            }
            match o {
                GroundOpt::Holds(paths, _) => {
                    holds = true;
                    for p in paths {
                        self.hold(ji, p);
                    }
                }
                GroundOpt::At(v, _) => at = Some(self.point(v)),
                GroundOpt::Angle(q, s) => angle = Some(self.s.qty(q, Dim::ANGLE).map(|a| (a, *s))),
                GroundOpt::Along(a, _) => {
                    along = Some(match a {
                        ast::Along::Angle(q) => self.s.qty(q, Dim::ANGLE),
                        ast::Along::Axis(i) => match i.name.as_str() {
                            "x" => Some(0.0),
                            "y" => Some(std::f64::consts::FRAC_PI_2),
                            other => {
                                self.s.err(MechError::UnknownName {
                                    kind: "direction".into(),
                                    name: other.to_string(),
                                    at: i.span,
                                    help: Some(
                                        "write `along x`, `along y` or `along 30 deg`".into(),
                                    ),
                                });
                                None
                            }
                        },
                    })
                }
                GroundOpt::Through(v, _) => through = Some(self.point(v)),
                GroundOpt::Rotation(v, _) => rotation = Some(self.s.profile(v, Dim::ANGLE)),
                GroundOpt::Clamped(_) => clamped = true,
            }
        }
        let owner = format!("ground `{}`", self.joints[ji].name);
        if !holds {
            self.s.missing(
                &owner,
                "holds",
                span,
                Some("say which link ends it holds, e.g. `holds crank.start`".into()),
            );
        }
        let ok = |x: &Option<Option<[f64; 2]>>| x.as_ref().is_none_or(Option::is_some);
        let k = match kname {
            "revolute" | "clamp" => {
                if at.is_none() {
                    self.s.missing(
                        &owner,
                        "at",
                        span,
                        Some("give its position, e.g. `at (0 m, 0 m)`".into()),
                    );
                }
                match (kname, at.flatten()) {
                    ("revolute", Some(p)) => Some(JointKind::GroundRevolute { at: p }),
                    ("clamp", Some(p)) => match rotation {
                        None => Some(JointKind::GroundClamp {
                            at: p,
                            rotation: Profile::Constant(0.0),
                        }),
                        Some(Some(r)) => {
                            let phi0 = r.eval(0.0);
                            if phi0.abs() > 1e-12 {
                                if let Some(s) =
                                    opts.iter().find(|o| matches!(o, GroundOpt::Rotation(..)))
                                {
                                    self.s.warns.push(MechError::Suspicious {
                                        message: format!(
                                            "the prescribed rotation starts at φ(0) = {} deg, not 0",
                                            num(phi0.to_degrees())
                                        ),
                                        at: s.span(),
                                        label: "the clamp jumps at t = 0".into(),
                                        help: Some(
                                            "φ(t) is added to the assembled angle; start it at 0 and put the initial angle in `angle`"
                                                .into(),
                                        ),
                                    });
                                }
                            }
                            Some(JointKind::GroundClamp { at: p, rotation: r })
                        }
                        Some(None) => None,
                    },
                    _ => None,
                }
            }
            "slider" => {
                if along.is_none() {
                    self.s.missing(
                        &owner,
                        "along",
                        span,
                        Some("give its direction, e.g. `along x`".into()),
                    );
                }
                if through.is_none() && at.is_none() {
                    self.s.missing(
                        &owner,
                        "through",
                        span,
                        Some("give a point of its line, e.g. `through (0 m, 0 m)`".into()),
                    );
                }
                let point = through.flatten().or(at.flatten());
                match (along.flatten(), point, ok(&through) && ok(&at)) {
                    (Some(d), Some(p), true) => Some(JointKind::GroundSlider {
                        through: p,
                        direction: d,
                        angle: if clamped {
                            SliderAngle::Clamped
                        } else {
                            SliderAngle::Revolute
                        },
                    }),
                    _ => None,
                }
            }
            _ => None,
        };
        self.joints[ji].at = at.flatten();
        self.joints[ji].angle = angle.flatten();
        self.joints[ji].kind = k;
    }

    // ------------------------------------------------------------ loads

    /// A load; `unknowns` collects `(name, span, load index, component)` of
    /// components written as a name (static preloads only).
    fn load(
        &mut self,
        l: &ast::LoadDecl,
        preload: bool,
        unknowns: &mut Vec<(String, Span, LoadComponent)>,
    ) -> Option<Load> {
        let names = self.load_names.clone();
        if dup(&mut self.s, &names, "load", &l.name) {
            return None;
        }
        self.load_names.insert(l.name.name.clone(), l.name.span);
        match &l.spec {
            ast::LoadSpec::Torque {
                on,
                at,
                against,
                value,
            } => {
                let link = self.link_id(on, false);
                let joint = self.joint_id(at, false);
                let v =
                    self.component(value, Dim::MOMENT, preload, LoadComponent::Torque, unknowns);
                let (link, joint) = (link?, joint?);
                let j = &self.joints[joint];
                let on_end = j
                    .ends
                    .iter()
                    .find(|e| e.0.link.index() == link)
                    .map(|e| e.0);
                let Some(on_end) = on_end else {
                    if j.kind.is_some() {
                        self.s.invalid(
                            on.span,
                            format!("link `{}` has no end at joint `{}`", on.name, at.name),
                            "not held by this joint",
                            Some(format!("`{}` holds: {}", at.name, self.end_list(joint))),
                        );
                    }
                    return None;
                };
                let kind = j.kind.clone()?;
                let cannot_turn = match &kind {
                    JointKind::Clamp => Some("clamp"),
                    JointKind::GroundClamp { .. } => Some("ground clamp"),
                    JointKind::GroundSlider {
                        angle: SliderAngle::Clamped,
                        ..
                    } => Some("clamped slider"),
                    _ => None,
                };
                if let Some(k) = cannot_turn {
                    self.s.err(MechError::TorqueOnClamp {
                        load: l.name.name.clone(),
                        joint: at.name.clone(),
                        kind: k.into(),
                        at: l.span,
                        joint_at: self.joints[joint].span,
                    });
                    return None;
                }
                let reaction = if kind.is_ground() {
                    if let Some(a) = against {
                        self.s.invalid(
                            a.span,
                            "the ground takes the reaction of a torque at a ground joint".into(),
                            "not needed",
                            None,
                        );
                        return None;
                    }
                    None
                } else {
                    let others: Vec<LinkEnd> = self.joints[joint]
                        .ends
                        .iter()
                        .map(|e| e.0)
                        .filter(|e| e.link.index() != link)
                        .collect();
                    match against {
                        Some(a) => {
                            let al = self.link_id(a, false)?;
                            match others.iter().find(|e| e.link.index() == al) {
                                Some(e) => Some(*e),
                                None => {
                                    self.s.invalid(
                                        a.span,
                                        format!(
                                            "link `{}` has no end at joint `{}`",
                                            a.name, at.name
                                        ),
                                        "not held by this joint",
                                        None,
                                    );
                                    return None;
                                }
                            }
                        }
                        None if others.len() == 1 => Some(others[0]),
                        None => {
                            self.s.invalid(
                                l.span,
                                format!("joint `{}` holds {} other links: which one takes the reaction?", at.name, others.len()),
                                "ambiguous reaction",
                                Some(format!("write `torque on {} at {} against LINK`", on.name, at.name)),
                            );
                            return None;
                        }
                    }
                };
                Some(Load::Torque {
                    name: l.name.name.clone(),
                    joint: Some(JointId(joint as u32)),
                    on: on_end,
                    reaction,
                    value: v?,
                })
            }
            ast::LoadSpec::Force { on, value } => {
                let end = self.link_end(on, false);
                let fx = self.component(&value.x, Dim::FORCE, preload, LoadComponent::Fx, unknowns);
                let fy = self.component(&value.y, Dim::FORCE, preload, LoadComponent::Fy, unknowns);
                let (l_i, is_end) = end?;
                Some(Load::Force {
                    name: l.name.name.clone(),
                    on: LinkEnd {
                        link: LinkId(l_i as u32),
                        end: if is_end { End::End } else { End::Start },
                    },
                    fx: fx?,
                    fy: fy?,
                })
            }
            ast::LoadSpec::Moment { on, value } => {
                let end = self.link_end(on, false);
                let v =
                    self.component(value, Dim::MOMENT, preload, LoadComponent::Torque, unknowns);
                let (l_i, is_end) = end?;
                let e = LinkEnd {
                    link: LinkId(l_i as u32),
                    end: if is_end { End::End } else { End::Start },
                };
                // a held angle takes the couple itself: it would do no work
                let holder = self.joints.iter().find(|j| j.ends.iter().any(|x| x.0 == e));
                if let Some(j) = holder {
                    let cannot_turn = match &j.kind {
                        Some(JointKind::GroundClamp { .. }) => Some("ground clamp"),
                        Some(JointKind::GroundSlider {
                            angle: SliderAngle::Clamped,
                            ..
                        }) => Some("clamped slider"),
                        _ => None,
                    };
                    if let Some(k) = cannot_turn {
                        self.s.err(MechError::TorqueOnClamp {
                            load: l.name.name.clone(),
                            joint: j.name.clone(),
                            kind: k.into(),
                            at: l.span,
                            joint_at: j.span,
                        });
                        return None;
                    }
                }
                Some(Load::Torque {
                    name: l.name.name.clone(),
                    joint: None,
                    on: e,
                    reaction: None,
                    value: v?,
                })
            }
        }
    }

    fn end_list(&self, joint: usize) -> String {
        let ends: Vec<String> = self.joints[joint]
            .ends
            .iter()
            .map(|e| {
                format!(
                    "`{}.{}`",
                    self.links[e.0.link.index()].name,
                    if e.0.end == End::End { "end" } else { "start" }
                )
            })
            .collect();
        if ends.is_empty() {
            "nothing".into()
        } else {
            ends.join(", ")
        }
    }

    /// A load component: a profile, or in a preload a constant or an unknown.
    fn component(
        &mut self,
        v: &Value,
        dim: Dim,
        preload: bool,
        comp: LoadComponent,
        unknowns: &mut Vec<(String, Span, LoadComponent)>,
    ) -> Option<Profile> {
        if !preload {
            return self.s.profile(v, dim);
        }
        if let Some(id) = as_ident(v) {
            unknowns.push((id.name.clone(), id.span, comp));
            return Some(Profile::Constant(0.0));
        }
        match &v.kind {
            ValueKind::Quantity(q) => self.s.qty(q, dim).map(Profile::Constant),
            _ => {
                self.s.wrong_value(
                    v,
                    &format!(
                        "a constant {}",
                        dim.describe()
                            .trim_start_matches("a ")
                            .trim_start_matches("an ")
                    ),
                    Some(
                        "a static preload is constant; write e.g. `2 N`, or a name found by `find`"
                            .into(),
                    ),
                );
                None
            }
        }
    }

    // ------------------------------------------------------------ initial

    fn initial(&mut self, init: &ast::Initial) -> Option<Initial> {
        let ast::Initial::Static { loads, finds, .. } = init else {
            return Some(Initial::Straight);
        };
        let mut out = Vec::new();
        let mut unknowns: Vec<(String, Span, usize, LoadComponent)> = Vec::new();
        let mut ok = true;
        for l in loads {
            let mut u = Vec::new();
            match self.load(l, true, &mut u) {
                Some(load) => {
                    for (n, s, c) in u {
                        unknowns.push((n, s, out.len(), c));
                    }
                    out.push(load);
                }
                None => ok = false,
            }
        }
        let mut find = None;
        for (k, f) in finds.iter().enumerate() {
            if k > 0 {
                self.s.invalid(
                    f.span,
                    "only one `find` per `initial static` block".into(),
                    "second `find`",
                    None,
                );
                ok = false;
                continue;
            }
            let Some(pos) = unknowns.iter().position(|u| u.0 == f.unknown.name) else {
                let cands: Vec<&str> = unknowns.iter().map(|u| u.0.as_str()).collect();
                self.s.err(MechError::UnknownName {
                    kind: "value to find".into(),
                    name: f.unknown.name.clone(),
                    at: f.unknown.span,
                    help: suggest::help(&f.unknown.name, &cands, "unknown").map(|h| {
                        format!("{h} (an unknown is a name written in place of a load value)")
                    }),
                });
                ok = false;
                continue;
            };
            let (_, _, load_idx, comp) = unknowns[pos].clone();
            let dim = if comp == LoadComponent::Torque {
                Dim::MOMENT
            } else {
                Dim::FORCE
            };
            let guess = f.guess.as_ref().map(|q| self.s.qty(q, dim));
            let target = self.find_target(&f.target);
            let (Some((link, u, coord)), g) = (target, guess) else {
                ok = false;
                continue;
            };
            let target_dim = if coord == Coord::Angle {
                Dim::ANGLE
            } else {
                Dim::LENGTH
            };
            let Some(value) = self.s.qty(&f.value, target_dim) else {
                ok = false;
                continue;
            };
            if let Some(Some(g)) = g {
                set_component(&mut out[load_idx], comp, g);
            } else if g.is_some() {
                ok = false;
            }
            find = Some(Find {
                load: load_idx,
                component: comp,
                link: LinkId(link as u32),
                u,
                coord,
                value,
            });
        }
        for (k, (n, s, _, _)) in unknowns.iter().enumerate() {
            let found = finds.first().is_some_and(|f| f.unknown.name == *n);
            let repeated = unknowns[..k].iter().any(|u| u.0 == *n);
            if repeated {
                self.s.invalid(
                    *s,
                    format!("unknown `{n}` is used twice"),
                    "used again",
                    Some("a `find` solves for one value".into()),
                );
                ok = false;
            } else if !found {
                self.s.invalid(
                    *s,
                    format!("`{n}` is not a value"),
                    "a name in place of a number",
                    Some(format!(
                        "write a number with a unit, or add `find {n} such that LINK.end.y = ...`"
                    )),
                );
                ok = false;
            }
        }
        ok.then_some(Initial::Static { loads: out, find })
    }

    /// `link.end.y`, `link[u = 0.5].x`, `link.start.angle` → (link, u, coord).
    fn find_target(&mut self, p: &ast::Path) -> Option<(usize, f64, Coord)> {
        let (rest_point, coord) = match p.parts.split_last() {
            Some((PathPart::Name(c), rest))
                if rest.len() >= 2 || matches!(rest.last(), Some(PathPart::AtU(..))) =>
            {
                let coord = match c.name.as_str() {
                    "x" => Coord::X,
                    "y" => Coord::Y,
                    "angle" => Coord::Angle,
                    other => {
                        self.s.err(MechError::UnknownName {
                            kind: "coordinate".into(),
                            name: other.to_string(),
                            at: c.span,
                            help: suggest::help(other, &["x", "y", "angle"], "coordinate"),
                        });
                        return None;
                    }
                };
                (rest, coord)
            }
            _ => {
                self.s.wrong_value_at(
                    p.span,
                    "expected a point coordinate such as `rod.end.y`".into(),
                    "which coordinate?",
                );
                return None;
            }
        };
        let (link, u) = self.point_on_link(rest_point, p.span, false)?;
        Some((link, u, coord))
    }

    /// `link.start|end|mid` or `link[u = q]` → (link, u).
    fn point_on_link(
        &mut self,
        parts: &[PathPart],
        span: Span,
        probe: bool,
    ) -> Option<(usize, f64)> {
        let (head, rest) = match parts.split_first() {
            Some((PathPart::Name(h), rest)) => (h, rest),
            _ => return None,
        };
        let link = self.link_id(head, probe)?;
        let u = match rest {
            [PathPart::Name(e)] => match e.name.as_str() {
                "start" => 0.0,
                "end" => 1.0,
                "mid" => 0.5,
                other => {
                    let help = suggest::help(other, &["start", "end", "mid"], "point")
                        .map(|h| format!("{h} (or `{}[u = 0.25]`)", head.name));
                    if probe {
                        self.s.err(MechError::UnknownProbeTarget {
                            target: format!("{}.{other}", head.name),
                            at: e.span,
                            kind: "point".into(),
                            help,
                        });
                    } else {
                        self.s.err(MechError::UnknownName {
                            kind: "point".into(),
                            name: other.to_string(),
                            at: e.span,
                            help,
                        });
                    }
                    return None;
                }
            },
            [PathPart::AtU(q, s)] => {
                let u = self.s.qty(q, Dim::DIMENSIONLESS)?;
                if !(0.0..=1.0).contains(&u) {
                    self.s.out_of_range(
                        *s,
                        format!("u = {} lies outside the link", num(u)),
                        "u must be in [0, 1]",
                        Some("u is the fraction of the length from the start"),
                    );
                    return None;
                }
                u
            }
            _ => {
                self.s.wrong_value_at(
                    span,
                    format!(
                        "expected a point such as `{0}.end` or `{0}[u = 0.5]`",
                        head.name
                    ),
                    "which point?",
                );
                return None;
            }
        };
        Some((link, u))
    }

    // ------------------------------------------------------------ simulate

    fn simulate(&mut self, props: &[ast::Property], keyword: Span) -> Option<SimSettings> {
        let m = self.s.props(props, SIM_KEYS, "`simulate`");
        let duration = match m.get("duration") {
            Some(v) => self.s.positive(v, Dim::TIME, "the duration"),
            None => {
                self.s.missing(
                    "`simulate`",
                    "duration",
                    keyword,
                    Some("add e.g. `duration = 2 s`".into()),
                );
                None
            }
        };
        let step = match m.get("step") {
            Some(v) => self.s.positive(v, Dim::TIME, "the time step"),
            None => {
                self.s.missing(
                    "`simulate`",
                    "step",
                    keyword,
                    Some("add e.g. `step = 5 ms`".into()),
                );
                None
            }
        };
        if let (Some(d), Some(s), Some(dv), Some(sv)) =
            (duration, step, m.get("duration"), m.get("step"))
        {
            if d < s {
                self.s.err(MechError::DurationShorterThanStep {
                    duration: format!("{} s", num(d)),
                    step: format!("{} s", num(s)),
                    at: dv.span,
                    step_at: sv.span,
                });
            }
        }
        let scheme = match m.get("scheme") {
            None => Some(Scheme::GeneralizedAlpha { rho_inf: 0.8 }),
            Some(v) => self.scheme(v),
        };
        if scheme == Some(Scheme::EnergyMomentum) {
            let rk4: Vec<Span> = self
                .links
                .iter()
                .filter(|l| {
                    l.link
                        .as_ref()
                        .is_some_and(|k| k.integrator == Some(Integrator::Rk4))
                })
                .filter_map(|l| l.integrator_at)
                .collect();
            for at in rk4 {
                self.rk4_with_em(at);
            }
        }
        let nodes = m
            .get("nodes")
            .map_or(Some(20), |v| self.s.int(v, 2, "`nodes`"));
        let tol = match m.get("tolerance") {
            None => Some(1e-10),
            Some(v) => self.s.positive(v, Dim::DIMENSIONLESS, "the tolerance"),
        };
        let max_it = m
            .get("max_iterations")
            .map_or(Some(30), |v| self.s.int(v, 1, "`max_iterations`"));
        let integrator = match m.get("integrator") {
            None => Some(Integrator::Collocation),
            Some(v) => self.integrator(v, scheme),
        };
        Some(SimSettings {
            duration: duration?,
            step: step?,
            scheme: scheme?,
            nodes: nodes?,
            newton_tol: tol?,
            max_iterations: max_it?,
            integrator: integrator?,
        })
    }

    /// `integrator = rk4 | collocation`; the energy–momentum scheme needs
    /// collocation (its discrete gradient is exact only on its own stage
    /// states).
    fn integrator(&mut self, v: &Value, scheme: Option<Scheme>) -> Option<Integrator> {
        let it = self.integrator_name(v)?;
        if scheme == Some(Scheme::EnergyMomentum) {
            if it == Integrator::Rk4 {
                self.rk4_with_em(v.span);
                return None;
            }
            return Some(Integrator::Collocation);
        }
        Some(it)
    }

    /// `rk4 | collocation` (in `simulate` or on a link).
    fn integrator_name(&mut self, v: &Value) -> Option<Integrator> {
        let hint = "write `integrator = collocation` (the default) or `integrator = rk4` (cheaper per interval, far less accurate per interval, raised to 4λ intervals)";
        match as_ident(v).map(|i| i.name.as_str()) {
            Some("rk4") => Some(Integrator::Rk4),
            Some("collocation") => Some(Integrator::Collocation),
            _ => {
                self.s.wrong_value(v, "an integrator", Some(hint.into()));
                None
            }
        }
    }

    /// `integrator = rk4` (at `at`) under the energy–momentum scheme.
    fn rk4_with_em(&mut self, at: Span) {
        self.s.invalid(
            at,
            "`integrator = rk4` cannot be used with `scheme = energy_momentum`".into(),
            "needs `collocation`",
            Some("the energy–momentum scheme always integrates by collocation: remove the `integrator` line".into()),
        );
    }

    fn scheme(&mut self, v: &Value) -> Option<Scheme> {
        let ValueKind::Call(c) = &v.kind else {
            if let Some(i) = as_ident(v) {
                if i.name == "energy_momentum" {
                    return Some(Scheme::EnergyMomentum);
                }
                if i.name == "newmark" || i.name == "generalized_alpha" {
                    self.s.wrong_value(v, "a scheme with its parameters", Some(format!("write `{}(...)` with its parameters, e.g. `newmark(a1 = 1/2, a2 = 1/2)` or `generalized_alpha(rho_inf = 0.8)`", i.name)));
                    return None;
                }
            }
            self.s.wrong_value(
                v,
                "a scheme",
                Some(
                    "write `newmark(a1 = 1/2, a2 = 1/2)`, `generalized_alpha(rho_inf = 0.8)` or `energy_momentum`"
                        .into(),
                ),
            );
            return None;
        };
        match c.name.name.as_str() {
            "newmark" => {
                let a = self
                    .s
                    .args(c, &[("a1", &["gamma"]), ("a2", &[])], "`newmark`");
                let a1 = a
                    .get("a1")
                    .map_or(Some(0.5), |x| self.s.val_qty(x, Dim::DIMENSIONLESS));
                let a2 = a
                    .get("a2")
                    .map_or(Some(0.5), |x| self.s.val_qty(x, Dim::DIMENSIONLESS));
                let (a1, a2) = (a1?, a2?);
                if a2 <= 0.0 {
                    if let Some(x) = a.get("a2") {
                        self.s.out_of_range(
                            x.span,
                            "a2 = 2β must be positive".into(),
                            "a2 ≤ 0",
                            None,
                        );
                    }
                    return None;
                }
                let s = Scheme::Newmark { a1, a2 };
                if !SchemeParams::from_scheme(&s).unconditionally_stable() {
                    self.s.warns.push(MechError::NewmarkUnstable {
                        a1: num(a1),
                        a2: num(a2),
                        at: c.span,
                    });
                }
                Some(s)
            }
            "energy_momentum" => {
                self.s.args(c, &[], "`energy_momentum`");
                Some(Scheme::EnergyMomentum)
            }
            "generalized_alpha" => {
                let a = self
                    .s
                    .args(c, &[("rho_inf", &["rho", "ρ∞"])], "`generalized_alpha`");
                let r = a
                    .get("rho_inf")
                    .map_or(Some(0.8), |x| self.s.val_qty(x, Dim::DIMENSIONLESS))?;
                if !(0.0..=1.0).contains(&r) {
                    if let Some(x) = a.get("rho_inf") {
                        self.s.out_of_range(
                            x.span,
                            format!("ρ∞ must lie in [0, 1], found {}", num(r)),
                            "outside [0, 1]",
                            Some(
                                "1 keeps every frequency (no dissipation); 0.8 is a common choice",
                            ),
                        );
                    }
                    return None;
                }
                Some(Scheme::GeneralizedAlpha { rho_inf: r })
            }
            other => {
                self.s.err(MechError::UnknownName {
                    kind: "scheme".into(),
                    name: other.to_string(),
                    at: c.name.span,
                    help: suggest::help(
                        other,
                        &["newmark", "generalized_alpha", "energy_momentum"],
                        "scheme",
                    ),
                });
                None
            }
        }
    }

    // ------------------------------------------------------------ probes

    fn probe(&mut self, what: &ast::Call) -> Option<ProbeKind> {
        const KINDS: &[&str] = &[
            "point",
            "angle",
            "end_force",
            "end_moment",
            "reaction",
            "deflection",
            "energy",
            "stress",
        ];
        let kind = what.name.name.as_str();
        if !KINDS.contains(&kind) {
            self.s.err(MechError::UnknownName {
                kind: "probe kind".into(),
                name: kind.to_string(),
                at: what.name.span,
                help: suggest::help(kind, KINDS, "probe kind"),
            });
            return None;
        }
        if kind == "energy" {
            if !what.args.is_empty() {
                self.s.invalid(
                    what.span,
                    "`energy` takes no target".into(),
                    "write just `energy`",
                    None,
                );
                return None;
            }
            return Some(ProbeKind::Energy);
        }
        let [arg] = what.args.as_slice() else {
            self.s.invalid(
                what.span,
                format!("`{kind}` takes one target"),
                "expected one target",
                Some(probe_example(kind)),
            );
            return None;
        };
        let ValueKind::Path(p, None) = &arg.value.kind else {
            self.s
                .wrong_value(&arg.value, "a probe target", Some(probe_example(kind)));
            return None;
        };
        match kind {
            "point" | "angle" => {
                let (link, u) = self.point_on_link(&p.parts, p.span, true)?;
                let link = LinkId(link as u32);
                Some(if kind == "point" {
                    ProbeKind::Point { link, u }
                } else {
                    ProbeKind::Angle { link, u }
                })
            }
            "end_force" | "end_moment" => {
                let (l, is_end) = self.link_end(p, true)?;
                let e = LinkEnd {
                    link: LinkId(l as u32),
                    end: if is_end { End::End } else { End::Start },
                };
                Some(if kind == "end_force" {
                    ProbeKind::EndForce(e)
                } else {
                    ProbeKind::EndMoment(e)
                })
            }
            "reaction" => {
                let id = single(p)?;
                let j = self.joint_id(id, true)?;
                Some(ProbeKind::JointReaction(JointId(j as u32)))
            }
            _ => {
                let Some(id) = single(p) else {
                    self.s
                        .wrong_value(&arg.value, "a link name", Some(probe_example(kind)));
                    return None;
                };
                let l = self.link_id(id, true)?;
                if kind == "stress" {
                    self.stress_section(l, p.span)?;
                    return Some(ProbeKind::Stress(LinkId(l as u32)));
                }
                Some(ProbeKind::MidDeflection(LinkId(l as u32)))
            }
        }
    }

    /// A `stress` probe on link `l` needs the section's fibre distance and
    /// peak shear ratio; an explicit section may lack them. `None` (with a
    /// diagnostic) when it does; a link that failed to check passes (its
    /// own errors are reported).
    fn stress_section(&mut self, l: usize, probe_at: Span) -> Option<()> {
        let info = &self.links[l];
        let Some(link) = &info.link else {
            return Some(());
        };
        let missing = match (link.fibre_distance, link.shear_peak) {
            (Some(_), Some(_)) => return Some(()),
            (None, _) => "c",
            (Some(_), None) => "shear_peak",
        };
        let both = link.fibre_distance.is_none() && link.shear_peak.is_none();
        let at = info.section_at.unwrap_or(probe_at);
        let help = format!(
            "probe `stress({0})` needs {1}: add {2} to this section, e.g. \
             `explicit(A = 1.27e-5 m^2, I = 1.08e-12 m^4, kappa = 0.85, c = 0.5 mm, shear_peak = 1.5)` \
             (`c`: largest distance from the neutral axis in the plane of bending; \
             `shear_peak`: τ_max/(Q/A), 3/2 for a rectangle, 4/3 for a circle)",
            info.name,
            if both {
                "the extreme-fibre distance and the peak shear ratio"
            } else if missing == "c" {
                "the extreme-fibre distance"
            } else {
                "the peak shear ratio"
            },
            if both {
                "`c = …` and `shear_peak = …`".to_string()
            } else {
                format!("`{missing} = …`")
            },
        );
        let owner = format!("the section of link `{}`", info.name);
        self.s.missing(&owner, missing, at, Some(help));
        None
    }
}

fn single(p: &ast::Path) -> Option<&ast::Ident> {
    match p.parts.as_slice() {
        [PathPart::Name(i)] => Some(i),
        _ => None,
    }
}

fn probe_example(kind: &str) -> String {
    match kind {
        "point" => "write e.g. `point(rod.end)` or `point(rod[u = 0.5])`".into(),
        "angle" => "write e.g. `angle(crank.start)`".into(),
        "end_force" | "end_moment" => format!("write e.g. `{kind}(rod.start)`"),
        "reaction" => "write e.g. `reaction(base)` with a joint name".into(),
        "stress" => "write e.g. `stress(beam)` with a link name".into(),
        _ => "write e.g. `deflection(coupler)` with a link name".into(),
    }
}

fn set_component(load: &mut Load, comp: LoadComponent, v: f64) {
    match (load, comp) {
        (Load::Force { fx, .. }, LoadComponent::Fx) => *fx = Profile::Constant(v),
        (Load::Force { fy, .. }, LoadComponent::Fy) => *fy = Profile::Constant(v),
        (Load::Torque { value, .. }, LoadComponent::Torque) => *value = Profile::Constant(v),
        _ => {}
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
