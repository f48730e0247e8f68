//! The checked mechanism: span-free, SI, ready for the compiler.
//!
//! Stage: produced by [`crate::check`], consumed by [`crate::shooting`].
//! Imports nothing from `syntax`, `check` or `numerics`.
//!
//! Conventions used throughout cmech:
//! - every quantity is SI `f64`: metres, kilograms, seconds, newtons,
//!   pascals; angles in radians, counter-clockwise positive;
//! - the plane is `x`–`y` of one inertial frame; a link's arc length runs
//!   from its `start` (u = 0) to its `end` (u = 1);
//! - a torque or moment is positive counter-clockwise (about +z).

use serde::{Deserialize, Serialize};

/// Index of a link in [`Mechanism::links`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(transparent)]
pub struct LinkId(pub u32);

/// Index of a joint in [`Mechanism::joints`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(transparent)]
pub struct JointId(pub u32);

impl LinkId {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl JointId {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A whole mechanism after checking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mechanism {
    /// Identifier from the `mechanism` line.
    pub name: String,
    /// Optional human title.
    pub title: Option<String>,
    /// Links, indexed by [`LinkId`].
    pub links: Vec<Link>,
    /// Joints, indexed by [`JointId`]. An end that appears in no joint is free.
    pub joints: Vec<Joint>,
    /// Loads applied during the simulation (input torques, end forces).
    pub loads: Vec<Load>,
    /// Gravitational acceleration `(g_x, g_y)` \[m/s²\] (default `(0, 0)`).
    pub gravity: [f64; 2],
    /// How the motion starts.
    pub initial: Initial,
    /// Time stepping and solver settings.
    pub sim: SimSettings,
    /// Named outputs.
    pub probes: Vec<Probe>,
    /// The quasi-static equilibrium path of `cmech static`, if declared.
    #[serde(default)]
    pub path: Option<EquilibriumPath>,
}

/// Which effects a link models. Cost grows with what is switched on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Theory {
    /// Rigid body: no bending, shear or stretch (3 DOF).
    Rigid,
    /// Euler–Bernoulli: bending only (shear-rigid, `γ = 0`).
    EulerBernoulli,
    /// Timoshenko: bending and shear.
    Timoshenko,
}

/// Model fidelity of one link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fidelity {
    /// Bending/shear theory.
    pub theory: Theory,
    /// Axial strain `ε` modelled (`false`: inextensible, `EA → ∞`).
    pub extensible: bool,
    /// Rotary inertia `ρI ψ̈` kept in the moment balance.
    pub rotary_inertia: bool,
}

/// One link: a straight-as-built planar beam.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Name from the source.
    pub name: String,
    /// Undeformed length `L` \[m\].
    pub length: f64,
    /// Young's modulus `E` \[Pa\].
    pub youngs_modulus: f64,
    /// Shear modulus `G` \[Pa\].
    pub shear_modulus: f64,
    /// Density `ρ` \[kg/m³\].
    pub density: f64,
    /// Cross-section area `A` \[m²\].
    pub area: f64,
    /// Second moment of area `I` \[m⁴\].
    pub second_moment: f64,
    /// Shear correction factor `κ` \[-\].
    pub shear_factor: f64,
    /// What the link models.
    pub fidelity: Fidelity,
    /// Mass-proportional damping coefficient `σ` \[1/s\] (default 0).
    pub damping: f64,
    /// Where the link lies as assembled (undeformed, at t = 0 before any
    /// static preload).
    pub placement: Placement,
    /// Spatial intervals along the link; `None` takes [`SimSettings::nodes`].
    pub nodes: Option<u32>,
    /// Shooting segments; `None` lets the solver choose from the growth
    /// estimate in `docs/physics.md`.
    pub segments: Option<u32>,
    /// Spatial integrator of this link; `None` follows
    /// [`SimSettings::integrator`].
    pub integrator: Option<Integrator>,
    /// Extreme-fibre distance `c` \[m\]: the largest distance of the
    /// section from its neutral axis in the plane of bending (circle `d/2`,
    /// rectangle `thickness/2`, tube `outer/2`). Outer-fibre normal stress
    /// is `|N|/A + |M| c/I`. `None` for an explicit section written without
    /// `c`: its stresses are unknown (a `stress` probe is then an error).
    #[serde(default)]
    pub fibre_distance: Option<f64>,
    /// Peak-to-mean ratio of the shear stress over the section,
    /// `τ_max / (|Q|/A)` \[-\] (elementary Jourawski theory: rectangle 3/2,
    /// circle 4/3, tube `4/3 (D² + Dd + d²)/(D² + d²)`). `None` for an
    /// explicit section written without `shear_peak`.
    #[serde(default)]
    pub shear_peak: Option<f64>,
}

impl Link {
    /// Bending stiffness `EI` \[N·m²\].
    pub fn ei(&self) -> f64 {
        self.youngs_modulus * self.second_moment
    }
    /// Axial stiffness `EA` \[N\].
    pub fn ea(&self) -> f64 {
        self.youngs_modulus * self.area
    }
    /// Shear stiffness `κGA` \[N\].
    pub fn kga(&self) -> f64 {
        self.shear_factor * self.shear_modulus * self.area
    }
    /// Mass per length `ρA` \[kg/m\].
    pub fn rho_a(&self) -> f64 {
        self.density * self.area
    }
    /// Rotary inertia per length `ρI` \[kg·m\].
    pub fn rho_i(&self) -> f64 {
        self.density * self.second_moment
    }
}

/// Undeformed position of a link: start point and direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Start point `(x, y)` \[m\].
    pub start: [f64; 2],
    /// Direction of the centre line from start to end \[rad\].
    pub angle: f64,
}

/// One of the two ends of a link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum End {
    /// `u = 0`.
    Start,
    /// `u = 1`.
    End,
}

/// A link end: which link, which end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct LinkEnd {
    /// The link.
    pub link: LinkId,
    /// Its end.
    pub end: End,
}

/// A joint holding one or more link ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Name from the source.
    pub name: String,
    /// What the joint does.
    pub kind: JointKind,
    /// The link ends it holds (at least one; two or more for link–link).
    pub ends: Vec<LinkEnd>,
}

/// How a slider (prismatic joint) treats the angle of the ends it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SliderAngle {
    /// The ends turn freely (a pin on the slider block).
    Revolute,
    /// The ends keep their assembled angle.
    Clamped,
}

/// Joint types.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum JointKind {
    /// Link–link pin: common point, no moment transmitted.
    Pin,
    /// Link–link clamp: common point, relative angles kept as built.
    Clamp,
    /// Pin to ground at a fixed point \[m\].
    GroundRevolute {
        /// Pivot `(x, y)` \[m\].
        at: [f64; 2],
    },
    /// Clamp to ground at a point; the angle of every end is its assembled
    /// angle plus `rotation(t)`.
    GroundClamp {
        /// Clamp point `(x, y)` \[m\].
        at: [f64; 2],
        /// Prescribed rotation `φ(t)` \[rad\] added to the assembled angle
        /// (`Profile::Constant(0.0)` for a fixed clamp).
        rotation: Profile,
    },
    /// Massless, frictionless slider on a ground line.
    GroundSlider {
        /// A point of the line `(x, y)` \[m\].
        through: [f64; 2],
        /// Direction of the line \[rad\].
        direction: f64,
        /// Angle condition on the held ends.
        angle: SliderAngle,
    },
    /// Guide to ground: every held end keeps its assembled angle and is free
    /// to translate (a parallel guide; the ground takes only a moment).
    GroundGuide,
}

impl JointKind {
    /// True for joints to ground.
    pub fn is_ground(&self) -> bool {
        !matches!(self, JointKind::Pin | JointKind::Clamp)
    }
}

/// A load applied during the motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Load {
    /// Torque applied to `link` at its end held by `joint` (counter-clockwise
    /// positive) \[N·m\]. At a link–link pin the other link in the joint
    /// (`reaction`) receives the opposite torque; at a ground joint the ground
    /// does. Without a joint it is an external couple on the end `on`
    /// (`moment on LINK.END`), reacted by nothing in the mechanism.
    Torque {
        /// Source name of the input.
        name: String,
        /// The joint, or `None` for a moment on a link end
        /// (`moment on LINK.END`, free or held), which no joint reacts.
        joint: Option<JointId>,
        /// The driven link end.
        on: LinkEnd,
        /// The link end that takes the reaction, for link–link joints.
        reaction: Option<LinkEnd>,
        /// `M(t)` \[N·m\].
        value: Profile,
    },
    /// Force on a link end, in the inertial frame \[N\].
    Force {
        /// Source name of the input.
        name: String,
        /// The loaded end.
        on: LinkEnd,
        /// `F_x(t)` \[N\].
        fx: Profile,
        /// `F_y(t)` \[N\].
        fy: Profile,
    },
}

/// A scalar function of time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Profile {
    /// A constant.
    Constant(f64),
    /// An expression in `t`.
    Expr(Expr),
    /// Pieces `[from, to)` (`to = +∞` for the last open piece), sorted,
    /// without gaps or overlaps (checked); outside every piece the value is 0.
    Piecewise(Vec<Piece>),
    /// Linear from `(t0, v0)` to `(t1, v1)`, constant outside.
    Ramp {
        /// Start time \[s\].
        t0: f64,
        /// End time \[s\].
        t1: f64,
        /// Value before and at `t0`.
        v0: f64,
        /// Value at and after `t1`.
        v1: f64,
    },
    /// `offset + amplitude · sin(2π f t + phase)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency \[Hz\].
        frequency: f64,
        /// Phase \[rad\].
        phase: f64,
        /// Offset.
        offset: f64,
    },
    /// Linear interpolation between points `(t, value)` sorted by `t`;
    /// constant beyond the ends.
    Table(Vec<(f64, f64)>),
}

/// One piece of a [`Profile::Piecewise`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Piece {
    /// Start of the interval (inclusive) \[s\].
    pub from: f64,
    /// End of the interval (exclusive) \[s\]; `f64::INFINITY` if open.
    pub to: f64,
    /// Value on the interval.
    pub value: Expr,
}

/// An arithmetic expression in time `t` (SI seconds), evaluated to SI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Expr {
    /// A number (already SI).
    Num(f64),
    /// The time `t` \[s\].
    T,
    /// `-a`.
    Neg(Box<Expr>),
    /// `a + b`.
    Add(Box<Expr>, Box<Expr>),
    /// `a - b`.
    Sub(Box<Expr>, Box<Expr>),
    /// `a * b`.
    Mul(Box<Expr>, Box<Expr>),
    /// `a / b`.
    Div(Box<Expr>, Box<Expr>),
    /// `a ^ b`.
    Pow(Box<Expr>, Box<Expr>),
    /// A function call: `sin cos tan exp ln sqrt abs`.
    Call(Func, Box<Expr>),
}

/// Functions usable in [`Expr`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Func {
    /// sine
    Sin,
    /// cosine
    Cos,
    /// tangent
    Tan,
    /// exponential
    Exp,
    /// natural logarithm
    Ln,
    /// square root
    Sqrt,
    /// absolute value
    Abs,
}

impl Expr {
    /// Value at time `t` \[s\].
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Expr::Num(x) => *x,
            Expr::T => t,
            Expr::Neg(a) => -a.eval(t),
            Expr::Add(a, b) => a.eval(t) + b.eval(t),
            Expr::Sub(a, b) => a.eval(t) - b.eval(t),
            Expr::Mul(a, b) => a.eval(t) * b.eval(t),
            Expr::Div(a, b) => a.eval(t) / b.eval(t),
            Expr::Pow(a, b) => a.eval(t).powf(b.eval(t)),
            Expr::Call(f, a) => {
                let x = a.eval(t);
                match f {
                    Func::Sin => x.sin(),
                    Func::Cos => x.cos(),
                    Func::Tan => x.tan(),
                    Func::Exp => x.exp(),
                    Func::Ln => x.ln(),
                    Func::Sqrt => x.sqrt(),
                    Func::Abs => x.abs(),
                }
            }
        }
    }
}

impl Profile {
    /// Value at time `t` \[s\].
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Profile::Constant(c) => *c,
            Profile::Expr(e) => e.eval(t),
            Profile::Piecewise(pieces) => pieces
                .iter()
                .find(|p| p.from <= t && t < p.to)
                .map_or(0.0, |p| p.value.eval(t)),
            Profile::Ramp { t0, t1, v0, v1 } => {
                if t <= *t0 {
                    *v0
                } else if t >= *t1 {
                    *v1
                } else {
                    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                }
            }
            Profile::Sine {
                amplitude,
                frequency,
                phase,
                offset,
            } => offset + amplitude * (std::f64::consts::TAU * frequency * t + phase).sin(),
            Profile::Table(points) => table_eval(points, t),
        }
    }
}

fn table_eval(points: &[(f64, f64)], t: f64) -> f64 {
    match points {
        [] => 0.0,
        [(_, v)] => *v,
        _ => {
            let i = points.partition_point(|(ti, _)| *ti <= t);
            if i == 0 {
                points[0].1
            } else if i == points.len() {
                points[points.len() - 1].1
            } else {
                let (ta, va) = points[i - 1];
                let (tb, vb) = points[i];
                va + (vb - va) * (t - ta) / (tb - ta)
            }
        }
    }
}

/// How the motion starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Initial {
    /// At rest, unloaded and straight as assembled.
    Straight,
    /// At rest in static equilibrium under `loads` (which are removed at
    /// t = 0⁺, i.e. the mechanism is released), optionally with one load
    /// component found so that a point reaches a target.
    Static {
        /// Loads of the preload (constant; `Profile::Constant`).
        loads: Vec<Load>,
        /// Target finding.
        find: Option<Find>,
    },
}

/// A quasi-static equilibrium path (`path { ... }`), traced from the
/// initial state with its preload held.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumPath {
    /// Loads held along the path besides the preload (constant); the swept
    /// component of a [`PathControl::Load`] is one of theirs.
    pub loads: Vec<Load>,
    /// What the path prescribes.
    pub control: PathControl,
    /// First value of the path parameter (SI: N, N·m, m or rad).
    pub from: f64,
    /// Last value of the path parameter (SI).
    pub to: f64,
    /// Most path points computed (`points`, default 400).
    pub max_points: usize,
    /// Which branch to follow past the first bifurcation (`branch`).
    pub branch: PathBranch,
}

/// The parameter of an equilibrium path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PathControl {
    /// `vary`: component `component` of the path's load `load` swept.
    Load {
        /// Index into [`EquilibriumPath::loads`].
        load: usize,
        /// The swept component.
        component: LoadComponent,
    },
    /// `drive`: a coordinate of a link end prescribed (displacement
    /// control); its reaction (force along `x`/`y`, or moment for `angle`,
    /// applied to the end) is an output.
    Drive {
        /// The driven end.
        end: LinkEnd,
        /// The driven coordinate.
        coord: Coord,
    },
}

/// Which branch a path follows past its first bifurcation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PathBranch {
    /// Stay on the branch the path started on (bifurcations are marked).
    Primary,
    /// Switch to the secondary branch (post-buckling) at the first one.
    Secondary,
}

/// Which scalar of a static load is the unknown of a target search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LoadComponent {
    /// `F_x` of a [`Load::Force`].
    Fx,
    /// `F_y` of a [`Load::Force`].
    Fy,
    /// The value of a [`Load::Torque`].
    Torque,
}

/// A coordinate of a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Coord {
    /// `x` \[m\].
    X,
    /// `y` \[m\].
    Y,
    /// Section angle `ψ` \[rad\].
    Angle,
}

/// Find one load component so that a point coordinate reaches a value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Find {
    /// Index into the static `loads`.
    pub load: usize,
    /// Which component of it is unknown (its written value is the first guess).
    pub component: LoadComponent,
    /// The link whose point is targeted.
    pub link: LinkId,
    /// Where on the link, `u ∈ [0, 1]`.
    pub u: f64,
    /// Which coordinate.
    pub coord: Coord,
    /// Target value (SI).
    pub value: f64,
}

/// Time integration scheme.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Scheme {
    /// Newmark in the paper's parametrisation: `a1 = γ_N`, `a2 = 2β`.
    /// `(1/2, 1/2)` is the trapezoidal (average acceleration) rule.
    Newmark {
        /// `a1 = γ_N`.
        a1: f64,
        /// `a2 = 2β`.
        a2: f64,
    },
    /// Chung–Hulbert generalized-α with spectral radius `ρ∞ ∈ [0, 1]` at
    /// infinite frequency.
    GeneralizedAlpha {
        /// `ρ∞`.
        rho_inf: f64,
    },
    /// Energy–momentum (discrete-gradient) scheme: mean accelerations and
    /// algorithmic internal forces that make the step conserve
    /// `K + V − W_in` exactly for the continuum-in-space problem (Simo &
    /// Tarnow 1992); second order, no numerical dissipation.
    EnergyMomentum,
}

/// Simulation and solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimSettings {
    /// Simulated duration \[s\].
    pub duration: f64,
    /// Time step `Δt` \[s\].
    pub step: f64,
    /// Time integration scheme.
    pub scheme: Scheme,
    /// Spatial intervals per link (default 20).
    pub nodes: u32,
    /// Newton tolerance on the scaled residual, ∞-norm (default `1e-10`).
    pub newton_tol: f64,
    /// Newton iteration limit per step (default 30).
    pub max_iterations: u32,
    /// How each link's ODE is integrated along `u` in the time steps
    /// (statics always use RK4).
    #[serde(default)]
    pub integrator: Integrator,
    /// Requested accuracy `REL` \[-\] (`simulate { accuracy = … }` or
    /// `--accuracy`): every probe component's max-over-time error within
    /// `REL` of its peak, with adaptive steps and `step` as the first and
    /// largest step; `None`: fixed steps of `step`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<f64>,
    /// Internal solver setting (no `.mech` syntax): collocated links in the
    /// defect form, every node's state a shooting unknown and the
    /// Hermite–Simpson defect the residual (no interval Newton), instead of
    /// the condensed form (intervals solved inside segments). A link with
    /// `segments` set keeps the condensed form, so that setting means what it
    /// says; equilibrium paths take the condensed form. Default
    /// [`defect_default`] (`CMECH_SOLVER=defect|condensed` overrides it).
    #[serde(default, skip_serializing)]
    pub defect: bool,
}

/// The default of [`SimSettings::defect`]: `true` (the defect form, 22–35 %
/// fewer instructions per step, BENCHMARKS.md phase 6), unless the
/// environment variable `CMECH_SOLVER` is `condensed` (read once, for A/B
/// measurements of the same binary).
pub fn defect_default() -> bool {
    static D: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *D.get_or_init(|| match std::env::var("CMECH_SOLVER").as_deref() {
        Ok("defect") => true,
        Ok("condensed") => false,
        _ => true,
    })
}

/// Accepted `accuracy` values \[-\]: below, the steps would need to be
/// smaller than the adaptive loop's floor; above, the error estimate's
/// asymptotic assumption (error ∝ tolerance) no longer holds.
pub const ACCURACY_RANGE: (f64, f64) = (1e-6, 0.1);

/// Spatial integrator of the time steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical RK4 with the history recorded at the nodes and Hermite
    /// midpoints: cheapest per interval, but the recorded history differs
    /// from the stage states the balance used, so the grid is raised to
    /// `4λ` intervals, and the spatial error is 10–100× collocation's on
    /// the same grid and stalls convergence at small steps
    /// (docs/energy-growth.md §7). Opt-in.
    Rk4,
    /// Hermite–Simpson collocation, the history recorded at its own stage
    /// states (default; always used by the energy–momentum scheme):
    /// converges at second order as Δt → 0; 1.7–2× the cost of RK4 per
    /// interval, on a grid floor of only `λ` intervals.
    #[default]
    Collocation,
}

/// A named output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// Name; columns are `<name>.<component>`.
    pub name: String,
    /// What it measures.
    pub kind: ProbeKind,
}

/// What a probe measures. Components in brackets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ProbeKind {
    /// Position of the point at `u` of a link \[`x`, `y`\] (m).
    Point {
        /// The link.
        link: LinkId,
        /// `u ∈ [0, 1]`.
        u: f64,
    },
    /// Section angle `ψ` at `u` \[`angle`\] (rad, unwrapped).
    Angle {
        /// The link.
        link: LinkId,
        /// `u ∈ [0, 1]`.
        u: f64,
    },
    /// Force the outside exerts on a link end \[`fx`, `fy`\] (N).
    EndForce(LinkEnd),
    /// Moment the outside exerts on a link end \[`m`\] (N·m).
    EndMoment(LinkEnd),
    /// Reaction the ground (or the joint) exerts, summed over its ends
    /// \[`fx`, `fy`, `m`\].
    JointReaction(JointId),
    /// Signed distance of the mid-span point from the chord through the
    /// link's ends, positive to the left of start→end \[`deflection`\] (m).
    MidDeflection(LinkId),
    /// Energies \[`kinetic`, `strain`, `work`, `dissipated`\] (J).
    Energy,
    /// Largest stresses along a link at one time \[`max`, `at`, `shear`\]:
    /// `max` (Pa) is the outer-fibre normal stress `|N|/A + |M| c/I`
    /// maximised along the link's cubic Hermite interpolant: at the grid
    /// nodes, the interval midpoints and the extrema of the interpolated
    /// `M` inside each interval (so an interior moment peak is found, not
    /// sampled); `at` (-) the `u ∈ [0, 1]` where it occurs (the smallest
    /// such `u` on ties), `shear` (Pa) the largest `shear_peak · |Q|/A` over
    /// the same points. `N`, `Q`, `M` as in
    /// `docs/physics.md`. Needs [`Link::fibre_distance`] and
    /// [`Link::shear_peak`] (the checker makes sure).
    Stress(LinkId),
}

impl ProbeKind {
    /// Component names in output order.
    pub fn components(&self) -> &'static [&'static str] {
        match self {
            ProbeKind::Point { .. } => &["x", "y"],
            ProbeKind::Angle { .. } => &["angle"],
            ProbeKind::EndForce(_) => &["fx", "fy"],
            ProbeKind::EndMoment(_) => &["m"],
            ProbeKind::JointReaction(_) => &["fx", "fy", "m"],
            ProbeKind::MidDeflection(_) => &["deflection"],
            ProbeKind::Energy => &["kinetic", "strain", "work", "dissipated"],
            ProbeKind::Stress(_) => &["max", "at", "shear"],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_slider_crank_torque_profile() {
        // M(t) of the paper's Example I, Table 4 text.
        let e = |a: Expr| a;
        let t = || Box::new(Expr::T);
        let n = |x: f64| Box::new(Expr::Num(x));
        let p = Profile::Piecewise(vec![
            Piece {
                from: 0.0,
                to: 0.5,
                value: e(Expr::Mul(n(0.02), t())),
            },
            Piece {
                from: 0.5,
                to: 0.7,
                value: Expr::Num(0.01),
            },
            Piece {
                from: 0.7,
                to: 1.2,
                value: Expr::Sub(
                    n(0.01),
                    Box::new(Expr::Mul(n(0.02), Box::new(Expr::Sub(t(), n(0.7))))),
                ),
            },
            Piece {
                from: 1.2,
                to: f64::INFINITY,
                value: Expr::Num(0.0),
            },
        ]);
        approx::assert_abs_diff_eq!(p.eval(0.25), 0.005, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(p.eval(0.6), 0.01, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(p.eval(0.95), 0.005, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(p.eval(1.5), 0.0, epsilon = 1e-15);
    }

    #[test]
    fn table_interpolates_and_clamps() {
        let p = Profile::Table(vec![(0.0, 0.0), (1.0, 2.0), (3.0, 0.0)]);
        approx::assert_abs_diff_eq!(p.eval(-1.0), 0.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(p.eval(0.5), 1.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(p.eval(2.0), 1.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(p.eval(9.0), 0.0, epsilon = 1e-15);
    }
}

/// Where a compiled entry (an unknown, a residual, a failure) came from, so
/// the front end's span table can point at the declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Origin {
    /// A link declaration.
    Link(LinkId),
    /// A joint (or ground) declaration.
    Joint(JointId),
    /// A load (input) declaration, index into [`Mechanism::loads`].
    Load(usize),
    /// A probe, index into [`Mechanism::probes`].
    Probe(usize),
    /// The `initial` block.
    Initial,
    /// The `simulate` block.
    Simulate,
}
