//! Probe declarations: `energy`, `point`, `angle`, `end_force`,
//! `end_moment`, `reaction`, `stress` and `deflection`, resolved to their link, end,
//! point or joint; a stress probe also needs the link's section fibre data.
//!
//! Raises: `UnknownName` (probe kind), `UnknownProbeTarget` (via the shared
//! name helpers), `MissingProperty` (a section without `c`/`shear_peak`),
//! `Invalid` (wrong number or kind of arguments).

use super::context::{single, Ck};
use crate::check::suggest;
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, ValueKind};

impl Ck<'_> {
    pub(super) fn probe(&mut self, what: &ast::Call) -> Option<ProbeKind> {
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
