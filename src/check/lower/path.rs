//! The `path` block: a quasi-static equilibrium path, either a load value
//! swept (`load F = force on col.end = (P, 0 N)` with `vary P from 0 N to
//! -20 N`) or a link end's coordinate prescribed (`drive blade.end.y from
//! 0 mm to 20 mm`, displacement control), with the settings `points` (most
//! path points, default 400) and `branch = primary | secondary`.
//!
//! Raises: `UnknownName` (unknowns, link ends, coordinates, settings),
//! `WrongDimension` (through the sink), `Invalid` (no or two controls, an
//! empty range, a drive on a coordinate a ground holds, an unknown left
//! unswept), `MissingProperty`.

use super::context::Ck;
use crate::check::suggest;
use crate::check::units::Dim;
use crate::check::values::as_ident;
use crate::diag::MechError;
use crate::model::*;
use crate::source::Span;
use crate::syntax::ast::{self, PathPart};

const PATH_KEYS: &crate::check::values::Keys = &[("points", &["steps"]), ("branch", &[])];

/// Path points computed when `points` is not written.
pub(crate) const DEFAULT_POINTS: u32 = 400;

impl Ck<'_> {
    pub(super) fn path(&mut self, d: &ast::PathDecl) -> Option<EquilibriumPath> {
        let mut ok = true;
        let mut loads = Vec::new();
        let mut unknowns: Vec<(String, Span, usize, LoadComponent)> = Vec::new();
        for l in &d.loads {
            let mut u = Vec::new();
            match self.load(l, true, &mut u) {
                Some(load) => {
                    for (n, s, c) in u {
                        unknowns.push((n, s, loads.len(), c));
                    }
                    loads.push(load);
                }
                None => ok = false,
            }
        }
        let m = self.s.props(&d.props, PATH_KEYS, "`path`");
        let max_points = m
            .get("points")
            .map_or(Some(DEFAULT_POINTS), |v| self.s.int(v, 3, "`points`"));
        let branch = match m.get("branch") {
            None => Some(PathBranch::Primary),
            Some(v) => match as_ident(v).map(|i| i.name.as_str()) {
                Some("primary") => Some(PathBranch::Primary),
                Some("secondary") => Some(PathBranch::Secondary),
                _ => {
                    self.s.wrong_value(
                        v,
                        "a branch",
                        Some("write `branch = primary` (stay on the path, mark bifurcations) or `branch = secondary` (follow the buckled branch from the first bifurcation)".into()),
                    );
                    None
                }
            },
        };
        let mut control = None;
        let mut swept = None;
        for (k, c) in d.controls.iter().enumerate() {
            let span = match c {
                ast::PathControl::Vary { span, .. } | ast::PathControl::Drive { span, .. } => *span,
            };
            if k > 0 {
                self.s.invalid(
                    span,
                    "a path has one control: one `vary` or one `drive`".into(),
                    "second control",
                    Some("trace the other one in a second file".into()),
                );
                ok = false;
                continue;
            }
            let got = match c {
                ast::PathControl::Vary {
                    unknown, from, to, ..
                } => {
                    let Some(pos) = unknowns.iter().position(|u| u.0 == unknown.name) else {
                        let cands: Vec<&str> = unknowns.iter().map(|u| u.0.as_str()).collect();
                        self.s.err(MechError::UnknownName {
                            kind: "value to vary".into(),
                            name: unknown.name.clone(),
                            at: unknown.span,
                            help: suggest::help(&unknown.name, &cands, "unknown").or(Some(
                                "write the name in place of a value of a `load` in this block, e.g. `load F = force on blade.end = (0 N, P)`".into(),
                            )),
                        });
                        ok = false;
                        continue;
                    };
                    swept = Some(unknown.name.clone());
                    let (_, _, load, component) = unknowns[pos].clone();
                    let dim = if component == LoadComponent::Torque {
                        Dim::MOMENT
                    } else {
                        Dim::FORCE
                    };
                    let range = self.range(from, to, dim, span);
                    range.map(|r| (PathControl::Load { load, component }, r))
                }
                ast::PathControl::Drive {
                    target, from, to, ..
                } => {
                    let driven = self.driven(target);
                    let dim = match driven {
                        Some((_, Coord::Angle)) => Dim::ANGLE,
                        _ => Dim::LENGTH,
                    };
                    let range = self.range(from, to, dim, span);
                    match (driven, range) {
                        (Some((end, coord)), Some(r)) => {
                            Some((PathControl::Drive { end, coord }, r))
                        }
                        _ => None,
                    }
                }
            };
            match got {
                Some(g) => control = Some(g),
                None => ok = false,
            }
        }
        if d.controls.is_empty() {
            self.s.missing(
                "`path`",
                "vary",
                d.keyword,
                Some("add `drive LINK.end.y from 0 mm to 5 mm`, or a `load` with a name in place of a value and `vary NAME from 0 N to 5 N`".into()),
            );
            ok = false;
        }
        for (k, (n, s, _, _)) in unknowns.iter().enumerate() {
            if unknowns[..k].iter().any(|u| u.0 == *n) {
                self.s.invalid(
                    *s,
                    format!("unknown `{n}` is used twice"),
                    "used again",
                    Some("a path sweeps one value".into()),
                );
                ok = false;
            } else if swept.as_deref() != Some(n.as_str()) {
                self.s.invalid(
                    *s,
                    format!("`{n}` is not a value"),
                    "a name in place of a number",
                    Some(format!(
                        "write a number with a unit, or sweep it: `vary {n} from 0 N to 1 N`"
                    )),
                );
                ok = false;
            }
        }
        let (control, (from, to)) = control?;
        (ok && max_points.is_some() && branch.is_some()).then_some(EquilibriumPath {
            loads,
            control,
            from,
            to,
            max_points: max_points? as usize,
            branch: branch?,
        })
    }

    /// `from A to B` in `dim`, refused when empty.
    fn range(
        &mut self,
        from: &ast::Quantity,
        to: &ast::Quantity,
        dim: Dim,
        span: Span,
    ) -> Option<(f64, f64)> {
        let a = self.s.qty(from, dim);
        let b = self.s.qty(to, dim);
        let (a, b) = (a?, b?);
        if a.total_cmp(&b).is_eq() || !(a.is_finite() && b.is_finite()) {
            self.s.invalid(
                span,
                "the path's range is empty".into(),
                "`from` and `to` are equal",
                Some("give two different values, e.g. `from 0 mm to 5 mm`".into()),
            );
            return None;
        }
        Some((a, b))
    }

    /// `link.start|end.x|y|angle` → (end, coordinate), refused when a
    /// ground already holds that coordinate of the end.
    fn driven(&mut self, p: &ast::Path) -> Option<(LinkEnd, Coord)> {
        let Some((PathPart::Name(c), rest)) = p.parts.split_last() else {
            return None;
        };
        let coord = match c.name.as_str() {
            "x" => Coord::X,
            "y" => Coord::Y,
            "angle" => Coord::Angle,
            other if rest.len() >= 2 => {
                self.s.err(MechError::UnknownName {
                    kind: "coordinate".into(),
                    name: other.to_string(),
                    at: c.span,
                    help: suggest::help(other, &["x", "y", "angle"], "coordinate"),
                });
                return None;
            }
            _ => {
                self.s.wrong_value_at(
                    p.span,
                    "expected a link end's coordinate such as `blade.end.y`".into(),
                    "which coordinate?",
                );
                return None;
            }
        };
        let end_path = ast::Path {
            parts: rest.to_vec(),
            span: p.span,
        };
        if let Some(PathPart::AtU(_, s)) = rest.last() {
            self.s.invalid(
                *s,
                "a drive acts on a link end".into(),
                "not an end",
                Some("drive `.start` or `.end`; split the link at the point to drive it".into()),
            );
            return None;
        }
        let (link, is_end) = self.link_end(&end_path, false)?;
        let end = LinkEnd {
            link: LinkId(link as u32),
            end: if is_end { End::End } else { End::Start },
        };
        for j in &self.joints {
            if !j.ends.iter().any(|e| e.0 == end) {
                continue;
            }
            let held = match (&j.kind, coord) {
                (Some(JointKind::GroundClamp { .. }), _) => true,
                (Some(JointKind::GroundRevolute { .. }), Coord::X | Coord::Y) => true,
                (Some(JointKind::GroundGuide), Coord::Angle) => true,
                (Some(JointKind::GroundSlider { angle, .. }), Coord::Angle) => {
                    *angle == SliderAngle::Clamped
                }
                (Some(JointKind::GroundSlider { direction, .. }), Coord::X) => {
                    direction.cos().abs() < 1e-9
                }
                (Some(JointKind::GroundSlider { direction, .. }), Coord::Y) => {
                    direction.sin().abs() < 1e-9
                }
                _ => false,
            };
            if held {
                let cn = ["x", "y", "angle"][coord as usize];
                self.s.invalid(
                    p.span,
                    format!("ground `{}` already holds this end's {cn}", j.name),
                    "held by a ground",
                    Some(format!(
                        "drive a coordinate the ground leaves free, or hold the end with a ground that leaves {cn} free (`guide` keeps only the angle)"
                    )),
                );
                return None;
            }
        }
        Some((end, coord))
    }
}
