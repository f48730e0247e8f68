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
//!
//! The module is split by what each part holds:
//!
//! - `layout.rs`: segment and node counts per link, the unknown vector's
//!   layout (six start values per segment) and the Jacobian pattern;
//! - `naming.rs`: the names of unknowns and residuals, each traced to the
//!   declaration it came from (`cmech compile`, singular-Jacobian hints);
//! - `residuals.rs`: the residual equations (continuity, joint conditions,
//!   applied loads, the target search) and their scales;
//! - `problem.rs`: integration buffers and the [`Problem`] evaluated by
//!   Newton (residuals and Jacobian).

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

mod layout;
mod naming;
mod problem;
mod residuals;
#[cfg(test)]
mod tests;

pub use layout::{collocates, growth, LAMBDA_MAX, NODES_PER_LAMBDA, NODES_PER_LAMBDA_COLLOCATION};
pub use naming::COMP;
pub use problem::{IntegrationError, Problem, Workspace};

use crate::model::{LinkId, Load, LoadComponent, Mechanism, Origin, Profile};
use crate::numerics::beam::{Section, State};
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
    /// Defect form ([`crate::model::SimSettings::defect`]): one interval
    /// per segment, each evaluated explicitly, its continuity residual the
    /// Hermite–Simpson defect ([`crate::numerics::beam::defect`]); then one
    /// terminal segment without an interval, whose start unknowns are the
    /// link's end state (its end is its start: the joint rows read the
    /// unknowns). `segments` is the intervals plus one.
    pub defect: bool,
}

impl LinkPlan {
    /// Total intervals along the link (a defect-form link's terminal
    /// segment has none).
    pub fn intervals(&self) -> usize {
        self.per_seg * self.segments - usize::from(self.defect)
    }
    /// The segments the intervals are grouped in (a defect-form link's
    /// terminal segment, which has none, not counted): the `segments` a
    /// file sets for this grid.
    pub fn grid_segments(&self) -> usize {
        self.segments - usize::from(self.defect)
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
    /// Per equation: `Some((g, c))` for a continuity equation
    /// `End(g)_c − Start(g+1)_c = 0` (no loads), which the residual
    /// evaluates directly.
    continuity: Vec<Option<(usize, usize)>>,
    /// The equations in evaluation order, grouped (see [`Run`]).
    runs: Vec<Run>,
    /// Global segment → link plan index.
    seg_link: Vec<usize>,
    /// Whether the last unknown is a found load.
    pub has_found: bool,
    preload: Vec<Load>,
    loads: Vec<Load>,
}

/// Equations the residual and its Jacobian evaluate together: the six
/// continuity equations of one segment boundary (`End(g)_c − Start(g+1)_c`
/// for `c = 0..6` at rows `row..row + 6`), or one equation.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Run {
    /// Rows `row..row + 6`, the boundary after global segment `g`.
    Boundary { row: usize, g: usize },
    /// One row.
    One(usize),
}

/// Why a layout could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutError {
    /// Plain words.
    pub message: String,
    /// Declarations involved.
    pub origins: Vec<Origin>,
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

/// Builds a [`Layout`]: plans ([`layout`]), unknowns ([`naming`]), then
/// residual equations ([`residuals`]).
struct Builder<'a> {
    m: &'a Mechanism,
    lay: Layout,
    with_find: bool,
    /// Defect-form links on their requested intervals, floored for this
    /// inertia coefficient only ([`Layout::sized`]).
    requested: Option<f64>,
}
