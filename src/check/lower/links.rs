//! Link bodies: length, material, section, beam model, extensibility,
//! rotary inertia, damping, written angle, discretisation (`nodes` /
//! `segments`) and the per-link integrator, into a `model::Link`.
//!
//! Raises: `UnknownName` (section, model), and through the sink
//! `MissingProperty`, `UnknownProperty`, `WrongValue`, `WrongDimension`,
//! `OutOfRange`.

use super::context::Ck;
use crate::check::suggest;
use crate::check::units::Dim;
use crate::check::values::as_ident;
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, ValueKind};

const LINK_KEYS: &crate::check::values::Keys = &[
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

impl Ck<'_> {
    pub(super) fn link_body(
        &mut self,
        idx: usize,
        name: &ast::Ident,
        props: &[ast::Property],
        span: Span,
    ) {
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
}
