//! Observation: energies, probes, output rows and columns, link shapes and
//! stresses of the current state. Reads the state; never changes it.

use super::*;

/// Strain-energy density ×2 at state `q` (`M²/EI + κGA γ² + EA ε²`,
/// \[J/m\]; 0 for a rigid link) and the centre-line slope `(x', y')` in `u`
/// (zero where the strains cannot be evaluated).
pub(super) fn energy_density(sec: &beam::Section, q: &State) -> (f64, [f64; 2]) {
    if sec.rigid {
        return (0.0, sec.slope(q).unwrap_or([0.0, 0.0]));
    }
    let mut d = q[MOM] * q[MOM] / sec.ei;
    let mut sl = [0.0, 0.0];
    if let Ok(st) = sec.strain(q[PSI], q[H], q[V]) {
        if let Some(kga) = sec.kga {
            d += kga * st.gamma * st.gamma;
        }
        if let Some(ea) = sec.ea {
            d += ea * st.eps * st.eps;
        }
        let l = sec.length * (1.0 + st.eps);
        sl = [l * st.cos_t, l * st.sin_t];
    }
    (d, sl)
}

/// `(sin θ, cos θ)` of the tangent angle from the centre-line slope
/// `(x', y') = L(1+ε)(cos θ, sin θ)` that an evaluation of the standard
/// relations found at a point (`None` for a zero or non-finite slope).
pub(super) fn tangent(sl: [f64; 2]) -> Option<(f64, f64)> {
    let len = (sl[0] * sl[0] + sl[1] * sl[1]).sqrt();
    (len > 0.0 && len.is_finite()).then(|| (sl[1] / len, sl[0] / len))
}

/// [`energy_density`]'s density at `q` from the slope `sl` the last
/// evaluation found there (the standard relations), instead of solving the
/// shear relation again: `N`, `Q` at the slope's `θ`, `ε = N/EA`, `κGA γ =
/// (1+ε) Q`. The bending part is the same product; the others agree to
/// roundoff (`θ` from the slope: 1e-16 rad).
pub(super) fn energy_density_from_slope(sec: &beam::Section, q: &State, sl: [f64; 2]) -> f64 {
    if sec.rigid {
        return 0.0;
    }
    let mut d = q[MOM] * q[MOM] / sec.ei;
    if sec.kga.is_none() && sec.ea.is_none() {
        return d;
    }
    let Some((s, c)) = tangent(sl) else {
        return energy_density(sec, q).0;
    };
    let n = q[H] * c + q[V] * s;
    let eps = sec.ea.map_or(0.0, |ea| n / ea);
    if let Some(kga) = sec.kga {
        let gamma = (1.0 + eps) * (q[V] * c - q[H] * s) / kga;
        d += kga * gamma * gamma;
    }
    if let Some(ea) = sec.ea {
        d += ea * eps * eps;
    }
    d
}

/// Previous-step fields of the energy–momentum scheme from a state that
/// satisfies the standard relations (`M = EI ψ_s`, the shear/axial root).
pub(super) fn standard_prev(sec: &beam::Section, q: &State) -> beam::Prev {
    if sec.rigid {
        return beam::Prev::new(0.0, 0.0, q[PSI], 0.0);
    }
    let st = sec.strain(q[PSI], q[H], q[V]);
    let (eps, gamma) = st.map_or((0.0, 0.0), |st| (st.eps, st.gamma));
    beam::Prev::new(q[MOM] / sec.ei, eps, q[PSI] + gamma, gamma)
}

/// Energy–momentum scheme: strain-energy density ×2 \[J/m\] of the new
/// fields at a slot with state `q` (algorithmic `M = EI κ̄`) and previous
/// fields `p`, and the new fields (`κ₁ = 2M/EI − κ₀`, `ε₁`, `θ₁`,
/// `γ₁ = θ₁ − ψ₁`).
pub(super) fn em_density(sec: &beam::Section, q: &State, p: &beam::Prev) -> (f64, beam::Prev) {
    let Ok(st) = sec.em_strain(q[PSI], q[H], q[V], p) else {
        // not reached after a converged step (the same evaluation succeeded)
        return (energy_density(sec, q).0, standard_prev(sec, q));
    };
    let kappa = if sec.rigid {
        0.0
    } else {
        2.0 * q[MOM] / sec.ei - p.kappa
    };
    let gamma = st.theta - q[PSI];
    let mut d = 0.0;
    if !sec.rigid {
        d += sec.ei * kappa * kappa;
        if let Some(kga) = sec.kga {
            d += kga * gamma * gamma;
        }
        if let Some(ea) = sec.ea {
            d += ea * st.eps * st.eps;
        }
    }
    (d, beam::Prev::new(kappa, st.eps, st.theta, gamma))
}

impl<'m> Engine<'m> {
    /// Strain energy \[J\] from the slots (RK4 weights).
    pub(in crate::analysis) fn strain_energy(&self) -> f64 {
        let mut e = 0.0;
        for lp in 0..self.lay.links.len() {
            let plan = &self.lay.links[lp];
            if plan.section.rigid {
                continue;
            }
            let w = self.stage_weights(lp);
            for (p, wp) in w.iter().enumerate() {
                let (q, _) = self.slot(lp, p, [0.0, 0.0]);
                let d = energy_density(&plan.section, &q).0;
                e += wp * 0.5 * d;
            }
        }
        e
    }

    /// End state of a link end (current integration).
    pub fn end_state(&self, e: LinkEnd) -> State {
        let lp = e.link.index();
        let n = self.lay.links[lp].intervals();
        let i = if e.end == End::Start { 0 } else { n };
        self.ws.node(&self.lay, lp, i).q
    }

    /// `(x, y, angle difference)` per dynamic load, for the work.
    pub(in crate::analysis) fn load_positions(&self) -> Vec<[f64; 3]> {
        self.m.loads.iter().map(|l| self.load_position(l)).collect()
    }

    pub(in crate::analysis) fn load_position(&self, l: &Load) -> [f64; 3] {
        match l {
            Load::Force { on, .. } => {
                let q = self.end_state(*on);
                [q[X], q[Y], 0.0]
            }
            Load::Torque { on, reaction, .. } => {
                let a = self.end_state(*on)[PSI];
                let b = reaction.map_or(0.0, |r| self.end_state(r)[PSI]);
                [0.0, 0.0, a - b]
            }
        }
    }

    /// Ends of rotating ground clamps: (joint, end, moment on end, angle).
    pub(in crate::analysis) fn clamp_states(&self) -> Vec<(usize, LinkEnd, f64, f64)> {
        let mut v = Vec::new();
        for (ji, j) in self.m.joints.iter().enumerate() {
            if let JointKind::GroundClamp { rotation, .. } = &j.kind {
                if matches!(rotation, crate::model::Profile::Constant(_)) {
                    continue;
                }
                for e in &j.ends {
                    let (f, m) = self.end_action(*e);
                    let _ = f;
                    v.push((ji, *e, m, self.end_state(*e)[PSI]));
                }
            }
        }
        v
    }

    /// Force and moment the outside exerts on a link end.
    pub fn end_action(&self, e: LinkEnd) -> ([f64; 2], f64) {
        let q = self.end_state(e);
        let s = if e.end == End::End { 1.0 } else { -1.0 };
        ([s * q[H], s * q[V]], s * q[MOM])
    }

    /// Probe values, in component order.
    pub fn probe(&self, k: &ProbeKind, out: &mut Vec<f64>) {
        match k {
            ProbeKind::Point { link, u } => {
                let q = self.ws.state_at(&self.lay, link.index(), *u);
                out.push(q[X]);
                out.push(q[Y]);
            }
            ProbeKind::Angle { link, u } => {
                out.push(self.ws.state_at(&self.lay, link.index(), *u)[PSI]);
            }
            ProbeKind::EndForce(e) => {
                let (f, _) = self.end_action(*e);
                out.extend(f);
            }
            ProbeKind::EndMoment(e) => out.push(self.end_action(*e).1),
            ProbeKind::JointReaction(j) => {
                let (mut fx, mut fy, mut mm) = (0.0, 0.0, 0.0);
                if let Some(j) = self.m.joints.get(j.index()) {
                    for e in &j.ends {
                        let (f, m) = self.end_action(*e);
                        fx += f[0];
                        fy += f[1];
                        mm += m;
                    }
                }
                out.extend([fx, fy, mm]);
            }
            ProbeKind::MidDeflection(l) => {
                let lp = l.index();
                let a = self.ws.state_at(&self.lay, lp, 0.0);
                let b = self.ws.state_at(&self.lay, lp, 1.0);
                let c = self.ws.state_at(&self.lay, lp, 0.5);
                let (dx, dy) = (b[X] - a[X], b[Y] - a[Y]);
                let len = dx.hypot(dy);
                let d = if len > 0.0 {
                    (dx * (c[Y] - a[Y]) - dy * (c[X] - a[X])) / len
                } else {
                    0.0
                };
                out.push(d);
            }
            ProbeKind::Energy => out.extend([
                self.energy.kinetic,
                self.energy.strain,
                self.energy.work,
                self.energy.dissipated,
            ]),
            ProbeKind::Stress(l) => self.stress_probe(l.index(), out),
        }
    }

    /// One output row: probes then energies.
    pub fn row(&self) -> Vec<f64> {
        let mut r = Vec::new();
        for p in &self.m.probes {
            if is_energy_dup(p) {
                continue;
            }
            self.probe(&p.kind, &mut r);
        }
        r.extend([
            self.energy.kinetic,
            self.energy.strain,
            self.energy.work,
            self.energy.dissipated,
        ]);
        r
    }

    /// Centre lines at the nodes, with the internal resultants
    /// `[ψ, M, N, Q]` there (see [`ShapeFrame::resultants`]).
    pub fn shape(&self) -> ShapeFrame {
        let nodes = |lp: usize| 0..=self.lay.links[lp].intervals();
        ShapeFrame {
            t: self.t,
            links: (0..self.lay.links.len())
                .map(|lp| {
                    nodes(lp)
                        .map(|i| {
                            let q = self.ws.node(&self.lay, lp, i).q;
                            [q[X], q[Y]]
                        })
                        .collect()
                })
                .collect(),
            resultants: (0..self.lay.links.len())
                .map(|lp| {
                    let sec = &self.lay.links[lp].section;
                    nodes(lp)
                        .map(|i| resultants(sec, &self.ws.node(&self.lay, lp, i).q))
                        .collect()
                })
                .collect(),
            rates: Vec::new(),
        }
    }

    /// The largest stresses along link `lp` now (see
    /// [`ProbeKind::Stress`]), on the cubic Hermite interpolant between the
    /// grid nodes (the one the history and [`Engine::probe`] use): sought
    /// at the nodes, at every interval's midpoint and where the
    /// interpolated `M` has an extremum inside an interval (the roots of
    /// its quadratic derivative), so an interior peak of `|M|` is found to
    /// the interpolant's accuracy, not to the sampling. `None` when the
    /// link has no fibre distance or does not exist.
    pub fn link_stress(&self, lp: usize) -> Option<LinkStress> {
        let l = self.m.links.get(lp)?;
        let plan = self.lay.links.get(lp)?;
        let c = l.fibre_distance?;
        let (a, i2) = (l.area, l.second_moment);
        let tau = l.shear_peak.unwrap_or(f64::NAN);
        let n = plan.intervals();
        let du = plan.du();
        let mut best = LinkStress {
            max: f64::NEG_INFINITY,
            at: 0.0,
            shear: 0.0,
        };
        // the standard relations: θ at a node from its slope, at a
        // collocated interval's midpoint (the Hermite midpoint is the
        // collocation point) from the stage slope, both of the last
        // evaluation; elsewhere (and for the energy–momentum relations,
        // whose slope is the new fields') the shear relation is solved
        let f = self.ws.forcing.get(lp);
        let standard = f.is_some_and(|f| f.prev.is_empty());
        let collocated = standard && f.is_some_and(|f| f.collocation);
        let mut visit = |q: &State, u: f64, t: Option<(f64, f64)>| {
            let [_, m, nn, qq] = match t {
                Some(t) => resultants_with(q, t),
                None => resultants(&plan.section, q),
            };
            let sigma = nn.abs() / a + m.abs() * c / i2;
            if sigma > best.max {
                best.max = sigma;
                best.at = u;
            }
            best.shear = best.shear.max(tau * qq.abs() / a);
        };
        // each node fetched once: the interval's end is the next one's start
        let mut nb = self.ws.node(&self.lay, lp, 0);
        for j in 0..=n {
            let nd = nb;
            let at_node = if standard {
                tangent([nd.f[X], nd.f[Y]])
            } else {
                None
            };
            visit(&nd.q, j as f64 * du, at_node);
            if j < n {
                nb = self.ws.node(&self.lay, lp, j + 1);
                let [r0, r1] = moment_extrema(nd.q[MOM], nb.q[MOM], du * nd.f[MOM], du * nb.f[MOM]);
                let mut ts = [0.5, r0, r1];
                // no extremum inside (most intervals): the midpoint alone
                if !(r0.is_nan() && r1.is_nan()) {
                    ts.sort_by(f64::total_cmp);
                }
                for t in ts.into_iter().filter(|t| !t.is_nan()) {
                    let mid = if collocated && t.to_bits() == 0.5_f64.to_bits() {
                        tangent(nd.ss[1])
                    } else {
                        None
                    };
                    visit(&section_state(nd, nb, du, t), (j as f64 + t) * du, mid);
                }
            }
        }
        if tau.is_nan() {
            best.shear = f64::NAN;
        }
        Some(best)
    }

    /// Components `max, at, shear` of a stress probe on link `lp` (NaN if
    /// the link has no fibre distance: the checker rejects that).
    pub(in crate::analysis) fn stress_probe(&self, lp: usize, out: &mut Vec<f64>) {
        match self.link_stress(lp) {
            Some(s) => out.extend([s.max, s.at, s.shear]),
            None => out.extend([f64::NAN; 3]),
        }
    }

    /// Current unknowns (SI start states) — for tests.
    pub fn start_states(&self) -> Vec<State> {
        (0..self.lay.segments())
            .map(|g| self.lay.start_state(&self.z, g))
            .collect()
    }
}

/// Columns of a mechanism's output.
pub fn columns(m: &Mechanism) -> Vec<Column> {
    let mut c = Vec::new();
    for p in &m.probes {
        if is_energy_dup(p) {
            continue;
        }
        let units: &[&'static str] = match p.kind {
            ProbeKind::Point { .. } => &["m", "m"],
            ProbeKind::Angle { .. } => &["rad"],
            ProbeKind::EndForce(_) => &["N", "N"],
            ProbeKind::EndMoment(_) => &["N*m"],
            ProbeKind::JointReaction(_) => &["N", "N", "N*m"],
            ProbeKind::MidDeflection(_) => &["m"],
            ProbeKind::Energy => &["J", "J", "J", "J"],
            ProbeKind::Stress(_) => &["Pa", "-", "Pa"],
        };
        for (comp, unit) in p.kind.components().iter().zip(units) {
            c.push(Column {
                name: format!("{}.{comp}", p.name),
                unit,
            });
        }
    }
    for k in ["kinetic", "strain", "work", "dissipated"] {
        c.push(Column {
            name: format!("energy.{k}"),
            unit: "J",
        });
    }
    c
}

/// An energy probe named `energy` would repeat the trailing `energy.*`
/// columns exactly: it adds none.
fn is_energy_dup(p: &crate::model::Probe) -> bool {
    p.kind == ProbeKind::Energy && p.name == "energy"
}

/// The largest stresses along a link at one time (see
/// [`ProbeKind::Stress`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkStress {
    /// Outer-fibre normal stress `|N|/A + |M| c/I` \[Pa\], maximised over `u`.
    pub max: f64,
    /// Where the maximum is, `u ∈ [0, 1]` (the smallest `u` on ties).
    pub at: f64,
    /// Largest `shear_peak · |Q|/A` \[Pa\] (NaN without a shear factor).
    pub shear: f64,
}

/// Internal resultants `[ψ, M, N, Q]` (rad, N·m, N, N) at state `q`:
/// `N = h cos θ + v sin θ`, `Q = v cos θ − h sin θ` with the tangent angle
/// `θ = ψ + γ` of the link's shear relation (`θ = ψ` for shear-rigid and
/// rigid links, and wherever that relation cannot be evaluated).
pub fn resultants(sec: &beam::Section, q: &State) -> [f64; 4] {
    let (s, c) = match sec.strain(q[PSI], q[H], q[V]) {
        Ok(st) => (st.sin_t, st.cos_t),
        Err(_) => q[PSI].sin_cos(),
    };
    [q[PSI], q[MOM], q[H] * c + q[V] * s, q[V] * c - q[H] * s]
}

/// The Hermite interpolant's `(ψ, M, h, v)` between two nodes at fraction
/// `t` (as [`beam::hermite`], the same products; `x, y` left zero: the
/// resultants do not read them).
fn section_state(a: &beam::Node, b: &beam::Node, du: f64, t: f64) -> State {
    let w = beam::hermite_weights(t);
    let mut r = [0.0; beam::NQ];
    for i in [PSI, MOM, H, V] {
        r[i] = w[0] * a.q[i] + w[1] * b.q[i] + du * (w[2] * a.f[i] + w[3] * b.f[i]);
    }
    r
}

/// [`resultants`] with the tangent angle's `(sin θ, cos θ)` given.
fn resultants_with(q: &State, (s, c): (f64, f64)) -> [f64; 4] {
    [q[PSI], q[MOM], q[H] * c + q[V] * s, q[V] * c - q[H] * s]
}

/// Where the cubic Hermite interpolant with end values `ma, mb` and end
/// slopes `da, db` (per unit of `t ∈ [0, 1]`) has its extrema inside the
/// interval: the roots in `(0, 1)` of its derivative
/// `6(ma − mb)(t² − t) + da(3t² − 4t + 1) + db(3t² − 2t)`, NaN where
/// there is none (no allocation: this runs on every interval every step).
fn moment_extrema(ma: f64, mb: f64, da: f64, db: f64) -> [f64; 2] {
    let qa = 6.0 * (ma - mb) + 3.0 * (da + db);
    let qb = -6.0 * (ma - mb) - 4.0 * da - 2.0 * db;
    let qc = da;
    let scale = qa.abs().max(qb.abs()).max(qc.abs());
    let mut roots = [f64::NAN; 2];
    if !(scale > 0.0 && scale.is_finite()) {
        return roots;
    }
    if qa.abs() <= 1e-12 * scale {
        if qb != 0.0 {
            roots[0] = -qc / qb;
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            // the stable pair: no cancellation in either root
            let h = -0.5 * (qb + qb.signum() * disc.sqrt());
            if h != 0.0 {
                roots[0] = qc / h;
            }
            roots[1] = h / qa;
        }
    }
    roots.map(|t| if t > 0.0 && t < 1.0 { t } else { f64::NAN })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The recovery from an evaluation's slope (`θ` from `(x', y')`)
    /// against the shear relation solved again: strain-energy density
    /// within 1e-14 of `M²/EI + |F|²/κGA + |F|²/EA` (its scale), `sin θ`,
    /// `cos θ` within 4.5e-16 (2 ulp; 1 ulp seen) and `N`, `Q` within 1e-15 |F|, for Timoshenko
    /// links extensible or not, shear-rigid extensible, Euler–Bernoulli and
    /// rigid ones, at angles in every quadrant and forces up to 0.8 κGA;
    /// the section components of the interpolant equal `beam::hermite`'s.
    #[test]
    fn slope_recovery_matches_the_shear_solve() {
        let base = beam::Section {
            length: 0.7,
            ei: 3.0,
            ea: Some(900.0),
            kga: Some(300.0),
            rigid: false,
        };
        let sections = [
            base,
            beam::Section { ea: None, ..base },
            beam::Section { kga: None, ..base },
            beam::Section {
                ea: None,
                kga: None,
                ..base
            },
            beam::Section {
                rigid: true,
                ..base
            },
        ];
        let mut checked = 0;
        for sec in sections {
            for psi in [-2.9, -1.2, -0.3, 0.0, 0.4, 1.7, 3.0] {
                for (h, v) in [(0.0, 0.0), (5.0, -3.0), (-40.0, 90.0), (180.0, 160.0)] {
                    let q = [psi, 1.3, h, v, 0.2, -0.1];
                    let Ok(st) = sec.strain(psi, h, v) else {
                        continue;
                    };
                    let sl = sec.slope(&q).unwrap();
                    let (s, c) = tangent(sl).unwrap();
                    let off = (s - st.sin_t).abs().max((c - st.cos_t).abs());
                    assert!(off <= 4.5e-16, "{sec:?} {q:?}: θ off by {off}");
                    let f2 = h * h + v * v;
                    let scale = q[MOM] * q[MOM] / sec.ei
                        + sec.kga.map_or(0.0, |k| f2 / k)
                        + sec.ea.map_or(0.0, |e| f2 / e);
                    let (d, _) = energy_density(&sec, &q);
                    let e = energy_density_from_slope(&sec, &q, sl);
                    assert!((d - e).abs() <= 1e-14 * scale, "{sec:?} {q:?}: {d} vs {e}");
                    let (a, b) = (resultants(&sec, &q), resultants_with(&q, (s, c)));
                    for i in 0..4 {
                        assert!(
                            (a[i] - b[i]).abs() <= 1e-15 * (1.0 + f2.sqrt()),
                            "{a:?} {b:?}"
                        );
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked >= 130, "{checked}");
        let mut a = beam::Node::default();
        let mut b = beam::Node::default();
        a.q = [0.3, 1.1, -2.0, 4.0, 0.5, 0.6];
        a.f = [0.2, -0.7, 1.5, 0.1, 0.9, 0.4];
        b.q = [0.5, 0.8, -1.0, 3.0, 0.7, 0.9];
        b.f = [0.1, -0.2, 0.5, 0.6, 0.8, 0.3];
        for t in [0.0, 0.21, 0.5, 0.93] {
            let (x, y) = (
                section_state(&a, &b, 0.05, t),
                beam::hermite(&a, &b, 0.05, t),
            );
            for i in [PSI, MOM, H, V] {
                assert_eq!(x[i].to_bits(), y[i].to_bits());
            }
        }
    }

    #[test]
    fn moment_extrema_are_the_roots_of_the_cubic_derivative() {
        let found = |r: [f64; 2]| -> Vec<f64> {
            let mut v: Vec<f64> = r.into_iter().filter(|t| !t.is_nan()).collect();
            v.sort_by(f64::total_cmp);
            v
        };
        // M(t) = t³ − 1.35t² + 0.42t: M' = 3(t − 0.2)(t − 0.7)
        let r = found(moment_extrema(0.0, 0.07, 0.42, 0.72));
        assert_eq!(r.len(), 2);
        assert!(
            (r[0] - 0.2).abs() < 1e-14 && (r[1] - 0.7).abs() < 1e-14,
            "{r:?}"
        );
        // a parabola t(1 − t): one extremum, at ½ (the cubic term vanishes)
        let r = found(moment_extrema(0.0, 0.0, 1.0, -1.0));
        assert_eq!(r.len(), 1);
        assert!((r[0] - 0.5).abs() < 1e-15);
        // one root inside, one outside: M' = 3(t − 0.4)(t − 1.5)
        let r = found(moment_extrema(0.0, 1.0 - 2.85 + 1.8, 1.8, 3.0 - 5.7 + 1.8));
        assert_eq!(r.len(), 1);
        assert!((r[0] - 0.4).abs() < 1e-14, "{r:?}");
        // monotone and constant: none inside
        assert!(found(moment_extrema(0.0, 1.0, 1.0, 1.0)).is_empty());
        assert!(found(moment_extrema(2.0, 2.0, 0.0, 0.0)).is_empty());
    }
}
