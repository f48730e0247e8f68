//! Branch switching for a target search that starts on a bifurcation: a
//! column asked for a post-buckled shape (`find P such that col.mid.y =
//! …`) has, on its straight branch, a Jacobian singular for every `P`
//! (the straight shape meets `mid.y = 0` under any load). The search is
//! seeded instead on the buckled branch near the bifurcation: the load at
//! its critical value ([`crate::analysis::modes`]'s first buckling factor
//! of the written guess) and the state displaced along the buckling mode
//! by a small fraction of the target.

use crate::analysis::modes::critical_mode;
use crate::model::{Coord, Find, Initial, Load, LoadComponent, Mechanism, Profile};
use crate::numerics::beam::{NQ, PSI, X, Y};
use crate::shooting::Layout;

/// Fraction of the way to the target the seed is placed at.
pub(crate) const SEED_FRACTION: f64 = 0.02;

/// The scaled unknowns of the static layout `slay` (the found load last)
/// on the buckled branch at load factor [`SEED_FRACTION`] of the target
/// ramp, or `None` when the preload has no critical factor or the target
/// does not move with the mode.
pub(crate) fn seed(m: &Mechanism, slay: &Layout, f: &Find, guess: f64) -> Option<Vec<f64>> {
    let Initial::Static { loads, .. } = &m.initial else {
        return None;
    };
    if guess == 0.0 || !guess.is_finite() {
        return None;
    }
    let mut loads = loads.clone();
    match (loads.get_mut(f.load)?, f.component) {
        (Load::Force { fx, .. }, LoadComponent::Fx) => *fx = Profile::Constant(guess),
        (Load::Force { fy, .. }, LoadComponent::Fy) => *fy = Profile::Constant(guess),
        (Load::Torque { value, .. }, LoadComponent::Torque) => *value = Profile::Constant(guess),
        _ => return None,
    }
    let mut plain = m.clone();
    plain.initial = Initial::Static { loads, find: None };
    let cm = critical_mode(&plain).ok()?;
    let lay = &cm.layout;
    if lay.links.len() != slay.links.len() {
        return None;
    }
    // the target coordinate's straight value and its change along the mode
    let lp = f.link.index();
    let n = lay.links[lp].intervals();
    let x = f.u.clamp(0.0, 1.0) * n as f64;
    let j = (x.floor() as usize).min(n - 1);
    let t = x - j as f64;
    let comp = match f.coord {
        Coord::X => X,
        Coord::Y => Y,
        Coord::Angle => PSI,
    };
    let at = |v: &[crate::numerics::beam::State]| (1.0 - t) * v[j][comp] + t * v[j + 1][comp];
    let base: Vec<_> = cm.base[lp].iter().map(|(q, _)| *q).collect();
    let (c0, dc) = (at(&base), at(&cm.mode[lp]));
    if dc.abs() < 1e-12 * (1.0 + c0.abs()) {
        return None;
    }
    let a = SEED_FRACTION * (f.value - c0) / dc;
    let mut z = vec![0.0; slay.dim()];
    for (lp, p) in slay.links.iter().enumerate() {
        // the mode's grid may differ from the layout's (an adaptive run
        // sizes its own): each segment start read off the mode's nodes at
        // its arc-length fraction, linearly between them
        let (ns, nm) = (p.intervals(), lay.links[lp].intervals());
        for s in 0..p.segments {
            let x = (s * p.per_seg) as f64 / ns as f64 * nm as f64;
            let j = (x.floor() as usize).min(nm - 1);
            let t = x - j as f64;
            let (q0, _) = cm.base[lp][j];
            let (q1, _) = cm.base[lp][j + 1];
            let (d0, d1) = (cm.mode[lp][j], cm.mode[lp][j + 1]);
            for c in 0..NQ {
                let q = (1.0 - t) * q0[c] + t * q1[c];
                let dq = (1.0 - t) * d0[c] + t * d1[c];
                z[NQ * (p.first_seg + s) + c] = (q + a * dq) / p.scale[c];
            }
        }
    }
    let k = slay.dim() - 1;
    z[k] = cm.factor * guess / slay.unknowns[k].scale;
    Some(z)
}
