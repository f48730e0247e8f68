//! The layout of the shooting unknowns: how many segments and nodes each
//! link gets (from the growth rate `λ` of its spatial ODE), where each
//! segment's six start unknowns sit in the vector, and the Jacobian pattern.

use super::{Builder, Layout, LayoutError, LinkPlan, Src, Term};
use crate::model::{Initial, JointId, LinkId, Mechanism, Origin, Theory};
use crate::numerics::beam::{Section, State, NQ};

/// Default growth bound per segment. Measured on the paper's rod at
/// Δt = 1e-4 s (λ ≈ 72 over the link, gen-α 0.8, 0.02 s): 6 segments
/// (λ ≈ 12 each) fail in the first step, 8 (≈ 9) run with up to 8 Newton
/// iterations, 13 (≈ 5.5, the default) and 19 (≈ 3.8) with 7–9; 6 keeps a
/// margin. The simulation sizes segments for this bound at a quarter of
/// the time step (`transient::engine::SEGMENT_HALVINGS`), so that step halving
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
        Layout::sized(m, c, c_seg, None, with_find)
    }

    /// As [`Layout::with_segment_c`]; with `requested = Some(c_r)`, every
    /// link in the defect form (collocated, `segments` not set,
    /// `sim.defect`) gets its requested intervals raised only to the λ-floor
    /// of the inertia coefficient `c_r` ≤ `c` \[1/s²\] and not rounded up
    /// to a multiple of the segment count (each interval is its own
    /// segment, so no shooting across intervals needs `λ` bounded).
    /// Condensed and RK4 links keep both (RK4's floor bounds the energy its
    /// interpolated history creates, `docs/energy-growth.md`; a condensed
    /// segment shoots across its intervals). For the grid an accuracy run
    /// measures and raises itself ([`crate::analysis::accuracy_grid`]).
    pub fn sized(
        m: &Mechanism,
        c: f64,
        c_seg: f64,
        requested: Option<f64>,
        with_find: bool,
    ) -> Result<Layout, LayoutError> {
        let mut b = Builder {
            requested,
            m,
            lay: Layout {
                links: Vec::new(),
                unknowns: Vec::new(),
                residuals: Vec::new(),
                eqs: Vec::new(),
                continuity: Vec::new(),
                runs: Vec::new(),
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
        let mut lay = b.lay;
        lay.continuity = lay.eqs.iter().map(continuity_of).collect();
        lay.runs = runs_of(&lay.continuity);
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

    /// Prescribe the target of a static layout's search (its last
    /// residual, `coordinate = value` \[m or rad\]) at every load factor;
    /// returns the residual's scale (its derivative in `value` is
    /// `−1/scale`), or `None` without a target.
    pub fn set_target(&mut self, value: f64) -> Option<f64> {
        if !self.has_found {
            return None;
        }
        let eq = self.eqs.last_mut()?;
        eq.rhs = vec![super::Rhs::Const(value)];
        Some(eq.scale)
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
            // a defect segment's end: its start's block and the next's
            Src::End(s) if self.defect_end(s) => (0..2 * NQ).map(|c| NQ * s + c).collect(),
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

    /// Whether global segment `g`'s end is explicit, a function of its
    /// start and the next segment's (a defect-form link's interval, every
    /// segment but its terminal one).
    pub fn defect_end(&self, g: usize) -> bool {
        let (p, s) = self.seg(g);
        p.defect && s + 1 < p.segments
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
                let u = (s * p.per_seg) as f64 / p.intervals() as f64;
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

/// `Some((g, c))` when `eq` is `End(g)_c − Start(g+1)_c = 0`.
fn continuity_of(eq: &super::Equation) -> Option<(usize, usize)> {
    let unit = |x: f64, v: f64| x.to_bits() == v.to_bits();
    match (eq.terms.as_slice(), eq.rhs.is_empty()) {
        ([a, b], true) if unit(a.coef, 1.0) && unit(b.coef, -1.0) && a.comp == b.comp => {
            match (a.src, b.src) {
                (Src::End(g), Src::Start(h)) if h == g + 1 => Some((g, a.comp)),
                _ => None,
            }
        }
        _ => None,
    }
}

/// The equations in runs: six consecutive continuity equations of one
/// boundary in component order are one [`super::Run::Boundary`].
fn runs_of(cont: &[Option<(usize, usize)>]) -> Vec<super::Run> {
    let mut runs = Vec::new();
    let mut i = 0;
    while i < cont.len() {
        if let Some((g, 0)) = cont[i] {
            if i + NQ <= cont.len() && (0..NQ).all(|c| cont[i + c] == Some((g, c))) {
                runs.push(super::Run::Boundary { row: i, g });
                i += NQ;
                continue;
            }
        }
        runs.push(super::Run::One(i));
        i += 1;
    }
    runs
}

pub(super) fn point_interval(plan: &LinkPlan, u: f64) -> (usize, f64) {
    let n = plan.intervals();
    let x = (u.clamp(0.0, 1.0) * n as f64).min(n as f64);
    let j = (x.floor() as usize).min(n - 1);
    (j, x - j as f64)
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
            // the defect form as requested (`Layout::sized`): the requested
            // grid (at least the floor of `c_r`), every interval its own
            // segment
            let exact = self.requested.filter(|_| {
                self.m.sim.defect && l.segments.is_none() && collocation && !rigid && requested > 1
            });
            let nodes = match exact {
                _ if rigid => requested,
                Some(c_r) => requested.max((per_lambda * growth(l, c_r)).ceil() as usize),
                None => requested.max((per_lambda * lam).ceil() as usize),
            };
            let (mut per_seg, mut segments) = if exact.is_some() {
                (nodes, 1)
            } else {
                (nodes.div_ceil(segments).max(1), segments)
            };
            // the defect form: the same grid, every interval a segment
            // (a link whose `segments` the file sets keeps them: the condensed form)
            let defect = self.m.sim.defect
                && l.segments.is_none()
                && collocation
                && !rigid
                && per_seg * segments > 1;
            // and one terminal segment without an interval, whose start
            // unknowns are the link's end state (`LinkPlan::defect`)
            if defect {
                segments = segments * per_seg + 1;
                per_seg = 1;
            }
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
                defect,
            });
            for _ in 0..segments {
                self.lay.seg_link.push(i);
            }
            first += segments;
        }
        Ok(())
    }
}
