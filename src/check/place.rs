//! Assembly: where every link lies at t = 0, from the written joint
//! positions and angles; closed chains must close.
//!
//! Facts: a joint written `at (x, y)` (and every ground revolute or clamp)
//! fixes the point of all ends it holds; `angle = ...` on a link, or `angle`
//! on a ground clamp or slider, fixes a link's direction. A link with two of
//! {start point, end point, angle} gives the third; a link whose start and
//! end are both known must have their distance equal its length, and a link
//! whose point is derived twice must land on the same place — otherwise the
//! chain does not close, and the gap is reported in metres. The tolerance is
//! `1e-6 ×` the total length of all links.

use super::lower::context::Ck;
use super::values::num;
use crate::diag::MechError;
use crate::model::{End, JointKind, Placement};
use crate::source::Span;
use miette::LabeledSpan;

type P = [f64; 2];

fn dist(a: P, b: P) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn fmt_p(p: P) -> String {
    // Round-off below a picometre prints as 0.
    let c = |x: f64| if x.abs() < 1e-12 { 0.0 } else { x };
    format!("({}, {}) m", num(c(p[0])), num(c(p[1])))
}

fn gap(x: f64) -> String {
    if x >= 1e-3 {
        format!("{} m", num(x))
    } else {
        format!("{x:.2e} m")
    }
}

/// Compute every link's placement, or report why it cannot be done.
pub(crate) fn place(ck: &mut Ck<'_>) {
    let n_links = ck.links.len();
    let n_joints = ck.joints.len();
    // Node of each end: its joint, or a private node for a free end.
    let mut node = vec![[0usize; 2]; n_links];
    let mut next = n_joints;
    for (li, n) in node.iter_mut().enumerate() {
        for (k, is_end) in [(0, false), (1, true)] {
            let held = ck.joints.iter().position(|j| {
                j.ends
                    .iter()
                    .any(|e| e.0.link.index() == li && (e.0.end == End::End) == is_end)
            });
            n[k] = held.unwrap_or_else(|| {
                next += 1;
                next - 1
            });
        }
    }
    let mut pos: Vec<Option<P>> = vec![None; next];
    for (ji, j) in ck.joints.iter().enumerate() {
        pos[ji] = match &j.kind {
            Some(JointKind::GroundRevolute { at }) | Some(JointKind::GroundClamp { at, .. }) => {
                Some(*at)
            }
            _ => j.at,
        };
    }
    let mut angle: Vec<Option<(f64, Span)>> = ck.links.iter().map(|l| l.angle).collect();
    for j in &ck.joints {
        if let Some((a, s)) = j.angle {
            for e in &j.ends {
                let li = e.0.link.index();
                match angle[li] {
                    Some((b, other)) if (a - b).abs() > 1e-9 => {
                        ck.s.err(MechError::ChainNotClosed {
                            message: format!(
                                "link `{}` is given two angles, {} rad and {} rad",
                                ck.links[li].name,
                                num(b),
                                num(a)
                            ),
                            at: s,
                            label: "this angle".into(),
                            joints: vec![LabeledSpan::new_with_span(
                                Some("and this one".into()),
                                other,
                            )],
                            help: Some("give the angle once".into()),
                        });
                        return;
                    }
                    _ => angle[li] = Some((a, s)),
                }
            }
        }
    }
    let total: f64 = ck
        .links
        .iter()
        .filter_map(|l| l.link.as_ref())
        .map(|l| l.length)
        .sum();
    let tol = 1e-6 * total.max(1e-9);
    let mut checked = vec![false; n_links];
    let joint_label = |ck: &Ck<'_>, n: usize, what: &str| -> Option<LabeledSpan> {
        ck.joints
            .get(n)
            .map(|j| LabeledSpan::new_with_span(Some(format!("`{}` {what}", j.name)), j.span))
    };
    let mut changed = true;
    while changed {
        changed = false;
        for li in 0..n_links {
            let Some(len) = ck.links[li].link.as_ref().map(|l| l.length) else {
                continue;
            };
            let [ns, ne] = node[li];
            let th = angle[li].map(|a| a.0);
            match (pos[ns], pos[ne], th) {
                (Some(s), None, Some(t)) => {
                    pos[ne] = Some([s[0] + len * t.cos(), s[1] + len * t.sin()]);
                    changed = true;
                }
                (None, Some(e), Some(t)) => {
                    pos[ns] = Some([e[0] - len * t.cos(), e[1] - len * t.sin()]);
                    changed = true;
                }
                (Some(s), Some(e), None) => {
                    angle[li] = Some(((e[1] - s[1]).atan2(e[0] - s[0]), ck.links[li].name_span));
                    changed = true;
                    let d = dist(s, e);
                    checked[li] = true;
                    if (d - len).abs() > tol {
                        let name = ck.links[li].name.clone();
                        let joints: Vec<LabeledSpan> = [
                            joint_label(ck, ns, &format!("puts the start at {}", fmt_p(s))),
                            joint_label(ck, ne, &format!("puts the end at {}", fmt_p(e))),
                        ]
                        .into_iter()
                        .flatten()
                        .collect();
                        ck.s.err(MechError::ChainNotClosed {
                            message: format!(
                                "the chain does not close: link `{name}` is {} long but its ends are {} apart (gap {})",
                                gap(len),
                                gap(d),
                                gap((d - len).abs())
                            ),
                            at: ck.links[li].name_span,
                            label: format!("length {}", gap(len)),
                            joints,
                            help: Some("correct the joint positions or the link length so the chain closes as assembled".into()),
                        });
                    }
                }
                (Some(s), Some(e), Some(t)) if !checked[li] => {
                    checked[li] = true;
                    let reach = [s[0] + len * t.cos(), s[1] + len * t.sin()];
                    let d = dist(reach, e);
                    if d > tol {
                        let name = ck.links[li].name.clone();
                        let joints: Vec<LabeledSpan> = [
                            joint_label(ck, ns, &format!("is at {}", fmt_p(s))),
                            joint_label(ck, ne, &format!("is at {}", fmt_p(e))),
                        ]
                        .into_iter()
                        .flatten()
                        .collect();
                        ck.s.err(MechError::ChainNotClosed {
                            message: format!(
                                "the chain does not close: link `{name}` reaches {} instead of {} (gap {})",
                                fmt_p(reach),
                                fmt_p(e),
                                gap(d)
                            ),
                            at: ck.links[li].name_span,
                            label: format!("at {} rad this link misses its joint", num(t)),
                            joints,
                            help: Some("correct a joint position, a link length or an angle so the chain closes".into()),
                        });
                    }
                }
                _ => {}
            }
        }
    }
    // Slider lines.
    for (ji, p) in pos.iter().enumerate().take(n_joints) {
        if let Some(JointKind::GroundSlider {
            through, direction, ..
        }) = ck.joints[ji].kind.clone()
        {
            if let Some(p) = *p {
                let d = [direction.cos(), direction.sin()];
                let off = ((p[0] - through[0]) * d[1] - (p[1] - through[1]) * d[0]).abs();
                if off > tol {
                    let j = &ck.joints[ji];
                    ck.s.err(MechError::ChainNotClosed {
                        message: format!(
                            "the chain does not close: `{}` is {} off its slider line",
                            j.name,
                            gap(off)
                        ),
                        at: j.span,
                        label: format!("the held end is at {}", fmt_p(p)),
                        joints: Vec::new(),
                        help: Some(
                            "move the slider line (`through`) or the links so the end lies on it"
                                .into(),
                        ),
                    });
                }
            }
        }
    }
    for li in 0..n_links {
        let [ns, _] = node[li];
        let (start, th) = (pos[ns], angle[li]);
        let l = &ck.links[li];
        match (start, th, l.link.is_some()) {
            (Some(s), Some((t, _)), true) => {
                if let Some(link) = ck.links[li].link.as_mut() {
                    link.placement = Placement { start: s, angle: t };
                }
            }
            (_, _, true) => {
                let reason = if start.is_none() && th.is_none() {
                    "neither its position nor its angle follows from the joints"
                } else if start.is_none() {
                    "its position does not follow from the joints"
                } else {
                    "its angle does not follow from the joints"
                };
                let (name, span) = (l.name.clone(), l.name_span);
                ck.s.err(MechError::NotPlaced {
                    link: name,
                    reason: reason.into(),
                    at: span,
                    help: Some(
                        "give the link an `angle = 0 deg`, or write the position of a joint it is held by with `at (x, y)`"
                            .into(),
                    ),
                });
            }
            _ => {}
        }
    }
}
