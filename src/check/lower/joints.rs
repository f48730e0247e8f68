//! Joint and ground bodies: `pin`, `weld`, `slider` joints with the link
//! ends they hold and their written position, and `ground` clamps, pins
//! and sliders with their position, angle, axis and prescribed motion.
//!
//! Raises: `EndInTwoJoints`, `UnknownName` (joint kind, ground option),
//! `DuplicateName` (an option written twice), `MissingProperty`, `Invalid`,
//! and a `Suspicious` warning for options that have no effect.

use super::context::Ck;
use crate::check::suggest;
use crate::check::units::Dim;
use crate::check::values::num;
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, GroundOpt, ValueKind};
use std::collections::HashMap;

impl Ck<'_> {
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

    pub(super) fn joint_body(&mut self, ji: usize, kind: &ast::Call, at: Option<&ast::Vector>) {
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

    pub(super) fn ground_body(
        &mut self,
        ji: usize,
        kind: &ast::Ident,
        opts: &[GroundOpt],
        span: Span,
    ) {
        const KINDS: &[&str] = &["revolute", "clamp", "slider", "guide"];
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
                GroundOpt::At(..) => ("at", &["revolute", "clamp", "slider"]),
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
            // keeps the held ends' assembled angle, free to translate
            "guide" => Some(JointKind::GroundGuide),
            _ => None,
        };
        self.joints[ji].at = at.flatten();
        self.joints[ji].angle = angle.flatten();
        self.joints[ji].kind = k;
    }
}
