//! One planar, geometrically exact link: constitutive relations, the
//! spatial ODE in `u = s/L`, RK4 on a fixed grid with the exact derivative
//! of the discrete map (sensitivities), and cubic Hermite recovery.
//!
//! Stage: numerics. Imports nothing from the rest of the crate.
//!
//! State `q = (ψ, M, h, v, x, y)` (see `docs/physics.md`):
//!
//! | symbol | meaning | unit |
//! |---|---|---|
//! | `ψ` | section angle | rad |
//! | `M = EI ψ_s` | internal bending moment | N·m |
//! | `h, v` | internal force `F` (part beyond `s` on `[0, s]`) | N |
//! | `x, y` | centre line | m |
//! | `γ` | shear angle, `θ = ψ + γ` the tangent angle | rad |
//! | `ε` | axial strain | - |
//!
//! ODE (`()' = d/du`): `ψ' = L M/EI`, `x' = L(1+ε)cos θ`, `y' = L(1+ε)sin θ`,
//! `h' = L (k (x − r_x) − b_x)`, `v' = L (k (y − r_y) − b_y)`,
//! `M' = L(−(1+ε)Q + k_ψ ψ − b_ψ)` with `Q = v cos θ − h sin θ`. The affine
//! inertia terms are the force densities `X` the time scheme produces
//! ([`crate::numerics::scheme`]), written about a reference field `r(u)`
//! (the scheme's predicted position `d/c`); in statics `k = 0`, `r = 0` and
//! `b` is the weight.
//!
//! The integration runs in the displacement from the reference, `ξ = x − r`
//! (`ξ' = x' − r'`): the inertia coefficient `k = ρA c` grows like `1/Δt²`,
//! and `k·x` with `x = O(L)` as the RK4 source would cost both roundoff
//! (`k L ε_mach`) and accuracy (the stiff source makes RK4's error scale with
//! `(λ Δu)⁴` instead of `Δu⁴`). Nodes still report absolute `x, y`.
//!
//! The energy–momentum scheme replaces the constitutive relations by their
//! discrete-gradient form ([`Section::em_strain`], [`Section::rhs_em`]),
//! which needs the previous step's fields at each evaluation point, and
//! integrates by Hermite–Simpson collocation ([`collocate`]) instead of RK4.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

mod collocation;
mod defect;
mod em;
mod rk4;
mod strain;
#[cfg(test)]
mod tests;

pub use collocation::collocate;
pub use defect::{defect, defect_end, DefectCarry};
pub use em::{EmStrain, Prev};
pub use rk4::integrate;
pub use strain::Strain;

/// Number of state components.
pub const NQ: usize = 6;
/// Index of `ψ` in a [`State`].
pub const PSI: usize = 0;
/// Index of `M`.
pub const MOM: usize = 1;
/// Index of `h`.
pub const H: usize = 2;
/// Index of `v`.
pub const V: usize = 3;
/// Index of `x`.
pub const X: usize = 4;
/// Index of `y`.
pub const Y: usize = 5;

/// `(ψ, M, h, v, x, y)` in SI.
pub type State = [f64; NQ];
/// Sensitivity matrix stored by columns: `phi[c][i] = ∂q_i/∂p_c`.
pub type Sens = [[f64; NQ]; NQ];

/// Identity sensitivity.
pub const IDENTITY: Sens = {
    let mut m = [[0.0; NQ]; NQ];
    let mut i = 0;
    while i < NQ {
        m[i][i] = 1.0;
        i += 1;
    }
    m
};

/// Stiffness data of one link, as the ODE needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Undeformed length `L` \[m\].
    pub length: f64,
    /// Bending stiffness `EI` \[N·m²\].
    pub ei: f64,
    /// Axial stiffness `EA` \[N\]; `None` for an inextensible link.
    pub ea: Option<f64>,
    /// Shear stiffness `κGA` \[N\]; `None` for a shear-rigid link.
    pub kga: Option<f64>,
    /// Rigid link: `ψ' = 0`, `ε = γ = 0`.
    pub rigid: bool,
}

/// Why a point of the ODE could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BeamError {
    /// `|F|` is no longer small against `κGA` (or `EA`): the shear/axial
    /// relation may lose its unique root.
    #[error("internal force {force:.3e} N too large against the shear/axial stiffness {stiffness:.3e} N")]
    Overload {
        /// `|F|` \[N\].
        force: f64,
        /// `κGA` or `EA` \[N\].
        stiffness: f64,
    },
    /// A NaN or infinity appeared.
    #[error("non-finite value in the link state")]
    NonFinite,
    /// The implicit (collocation) interval equations did not converge.
    #[error("the collocation equations of an interval did not converge")]
    Collocation,
}

/// Source terms at one RK4 stage: `(b_x, b_y, b_ψ, r'_x, r'_y)` (force
/// densities \[N/m\], moment density \[N\], reference slopes \[m\]).
pub type Pt = [f64; 5];

/// RK4 stages per interval; every stage is an evaluation point with its own
/// time history (stages 2 and 3 share `u` but not their state).
pub const STAGES: usize = 4;

/// Per-link inertia coefficients `(k_xy, k_ψ)`, the stage sources and the
/// reference position at the nodes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Forcing {
    /// `(ρA c, ρI c)`: force (moment) density per unit displacement
    /// (rotation) \[N/m², N\].
    pub k: [f64; 2],
    /// Sources per stage: `STAGES · n` entries for `n` intervals.
    pub b: Vec<Pt>,
    /// Reference position `r = (r_x, r_y)` \[m\] at the `n + 1` nodes.
    pub r: Vec<[f64; 2]>,
    /// Energy–momentum scheme: the previous step's fields per stage
    /// (`STAGES · n`); empty for the other schemes.
    pub prev: Vec<Prev>,
    /// Integrate by Hermite–Simpson collocation ([`integrate`]) instead of
    /// classical RK4.
    pub collocation: bool,
}

/// Values computed at one node by an integration, and the stages of the
/// interval that starts there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// State (absolute `x, y`).
    pub q: State,
    /// `q'` (the ODE right-hand side, absolute slopes).
    pub f: State,
    /// `∂q/∂q_start` of the segment the node belongs to (column-major:
    /// `phi[c][i] = ∂q_i/∂q_start_c`); at the end of a [`defect`]
    /// interval row-major, `phi[i][c]`, as the Jacobian's rows read it.
    pub phi: Sens,
    /// `∂q'/∂q_start` (column-major); at the end of a [`defect`] interval
    /// `∂q/∂q_next`, the derivative by the next segment's start, row-major.
    pub dphi: Sens,
    /// Stage states of the following interval, in displacement form
    /// (`x, y` are `ξ = x − r`).
    pub sq: [State; STAGES],
    /// Absolute slopes `(x', y')` at the stages.
    pub ss: [[f64; 2]; STAGES],
    /// [`collocate`]: `∂q_{j+1}/∂q_j` of the interval that starts here (from
    /// the last evaluation with sensitivities).
    pub step: Sens,
    /// [`collocate`] solved the interval that starts here (`sq[0]`,
    /// `sq[3]` are its start and end): the next evaluation starts its
    /// Newton from them.
    pub warm: bool,
}

impl Default for Node {
    fn default() -> Self {
        Node {
            q: [0.0; NQ],
            f: [0.0; NQ],
            phi: [[0.0; NQ]; NQ],
            dphi: [[0.0; NQ]; NQ],
            sq: [[0.0; NQ]; STAGES],
            ss: [[0.0; 2]; STAGES],
            step: IDENTITY,
            warm: false,
        }
    }
}

/// Cubic Hermite weights on an interval of length `du` at fraction `t ∈ [0,
/// 1]`: value = `w0 q0 + w1 q1 + du (d0 f0 + d1 f1)`.
pub fn hermite_weights(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        -2.0 * t3 + 3.0 * t2,
        t3 - 2.0 * t2 + t,
        t3 - t2,
    ]
}

/// Hermite interpolation of a state between two nodes.
pub fn hermite(a: &Node, b: &Node, du: f64, t: f64) -> State {
    let w = hermite_weights(t);
    let mut r = [0.0; NQ];
    for i in 0..NQ {
        r[i] = w[0] * a.q[i] + w[1] * b.q[i] + du * (w[2] * a.f[i] + w[3] * b.f[i]);
    }
    r
}
