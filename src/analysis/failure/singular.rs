//! A singular Jacobian explained by names, with its usual cause.
//!
//! Stage: analysis (turns Newton's pivot indices into words for the
//! failure record; called by [`super::record`] only). The linear solver reports the unknown (column) and residual
//! (row) where its pivot vanished; this names both as `cmech compile` does,
//! says what a singular shooting Jacobian usually means in a mechanism, and
//! picks the declaration to point at: a link that cannot stretch between
//! two fixed points, the `initial` block of a target search at a
//! bifurcation, otherwise the declaration of the residual.

use super::SimFailure;
use crate::model::{End, Fidelity, Initial, Mechanism, Origin, Theory};

/// Rewrite a failure whose Newton solve met a singular Jacobian at pivot
/// (`col`, `row`): `unknown` and `residual` are the names and origins of
/// that column and row (from the layout); the reason loses its indices.
pub(crate) fn annotate(
    f: &mut SimFailure,
    mech: &Mechanism,
    (col, row): (usize, usize),
    unknown: Option<(String, Origin)>,
    residual: Option<(String, Origin)>,
) {
    let u = unknown.as_ref().map_or("?", |e| e.0.as_str());
    let r = residual.as_ref().map_or("?", |e| e.0.as_str());
    let owner = |e: &Option<(String, Origin)>| e.as_ref().map(|e| declaration(mech, e.1));
    let names = format!(
        "the Jacobian is singular: unknown `{u}`{} is not determined by residual `{r}`{}",
        owner(&unknown).map_or(String::new(), |d| format!(" ({d})")),
        owner(&residual).map_or(String::new(), |d| format!(" ({d})")),
    );
    let old = format!("the Jacobian is singular (unknown {col}, residual {row})");
    f.reason = if f.reason.contains(&old) {
        f.reason.replace(&old, &names)
    } else {
        names
    };
    let (origin, hint) = cause(mech, unknown.as_ref(), residual.as_ref());
    if origin.is_some() {
        f.origin = origin;
    }
    f.hint = hint;
}

/// "link `crank`", "joint `O`", ... for an origin.
fn declaration(mech: &Mechanism, o: Origin) -> String {
    match o {
        Origin::Link(id) => mech
            .links
            .get(id.index())
            .map_or("a link".into(), |l| format!("link `{}`", l.name)),
        Origin::Joint(id) => mech
            .joints
            .get(id.index())
            .map_or("a joint".into(), |j| format!("joint `{}`", j.name)),
        Origin::Load(i) => mech.loads.get(i).map_or("a load".into(), |l| match l {
            crate::model::Load::Torque { name, .. } | crate::model::Load::Force { name, .. } => {
                format!("input `{name}`")
            }
        }),
        Origin::Probe(i) => mech
            .probes
            .get(i)
            .map_or("a probe".into(), |p| format!("probe `{}`", p.name)),
        Origin::Initial => "the `initial` block".into(),
        Origin::Simulate => "the `simulate` block".into(),
    }
}

/// Where to point and what to say.
fn cause(
    mech: &Mechanism,
    unknown: Option<&(String, Origin)>,
    residual: Option<&(String, Origin)>,
) -> (Option<Origin>, String) {
    let target_search = matches!(mech.initial, Initial::Static { find: Some(_), .. })
        && [unknown, residual]
            .iter()
            .flatten()
            .any(|e| e.1 == Origin::Initial);
    if target_search {
        return (
            Some(Origin::Initial),
            "the `find` target does not change with the searched load at this state: \
             usually a bifurcation (a straight column under an axial load deflects \
             only past buckling, so its sideways position has no first-order \
             response to the load); start past it: add a small sideways preload, \
             or search with a target that moves from the first load on"
                .into(),
        );
    }
    if let Some((link, a, b)) = locked_link(mech) {
        return (
            Some(Origin::Link(crate::model::LinkId(link as u32))),
            format!(
                "link `{}` cannot stretch and both its ends are fixed to the ground \
                 (by `{a}` and `{b}`): a rigid link between two fixed points locks \
                 the chain and leaves its axial force undetermined; make it \
                 extensible (`extensible = on`), let one end slide, or remove a joint",
                mech.links[link].name
            ),
        );
    }
    let origin = residual.or(unknown).map(|e| e.1);
    (
        origin,
        "a singular Jacobian usually means the mechanism is locked (a closed chain \
         with no freedom left, or a rigid link between two fixed points), sits at a \
         bifurcation or a dead centre (a crank in line with its rod), or is missing \
         a joint (a link free to drift); check the joints around the named residual"
            .into(),
    )
}

/// A link that cannot change length (rigid or inextensible) with both ends
/// in ground joints at fixed points: its index and the two joints' names.
fn locked_link(mech: &Mechanism) -> Option<(usize, String, String)> {
    use crate::model::JointKind::{GroundClamp, GroundRevolute};
    let fixed = |li: usize, end: End| {
        mech.joints.iter().find(|j| {
            matches!(j.kind, GroundRevolute { .. } | GroundClamp { .. })
                && j.ends.iter().any(|e| e.link.index() == li && e.end == end)
        })
    };
    mech.links.iter().enumerate().find_map(|(i, l)| {
        let stiff = matches!(
            l.fidelity,
            Fidelity {
                theory: Theory::Rigid,
                ..
            } | Fidelity {
                extensible: false,
                ..
            }
        );
        let (a, b) = (fixed(i, End::Start)?, fixed(i, End::End)?);
        stiff.then(|| (i, a.name.clone(), b.name.clone()))
    })
}
