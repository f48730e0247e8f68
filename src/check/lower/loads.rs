//! Load declarations (`input`): forces, torques and couples (`moment`) on
//! a link end or a joint, their components as constants or time profiles; the same code
//! reads the static preloads of an `initial` block.
//!
//! Raises: `TorqueOnClamp`, `DuplicateName`, `Invalid`, `WrongValue`, and
//! through the sink and the shared name helpers `UnknownName`,
//! `WrongDimension`, `MissingUnit`.

use super::context::{dup, Ck};
use crate::check::units::Dim;
use crate::check::values::as_ident;
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, Value, ValueKind};

impl Ck<'_> {
    /// A load; `unknowns` collects `(name, span, load index, component)` of
    /// components written as a name (static preloads only).
    pub(super) fn load(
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
                    JointKind::GroundGuide => Some("ground guide"),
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
                        Some(JointKind::GroundGuide) => Some("ground guide"),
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
}
