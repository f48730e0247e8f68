//! The generalized shooting problem: which start values are unknowns, which
//! end and joint conditions are residuals, and how to evaluate them.
//!
//! Stage: shooting. Imports `model` and `numerics`.
//!
//! Every link is cut into shooting segments; every segment start carries all
//! six unknowns `q(0) = (ψ, M, h, v, x, y)`. Residuals are, per interior
//! segment boundary, the six continuity equations, and per link end three
//! equations written joint-centrically as in `docs/physics.md`: the force the
//! joint exerts on an end is `f = F(1)` at `u = 1` and `f = −F(0)` at `u = 0`,
//! the moment `m = M(1)`, `m = −M(0)`. Every residual is linear in the end
//! states, so it is stored as a list of terms plus a right-hand side of loads.
//!
//! Unknowns and residuals are scaled per link (lengths by `L`, forces by
//! `EI/L²`, moments by `EI/L`) so one tolerance means the same everywhere.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use crate::model::{
    Coord, End, Initial, JointId, JointKind, LinkEnd, LinkId, Load, LoadComponent, Mechanism,
    Origin, Profile, SliderAngle, Theory,
};
use crate::numerics::beam::{self, Forcing, Node, Section, State, H, MOM, NQ, PSI, V, X, Y};
use crate::numerics::newton::System;
use serde::Serialize;

mod conditions;
pub use conditions::{EndCondition, EndTerm};

/// One unknown or residual as `cmech compile` shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Entry {
    /// Readable name, e.g. `crank.seg0.start.h` or `joint C: force balance x`.
    pub name: String,
    /// What it is: `angle`, `moment`, `force`, `length`, `load`,
    /// `continuity`, `position`, `force balance`, `moment condition`, `target`.
    pub kind: &'static str,
    /// SI value of one scaled unit (m, N, N·m or rad).
    pub scale: f64,
    /// The declaration it came from.
    pub origin: Origin,
}

/// How one link is discretised.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkPlan {
    /// The link.
    pub link: LinkId,
    /// Its name.
    pub name: String,
    /// Stiffness data.
    pub section: Section,
    /// Intervals per segment.
    pub per_seg: usize,
    /// Segments.
    pub segments: usize,
    /// Global index of the first segment.
    pub first_seg: usize,
    /// Unknown scales `(1, EI/L, EI/L², EI/L², L, L)`.
    pub scale: State,
    /// Integrated by Hermite–Simpson collocation (else RK4).
    pub collocation: bool,
}

impl LinkPlan {
    /// Total RK4 intervals along the link.
    pub fn intervals(&self) -> usize {
        self.per_seg * self.segments
    }
    /// Grid step in `u`.
    pub fn du(&self) -> f64 {
        1.0 / self.intervals() as f64
    }
    /// (local segment, node in segment) of a link node.
    pub fn locate(&self, node: usize) -> (usize, usize) {
        let s = (node / self.per_seg).min(self.segments - 1);
        (s, node - s * self.per_seg)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Src {
    /// Start of global segment (= its unknowns).
    Start(usize),
    /// End of global segment (integrated).
    End(usize),
    /// Point `u` of a link plan (Hermite between nodes).
    Point(usize, f64),
    /// The found load.
    Found,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Term {
    src: Src,
    comp: usize,
    coef: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum Rhs {
    Const(f64),
    /// A load component (static preload set or dynamic set).
    Load {
        preload: bool,
        index: usize,
        comp: LoadComponent,
        coef: f64,
    },
    /// `φ(t)` of a ground clamp.
    Rotation(Profile),
    /// Target value ramped with λ from the straight value.
    Target {
        straight: f64,
        target: f64,
    },
    /// The found preload component in dynamics (non-zero only on the
    /// release step of the energy–momentum scheme, see [`LoadMean`]).
    Found {
        coef: f64,
    },
}

#[derive(Debug, Clone, PartialEq)]
struct Equation {
    terms: Vec<Term>,
    rhs: Vec<Rhs>,
    scale: f64,
}

/// The shooting problem of a mechanism.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Link discretisations, in link order.
    pub links: Vec<LinkPlan>,
    /// Unknowns in vector order.
    pub unknowns: Vec<Entry>,
    /// Residuals in vector order.
    pub residuals: Vec<Entry>,
    eqs: Vec<Equation>,
    /// Global segment → link plan index.
    seg_link: Vec<usize>,
    /// Whether the last unknown is a found load.
    pub has_found: bool,
    preload: Vec<Load>,
    loads: Vec<Load>,
}

/// Why a layout could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutError {
    /// Plain words.
    pub message: String,
    /// Declarations involved.
    pub origins: Vec<Origin>,
}

/// Component names of the state.
pub const COMP: [&str; NQ] = ["psi", "M", "h", "v", "x", "y"];
const COMP_KIND: [&str; NQ] = ["angle", "moment", "force", "force", "length", "length"];

fn end_name(m: &Mechanism, e: LinkEnd) -> String {
    let n = m.links.get(e.link.index()).map_or("?", |l| l.name.as_str());
    match e.end {
        End::Start => format!("{n}.start"),
        End::End => format!("{n}.end"),
    }
}

/// Default growth bound per segment. Measured on the paper's rod at
/// Δt = 1e-4 s (λ ≈ 72 over the link, gen-α 0.8, 0.02 s): 6 segments
/// (λ ≈ 12 each) fail in the first step, 8 (≈ 9) run with up to 8 Newton
/// iterations, 13 (≈ 5.5, the default) and 19 (≈ 3.8) with 7–9; 6 keeps a
/// margin. The simulation sizes segments for this bound at a quarter of
/// the time step (`sim::engine::SEGMENT_HALVINGS`), so that step halving
/// keeps working; `cmech compile` shows the count for the step itself.
pub const LAMBDA_MAX: f64 = 6.0;

/// RK4 intervals per unit of `λ` when the node count is chosen
/// automatically (`λ·Δu ≤ ¼`; measured: the spatial error grows like
/// `(λ Δu)⁴` through the inertia of the interpolated midpoint history).
pub const NODES_PER_LAMBDA: f64 = 4.0;

/// Collocation intervals per unit of `λ` (`λ·Δu ≤ 1`). Its history is its
/// own stage states, so no interpolation error meets the inertia `ρA c`:
/// the floor only keeps the boundary layers (width `L/λ`) resolved.
/// Measured against 96-interval collocation: the paper's rod at Δt = 1 ms
/// (λ ≈ 23, generalized-α 0.9) `tip.y(1 s)` within 2.4e-5 m at 24
/// intervals (RK4 at its 96-interval floor: 1.7e-4 m, at 48 4.1e-3 m),
/// 1.1e-4 at 16, 1.1e-3 at 8; the slider-crank at 1.25 ms (conrod λ ≈ 21)
/// `mid.deflection` within 9e-6 of its maximum at 21 intervals (RK4 at 84:
/// 5.4e-3); the four-bar's coupler at 5 ms, 24 intervals: 4.4e-5 (RK4 at
/// 66: 2.7e-3).
pub const NODES_PER_LAMBDA_COLLOCATION: f64 = 1.0;

/// Whether a link is integrated by collocation under `integrator` (the
/// energy–momentum scheme always collocates).
pub fn collocates(integrator: crate::model::Integrator, scheme: &crate::model::Scheme) -> bool {
    *scheme == crate::model::Scheme::EnergyMomentum
        || integrator == crate::model::Integrator::Collocation
}

/// Growth rate `λ` of the spatial ODE over one link for inertia coefficient
/// `c` \[1/s²\] (`docs/physics.md`, trap 3): the largest of the bending,
/// shear and axial estimates.
pub fn growth(link: &crate::model::Link, c: f64) -> f64 {
    if c <= 0.0 || link.fidelity.theory == Theory::Rigid {
        return 0.0;
    }
    let l = link.length;
    let bend = (link.rho_a() * c * l.powi(4) / link.ei()).powf(0.25);
    let shear = if link.fidelity.theory == Theory::Timoshenko {
        l * (link.rho_a() * c / link.kga()).sqrt()
    } else {
        0.0
    };
    let axial = if link.fidelity.extensible {
        l * (link.rho_a() * c / link.ea()).sqrt()
    } else {
        0.0
    };
    bend.max(shear).max(axial)
}

/// Values of one evaluation context.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context {
    /// Time \[s\].
    pub t: f64,
    /// `Some(λ)` in statics (load factor), `None` in dynamics.
    pub lambda: Option<f64>,
    /// Energy–momentum scheme: applied loads are the mean of their values
    /// at the step's start and end; `None` for the other schemes (values
    /// at `t`).
    pub mean: Option<LoadMean>,
}

/// Mean loads over one step `[t0, t]` (energy–momentum scheme).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadMean {
    /// Start of the step \[s\].
    pub t0: f64,
    /// 1 on the step that releases a static preload (it goes from its
    /// static value at `t0` to 0 at `t`: mean ½ P₀), else 0.
    pub release: f64,
    /// The found preload component \[N or N·m\] (0 without a target).
    pub found: f64,
}

impl Layout {
    /// Build the layout of `m` for a dynamic inertia coefficient `c`
    /// \[1/s²\] (chooses segment counts) with the target search when
    /// `with_find`.
    pub fn new(m: &Mechanism, c: f64, with_find: bool) -> Result<Layout, LayoutError> {
        Layout::with_segment_c(m, c, c, with_find)
    }

    /// As [`Layout::new`], with the automatic segment counts chosen for the
    /// inertia coefficient `c_seg` ≥ `c` (the finest sub-step the step
    /// halving may reach) and the node counts for `c`.
    pub fn with_segment_c(
        m: &Mechanism,
        c: f64,
        c_seg: f64,
        with_find: bool,
    ) -> Result<Layout, LayoutError> {
        let mut b = Builder {
            m,
            lay: Layout {
                links: Vec::new(),
                unknowns: Vec::new(),
                residuals: Vec::new(),
                eqs: Vec::new(),
                seg_link: Vec::new(),
                has_found: false,
                preload: match &m.initial {
                    Initial::Static { loads, .. } => loads.clone(),
                    Initial::Straight => Vec::new(),
                },
                loads: m.loads.clone(),
            },
            with_find,
        };
        b.plans(c, c_seg.max(c))?;
        b.unknowns();
        b.continuity();
        b.ends()?;
        if with_find {
            b.find()?;
        }
        let lay = b.lay;
        if lay.unknowns.len() != lay.residuals.len() {
            return Err(LayoutError {
                message: format!(
                    "{} unknowns but {} residuals: the joints do not determine the motion",
                    lay.unknowns.len(),
                    lay.residuals.len()
                ),
                origins: m
                    .joints
                    .iter()
                    .enumerate()
                    .map(|(i, _)| Origin::Joint(JointId(i as u32)))
                    .collect(),
            });
        }
        Ok(lay)
    }

    /// Number of unknowns.
    pub fn dim(&self) -> usize {
        self.unknowns.len()
    }

    /// Total shooting segments.
    pub fn segments(&self) -> usize {
        self.seg_link.len()
    }

    /// Link plan and local segment of a global segment.
    pub fn seg(&self, g: usize) -> (&LinkPlan, usize) {
        let p = &self.links[self.seg_link[g]];
        (p, g - p.first_seg)
    }

    /// Jacobian pattern `(row, col)`.
    pub fn pattern(&self) -> Vec<(usize, usize)> {
        let mut p = Vec::new();
        for (row, eq) in self.eqs.iter().enumerate() {
            for t in &eq.terms {
                for col in self.term_cols(t) {
                    p.push((row, col));
                }
            }
        }
        p
    }

    fn term_cols(&self, t: &Term) -> Vec<usize> {
        match t.src {
            Src::Start(s) => vec![NQ * s + t.comp],
            Src::End(s) => (0..NQ).map(|c| NQ * s + c).collect(),
            Src::Point(lp, u) => {
                let plan = &self.links[lp];
                let (j, _) = point_interval(plan, u);
                let (s0, _) = plan.locate(j);
                let (s1, _) = plan.locate(j + 1);
                let mut v: Vec<usize> = (0..NQ).map(|c| NQ * (plan.first_seg + s0) + c).collect();
                v.extend((0..NQ).map(|c| NQ * (plan.first_seg + s1) + c));
                v
            }
            Src::Found => vec![NQ * self.segments()],
        }
    }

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

    /// Unscaled start state of a global segment from the unknown vector.
    pub fn start_state(&self, z: &[f64], g: usize) -> State {
        let (p, _) = self.seg(g);
        let mut q = [0.0; NQ];
        for i in 0..NQ {
            q[i] = z[NQ * g + i] * p.scale[i];
        }
        q
    }

    /// Scaled unknowns of the undeformed, unloaded, assembled mechanism.
    pub fn straight(&self, m: &Mechanism) -> Vec<f64> {
        let mut z = vec![0.0; self.dim()];
        for p in &self.links {
            let l = &m.links[p.link.index()];
            for s in 0..p.segments {
                let u = s as f64 / p.segments as f64;
                let (sn, cs) = l.placement.angle.sin_cos();
                let q = [
                    l.placement.angle,
                    0.0,
                    0.0,
                    0.0,
                    l.placement.start[0] + u * l.length * cs,
                    l.placement.start[1] + u * l.length * sn,
                ];
                for i in 0..NQ {
                    z[NQ * (p.first_seg + s) + i] = q[i] / p.scale[i];
                }
            }
        }
        z
    }
}

fn point_interval(plan: &LinkPlan, u: f64) -> (usize, f64) {
    let n = plan.intervals();
    let x = (u.clamp(0.0, 1.0) * n as f64).min(n as f64);
    let j = (x.floor() as usize).min(n - 1);
    (j, x - j as f64)
}

struct Builder<'a> {
    m: &'a Mechanism,
    lay: Layout,
    with_find: bool,
}

impl Builder<'_> {
    fn plans(&mut self, c: f64, c_seg: f64) -> Result<(), LayoutError> {
        let mut first = 0;
        for (i, l) in self.m.links.iter().enumerate() {
            let bad = |what: &str| LayoutError {
                message: format!("link `{}`: {what} must be positive and finite", l.name),
                origins: vec![Origin::Link(LinkId(i as u32))],
            };
            for (v, what) in [
                (l.length, "length"),
                (l.youngs_modulus, "Young's modulus"),
                (l.area, "area"),
                (l.second_moment, "second moment of area"),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(what));
                }
            }
            let rigid = l.fidelity.theory == Theory::Rigid;
            let timo = l.fidelity.theory == Theory::Timoshenko;
            if timo && !(l.kga().is_finite() && l.kga() > 0.0) {
                return Err(bad("κGA"));
            }
            let section = Section {
                length: l.length,
                ei: l.ei(),
                ea: (l.fidelity.extensible && !rigid).then(|| l.ea()),
                kga: timo.then(|| l.kga()),
                rigid,
            };
            let lam = growth(l, c);
            let segments = match l.segments {
                Some(s) if s > 0 => s as usize,
                _ => ((growth(l, c_seg) / LAMBDA_MAX).ceil() as usize).max(1),
            };
            // the requested count is a minimum: RK4 needs λ·Δu ≤ ¼ (coarser,
            // its interpolated history makes the stepping create energy,
            // docs/energy-growth.md), collocation λ·Δu ≤ 1
            let requested = match l.nodes {
                Some(n) if n > 0 => n as usize,
                _ if rigid => 1,
                _ => self.m.sim.nodes.max(1) as usize,
            };
            let sim = &self.m.sim;
            let integrator = l.integrator.unwrap_or(sim.integrator);
            let collocation = collocates(integrator, &sim.scheme);
            let per_lambda = if collocation {
                NODES_PER_LAMBDA_COLLOCATION
            } else {
                NODES_PER_LAMBDA
            };
            let nodes = if rigid {
                requested
            } else {
                requested.max((per_lambda * lam).ceil() as usize)
            };
            let per_seg = nodes.div_ceil(segments).max(1);
            let ei = l.ei();
            let ll = l.length;
            let scale = [1.0, ei / ll, ei / (ll * ll), ei / (ll * ll), ll, ll];
            self.lay.links.push(LinkPlan {
                link: LinkId(i as u32),
                name: l.name.clone(),
                section,
                per_seg,
                segments,
                first_seg: first,
                scale,
                collocation,
            });
            for _ in 0..segments {
                self.lay.seg_link.push(i);
            }
            first += segments;
        }
        Ok(())
    }

    fn unknowns(&mut self) {
        for p in &self.lay.links {
            for s in 0..p.segments {
                for (c, comp) in COMP.iter().enumerate() {
                    self.lay.unknowns.push(Entry {
                        name: format!("{}.seg{s}.start.{comp}", p.name),
                        kind: COMP_KIND[c],
                        scale: p.scale[c],
                        origin: Origin::Link(p.link),
                    });
                }
            }
        }
    }

    fn push(&mut self, name: String, kind: &'static str, origin: Origin, eq: Equation) {
        self.lay.residuals.push(Entry {
            name,
            kind,
            scale: eq.scale,
            origin,
        });
        self.lay.eqs.push(eq);
    }

    fn continuity(&mut self) {
        let plans = self.lay.links.clone();
        for p in &plans {
            for s in 0..p.segments.saturating_sub(1) {
                let g = p.first_seg + s;
                for (c, comp) in COMP.iter().enumerate() {
                    self.push(
                        format!("{}: continuity seg{s}/seg{} {comp}", p.name, s + 1),
                        "continuity",
                        Origin::Link(p.link),
                        Equation {
                            terms: vec![
                                Term {
                                    src: Src::End(g),
                                    comp: c,
                                    coef: 1.0,
                                },
                                Term {
                                    src: Src::Start(g + 1),
                                    comp: c,
                                    coef: -1.0,
                                },
                            ],
                            rhs: Vec::new(),
                            scale: p.scale[c],
                        },
                    );
                }
            }
        }
    }

    fn src(&self, e: LinkEnd) -> Src {
        let p = &self.lay.links[e.link.index()];
        match e.end {
            End::Start => Src::Start(p.first_seg),
            End::End => Src::End(p.first_seg + p.segments - 1),
        }
    }

    /// `f` (comp H/V) or `m` (MOM) on an end: +F(1), −F(0).
    fn action(&self, e: LinkEnd, comp: usize, coef: f64) -> Term {
        let sign = match e.end {
            End::End => 1.0,
            End::Start => -1.0,
        };
        Term {
            src: self.src(e),
            comp,
            coef: sign * coef,
        }
    }

    fn value(&self, e: LinkEnd, comp: usize, coef: f64) -> Term {
        Term {
            src: self.src(e),
            comp,
            coef,
        }
    }

    fn plan(&self, e: LinkEnd) -> &LinkPlan {
        &self.lay.links[e.link.index()]
    }

    /// External forces applied at these ends, component `axis` (H or V),
    /// as rhs entries (and found-load terms to move to the left side).
    fn applied_force(&self, ends: &[LinkEnd], axis: usize) -> (Vec<Rhs>, Vec<Term>) {
        let comp = if axis == H {
            LoadComponent::Fx
        } else {
            LoadComponent::Fy
        };
        let mut rhs = Vec::new();
        let mut terms = Vec::new();
        for (preload, set) in [(false, &self.lay.loads), (true, &self.lay.preload)] {
            for (i, l) in set.iter().enumerate() {
                if let Load::Force { on, .. } = l {
                    if ends.contains(on) {
                        self.load_entry(preload, i, comp, 1.0, &mut rhs, &mut terms);
                    }
                }
            }
        }
        (rhs, terms)
    }

    /// Applied torque on one end (+ for `on`, − for `reaction`).
    fn applied_torque(&self, e: LinkEnd) -> (Vec<Rhs>, Vec<Term>) {
        let mut rhs = Vec::new();
        let mut terms = Vec::new();
        for (preload, set) in [(false, &self.lay.loads), (true, &self.lay.preload)] {
            for (i, l) in set.iter().enumerate() {
                if let Load::Torque { on, reaction, .. } = l {
                    let coef = if *on == e {
                        1.0
                    } else if *reaction == Some(e) {
                        -1.0
                    } else {
                        continue;
                    };
                    self.load_entry(
                        preload,
                        i,
                        LoadComponent::Torque,
                        coef,
                        &mut rhs,
                        &mut terms,
                    );
                }
            }
        }
        (rhs, terms)
    }

    fn load_entry(
        &self,
        preload: bool,
        index: usize,
        comp: LoadComponent,
        coef: f64,
        rhs: &mut Vec<Rhs>,
        terms: &mut Vec<Term>,
    ) {
        let found = match (&self.m.initial, preload) {
            (Initial::Static { find: Some(f), .. }, true) => f.load == index && f.component == comp,
            _ => false,
        };
        if found {
            if !self.with_find {
                // the preload is zero in dynamics except on the release
                // step of the energy–momentum scheme
                rhs.push(Rhs::Found { coef });
                return;
            }
            terms.push(Term {
                src: Src::Found,
                comp: 0,
                coef: -coef,
            });
        } else {
            rhs.push(Rhs::Load {
                preload,
                index,
                comp,
                coef,
            });
        }
    }

    fn eq(&self, terms: Vec<Term>, extra: (Vec<Rhs>, Vec<Term>), scale: f64) -> Equation {
        let (rhs, more) = extra;
        let mut terms = terms;
        terms.extend(more);
        Equation { terms, rhs, scale }
    }

    fn ends(&mut self) -> Result<(), LayoutError> {
        let m = self.m;
        let mut held = vec![[false; 2]; m.links.len()];
        for (ji, j) in m.joints.iter().enumerate() {
            let origin = Origin::Joint(JointId(ji as u32));
            if j.ends.is_empty() {
                return Err(LayoutError {
                    message: format!("joint `{}` holds no link end", j.name),
                    origins: vec![origin],
                });
            }
            for e in &j.ends {
                if e.link.index() >= m.links.len() {
                    return Err(LayoutError {
                        message: format!("joint `{}` names a link that does not exist", j.name),
                        origins: vec![origin],
                    });
                }
                let slot = &mut held[e.link.index()][(e.end == End::End) as usize];
                if *slot {
                    return Err(LayoutError {
                        message: format!(
                            "link end `{}` is held by more than one joint",
                            end_name(m, *e)
                        ),
                        origins: vec![origin, Origin::Link(e.link)],
                    });
                }
                *slot = true;
            }
            self.joint(ji, j)?;
        }
        for (li, l) in m.links.iter().enumerate() {
            for (k, end) in [End::Start, End::End].into_iter().enumerate() {
                if held[li][k] {
                    continue;
                }
                let e = LinkEnd {
                    link: LinkId(li as u32),
                    end,
                };
                let p = self.plan(e).clone();
                let en = end_name(m, e);
                let origin = Origin::Link(LinkId(li as u32));
                for (axis, an) in [(H, "x"), (V, "y")] {
                    let eq = self.eq(
                        vec![self.action(e, axis, 1.0)],
                        self.applied_force(&[e], axis),
                        p.scale[H],
                    );
                    self.push(
                        format!("{}: free end {en} force {an}", l.name),
                        "force balance",
                        origin,
                        eq,
                    );
                }
                let eq = self.eq(
                    vec![self.action(e, MOM, 1.0)],
                    self.applied_torque(e),
                    p.scale[MOM],
                );
                self.push(
                    format!("{}: free end {en} moment", l.name),
                    "moment condition",
                    origin,
                    eq,
                );
            }
        }
        Ok(())
    }

    fn min_scale(&self, ends: &[LinkEnd], comp: usize) -> f64 {
        ends.iter()
            .map(|e| self.plan(*e).scale[comp])
            .fold(f64::INFINITY, f64::min)
    }

    fn same_point(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd]) {
        let m = self.m;
        let sc = self.min_scale(ends, X);
        for e in &ends[1..] {
            for (axis, an) in [(X, "x"), (Y, "y")] {
                let eq = Equation {
                    terms: vec![self.value(*e, axis, 1.0), self.value(ends[0], axis, -1.0)],
                    rhs: Vec::new(),
                    scale: sc,
                };
                self.push(
                    format!(
                        "joint {jn}: position {an} ({} = {})",
                        end_name(m, *e),
                        end_name(m, ends[0])
                    ),
                    "position",
                    origin,
                    eq,
                );
            }
        }
    }

    fn force_balance(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd]) {
        let sc = self.min_scale(ends, H);
        for (axis, an) in [(H, "x"), (V, "y")] {
            let terms = ends.iter().map(|e| self.action(*e, axis, 1.0)).collect();
            let eq = self.eq(terms, self.applied_force(ends, axis), sc);
            self.push(
                format!("joint {jn}: force balance {an}"),
                "force balance",
                origin,
                eq,
            );
        }
    }

    fn moment_each(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd]) {
        for e in ends {
            let sc = self.plan(*e).scale[MOM];
            let eq = self.eq(vec![self.action(*e, MOM, 1.0)], self.applied_torque(*e), sc);
            let en = end_name(self.m, *e);
            self.push(
                format!("joint {jn}: moment on {en}"),
                "moment condition",
                origin,
                eq,
            );
        }
    }

    fn at_point(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd], at: [f64; 2]) {
        for e in ends {
            let sc = self.plan(*e).scale[X];
            for (axis, an, v) in [(X, "x", at[0]), (Y, "y", at[1])] {
                let eq = Equation {
                    terms: vec![self.value(*e, axis, 1.0)],
                    rhs: vec![Rhs::Const(v)],
                    scale: sc,
                };
                let en = end_name(self.m, *e);
                self.push(
                    format!("joint {jn}: {en} at {an} = {v}"),
                    "position",
                    origin,
                    eq,
                );
            }
        }
    }

    fn built_angle(&self, e: LinkEnd) -> f64 {
        self.m.links[e.link.index()].placement.angle
    }

    fn joint(&mut self, ji: usize, j: &crate::model::Joint) -> Result<(), LayoutError> {
        let origin = Origin::Joint(JointId(ji as u32));
        let ends = j.ends.clone();
        let jn = j.name.clone();
        match &j.kind {
            JointKind::Pin => {
                self.same_point(&jn, origin, &ends);
                self.force_balance(&jn, origin, &ends);
                self.moment_each(&jn, origin, &ends);
            }
            JointKind::Clamp => {
                self.same_point(&jn, origin, &ends);
                for e in &ends[1..] {
                    let eq = Equation {
                        terms: vec![self.value(*e, PSI, 1.0), self.value(ends[0], PSI, -1.0)],
                        rhs: vec![Rhs::Const(self.built_angle(*e) - self.built_angle(ends[0]))],
                        scale: 1.0,
                    };
                    let name = format!(
                        "joint {jn}: angle {} − {} as built",
                        end_name(self.m, *e),
                        end_name(self.m, ends[0])
                    );
                    self.push(name, "angle", origin, eq);
                }
                self.force_balance(&jn, origin, &ends);
                let sc = self.min_scale(&ends, MOM);
                let terms = ends.iter().map(|e| self.action(*e, MOM, 1.0)).collect();
                let (mut rhs, mut more) = (Vec::new(), Vec::new());
                for e in &ends {
                    let (r, t) = self.applied_torque(*e);
                    rhs.extend(r);
                    more.extend(t);
                }
                let eq = self.eq(terms, (rhs, more), sc);
                self.push(
                    format!("joint {jn}: moment balance"),
                    "moment condition",
                    origin,
                    eq,
                );
            }
            JointKind::GroundRevolute { at } => {
                self.at_point(&jn, origin, &ends, *at);
                self.moment_each(&jn, origin, &ends);
            }
            JointKind::GroundClamp { at, rotation } => {
                self.at_point(&jn, origin, &ends, *at);
                for e in &ends {
                    let eq = Equation {
                        terms: vec![self.value(*e, PSI, 1.0)],
                        rhs: vec![
                            Rhs::Const(self.built_angle(*e)),
                            Rhs::Rotation(rotation.clone()),
                        ],
                        scale: 1.0,
                    };
                    let en = end_name(self.m, *e);
                    self.push(format!("joint {jn}: angle of {en}"), "angle", origin, eq);
                }
            }
            JointKind::GroundSlider {
                through,
                direction,
                angle,
            } => {
                self.same_point(&jn, origin, &ends);
                let (s, c) = direction.sin_cos();
                // normal n = (−sin, cos): n·(p − through) = 0
                let sc = self.min_scale(&ends, X);
                let eq = Equation {
                    terms: vec![self.value(ends[0], X, -s), self.value(ends[0], Y, c)],
                    rhs: vec![Rhs::Const(-s * through[0] + c * through[1])],
                    scale: sc,
                };
                self.push(
                    format!("joint {jn}: on the slider line"),
                    "position",
                    origin,
                    eq,
                );
                let fs = self.min_scale(&ends, H);
                let mut terms = Vec::new();
                for e in &ends {
                    terms.push(self.action(*e, H, c));
                    terms.push(self.action(*e, V, s));
                }
                let (mut rhs, mut more) = (Vec::new(), Vec::new());
                for (axis, k) in [(H, c), (V, s)] {
                    let (r, t) = self.applied_force(&ends, axis);
                    rhs.extend(r.into_iter().map(|x| match x {
                        Rhs::Load {
                            preload,
                            index,
                            comp,
                            coef,
                        } => Rhs::Load {
                            preload,
                            index,
                            comp,
                            coef: coef * k,
                        },
                        other => other,
                    }));
                    more.extend(t.into_iter().map(|mut t| {
                        t.coef *= k;
                        t
                    }));
                }
                let eq = self.eq(terms, (rhs, more), fs);
                self.push(
                    format!("joint {jn}: no force along the slider"),
                    "force balance",
                    origin,
                    eq,
                );
                match angle {
                    SliderAngle::Revolute => self.moment_each(&jn, origin, &ends),
                    SliderAngle::Clamped => {
                        for e in &ends {
                            let eq = Equation {
                                terms: vec![self.value(*e, PSI, 1.0)],
                                rhs: vec![Rhs::Const(self.built_angle(*e))],
                                scale: 1.0,
                            };
                            let en = end_name(self.m, *e);
                            self.push(format!("joint {jn}: angle of {en}"), "angle", origin, eq);
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn find(&mut self) -> Result<(), LayoutError> {
        let m = self.m;
        let Initial::Static {
            loads,
            find: Some(f),
        } = &m.initial
        else {
            return Ok(());
        };
        let Some(load) = loads.get(f.load) else {
            return Err(LayoutError {
                message: "the target search names a load that does not exist".into(),
                origins: vec![Origin::Initial],
            });
        };
        let Some(p) = self.lay.links.get(f.link.index()).cloned() else {
            return Err(LayoutError {
                message: "the target search names a link that does not exist".into(),
                origins: vec![Origin::Initial],
            });
        };
        let used = self
            .lay
            .eqs
            .iter()
            .any(|e| e.terms.iter().any(|t| t.src == Src::Found));
        if !used {
            return Err(LayoutError {
                message: "the load to be found acts on no equation (is it on a ground joint?)"
                    .into(),
                origins: vec![Origin::Initial],
            });
        }
        let (lp, scale, unit_kind) = match (load, f.component) {
            (Load::Torque { on, .. }, _) => (on.link.index(), self.plan(*on).scale[MOM], "load"),
            (Load::Force { on, .. }, _) => (on.link.index(), self.plan(*on).scale[H], "load"),
        };
        let _ = lp;
        let name = match load {
            Load::Torque { name, .. } | Load::Force { name, .. } => name.clone(),
        };
        let comp_name = match f.component {
            LoadComponent::Fx => "fx",
            LoadComponent::Fy => "fy",
            LoadComponent::Torque => "value",
        };
        self.lay.unknowns.push(Entry {
            name: format!("initial: found load {name}.{comp_name}"),
            kind: unit_kind,
            scale,
            origin: Origin::Initial,
        });
        self.lay.has_found = true;
        let (comp, csc) = match f.coord {
            Coord::X => (X, p.scale[X]),
            Coord::Y => (Y, p.scale[X]),
            Coord::Angle => (PSI, 1.0),
        };
        let l = &m.links[f.link.index()];
        let (sn, cs) = l.placement.angle.sin_cos();
        let straight = match f.coord {
            Coord::X => l.placement.start[0] + f.u * l.length * cs,
            Coord::Y => l.placement.start[1] + f.u * l.length * sn,
            Coord::Angle => l.placement.angle,
        };
        let eq = Equation {
            terms: vec![Term {
                src: Src::Point(f.link.index(), f.u),
                comp,
                coef: 1.0,
            }],
            rhs: vec![Rhs::Target {
                straight,
                target: f.value,
            }],
            scale: csc,
        };
        let cn = ["x", "y", "angle"][match f.coord {
            Coord::X => 0,
            Coord::Y => 1,
            Coord::Angle => 2,
        }];
        self.push(
            format!("initial: target {}(u = {}).{cn} = {}", l.name, f.u, f.value),
            "target",
            Origin::Initial,
            eq,
        );
        Ok(())
    }
}

/// Integration buffers of every segment and the forcing of every link.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Per global segment, nodes `0..=per_seg`.
    pub seg_nodes: Vec<Vec<Node>>,
    /// Per link plan, inertia and history.
    pub forcing: Vec<Forcing>,
}

impl Workspace {
    /// Buffers for a layout, with zero forcing.
    pub fn new(lay: &Layout) -> Self {
        let mut seg_nodes = Vec::new();
        for g in 0..lay.segments() {
            let (p, _) = lay.seg(g);
            seg_nodes.push(vec![Node::default(); p.per_seg + 1]);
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
        Workspace { seg_nodes, forcing }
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

impl Problem<'_> {
    /// Integrate every segment from the unknowns `z`.
    pub fn integrate(&mut self, z: &[f64], sens: bool) -> Result<(), IntegrationError> {
        for g in 0..self.lay.segments() {
            let lp = self.lay.seg_link[g];
            let (p, s) = self.lay.seg(g);
            let q0 = self.lay.start_state(z, g);
            let f = &self.ws.forcing[lp];
            let ns = p.per_seg;
            let b = &f.b[beam::STAGES * s * ns..beam::STAGES * (s + 1) * ns];
            let r = &f.r[s * ns..=(s + 1) * ns];
            let prev = if f.prev.is_empty() {
                &f.prev[..]
            } else {
                &f.prev[beam::STAGES * s * ns..beam::STAGES * (s + 1) * ns]
            };
            let method = if f.collocation {
                beam::collocate
            } else {
                beam::integrate
            };
            method(
                &p.section,
                &q0,
                p.du(),
                f.k,
                b,
                r,
                prev,
                sens,
                &mut self.ws.seg_nodes[g],
            )
            .map_err(|error| IntegrationError { link: lp, error })?;
        }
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
        for (i, eq) in self.lay.eqs.iter().enumerate() {
            let lhs: f64 = eq
                .terms
                .iter()
                .map(|t| t.coef * self.term_value(t, z))
                .sum();
            let rhs: f64 = eq.rhs.iter().map(|x| self.rhs_value(x, z)).sum();
            r[i] = (lhs - rhs) / eq.scale;
        }
    }

    fn jacobian(&self, jac: &mut [f64]) {
        let mut k = 0;
        for eq in &self.lay.eqs {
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
                        let phi = &self.ws.seg_nodes[g][n].phi;
                        for c in 0..NQ {
                            jac[k] = w * phi[c][t.comp] * p.scale[c];
                            k += 1;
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
        }
    }
}

impl System for Problem<'_> {
    fn dim(&self) -> usize {
        self.lay.dim()
    }
    fn pattern(&self) -> Vec<(usize, usize)> {
        self.lay.pattern()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Scheme, Theory};
    use crate::sim::testing;

    /// The assembled Jacobian (sensitivities through every segment, joint
    /// and load term) against central differences of the residuals.
    #[test]
    fn jacobian_matches_central_differences() {
        let mut m = testing::four_bar(
            1e-3,
            0.0,
            Scheme::GeneralizedAlpha { rho_inf: 0.8 },
            8,
            Theory::Timoshenko,
            Theory::Timoshenko,
        );
        m.links[1].fidelity.extensible = true;
        m.links[1].segments = Some(2);
        let lay = Layout::new(&m, 1e4, false).unwrap();
        // the standard right-hand side (RK4), then the energy–momentum one
        // with previous fields at every stage, mean loads and Hermite–
        // Simpson collocation
        for em in [false, true] {
            jacobian_check(&m, &lay, em);
        }
    }

    fn jacobian_check(m: &Mechanism, lay: &Layout, em: bool) {
        let mut ws = Workspace::new(lay);
        for (lp, f) in ws.forcing.iter_mut().enumerate() {
            f.collocation = em;
            if em {
                f.prev = (0..f.b.len())
                    .map(|i| {
                        let u = i as f64 / f.b.len() as f64;
                        beam::Prev::new(0.2 * u, 0.0, 1.0 * u, 0.0)
                    })
                    .collect();
            }
            f.k = [50.0 * (lp as f64 + 1.0), 0.01];
            for (i, b) in f.b.iter_mut().enumerate() {
                let u = i as f64 * 0.01;
                *b = [10.0 * u, -5.0 + u, 0.3 * u, 0.05, -0.02 * u];
            }
            for (i, r) in f.r.iter_mut().enumerate() {
                *r = [0.01 * i as f64, -0.002 * i as f64];
            }
        }
        let n = lay.dim();
        let mut z = lay.straight(m);
        for (i, x) in z.iter_mut().enumerate() {
            *x += 0.01 * ((i * 7919 % 13) as f64 - 6.0) / 6.0;
        }
        let pattern = lay.pattern();
        let mut prob = Problem {
            lay,
            ws: &mut ws,
            ctx: Context {
                t: 0.3,
                lambda: None,
                mean: em.then_some(LoadMean {
                    t0: 0.29,
                    release: 0.0,
                    found: 0.0,
                }),
            },
            evaluations: 0,
        };
        let mut r0 = vec![0.0; n];
        let mut jac = vec![0.0; pattern.len()];
        prob.eval(&z, &mut r0, Some(&mut jac)).unwrap();
        let mut dense = vec![0.0; n * n];
        for (&(r, c), v) in pattern.iter().zip(&jac) {
            dense[r * n + c] += v;
        }
        let h = 1e-6;
        let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            let mut zp = z.clone();
            let mut zm = z.clone();
            zp[c] += h;
            zm[c] -= h;
            prob.eval(&zp, &mut rp, None).unwrap();
            prob.eval(&zm, &mut rm, None).unwrap();
            for r in 0..n {
                let fd = (rp[r] - rm[r]) / (2.0 * h);
                let an = dense[r * n + c];
                assert!(
                    (fd - an).abs() < 1e-6 * (1.0 + fd.abs()),
                    "∂{}/∂{}: fd {fd} vs {an}",
                    lay.residuals[r].name,
                    lay.unknowns[c].name
                );
            }
        }
    }

    #[test]
    fn layout_names_and_counts() {
        let m = testing::slider_crank(5e-3, 0.0, Scheme::Newmark { a1: 0.5, a2: 0.5 }, 20);
        let lay = Layout::new(&m, 1e3, false).unwrap();
        assert_eq!(lay.unknowns.len(), 12);
        assert_eq!(lay.residuals.len(), 12);
        let names: Vec<&str> = lay.residuals.iter().map(|e| e.name.as_str()).collect();
        assert!(names.contains(&"joint C: force balance x"), "{names:?}");
        assert!(
            names.contains(&"joint S: no force along the slider"),
            "{names:?}"
        );
        assert!(lay.unknowns.iter().any(|e| e.name == "crank.seg0.start.h"));
    }

    #[test]
    fn end_held_twice_is_a_setup_error() {
        let mut m = testing::slider_crank(5e-3, 0.0, Scheme::Newmark { a1: 0.5, a2: 0.5 }, 20);
        // crank.end would be held by joint C twice
        m.joints[1].ends.push(crate::model::LinkEnd {
            link: crate::model::LinkId(0),
            end: End::End,
        });
        assert!(Layout::new(&m, 1e3, false).is_err());
    }
}
