//! The `initial` block: straight, or a static preload solved for named
//! unknown load components (`find`) so that a point on a link reaches a
//! written coordinate; and the resolution of points on links
//! (`rod.end`, `rod[u = 0.5]`) that probes share.
//!
//! Raises: `UnknownName` / `UnknownProbeTarget` (targets and coordinates),
//! `OutOfRange` (a position along a link outside it), `WrongValue`,
//! `Invalid` (unknowns and targets that do not pair up).

use super::context::Ck;
use crate::check::suggest;
use crate::check::units::Dim;
use crate::check::values::num;
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, PathPart};

impl Ck<'_> {
    pub(super) fn initial(&mut self, init: &ast::Initial) -> Option<Initial> {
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
    pub(super) fn point_on_link(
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
}

fn set_component(load: &mut Load, comp: LoadComponent, v: f64) {
    match (load, comp) {
        (Load::Force { fx, .. }, LoadComponent::Fx) => *fx = Profile::Constant(v),
        (Load::Force { fy, .. }, LoadComponent::Fy) => *fy = Profile::Constant(v),
        (Load::Torque { value, .. }, LoadComponent::Torque) => *value = Profile::Constant(v),
        _ => {}
    }
}
