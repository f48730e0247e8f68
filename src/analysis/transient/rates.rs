//! The scheme's own time derivatives of the output: per probe column and
//! per shape node, the rate the Newmark history carries, for the dense
//! output of [`crate::analysis::resample`].
//!
//! Stage: transient analysis (no I/O). Reads the engine's history; never
//! changes it. Every Newmark-type step (Newmark, generalized-α,
//! energy–momentum, the `(½, 1)` release step) updates, per node, `x, y`
//! with their rates `ẋ, ẏ` (the node history) and, per stage slot, `ψ` and
//! the centre-line slopes `x', y'` with theirs (the slot history; slot 0 of
//! interval `j` is node `j`, slot 3 of the last interval the last node).
//! A probe that is linear in these fields gets the rate of the same linear
//! combination, so its rate is exactly the scheme's:
//!
//! - a point at `u` (`x, y` from the cubic Hermite in `u` through the two
//!   nodes' values and slopes, [`beam::hermite_weights`]): the same weights
//!   on `ẋ, ẏ` and `ẋ', ẏ'`;
//! - an angle at a node: `ψ̇` there. Between nodes the angle's Hermite needs
//!   the rate of `ψ' = L M/EI`, and `M` is not a Newmark field: no scheme
//!   rate (`None`);
//! - a mid-span deflection (a nonlinear function of three points): its
//!   chain rule with the three points' rates.
//!
//! Forces, moments, reactions, stresses and energies have no Newmark rate:
//! `None` (the resampler takes the three-point slope of the recorded values
//! there, see [`crate::analysis::resample`]).

use super::engine::Engine;
use crate::model::ProbeKind;
use crate::numerics::beam::{self, X};

/// `(x, y)` and `(ẋ, ẏ)` \[m, m/s\] of link `lp` at `u ∈ [0, 1]`, on the
/// Hermite interpolant [`crate::shooting::Workspace::state_at`] uses.
fn point_rate(eng: &Engine<'_>, lp: usize, u: f64) -> ([f64; 2], [f64; 2]) {
    let plan = &eng.lay.links[lp];
    let n = plan.intervals();
    // the interval and fraction of `shooting::layout::point_interval`
    let x = (u.clamp(0.0, 1.0) * n as f64).min(n as f64);
    let j = (x.floor() as usize).min(n - 1);
    let w = beam::hermite_weights(x - j as f64);
    let du = plan.du();
    let (a, b) = (
        eng.ws.node(&eng.lay, lp, j),
        eng.ws.node(&eng.lay, lp, j + 1),
    );
    let (sa, sb) = (&eng.hist[lp][slot(j, n)], &eng.hist[lp][slot(j + 1, n)]);
    let (na, nb) = (&eng.nhist[lp][j], &eng.nhist[lp][j + 1]);
    let mut pos = [0.0; 2];
    let mut rate = [0.0; 2];
    for c in 0..2 {
        pos[c] =
            w[0] * a.q[X + c] + w[1] * b.q[X + c] + du * (w[2] * a.f[X + c] + w[3] * b.f[X + c]);
        rate[c] = w[0] * na[c].v + w[1] * nb[c].v + du * (w[2] * sa[3 + c].v + w[3] * sb[3 + c].v);
    }
    (pos, rate)
}

/// The stage slot whose history records node `j` of a link with `n`
/// intervals.
fn slot(j: usize, n: usize) -> usize {
    if j < n {
        beam::STAGES * j
    } else {
        beam::STAGES * (n - 1) + 3
    }
}

/// `ψ̇` \[rad/s\] of link `lp` at `u` when `u` is a node (else `None`).
fn angle_rate(eng: &Engine<'_>, lp: usize, u: f64) -> Option<f64> {
    let n = eng.lay.links[lp].intervals();
    let x = u.clamp(0.0, 1.0) * n as f64;
    let j = x.round();
    ((x - j).abs() <= 1e-12 * n as f64).then(|| eng.hist[lp][slot(j as usize, n)][2].v)
}

/// Rate of the signed distance of the link's midpoint from its chord
/// \[m/s\] (the value of [`ProbeKind::MidDeflection`]).
fn deflection_rate(eng: &Engine<'_>, lp: usize) -> f64 {
    let (a, va) = point_rate(eng, lp, 0.0);
    let (b, vb) = point_rate(eng, lp, 1.0);
    let (c, vc) = point_rate(eng, lp, 0.5);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (ddx, ddy) = (vb[0] - va[0], vb[1] - va[1]);
    let len = dx.hypot(dy);
    if len <= 0.0 {
        return 0.0;
    }
    let cross = dx * (c[1] - a[1]) - dy * (c[0] - a[0]);
    let dcross =
        ddx * (c[1] - a[1]) + dx * (vc[1] - va[1]) - ddy * (c[0] - a[0]) - dy * (vc[0] - va[0]);
    let dlen = (dx * ddx + dy * ddy) / len;
    (dcross - cross * dlen / len) / len
}

impl Engine<'_> {
    /// The scheme's rate of every column of [`Engine::row`] now, in its
    /// order (SI per second); `None` where the scheme carries none (module
    /// doc).
    pub fn row_rates(&self) -> Vec<Option<f64>> {
        let mut r = Vec::new();
        for p in &self.m.probes {
            if p.kind == ProbeKind::Energy && p.name == "energy" {
                continue;
            }
            match &p.kind {
                ProbeKind::Point { link, u } => {
                    let (_, v) = point_rate(self, link.index(), *u);
                    r.extend(v.map(Some));
                }
                ProbeKind::Angle { link, u } => r.push(angle_rate(self, link.index(), *u)),
                ProbeKind::MidDeflection(l) => r.push(Some(deflection_rate(self, l.index()))),
                k => r.extend(std::iter::repeat_n(None, k.components().len())),
            }
        }
        r.extend([None; 4]);
        r
    }

    /// Per link and node, the scheme's `(ẋ, ẏ, ψ̇)` \[m/s, m/s, rad/s\] (the
    /// rates of the first three values of a [`super::ShapeFrame`] node).
    pub fn shape_rates(&self) -> Vec<Vec<[f64; 3]>> {
        (0..self.lay.links.len())
            .map(|lp| {
                let n = self.lay.links[lp].intervals();
                (0..=n)
                    .map(|j| {
                        let h = &self.nhist[lp][j];
                        [h[0].v, h[1].v, self.hist[lp][slot(j, n)][2].v]
                    })
                    .collect()
            })
            .collect()
    }
}
