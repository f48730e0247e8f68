//! The shooting problem bound to one evaluation context: integration
//! buffers of every segment, segment integration from the unknowns, and
//! the scaled residuals and their Jacobian that Newton solves (a
//! [`System`]).

use super::layout::point_interval;
use super::{Context, Layout, Rhs, Run, Src, Term};
use crate::model::{Load, LoadComponent};
use crate::numerics::beam::{self, Forcing, Node, State, NQ};
use crate::numerics::newton::System;

impl Layout {
    /// Right-hand side value of a load component in `ctx`.
    fn load_value(&self, preload: bool, index: usize, comp: LoadComponent, ctx: &Context) -> f64 {
        let set = if preload { &self.preload } else { &self.loads };
        let at = |t: f64| match (set.get(index), comp) {
            (Some(Load::Force { fx, .. }), LoadComponent::Fx) => fx.eval(t),
            (Some(Load::Force { fy, .. }), LoadComponent::Fy) => fy.eval(t),
            (Some(Load::Torque { value, .. }), LoadComponent::Torque) => value.eval(t),
            _ => 0.0,
        };
        let v = at(if ctx.lambda.is_some() { 0.0 } else { ctx.t });
        match (ctx.lambda, ctx.mean) {
            (Some(l), _) => l * v,
            (None, None) if preload => 0.0,
            (None, None) => v,
            // the preload's static value is its value at t = 0
            (None, Some(mm)) if preload => 0.5 * mm.release * at(0.0),
            (None, Some(mm)) => 0.5 * (at(mm.t0) + v),
        }
    }
}

/// Unscaled start state of global segment `g` with its link's scales
/// (what [`Layout::start_state`] computes, the same products).
#[inline(always)]
fn start_of(z: &[f64], g: usize, scale: &State) -> State {
    let zs = &z[NQ * g..NQ * (g + 1)];
    std::array::from_fn(|i| zs[i] * scale[i])
}

/// Integration buffers of every segment and the forcing of every link.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Per global segment, nodes `0..=per_seg`.
    pub seg_nodes: Vec<Vec<Node>>,
    /// Per link plan, inertia and history.
    pub forcing: Vec<Forcing>,
    /// Collocated intervals take one Newton round per evaluation from
    /// their warm start (`beam::collocate`'s loose mode): the outer Newton
    /// then iterates the interval equations with the shooting residuals
    /// and counts as converged only once every interval has settled
    /// ([`Workspace::open`]).
    pub loose: bool,
    /// The largest interval correction the last integration accepted
    /// unconverged (0 when every interval converged).
    pub open: f64,
}

impl Workspace {
    /// Buffers for a layout, with zero forcing.
    pub fn new(lay: &Layout) -> Self {
        let mut seg_nodes = Vec::new();
        for g in 0..lay.segments() {
            let (p, s) = lay.seg(g);
            // a defect-form link's terminal segment: one node, its start and end
            let n = if p.defect && s + 1 == p.segments {
                1
            } else {
                p.per_seg + 1
            };
            seg_nodes.push(vec![Node::default(); n]);
        }
        let forcing = lay
            .links
            .iter()
            .map(|p| Forcing {
                k: [0.0; 2],
                b: vec![[0.0; 5]; beam::STAGES * p.intervals()],
                r: vec![[0.0; 2]; p.intervals() + 1],
                prev: Vec::new(),
                collocation: false,
            })
            .collect();
        Workspace {
            seg_nodes,
            forcing,
            loose: false,
            open: 0.0,
        }
    }

    /// Node `i` (`0..=intervals`) of link plan `lp`.
    pub fn node(&self, lay: &Layout, lp: usize, i: usize) -> &Node {
        let p = &lay.links[lp];
        let (s, j) = p.locate(i);
        &self.seg_nodes[p.first_seg + s][j]
    }

    /// State at `u` of link plan `lp` (Hermite between nodes).
    pub fn state_at(&self, lay: &Layout, lp: usize, u: f64) -> State {
        let p = &lay.links[lp];
        let (j, t) = point_interval(p, u);
        beam::hermite(self.node(lay, lp, j), self.node(lay, lp, j + 1), p.du(), t)
    }
}

/// Failure while integrating a segment.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrationError {
    /// Link plan index.
    pub link: usize,
    /// What happened.
    pub error: beam::BeamError,
}

/// The shooting problem bound to one evaluation context (a [`System`]).
#[derive(Debug)]
pub struct Problem<'a> {
    /// Layout.
    pub lay: &'a Layout,
    /// Buffers (forcing must be set by the caller).
    pub ws: &'a mut Workspace,
    /// Context.
    pub ctx: Context,
    /// Residual evaluations done.
    pub evaluations: usize,
}

impl<'a> Problem<'a> {
    /// The static problem at its full load (`t = 0`, `λ = 1`), no
    /// evaluation done yet; forcing must be set by the caller.
    pub fn at_full_load(lay: &'a Layout, ws: &'a mut Workspace) -> Problem<'a> {
        Problem {
            lay,
            ws,
            ctx: Context {
                t: 0.0,
                lambda: Some(1.0),
                mean: None,
            },
            evaluations: 0,
        }
    }
}

impl Problem<'_> {
    /// Integrate every segment from the unknowns `z`.
    pub fn integrate(&mut self, z: &[f64], sens: bool) -> Result<(), IntegrationError> {
        let lay = self.lay;
        let ws = &mut *self.ws;
        ws.open = 0.0;
        let loose = ws.loose;
        let (forcing, seg_nodes) = (&ws.forcing, &mut ws.seg_nodes);
        // the end of the last defect interval (the next one's start)
        let mut carry = None;
        // the last defect interval's end unknowns, the next segment's start
        // (`start_state(z, g + 1)`, the same product)
        let mut next: Option<State> = None;
        let mut open: f64 = 0.0;
        for (g, (&lp, nodes)) in lay.seg_link.iter().zip(seg_nodes.iter_mut()).enumerate() {
            let p = &lay.links[lp];
            let s = g - p.first_seg;
            let q0 = match next.take() {
                Some(q) => q,
                None => start_of(z, g, &p.scale),
            };
            let f = &forcing[lp];
            // a defect-form link's terminal segment: its end state, with the
            // last interval's end stage (slot 3) and reference
            if p.defect && s + 1 == p.segments {
                let n = p.intervals();
                let slot = beam::STAGES * (n - 1) + 3;
                let (sec, pv) = (&p.section, f.prev.get(slot));
                beam::defect_end(sec, &q0, f.k, f.b[slot], f.r[n], pv, sens, &carry, nodes)
                    .map_err(|error| IntegrationError { link: lp, error })?;
                carry = None;
                continue;
            }
            let ns = p.per_seg;
            let b = &f.b[beam::STAGES * s * ns..beam::STAGES * (s + 1) * ns];
            let r = &f.r[s * ns..=(s + 1) * ns];
            let prev = if f.prev.is_empty() {
                &f.prev[..]
            } else {
                &f.prev[beam::STAGES * s * ns..beam::STAGES * (s + 1) * ns]
            };
            // by the layout (`Layout::defect_end`: a defect link always
            // collocates), so that the residuals are those whose Jacobian
            // `jacobian` assembles
            if p.defect && s + 1 < p.segments {
                // the same link: the same scales
                let q1 = start_of(z, g + 1, &p.scale);
                let (sec, du) = (&p.section, p.du());
                beam::defect(sec, &q0, &q1, du, f.k, b, r, prev, sens, &mut carry, nodes)
                    .map_err(|error| IntegrationError { link: lp, error })?;
                next = Some(q1);
                continue;
            }
            carry = None;
            let o = if f.collocation {
                beam::collocate(&p.section, &q0, p.du(), f.k, b, r, prev, sens, loose, nodes)
            } else {
                beam::integrate(&p.section, &q0, p.du(), f.k, b, r, prev, sens, nodes).map(|_| 0.0)
            }
            .map_err(|error| IntegrationError { link: lp, error })?;
            open = open.max(o);
        }
        ws.open = open;
        Ok(())
    }

    fn rhs_value(&self, r: &Rhs, z: &[f64]) -> f64 {
        let _ = z;
        match r {
            Rhs::Const(c) => *c,
            Rhs::Load {
                preload,
                index,
                comp,
                coef,
            } => coef * self.lay.load_value(*preload, *index, *comp, &self.ctx),
            Rhs::Rotation(p) => p.eval(if self.ctx.lambda.is_some() {
                0.0
            } else {
                self.ctx.t
            }),
            Rhs::Target { straight, target } => {
                let l = self.ctx.lambda.unwrap_or(1.0);
                (1.0 - l) * straight + l * target
            }
            Rhs::Found { coef } => match (self.ctx.lambda, self.ctx.mean) {
                (None, Some(mm)) => coef * 0.5 * mm.release * mm.found,
                _ => 0.0,
            },
        }
    }

    fn term_value(&self, t: &Term, z: &[f64]) -> f64 {
        match t.src {
            Src::Start(g) => z[NQ * g + t.comp] * self.lay.seg(g).0.scale[t.comp],
            Src::End(g) => {
                let n = self.ws.seg_nodes[g].len() - 1;
                self.ws.seg_nodes[g][n].q[t.comp]
            }
            Src::Point(lp, u) => self.ws.state_at(self.lay, lp, u)[t.comp],
            Src::Found => {
                if self.lay.has_found {
                    z[NQ * self.lay.segments()] * self.lay.unknowns[z.len() - 1].scale
                } else {
                    0.0
                }
            }
        }
    }

    /// Residuals (scaled) from the current integration.
    fn residuals(&self, z: &[f64], r: &mut [f64]) {
        let lay = self.lay;
        for run in &lay.runs {
            match *run {
                // a boundary's six continuity equations at once (the same
                // operations as the terms: `1·end − 1·start`, no loads)
                Run::Boundary { row, g } => {
                    let (Some(end), Some(eqs), Some(out)) = (
                        self.ws.seg_nodes[g].last(),
                        lay.eqs.get(row..row + NQ),
                        r.get_mut(row..row + NQ),
                    ) else {
                        continue;
                    };
                    let scale = &lay.seg(g + 1).0.scale;
                    let zs = &z[NQ * (g + 1)..NQ * (g + 2)];
                    for c in 0..NQ {
                        out[c] = (end.q[c] - zs[c] * scale[c]) / eqs[c].scale;
                    }
                }
                Run::One(i) => r[i] = self.residual(i, z),
            }
        }
    }

    /// Residual `i` (scaled).
    pub(super) fn residual(&self, i: usize, z: &[f64]) -> f64 {
        let eq = &self.lay.eqs[i];
        if let Some((g, c)) = self.lay.continuity[i] {
            let end = self.ws.seg_nodes[g].last().map_or(0.0, |n| n.q[c]);
            let start = z[NQ * (g + 1) + c] * self.lay.seg(g + 1).0.scale[c];
            return (end - start) / eq.scale;
        }
        let lhs: f64 = eq
            .terms
            .iter()
            .map(|t| t.coef * self.term_value(t, z))
            .sum();
        let rhs: f64 = eq.rhs.iter().map(|x| self.rhs_value(x, z)).sum();
        (lhs - rhs) / eq.scale
    }

    fn jacobian(&self, jac: &mut [f64]) {
        let lay = self.lay;
        let mut k = 0;
        for run in &lay.runs {
            match *run {
                Run::Boundary { row, g } => k = self.continuity_rows(row, g, jac, k),
                Run::One(i) => k = self.jacobian_row(i, jac, k),
            }
        }
    }

    /// The entries of a boundary's six continuity equations (rows `row..row
    /// + 6`, segment `g`'s end against `g + 1`'s start) from `jac[k]` on:
    /// [`Problem::continuity_row`]'s products, with the segment, its end
    /// node and the next segment's scales looked up once; the next `k`.
    fn continuity_rows(&self, row: usize, g: usize, jac: &mut [f64], mut k: usize) -> usize {
        let lay = self.lay;
        let p = lay.seg(g).0;
        let next = &lay.seg(g + 1).0.scale;
        let defect = lay.defect_end(g);
        let n = if defect { 2 * NQ } else { NQ };
        let end = self.ws.seg_nodes[g].last();
        for (c, eq) in lay.eqs[row..row + NQ].iter().enumerate() {
            let (w, wm) = (1.0 / eq.scale, -1.0 / eq.scale);
            let out = &mut jac[k..=k + n];
            match end {
                // a defect end: its blocks by rows, `dphi` the next start's
                Some(end) if defect => {
                    // fixed-size rows, so that the products vectorise
                    let (pr, dr, sc) = (&end.phi[c], &end.dphi[c], &p.scale);
                    if let Some(o) = out.first_chunk_mut::<{ 2 * NQ }>() {
                        let (a, b) = o.split_at_mut(NQ);
                        for ((o, x), s) in a.iter_mut().zip(pr).zip(sc) {
                            *o = w * x * s;
                        }
                        for ((o, x), s) in b.iter_mut().zip(dr).zip(sc) {
                            *o = w * x * s;
                        }
                    }
                }
                Some(end) => {
                    for cc in 0..NQ {
                        out[cc] = w * end.phi[cc][c] * p.scale[cc];
                    }
                }
                None => {}
            }
            out[n] = wm * next[c];
            k += n + 1;
        }
        k
    }

    /// The entries of a continuity equation `1·End(g)_c − 1·Start(g+1)_c`
    /// of scale `scale` from `jac[k]` on, in the terms' order (the products
    /// of [`Problem::jacobian_row`]'s term loop); the next `k`.
    #[inline(always)]
    fn continuity_row(&self, scale: f64, g: usize, c: usize, jac: &mut [f64], k: usize) -> usize {
        let lay = self.lay;
        let (w, wm) = (1.0 / scale, -1.0 / scale);
        let p = lay.seg(g).0;
        let defect = lay.defect_end(g);
        let n = if defect { 2 * NQ } else { NQ };
        let out = &mut jac[k..=k + n];
        match self.ws.seg_nodes[g].last() {
            // a defect end: its blocks by rows, `dphi` holds `∂E/∂q` of the
            // next start
            Some(end) if defect => {
                for cc in 0..NQ {
                    out[cc] = w * end.phi[c][cc] * p.scale[cc];
                }
                for cc in 0..NQ {
                    out[NQ + cc] = w * end.dphi[c][cc] * p.scale[cc];
                }
            }
            Some(end) => {
                for cc in 0..NQ {
                    out[cc] = w * end.phi[cc][c] * p.scale[cc];
                }
            }
            None => {}
        }
        out[n] = wm * lay.seg(g + 1).0.scale[c];
        k + n + 1
    }

    /// The entries of equation `i` from `jac[k]` on; the next `k`.
    pub(super) fn jacobian_row(&self, i: usize, jac: &mut [f64], mut k: usize) -> usize {
        let eq = &self.lay.eqs[i];
        if let Some((g, c)) = self.lay.continuity[i] {
            return self.continuity_row(eq.scale, g, c, jac, k);
        }
        for t in &eq.terms {
            let w = t.coef / eq.scale;
            match t.src {
                Src::Start(g) => {
                    jac[k] = w * self.lay.seg(g).0.scale[t.comp];
                    k += 1;
                }
                Src::End(g) => {
                    let p = self.lay.seg(g).0;
                    let n = self.ws.seg_nodes[g].len() - 1;
                    let end = &self.ws.seg_nodes[g][n];
                    // a defect end: its blocks by rows, `dphi` holds
                    // `∂E/∂q` of the next start
                    if self.lay.defect_end(g) {
                        for c in 0..NQ {
                            jac[k] = w * end.phi[t.comp][c] * p.scale[c];
                            k += 1;
                        }
                        for c in 0..NQ {
                            jac[k] = w * end.dphi[t.comp][c] * p.scale[c];
                            k += 1;
                        }
                    } else {
                        for c in 0..NQ {
                            jac[k] = w * end.phi[c][t.comp] * p.scale[c];
                            k += 1;
                        }
                    }
                }
                Src::Point(lp, u) => {
                    let p = &self.lay.links[lp];
                    let (j, tt) = point_interval(p, u);
                    let hw = beam::hermite_weights(tt);
                    let du = p.du();
                    for (node, wa, wb) in [(j, hw[0], hw[2]), (j + 1, hw[1], hw[3])] {
                        let nd = self.ws.node(self.lay, lp, node);
                        let (s, _) = p.locate(node);
                        let _ = s;
                        for c in 0..NQ {
                            jac[k] = w
                                * (wa * nd.phi[c][t.comp] + du * wb * nd.dphi[c][t.comp])
                                * p.scale[c];
                            k += 1;
                        }
                    }
                }
                Src::Found => {
                    jac[k] = if self.lay.has_found {
                        w * self.lay.unknowns[self.lay.dim() - 1].scale
                    } else {
                        0.0
                    };
                    k += 1;
                }
            }
        }
        k
    }
}

impl System for Problem<'_> {
    fn dim(&self) -> usize {
        self.lay.dim()
    }
    fn pattern(&self) -> Vec<(usize, usize)> {
        self.lay.pattern()
    }
    fn settled(&self) -> bool {
        self.ws.open == 0.0
    }
    fn eval(&mut self, z: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> Result<(), String> {
        self.evaluations += 1;
        let sens = jac.is_some();
        self.integrate(z, sens)
            .map_err(|e| format!("link `{}`: {}", self.lay.links[e.link].name, e.error))?;
        self.residuals(z, r);
        if let Some(j) = jac {
            self.jacobian(j);
        }
        Ok(())
    }
}
