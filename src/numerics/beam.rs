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

/// Strains at a point and their derivatives with respect to `(ψ, h, v)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strain {
    /// Shear angle `γ` \[rad\].
    pub gamma: f64,
    /// Axial strain `ε` \[-\].
    pub eps: f64,
    /// `∂γ/∂(ψ, h, v)`.
    pub dgamma: [f64; 3],
    /// `∂ε/∂(ψ, h, v)` (total, through `γ` too).
    pub deps: [f64; 3],
    /// `sin θ`, `θ = ψ + γ`.
    pub sin_t: f64,
    /// `cos θ`.
    pub cos_t: f64,
}

/// Largest `|F|/EA` accepted (80 % axial strain: far outside the model).
const OVERLOAD: f64 = 0.8;

/// Smallest accepted lower bound of `∂g/∂γ` of the shear relation, as a
/// fraction of `κGA` (uniqueness of the root).
const SHEAR_MARGIN: f64 = 0.05;

impl Section {
    /// Shear angle and axial strain from `(ψ, h, v)`, with their derivatives
    /// (implicit function theorem on `κGA γ = (1+ε(θ)) Q(θ)`).
    pub fn strain(&self, psi: f64, h: f64, v: f64) -> Result<Strain, BeamError> {
        if self.rigid {
            let (sin_t, cos_t) = psi.sin_cos();
            return Ok(Strain {
                gamma: 0.0,
                eps: 0.0,
                dgamma: [0.0; 3],
                deps: [0.0; 3],
                sin_t,
                cos_t,
            });
        }
        let f = (h * h + v * v).sqrt();
        if !f.is_finite() || !psi.is_finite() {
            return Err(BeamError::NonFinite);
        }
        let inv_ea = match self.ea {
            Some(ea) => {
                if f > OVERLOAD * ea {
                    return Err(BeamError::Overload {
                        force: f,
                        stiffness: ea,
                    });
                }
                1.0 / ea
            }
            None => 0.0,
        };
        match self.kga {
            None => {
                let (s, c) = psi.sin_cos();
                let n = h * c + v * s;
                let q = v * c - h * s;
                Ok(Strain {
                    gamma: 0.0,
                    eps: n * inv_ea,
                    dgamma: [0.0; 3],
                    deps: [q * inv_ea, c * inv_ea, s * inv_ea],
                    sin_t: s,
                    cos_t: c,
                })
            }
            Some(kga) => {
                // g'(γ) = κGA − Q²/EA + (1+N/EA) N ≥ κGA − F²/EA − (1+F/EA) F:
                // the root is unique while this bound stays positive; stop
                // when it falls below 5 % of κGA (|F| → κGA)
                let margin = kga - f * f * inv_ea - (1.0 + f * inv_ea) * f;
                if margin < SHEAR_MARGIN * kga {
                    return Err(BeamError::Overload {
                        force: f,
                        stiffness: kga,
                    });
                }
                let (s0, c0) = psi.sin_cos();
                let (gamma, s, c, n, q) = shear_root(s0, c0, h, v, kga, inv_ea, f);
                let e = 1.0 + n * inv_ea;
                // g = κGA γ − e Q
                let g_gamma = kga - q * q * inv_ea + e * n;
                let g_psi = g_gamma - kga;
                let g_h = -c * inv_ea * q + e * s;
                let g_v = -s * inv_ea * q - e * c;
                let inv_g = -1.0 / g_gamma;
                let dgamma = [g_psi * inv_g, g_h * inv_g, g_v * inv_g];
                let deps = [
                    q * inv_ea * (1.0 + dgamma[0]),
                    (c + q * dgamma[1]) * inv_ea,
                    (s + q * dgamma[2]) * inv_ea,
                ];
                Ok(Strain {
                    gamma,
                    eps: n * inv_ea,
                    dgamma,
                    deps,
                    sin_t: s,
                    cos_t: c,
                })
            }
        }
    }

    /// Right-hand side `f(q)` of the ODE in `u`, with inertia `k = (k_xy,
    /// k_ψ)` and history `b = (b_x, b_y, b_ψ)` at this point.
    pub fn rhs(&self, q: &State, k: [f64; 2], b: Pt) -> Result<State, BeamError> {
        let st = self.strain(q[PSI], q[H], q[V])?;
        Ok(self.rhs_with(q, k, b, &st))
    }

    fn rhs_with(&self, q: &State, k: [f64; 2], b: Pt, st: &Strain) -> State {
        let l = self.length;
        let (s, c) = (st.sin_t, st.cos_t);
        let e1 = 1.0 + st.eps;
        let qq = q[V] * c - q[H] * s;
        [
            if self.rigid {
                0.0
            } else {
                l * q[MOM] / self.ei
            },
            l * (-e1 * qq + k[1] * q[PSI] - b[2]),
            l * (k[0] * q[X] - b[0]),
            l * (k[0] * q[Y] - b[1]),
            l * e1 * c - b[3],
            l * e1 * s - b[4],
        ]
    }

    /// Tangent `(x', y') = L(1+ε)(cos θ, sin θ)` of the centre line in `u`.
    pub fn slope(&self, q: &State) -> Result<[f64; 2], BeamError> {
        let st = self.strain(q[PSI], q[H], q[V])?;
        let (s, c) = (st.sin_t, st.cos_t);
        let l = self.length * (1.0 + st.eps);
        Ok([l * c, l * s])
    }

    /// `f(q)` and `J(q)·dq` for every column of `dq`.
    pub fn rhs_tangent(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        dq: &Sens,
        df: &mut Sens,
    ) -> Result<State, BeamError> {
        let st = self.strain(q[PSI], q[H], q[V])?;
        let f = self.rhs_with(q, k, b, &st);
        let l = self.length;
        let (s, c) = (st.sin_t, st.cos_t);
        let e1 = 1.0 + st.eps;
        let n = q[H] * c + q[V] * s;
        let qq = q[V] * c - q[H] * s;
        // θ and ε as functions of (ψ, h, v)
        let th_d = [1.0 + st.dgamma[0], st.dgamma[1], st.dgamma[2]];
        let ei_inv = if self.rigid { 0.0 } else { l / self.ei };
        for (col, out) in dq.iter().zip(df.iter_mut()) {
            let dth = th_d[0] * col[PSI] + th_d[1] * col[H] + th_d[2] * col[V];
            let de = st.deps[0] * col[PSI] + st.deps[1] * col[H] + st.deps[2] * col[V];
            let dqq = -n * dth - s * col[H] + c * col[V];
            out[PSI] = ei_inv * col[MOM];
            out[MOM] = l * (-(de * qq + e1 * dqq) + k[1] * col[PSI]);
            out[H] = l * k[0] * col[X];
            out[V] = l * k[0] * col[Y];
            out[X] = l * (c * de - e1 * s * dth);
            out[Y] = l * (s * de + e1 * c * dth);
        }
        Ok(f)
    }
}

/// Fields of the previous time step at one evaluation point, as the
/// energy–momentum scheme needs them (see [`Section::em_strain`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prev {
    /// Curvature `κ₀ = ψ_s` \[1/m\].
    pub kappa: f64,
    /// Axial strain `ε₀` \[-\].
    pub eps: f64,
    /// Tangent angle `θ₀` \[rad\] (continuous in time, not wrapped).
    pub theta: f64,
    /// Shear angle `γ₀ = θ₀ − ψ₀` \[rad\].
    pub gamma: f64,
    /// `(sin θ₀, cos θ₀)`, computed once per step by [`Prev::new`] (every
    /// evaluation of the point rotates from them).
    pub sc_theta: (f64, f64),
}

impl Prev {
    /// Previous fields from `κ₀` \[1/m\], `ε₀`, `θ₀` \[rad\], `γ₀` \[rad\].
    pub fn new(kappa: f64, eps: f64, theta: f64, gamma: f64) -> Prev {
        Prev {
            kappa,
            eps,
            theta,
            gamma,
            sc_theta: theta.sin_cos(),
        }
    }
}

impl Default for Prev {
    fn default() -> Self {
        Prev::new(0.0, 0.0, 0.0, 0.0)
    }
}

/// New strains of the energy–momentum step at one point and the
/// algorithmic shear couple, with derivatives with respect to `(ψ₁, h, v)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmStrain {
    /// Tangent angle `θ₁` \[rad\].
    pub theta: f64,
    /// Axial strain `ε₁` \[-\].
    pub eps: f64,
    /// `T = ρ̄ sinc(δ/2) (F·n_m)` \[N\]: the algorithmic `κGA γ̄` (the
    /// shear force couple in the moment balance, `→ (1+ε)Q` as `δ → 0`).
    pub couple: f64,
    /// `∂θ₁/∂(ψ, h, v)`.
    pub dtheta: [f64; 3],
    /// `∂ε₁/∂(ψ, h, v)`.
    pub deps: [f64; 3],
    /// `∂T/∂(ψ, h, v)`.
    pub dcouple: [f64; 3],
    /// `sin θ₁`.
    pub sin_t: f64,
    /// `cos θ₁`.
    pub cos_t: f64,
}

/// `sin x / x` and its derivative `d/dx` from `(sin x, cos x)`, by Taylor
/// series near 0 (|x| < 0.1: truncation below 3e-18).
fn sinc(x: f64, s: f64, c: f64) -> (f64, f64) {
    if x.abs() < 0.1 {
        let x2 = x * x;
        (
            1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0))),
            x * (-1.0 / 3.0 + x2 * (1.0 / 30.0 - x2 * (1.0 / 840.0 - x2 / 45360.0))),
        )
    } else {
        (s / x, (x * c - s) / (x * x))
    }
}

/// The energy–momentum quantities at a trial `θ₁` (fixed `h, v`):
/// `T`, `ε₁`, `∂T/∂(θ₁, h, v)`, `∂ε₁/∂(θ₁, h, v)`, and `sin`, `cos` of
/// `θ_m` and `δ/2`.
#[derive(Debug, Clone, Copy)]
struct EmTrial {
    t: f64,
    eps: f64,
    dt: [f64; 3],
    de: [f64; 3],
    sm: f64,
    cm: f64,
    sd: f64,
    cd: f64,
}

impl EmTrial {
    /// The trial at `θ₁ + d` for a step `|d| ≤ SHEAR_CORRECTION_MAX`, to
    /// first order: values and `sin`, `cos` exact to `O(d²) ≤ 1e-18`
    /// (relative), the derivatives those at `θ₁` (`O(d)` off).
    fn advance(self, d: f64) -> EmTrial {
        let h = 0.5 * d;
        EmTrial {
            t: self.t + self.dt[0] * d,
            eps: self.eps + self.de[0] * d,
            sm: self.sm + h * self.cm,
            cm: self.cm - h * self.sm,
            sd: self.sd + h * self.cd,
            cd: self.cd - h * self.sd,
            ..self
        }
    }
}

impl Section {
    /// `sc0 = (sin θ₀, cos θ₀)`: `θ_m = θ₀ + δ/2` by rotation, one
    /// (small-angle) `sin_cos` per trial.
    fn em_trial(
        &self,
        th1: f64,
        h: f64,
        v: f64,
        p: &Prev,
        inv_ea: f64,
        sc0: (f64, f64),
    ) -> EmTrial {
        let x = 0.5 * (th1 - p.theta);
        let (sd, cd) = small_sin_cos(x);
        let (sm, cm) = (sc0.0 * cd + sc0.1 * sd, sc0.1 * cd - sc0.0 * sd);
        let (sc, dsc) = sinc(x, sd, cd);
        let nm = h * cm + v * sm;
        let qm = v * cm - h * sm;
        // ρ̄ = 1 + (ε₀ + ε₁)/2 = 1 + cos(δ/2) N_m / EA
        let rho = 1.0 + cd * nm * inv_ea;
        let eps = if inv_ea == 0.0 {
            0.0
        } else {
            2.0 * cd * nm * inv_ea - p.eps
        };
        let r_th = (-0.5 * sd * nm + 0.5 * cd * qm) * inv_ea;
        let r_h = cd * cm * inv_ea;
        let r_v = cd * sm * inv_ea;
        let t = rho * sc * qm;
        EmTrial {
            t,
            eps,
            dt: [
                r_th * sc * qm + rho * 0.5 * dsc * qm - 0.5 * rho * sc * nm,
                r_h * sc * qm - rho * sc * sm,
                r_v * sc * qm + rho * sc * cm,
            ],
            de: [2.0 * r_th, 2.0 * r_h, 2.0 * r_v],
            sm,
            cm,
            sd,
            cd,
        }
    }

    /// New tangent angle and axial strain of the energy–momentum step from
    /// `(ψ₁, h, v)` and the previous fields `p`, with the algorithmic shear
    /// couple `T`: with `δ = θ₁ − θ₀`, `θ_m = (θ₀ + θ₁)/2` and `F·t_m`,
    /// `F·n_m` the force components along and across the mean direction,
    /// `ε₁ = 2 cos(δ/2) (F·t_m)/EA − ε₀` (extensible), and `θ₁` the root of
    /// `κGA (γ₀ + θ₁ − ψ₁)/2 = ρ̄ sinc(δ/2) (F·n_m)` (shearable; `θ₁ = ψ₁`
    /// shear-rigid or rigid), bracketed in `|γ₁ + γ₀| ≤ 2(1+|F|/EA)|F|/κGA`.
    /// Then `ΔW = M Δκ + F·Δr_s − T Δψ` exactly for `M = EI κ̄`.
    pub fn em_strain(&self, psi: f64, h: f64, v: f64, p: &Prev) -> Result<EmStrain, BeamError> {
        let f = (h * h + v * v).sqrt();
        if !f.is_finite() || !psi.is_finite() {
            return Err(BeamError::NonFinite);
        }
        let inv_ea = match (self.rigid, self.ea) {
            (false, Some(ea)) => {
                if f > OVERLOAD * ea {
                    return Err(BeamError::Overload {
                        force: f,
                        stiffness: ea,
                    });
                }
                1.0 / ea
            }
            _ => 0.0,
        };
        let sc0 = p.sc_theta;
        let (th1, dtheta, tr) = match (self.rigid, self.kga) {
            (false, Some(kga)) => {
                let margin = kga - f * f * inv_ea - (1.0 + f * inv_ea) * f;
                if margin < SHEAR_MARGIN * kga {
                    return Err(BeamError::Overload {
                        force: f,
                        stiffness: kga,
                    });
                }
                let (gamma, last) = self.em_shear(psi, h, v, p, kga, inv_ea, f, sc0);
                let th1 = psi + gamma;
                let tr = match last {
                    Some(tr) => tr,
                    None => self.em_trial(th1, h, v, p, inv_ea, sc0),
                };
                // g = κGA (γ₀ + θ₁ − ψ)/2 − T(θ₁, h, v)
                let g_th = 0.5 * kga - tr.dt[0];
                if g_th.is_nan() || g_th <= SHEAR_MARGIN * 0.5 * kga {
                    return Err(BeamError::Overload {
                        force: f,
                        stiffness: kga,
                    });
                }
                let inv = 1.0 / g_th;
                (th1, [0.5 * kga * inv, tr.dt[1] * inv, tr.dt[2] * inv], tr)
            }
            _ => (
                psi,
                [1.0, 0.0, 0.0],
                self.em_trial(psi, h, v, p, inv_ea, sc0),
            ),
        };
        let total = |d: &[f64; 3]| {
            [
                d[0] * dtheta[0],
                d[1] + d[0] * dtheta[1],
                d[2] + d[0] * dtheta[2],
            ]
        };
        // θ₁ = θ_m + δ/2
        let (sin_t, cos_t) = (tr.sm * tr.cd + tr.cm * tr.sd, tr.cm * tr.cd - tr.sm * tr.sd);
        Ok(EmStrain {
            theta: th1,
            eps: tr.eps,
            couple: tr.t,
            dtheta,
            deps: total(&tr.de),
            dcouple: total(&tr.dt),
            sin_t,
            cos_t,
        })
    }

    /// Root `γ₁ = θ₁ − ψ₁` of the energy–momentum shear relation, by Newton
    /// safeguarded with bisection in its bracket (as [`solve_shear`]), with
    /// the trial at the root when the last step was a converged Newton step
    /// (see [`EmTrial::advance`]).
    #[allow(clippy::too_many_arguments)]
    fn em_shear(
        &self,
        psi: f64,
        h: f64,
        v: f64,
        p: &Prev,
        kga: f64,
        inv_ea: f64,
        f: f64,
        sc0: (f64, f64),
    ) -> (f64, Option<EmTrial>) {
        let bound = 2.0 * (1.0 + f * inv_ea) * f / kga;
        let centre = -p.gamma;
        if bound == 0.0 {
            return (centre, None);
        }
        let x = p.gamma.clamp(centre - bound, centre + bound);
        // as in shear_root: a Newton step below SHEAR_CORRECTION_MAX leaves
        // an error |g''/2g'| step² below roundoff (here g' ≥ κGA/40 under
        // the guards and |g''| ≲ 2|F|), and the trial follows the step to
        // the same order
        let root = safeguarded_newton(
            centre - bound,
            centre + bound,
            x,
            SHEAR_CORRECTION_MAX,
            bound,
            |x| {
                let tr = self.em_trial(psi + x, h, v, p, inv_ea, sc0);
                (0.5 * kga * (p.gamma + x) - tr.t, 0.5 * kga - tr.dt[0], tr)
            },
        );
        match root {
            Root::Exact(x, tr) => (x, Some(tr)),
            Root::Converged { x, step, last } => (x, Some(last.advance(step))),
            Root::Bracketed(x) => (x, None),
        }
    }

    /// Energy–momentum right-hand side at a point with previous fields `p`:
    /// `ψ' = L(2M/EI − κ₀)`, `M' = L(−T + k_ψ ψ − b_ψ)`, `x' = L(1+ε₁) cos θ₁`,
    /// `y' = L(1+ε₁) sin θ₁`, `h', v'` as in [`Section::rhs`].
    pub fn rhs_em(&self, q: &State, k: [f64; 2], b: Pt, p: &Prev) -> Result<State, BeamError> {
        let st = self.em_strain(q[PSI], q[H], q[V], p)?;
        Ok(self.rhs_em_with(q, k, b, p, &st))
    }

    fn rhs_em_with(&self, q: &State, k: [f64; 2], b: Pt, p: &Prev, st: &EmStrain) -> State {
        let l = self.length;
        let e1 = 1.0 + st.eps;
        [
            if self.rigid {
                0.0
            } else {
                l * (2.0 * q[MOM] / self.ei - p.kappa)
            },
            l * (-st.couple + k[1] * q[PSI] - b[2]),
            l * (k[0] * q[X] - b[0]),
            l * (k[0] * q[Y] - b[1]),
            l * e1 * st.cos_t - b[3],
            l * e1 * st.sin_t - b[4],
        ]
    }

    /// [`Section::rhs_em`] and its Jacobian applied to every column of `dq`.
    pub fn rhs_em_tangent(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        p: &Prev,
        dq: &Sens,
        df: &mut Sens,
    ) -> Result<State, BeamError> {
        let st = self.em_strain(q[PSI], q[H], q[V], p)?;
        let f = self.rhs_em_with(q, k, b, p, &st);
        let l = self.length;
        let (s, c) = (st.sin_t, st.cos_t);
        let e1 = 1.0 + st.eps;
        let ei_inv = if self.rigid { 0.0 } else { 2.0 * l / self.ei };
        let dot = |d: &[f64; 3], col: &State| d[0] * col[PSI] + d[1] * col[H] + d[2] * col[V];
        for (col, out) in dq.iter().zip(df.iter_mut()) {
            let dth = dot(&st.dtheta, col);
            let de = dot(&st.deps, col);
            out[PSI] = ei_inv * col[MOM];
            out[MOM] = l * (-dot(&st.dcouple, col) + k[1] * col[PSI]);
            out[H] = l * k[0] * col[X];
            out[V] = l * k[0] * col[Y];
            out[X] = l * (c * de - e1 * s * dth);
            out[Y] = l * (s * de + e1 * c * dth);
        }
        Ok(f)
    }

    /// `f(q)` of the scheme in use: [`Section::rhs_em`] with previous
    /// fields, else [`Section::rhs`].
    fn eval(&self, q: &State, k: [f64; 2], b: Pt, p: Option<&Prev>) -> Result<State, BeamError> {
        match p {
            Some(p) => self.rhs_em(q, k, b, p),
            None => self.rhs(q, k, b),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn eval_tangent(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        p: Option<&Prev>,
        dq: &Sens,
        df: &mut Sens,
    ) -> Result<State, BeamError> {
        match p {
            Some(p) => self.rhs_em_tangent(q, k, b, p, dq, df),
            None => self.rhs_tangent(q, k, b, dq, df),
        }
    }
}

/// Largest Newton correction of [`shear_root`] taken as converged \[rad\]:
/// the error left is `|g''/2g'| δ²` with `g'' = Q (e + 3N/EA)`, and
/// `|g''/g'| ≤ 20 (1 + 4F/EA) F/κGA ≤ 84` under the overload guards, so
/// at most 4.2e-17 rad — below the roundoff of `θ = ψ + γ`.
const SHEAR_CORRECTION_MAX: f64 = 1e-9;

/// Shear angle `γ` with `sin θ`, `cos θ`, `N(θ)`, `Q(θ)` at `θ = ψ + γ`.
///
/// The root of `g(γ) = κGA γ − (1 + N/EA) Q` is linearised at `γ = 0`
/// (closed form, no trig: `N`, `Q` rotate with `γ` as `N = N₀ cos γ +
/// Q₀ sin γ`, `Q = Q₀ cos γ − N₀ sin γ`) and corrected by one Newton step;
/// when that correction is below [`SHEAR_CORRECTION_MAX`] the result is
/// converged (quadratic convergence) and the final rotation by the
/// correction is exact to `δ² ≤ 1e-18`. Otherwise (large shear) the
/// bracketed iteration [`solve_shear`] decides.
fn shear_root(
    s0: f64,
    c0: f64,
    h: f64,
    v: f64,
    kga: f64,
    inv_ea: f64,
    f: f64,
) -> (f64, f64, f64, f64, f64) {
    let n0 = h * c0 + v * s0;
    let q0 = v * c0 - h * s0;
    let e0 = 1.0 + n0 * inv_ea;
    let g1 = e0 * q0 / (kga - q0 * q0 * inv_ea + e0 * n0);
    let bound = (1.0 + f * inv_ea) * f / kga;
    if g1.abs() < 1e-2 && g1.abs() <= bound {
        let (sg, cg) = small_sin_cos(g1);
        let n1 = n0 * cg + q0 * sg;
        let q1 = q0 * cg - n0 * sg;
        let e1 = 1.0 + n1 * inv_ea;
        let d = kga - q1 * q1 * inv_ea + e1 * n1;
        let delta = (e1 * q1 - kga * g1) / d;
        if delta.abs() <= SHEAR_CORRECTION_MAX && d > 0.0 {
            let (sg, cg) = (sg + delta * cg, cg - delta * sg);
            return (
                g1 + delta,
                s0 * cg + c0 * sg,
                c0 * cg - s0 * sg,
                n1 + delta * q1,
                q1 - delta * n1,
            );
        }
    }
    let gamma = solve_shear(s0, c0, h, v, kga, inv_ea, f);
    let (sg, cg) = small_sin_cos(gamma);
    let (s, c) = (s0 * cg + c0 * sg, c0 * cg - s0 * sg);
    (gamma, s, c, h * c + v * s, v * c - h * s)
}

/// Root of `κGA γ − (1 + N(θ)/EA) Q(θ) = 0`, `θ = ψ + γ`, by Newton
/// safeguarded with bisection inside the bracket `|γ| ≤ (1+|F|/EA)|F|/κGA`.
fn solve_shear(s0: f64, c0: f64, h: f64, v: f64, kga: f64, inv_ea: f64, f: f64) -> f64 {
    let bound = (1.0 + f * inv_ea) * f / kga;
    if bound == 0.0 {
        return 0.0;
    }
    // sin/cos of ψ + γ from those of ψ (one trig call per point)
    let g = |gamma: f64| {
        let (sg, cg) = small_sin_cos(gamma);
        let (s, c) = (s0 * cg + c0 * sg, c0 * cg - s0 * sg);
        let n = h * c + v * s;
        let q = v * c - h * s;
        let e = 1.0 + n * inv_ea;
        (kga * gamma - e * q, kga - q * q * inv_ea + e * n)
    };
    let (g0, _) = g(0.0);
    let x = (-g0 / kga).clamp(-bound, bound);
    // a Newton step below 1e-8·bound leaves an error ~ step²/bound
    // (quadratic convergence, g'' ~ g'/bound): below roundoff, stop without
    // another evaluation
    match safeguarded_newton(-bound, bound, x, 1e-8 * bound, bound, |x| {
        let (gx, dg) = g(x);
        (gx, dg, ())
    }) {
        Root::Exact(x, ()) | Root::Converged { x, .. } | Root::Bracketed(x) => x,
    }
}

/// How [`safeguarded_newton`] ended.
enum Root<T> {
    /// `g(x) = 0` exactly, with that evaluation's extra data.
    Exact(f64, T),
    /// A Newton step of at most the tolerance: the new `x`, the `step` that
    /// led there from the last evaluation, and that evaluation's data.
    Converged { x: f64, step: f64, last: T },
    /// The bracket shrank to roundoff (or 100 iterations ran out).
    Bracketed(f64),
}

/// Root of an increasing `g` inside `[lo, hi]` from `x` by Newton,
/// safeguarded with bisection (a step leaving the bracket, or a
/// non-positive or NaN slope, bisects); `g(x) = (g, g', extra)`. Stops on
/// a Newton step of at most `step_tol` (callers bound the error it leaves)
/// or when the bracket is below `4ε·scale`.
fn safeguarded_newton<T>(
    mut lo: f64,
    mut hi: f64,
    mut x: f64,
    step_tol: f64,
    scale: f64,
    mut g: impl FnMut(f64) -> (f64, f64, T),
) -> Root<T> {
    for _ in 0..100 {
        let (gx, dg, extra) = g(x);
        if gx == 0.0 {
            return Root::Exact(x, extra);
        }
        if gx > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let mut next = x - gx / dg;
        let mut newton = true;
        if dg.is_nan() || dg <= 0.0 || next.is_nan() || next <= lo || next >= hi {
            next = 0.5 * (lo + hi);
            newton = false;
        }
        let step = next - x;
        x = next;
        if newton && step.abs() <= step_tol {
            return Root::Converged {
                x,
                step,
                last: extra,
            };
        }
        if hi - lo <= 4.0 * f64::EPSILON * scale {
            break;
        }
    }
    Root::Bracketed(x)
}

/// `(sin γ, cos γ)`, by Taylor series for the small shear angles of
/// practice (|γ| < 1e-2: truncation below 1e-18), else the library call.
fn small_sin_cos(g: f64) -> (f64, f64) {
    // reciprocals as constants: the compiler keeps a division by a literal
    // (it is not exact), and six of them showed as the hottest lines of
    // the shear relation (4 % of the slider-crank's run time)
    const S3: f64 = 1.0 / 6.0;
    const S5: f64 = 1.0 / 20.0;
    const S7: f64 = 1.0 / 42.0;
    const C4: f64 = 1.0 / 12.0;
    const C6: f64 = 1.0 / 30.0;
    if g.abs() < 1e-2 {
        let g2 = g * g;
        (
            g * (1.0 - g2 * S3 * (1.0 - g2 * S5 * (1.0 - g2 * S7))),
            1.0 - g2 * 0.5 * (1.0 - g2 * C4 * (1.0 - g2 * C6)),
        )
    } else {
        g.sin_cos()
    }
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
    /// `∂q/∂q_start` of the segment the node belongs to.
    pub phi: Sens,
    /// `∂q'/∂q_start`.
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

fn axpy(q: &State, a: f64, k: &State) -> State {
    let mut r = *q;
    for i in 0..NQ {
        r[i] += a * k[i];
    }
    r
}

fn axpy_s(q: &Sens, a: f64, k: &Sens) -> Sens {
    let mut r = *q;
    for c in 0..NQ {
        for i in 0..NQ {
            r[c][i] += a * k[c][i];
        }
    }
    r
}

/// Integrate one segment by classical RK4 with `n` intervals of size `du`
/// from `q0` (absolute), writing node data into `nodes[0..=n]` (node 0 is
/// the start), with stage sources `b` (`STAGES · n`) and node references `r`
/// (`n + 1`). With `sens`, the sensitivities `∂q/∂q0` are the exact
/// derivative of the discrete map. With `prev` (`STAGES · n` entries) the
/// energy–momentum right-hand side [`Section::rhs_em`] is used; an empty
/// `prev` selects [`Section::rhs`].
#[allow(clippy::too_many_arguments)]
pub fn integrate(
    sec: &Section,
    q0: &State,
    du: f64,
    k: [f64; 2],
    b: &[Pt],
    r: &[[f64; 2]],
    prev: &[Prev],
    sens: bool,
    nodes: &mut [Node],
) -> Result<(), BeamError> {
    let n = nodes.len() - 1;
    let mut q = *q0;
    q[X] -= r[0][0];
    q[Y] -= r[0][1];
    let abs = |q: &State, f: &State, node: usize, pt: &Pt| {
        let mut qa = *q;
        qa[X] += r[node][0];
        qa[Y] += r[node][1];
        let mut fa = *f;
        fa[X] += pt[3];
        fa[Y] += pt[4];
        (qa, fa)
    };
    let slope = |f: &State, pt: &Pt| [f[X] + pt[3], f[Y] + pt[4]];
    let mut phi = IDENTITY;
    let mut d1 = [[0.0; NQ]; NQ];
    let mut d2 = d1;
    let mut d3 = d1;
    let mut d4 = d1;
    for j in 0..n {
        let st = &b[STAGES * j..STAGES * (j + 1)];
        let pv = |i: usize| prev.get(STAGES * j + i);
        let (k1, k2, k3, k4, q2, q3, q4);
        if sens {
            k1 = sec.eval_tangent(&q, k, st[0], pv(0), &phi, &mut d1)?;
            q2 = axpy(&q, 0.5 * du, &k1);
            let p2 = axpy_s(&phi, 0.5 * du, &d1);
            k2 = sec.eval_tangent(&q2, k, st[1], pv(1), &p2, &mut d2)?;
            q3 = axpy(&q, 0.5 * du, &k2);
            let p3 = axpy_s(&phi, 0.5 * du, &d2);
            k3 = sec.eval_tangent(&q3, k, st[2], pv(2), &p3, &mut d3)?;
            q4 = axpy(&q, du, &k3);
            let p4 = axpy_s(&phi, du, &d3);
            k4 = sec.eval_tangent(&q4, k, st[3], pv(3), &p4, &mut d4)?;
        } else {
            k1 = sec.eval(&q, k, st[0], pv(0))?;
            q2 = axpy(&q, 0.5 * du, &k1);
            k2 = sec.eval(&q2, k, st[1], pv(1))?;
            q3 = axpy(&q, 0.5 * du, &k2);
            k3 = sec.eval(&q3, k, st[2], pv(2))?;
            q4 = axpy(&q, du, &k3);
            k4 = sec.eval(&q4, k, st[3], pv(3))?;
        }
        let (qa, fa) = abs(&q, &k1, j, &st[0]);
        let node = &mut nodes[j];
        node.q = qa;
        node.f = fa;
        node.sq = [q, q2, q3, q4];
        node.warm = false;
        node.ss = [
            slope(&k1, &st[0]),
            slope(&k2, &st[1]),
            slope(&k3, &st[2]),
            slope(&k4, &st[3]),
        ];
        if sens {
            node.phi = phi;
            node.dphi = d1;
            for c in 0..NQ {
                for i in 0..NQ {
                    phi[c][i] += du / 6.0 * (d1[c][i] + 2.0 * (d2[c][i] + d3[c][i]) + d4[c][i]);
                }
            }
        }
        for i in 0..NQ {
            q[i] += du / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        if !q.iter().all(|x| x.is_finite()) {
            return Err(BeamError::NonFinite);
        }
    }
    // the last node: slopes referred to the last interval's stage 4
    let bl = b[STAGES * n - 1];
    let pl = prev.get(STAGES * n - 1);
    let f = if sens {
        sec.eval_tangent(&q, k, bl, pl, &phi, &mut d1)?
    } else {
        sec.eval(&q, k, bl, pl)?
    };
    let (qa, fa) = abs(&q, &f, n, &bl);
    nodes[n].q = qa;
    nodes[n].f = fa;
    if sens {
        nodes[n].phi = phi;
        nodes[n].dphi = d1;
    }
    Ok(())
}

/// LU factors of a 6×6 matrix by Gaussian elimination with partial
/// pivoting (row-major, unit lower factor below the diagonal).
#[derive(Debug, Clone, Copy)]
struct Lu6 {
    m: [[f64; NQ]; NQ],
    perm: [usize; NQ],
}

impl Lu6 {
    /// Factor the column-major `a`; `None` when it is singular.
    fn new(a: &Sens) -> Option<Lu6> {
        let mut m = [[0.0; NQ]; NQ];
        for c in 0..NQ {
            for i in 0..NQ {
                m[i][c] = a[c][i];
            }
        }
        let mut perm = [0, 1, 2, 3, 4, 5];
        for col in 0..NQ {
            let mut piv = col;
            for i in col + 1..NQ {
                if m[i][col].abs() > m[piv][col].abs() {
                    piv = i;
                }
            }
            if m[piv][col] == 0.0 || !m[piv][col].is_finite() {
                return None;
            }
            m.swap(col, piv);
            perm.swap(col, piv);
            for i in col + 1..NQ {
                let f = m[i][col] / m[col][col];
                m[i][col] = f;
                for c in col + 1..NQ {
                    m[i][c] -= f * m[col][c];
                }
            }
        }
        Some(Lu6 { m, perm })
    }

    /// `v ↦ A⁻¹ v`.
    fn solve(&self, v: &mut State) {
        let m = &self.m;
        let mut y: State = std::array::from_fn(|i| v[self.perm[i]]);
        for i in 0..NQ {
            for c in 0..i {
                y[i] -= m[i][c] * y[c];
            }
        }
        for i in (0..NQ).rev() {
            for c in i + 1..NQ {
                y[i] -= m[i][c] * y[c];
            }
            y[i] /= m[i][i];
        }
        *v = y;
    }
}

/// Largest relative Newton correction of [`collocate`]'s interval
/// equations taken as the last one (see `Interval::solve`).
const COLLOCATION_CORRECTION_MAX: f64 = 1e-9;

/// `J x` for a Jacobian `J` of the link ODE (column-major), using its
/// pattern: `ψ'` depends on `M` only, `h'` on `x`, `v'` on `y`, and `M'`,
/// `x'`, `y'` on `(ψ, h, v)` (see [`Section::rhs_tangent`],
/// [`Section::rhs_em_tangent`]; checked by a unit test).
fn jac_vec(j: &Sens, x: &State) -> State {
    let (p, h, v) = (x[PSI], x[H], x[V]);
    let row = |i: usize| j[PSI][i] * p + j[H][i] * h + j[V][i] * v;
    [
        j[MOM][PSI] * x[MOM],
        row(MOM),
        j[X][H] * x[X],
        j[Y][V] * x[Y],
        row(X),
        row(Y),
    ]
}

/// `J B` for a Jacobian `J` of the link ODE ([`jac_vec`] per column).
fn jac_mul(j: &Sens, b: &Sens) -> Sens {
    std::array::from_fn(|c| jac_vec(j, &b[c]))
}

/// Newton iterations allowed for one interval of [`collocate`].
const COLLOCATION_ITERATIONS: usize = 12;

/// As [`integrate`], by Hermite–Simpson collocation (3-stage Lobatto IIIA,
/// order 4): on each interval the cubic through `(q_j, f_j)` and
/// `(q_{j+1}, f_{j+1})` is collocated at its midpoint,
/// `q_m = (q_j + q_{j+1})/2 + Δu (f_j − f_{j+1})/8`,
/// `q_{j+1} = q_j + Δu (f_j + 4 f(q_m) + f_{j+1})/6`, solved by Newton
/// for `q_{j+1}`; the sensitivities follow by the implicit function theorem
/// (exact derivative of the discrete map). The stage slots are the node,
/// the midpoint (slots 1 and 2, one state) and the next node (slot 3, the
/// same state as the next interval's slot 0, whose `f` it reuses), so the
/// stage states are the values of the interpolating cubic: a history
/// recorded at the nodes and the Hermite midpoint is the one the balance
/// law used, and no two slots at one `u` carry different states.
///
/// Cost: each interval's Newton starts from the solution `nodes` hold from
/// the last call (`Node::warm`), moved to the new start by that interval's
/// sensitivity `Node::step` (first-order exact in the change of the start,
/// which between outer Newton iterates is small), else — or if that start
/// fails — from the explicit Heun step; it stops on a correction below
/// `COLLOCATION_CORRECTION_MAX`. Measured on the shipped mechanisms
/// (energy–momentum, shipped steps): 1.7–1.9 Newton rounds per interval
/// instead of 2.9–3.0 with the Heun start and a confirming round, and no
/// Heun evaluation; the results agree to the outer Newton tolerance.
#[allow(clippy::too_many_arguments)]
pub fn collocate(
    sec: &Section,
    q0: &State,
    du: f64,
    k: [f64; 2],
    b: &[Pt],
    r: &[[f64; 2]],
    prev: &[Prev],
    sens: bool,
    nodes: &mut [Node],
) -> Result<(), BeamError> {
    let n = nodes.len() - 1;
    let mut q = *q0;
    q[X] -= r[0][0];
    q[Y] -= r[0][1];
    let pv = |p: usize| prev.get(p);
    let slope = |f: &State, pt: &Pt| [f[X] + pt[3], f[Y] + pt[4]];
    let mut j0 = [[0.0; NQ]; NQ];
    let mut f0 = sec.eval_tangent(&q, k, b[0], pv(0), &IDENTITY, &mut j0)?;
    let mut phi = IDENTITY;
    // natural magnitudes (angle, EI/L, EI/L², L) as absolute floors of the
    // convergence test, for components that vanish (a straight, unloaded
    // link)
    let (l, ei) = (sec.length, sec.ei);
    let floor = [1.0, ei / l, ei / (l * l), ei / (l * l), l, l].map(|x| 1e-3 * x);
    for j in 0..n {
        let (pm, pe) = (STAGES * j + 1, STAGES * j + 3);
        let iv = Interval {
            sec,
            q: &q,
            f0: &f0,
            du,
            k,
            bm: b[pm],
            be: b[pe],
            pm: pv(pm),
            pe: pv(pe),
            floor: &floor,
        };
        // predictor: the last evaluation's solution of this interval,
        // carried to the new start by its interval sensitivity (exact to
        // first order in the change of the start); else the explicit Heun
        // step
        let old = &nodes[j];
        let warm = old.warm.then(|| {
            let mut g = old.sq[3];
            for c in 0..NQ {
                let d = q[c] - old.sq[0][c];
                if d != 0.0 {
                    for i in 0..NQ {
                        g[i] += old.step[c][i] * d;
                    }
                }
            }
            g
        });
        let sol = match warm.map(|g| iv.solve(g)) {
            Some(Ok(s)) => s,
            _ => {
                let mut q1 = axpy(&q, du, &f0);
                let fp = sec.eval(&q1, k, b[pe], pv(pe))?;
                for i in 0..NQ {
                    q1[i] = q[i] + 0.5 * du * (f0[i] + fp[i]);
                }
                iv.solve(q1)?
            }
        };
        let (q1, f1, qm, fm, j1, jm) = (sol.q1, sol.f1, sol.qm, sol.fm, sol.j1, sol.jm);
        let (st0, stm, ste) = (b[STAGES * j], b[pm], b[pe]);
        let node = &mut nodes[j];
        node.q = q;
        node.q[X] += r[j][0];
        node.q[Y] += r[j][1];
        node.f = f0;
        node.f[X] += st0[3];
        node.f[Y] += st0[4];
        node.sq = [q, qm, qm, q1];
        node.warm = true;
        let sm = slope(&fm, &stm);
        node.ss = [slope(&f0, &st0), sm, sm, slope(&f1, &ste)];
        if sens {
            node.phi = phi;
            node.dphi = jac_mul(&j0, &phi);
            // ∂q1/∂q = A⁻¹ (I + Δu/6 (J0 + 4 Jm (½ I + Δu/8 J0))), A = ∂R/∂q1
            let mut half = [[0.0; NQ]; NQ];
            for c in 0..NQ {
                for i in 0..NQ {
                    half[c][i] = du / 8.0 * j0[c][i];
                }
                half[c][c] += 0.5;
            }
            let jmh = jac_mul(&jm, &half);
            let mut step = [[0.0; NQ]; NQ];
            for c in 0..NQ {
                for i in 0..NQ {
                    step[c][i] = du / 6.0 * (j0[c][i] + 4.0 * jmh[c][i]);
                }
                step[c][c] += 1.0;
            }
            let lu = match sol.lu {
                Some(lu) => lu,
                None => {
                    Lu6::new(&collocation_matrix(du, &j1, &jm)).ok_or(BeamError::Collocation)?
                }
            };
            for col in step.iter_mut() {
                lu.solve(col);
            }
            node.step = step;
            phi = std::array::from_fn(|c| {
                let mut r = [0.0; NQ];
                for k in 0..NQ {
                    let bk = phi[c][k];
                    for i in 0..NQ {
                        r[i] += step[k][i] * bk;
                    }
                }
                r
            });
        }
        q = q1;
        f0 = f1;
        j0 = j1;
    }
    let bl = b[STAGES * n - 1];
    nodes[n].q = q;
    nodes[n].q[X] += r[n][0];
    nodes[n].q[Y] += r[n][1];
    nodes[n].f = f0;
    nodes[n].f[X] += bl[3];
    nodes[n].f[Y] += bl[4];
    if sens {
        nodes[n].phi = phi;
        nodes[n].dphi = jac_mul(&j0, &phi);
    }
    Ok(())
}

/// `∂R/∂q1 = I − Δu/6 (4 Jm (½ I − Δu/8 J1) + J1)` of the collocation
/// residual `R = q1 − q − Δu (f0 + 4 fm + f1)/6`.
fn collocation_matrix(du: f64, j1: &Sens, jm: &Sens) -> Sens {
    let mut half = [[0.0; NQ]; NQ];
    for c in 0..NQ {
        for i in 0..NQ {
            half[c][i] = -du / 8.0 * j1[c][i];
        }
        half[c][c] += 0.5;
    }
    let jmh = jac_mul(jm, &half);
    let mut a = [[0.0; NQ]; NQ];
    for c in 0..NQ {
        for i in 0..NQ {
            a[c][i] = -du / 6.0 * (4.0 * jmh[c][i] + j1[c][i]);
        }
        a[c][c] += 1.0;
    }
    a
}

/// One interval of [`collocate`]: its start, sources and tolerances.
struct Interval<'a> {
    sec: &'a Section,
    q: &'a State,
    f0: &'a State,
    du: f64,
    k: [f64; 2],
    bm: Pt,
    be: Pt,
    pm: Option<&'a Prev>,
    pe: Option<&'a Prev>,
    floor: &'a State,
}

/// The converged interval: end and midpoint states, their right-hand
/// sides and Jacobians.
struct Solved {
    q1: State,
    f1: State,
    qm: State,
    fm: State,
    j1: Sens,
    jm: Sens,
    /// The factors of `∂R/∂q1` at `j1`, `jm`, when the last round made them.
    lu: Option<Lu6>,
}

impl Interval<'_> {
    /// Newton on the interval equations from the guess `q1`.
    fn solve(&self, mut q1: State) -> Result<Solved, BeamError> {
        let (sec, q, f0, du, k) = (self.sec, self.q, self.f0, self.du, self.k);
        let mut j1 = [[0.0; NQ]; NQ];
        let mut jm = j1;
        let mut last = f64::INFINITY;
        for it in 0..COLLOCATION_ITERATIONS {
            let f1 = sec.eval_tangent(&q1, k, self.be, self.pe, &IDENTITY, &mut j1)?;
            let mut qm = [0.0; NQ];
            for i in 0..NQ {
                qm[i] = 0.5 * (q[i] + q1[i]) + du / 8.0 * (f0[i] - f1[i]);
            }
            let fm = sec.eval_tangent(&qm, k, self.bm, self.pm, &IDENTITY, &mut jm)?;
            // R = q1 − q − Δu (f0 + 4 fm + f1)/6 and its scale
            let mut res = [0.0; NQ];
            let mut small = true;
            let mut norm: f64 = 0.0;
            for i in 0..NQ {
                res[i] = q1[i] - q[i] - du / 6.0 * (f0[i] + 4.0 * fm[i] + f1[i]);
                let scale = q1[i].abs()
                    + q[i].abs()
                    + du / 6.0 * (f0[i].abs() + 4.0 * fm[i].abs() + f1[i].abs())
                    + self.floor[i];
                let rel = res[i].abs() / scale.max(f64::MIN_POSITIVE);
                norm = norm.max(rel);
                small &= rel <= 1e-14;
            }
            // converged: below roundoff, or stagnating there (quadratic
            // convergence no longer reduces it)
            if small || (it >= 2 && norm < 1e-11 && norm >= 0.5 * last) {
                return Ok(Solved {
                    q1,
                    f1,
                    qm,
                    fm,
                    j1,
                    jm,
                    lu: None,
                });
            }
            last = norm;
            let lu = Lu6::new(&collocation_matrix(du, &j1, &jm)).ok_or(BeamError::Collocation)?;
            let mut d = [res];
            lu.solve(&mut d[0]);
            // a correction this small is the last: quadratic convergence
            // leaves an error C δ² below roundoff (C ≤ 1.1e2 measured on
            // the shipped mechanisms, so ≤ 1e-16 at δ = 1e-9), and f1, fm
            // follow to the same order by their tangents, without another
            // evaluation (the Jacobians stay those of the last one,
            // O(δ) off)
            let mut step: f64 = 0.0;
            for i in 0..NQ {
                let scale = q1[i].abs()
                    + q[i].abs()
                    + du / 6.0 * (f0[i].abs() + 4.0 * fm[i].abs() + f1[i].abs())
                    + self.floor[i];
                step = step.max(d[0][i].abs() / scale.max(f64::MIN_POSITIVE));
            }
            for i in 0..NQ {
                q1[i] -= d[0][i];
            }
            if !q1.iter().all(|x| x.is_finite()) {
                return Err(BeamError::NonFinite);
            }
            if step <= COLLOCATION_CORRECTION_MAX {
                let d1 = jac_vec(&j1, &d[0]);
                let mut dqm = [0.0; NQ];
                let mut f1n = f1;
                for i in 0..NQ {
                    f1n[i] -= d1[i];
                    dqm[i] = -0.5 * d[0][i] + du / 8.0 * d1[i];
                    qm[i] += dqm[i];
                }
                let dm = jac_vec(&jm, &dqm);
                let mut fmn = fm;
                for i in 0..NQ {
                    fmn[i] += dm[i];
                }
                return Ok(Solved {
                    q1,
                    f1: f1n,
                    qm,
                    fm: fmn,
                    j1,
                    jm,
                    lu: Some(lu),
                });
            }
        }
        Err(BeamError::Collocation)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn timo() -> Section {
        Section {
            length: 1.3,
            ei: 2.0,
            ea: Some(500.0),
            kga: Some(80.0),
            rigid: false,
        }
    }

    #[test]
    fn closed_form_shear_root_matches_the_bracketed_iteration() {
        // small shear (γ ≈ 1e-7 … 1e-3: the closed form plus one correction)
        // and large (γ ≈ 0.1: the bracketed fallback); both must satisfy
        // g(γ) = 0 to roundoff and return sin/cos/N/Q at θ = ψ + γ
        let (kga, inv_ea) = (8.0e4, 1.0 / 2.0e5);
        for (psi, h, v) in [
            (0.3, 1e-3, 8e-3),
            (-2.1, 0.5, -3.0),
            (1.2, -60.0, 45.0),
            (2.9, 4.0e3, 7.0e3),
        ] {
            let (s0, c0) = f64::sin_cos(psi);
            let f = f64::hypot(h, v);
            let (g, s, c, n, q) = shear_root(s0, c0, h, v, kga, inv_ea, f);
            let gb = solve_shear(s0, c0, h, v, kga, inv_ea, f);
            assert!((g - gb).abs() <= 1e-15 * (1.0 + gb.abs()), "{g} vs {gb}");
            let th = psi + g;
            assert!((s - th.sin()).abs() < 1e-15 && (c - th.cos()).abs() < 1e-15);
            let (ne, qe) = (h * c + v * s, v * c - h * s);
            assert!((n - ne).abs() <= 1e-15 * f && (q - qe).abs() <= 1e-15 * f);
            let r = kga * g - (1.0 + n * inv_ea) * q;
            assert!(r.abs() <= 1e-14 * f, "residual {r}");
        }
    }

    #[test]
    fn shear_root_satisfies_equation_and_derivatives_match_fd() {
        let sec = timo();
        let (psi, h, v) = (0.7, -6.0, 9.0);
        let st = sec.strain(psi, h, v).unwrap();
        let th = psi + st.gamma;
        let n = h * th.cos() + v * th.sin();
        let q = v * th.cos() - h * th.sin();
        let eps = n / 500.0;
        assert!((80.0 * st.gamma - (1.0 + eps) * q).abs() < 1e-12);
        assert!((st.eps - eps).abs() < 1e-15);
        let d = 1e-6;
        let p = [psi, h, v];
        for j in 0..3 {
            let mut a = p;
            let mut b = p;
            a[j] += d;
            b[j] -= d;
            let sa = sec.strain(a[0], a[1], a[2]).unwrap();
            let sb = sec.strain(b[0], b[1], b[2]).unwrap();
            let fd_g = (sa.gamma - sb.gamma) / (2.0 * d);
            let fd_e = (sa.eps - sb.eps) / (2.0 * d);
            assert!((fd_g - st.dgamma[j]).abs() < 1e-8, "dγ {j}");
            assert!((fd_e - st.deps[j]).abs() < 1e-8, "dε {j}");
        }
    }

    #[test]
    fn overload_is_reported() {
        let sec = timo();
        assert!(matches!(
            sec.strain(0.0, 0.0, 77.0),
            Err(BeamError::Overload { .. })
        ));
    }

    /// The sensitivities are the exact derivative of the discrete RK4 (and
    /// Hermite–Simpson) map: they agree with central differences of the
    /// same map to FD accuracy.
    #[test]
    fn rk4_sensitivities_match_central_differences() {
        for (sec, em) in [
            timo(),
            Section { ea: None, ..timo() },
            Section {
                kga: None,
                ea: None,
                ..timo()
            },
            Section {
                rigid: true,
                ..timo()
            },
        ]
        .into_iter()
        .flat_map(|s| [(s, false), (s, true)])
        {
            for method in [integrate, collocate] {
                let n = 8;
                // with `em`, the energy–momentum right-hand side with varied
                // previous fields at every stage
                let prev: Vec<Prev> = if em {
                    (0..STAGES * n)
                        .map(|i| {
                            let u = i as f64 / (STAGES * n) as f64;
                            Prev::new(
                                0.4 - 0.2 * u,
                                if sec.ea.is_some() { 2e-3 * u } else { 0.0 },
                                0.25 + 0.1 * u,
                                if sec.kga.is_some() { 0.01 } else { 0.0 },
                            )
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                let b: Vec<Pt> = (0..STAGES * n)
                    .map(|i| {
                        let u = i as f64 / (STAGES * n) as f64;
                        [3.0 * u, -2.0 + u * u, 0.5 * u, 0.9, 0.1 * u]
                    })
                    .collect();
                let r: Vec<[f64; 2]> = (0..=n)
                    .map(|i| {
                        let u = i as f64 / n as f64;
                        [0.9 * u, 0.05 * u * u]
                    })
                    .collect();
                let k = [4.0, 0.3];
                let q0 = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
                let du = 1.0 / n as f64;
                let mut nodes = vec![Node::default(); n + 1];
                method(&sec, &q0, du, k, &b, &r, &prev, true, &mut nodes).unwrap();
                let phi = nodes[n].phi;
                let dphi = nodes[n].dphi;
                let d = 1e-6;
                for c in 0..NQ {
                    let mut a = q0;
                    let mut m = q0;
                    a[c] += d;
                    m[c] -= d;
                    let mut na = vec![Node::default(); n + 1];
                    let mut nm = vec![Node::default(); n + 1];
                    method(&sec, &a, du, k, &b, &r, &prev, false, &mut na).unwrap();
                    method(&sec, &m, du, k, &b, &r, &prev, false, &mut nm).unwrap();
                    for i in 0..NQ {
                        let fd = (na[n].q[i] - nm[n].q[i]) / (2.0 * d);
                        assert!(
                            (fd - phi[c][i]).abs() < 1e-7 * (1.0 + fd.abs()),
                            "∂q{i}/∂q0_{c}: fd {fd} vs {}",
                            phi[c][i]
                        );
                        let fdf = (na[n].f[i] - nm[n].f[i]) / (2.0 * d);
                        assert!((fdf - dphi[c][i]).abs() < 1e-7 * (1.0 + fdf.abs()));
                    }
                }
            }
        }
    }

    /// `jac_vec` relies on the pattern of the ODE Jacobian: every entry
    /// outside it is exactly zero, for both right-hand sides and every
    /// fidelity.
    #[test]
    fn ode_jacobian_has_the_pattern_jac_vec_assumes() {
        let q = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
        let b = [3.0, -2.0, 0.5, 0.9, 0.1];
        let p = Prev::new(0.4, 2e-3, 0.25, 0.01);
        let x = [0.7, -1.1, 0.4, 2.0, -0.6, 1.3];
        for sec in [
            timo(),
            Section { ea: None, ..timo() },
            Section {
                kga: None,
                ea: None,
                ..timo()
            },
            Section {
                rigid: true,
                ..timo()
            },
        ] {
            for em in [false, true] {
                let mut j = [[0.0; NQ]; NQ];
                let pv = em.then_some(&p);
                sec.eval_tangent(&q, [4.0, 0.3], b, pv, &IDENTITY, &mut j)
                    .unwrap();
                let dense: State = std::array::from_fn(|i| (0..NQ).map(|c| j[c][i] * x[c]).sum());
                let sparse = jac_vec(&j, &x);
                for i in 0..NQ {
                    assert!(
                        (dense[i] - sparse[i]).abs() <= 1e-14 * (1.0 + dense[i].abs()),
                        "{sec:?} em {em}: row {i}"
                    );
                }
            }
        }
    }

    /// A warm start (the nodes of an evaluation at a nearby start, carried
    /// by their interval sensitivities) converges to the same discrete
    /// solution as the cold (Heun) start, with the same sensitivities, and
    /// they still match central differences of the map.
    #[test]
    fn warm_started_collocation_matches_the_cold_start() {
        let sec = timo();
        let n = 8;
        let prev: Vec<Prev> = (0..STAGES * n)
            .map(|i| {
                let u = i as f64 / (STAGES * n) as f64;
                Prev::new(0.4 - 0.2 * u, 2e-3 * u, 0.25 + 0.1 * u, 0.01)
            })
            .collect();
        let b: Vec<Pt> = (0..STAGES * n)
            .map(|i| {
                let u = i as f64 / (STAGES * n) as f64;
                [3.0 * u, -2.0 + u * u, 0.5 * u, 0.9, 0.1 * u]
            })
            .collect();
        let r: Vec<[f64; 2]> = (0..=n).map(|i| [0.9 * i as f64 / n as f64, 0.0]).collect();
        let k = [4.0, 0.3];
        let du = 1.0 / n as f64;
        let q0 = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
        let run = |q: &State, sens: bool, nodes: &mut Vec<Node>| {
            collocate(&sec, q, du, k, &b, &r, &prev, sens, nodes).unwrap();
        };
        // starts moved by 1e-2 … 1e-9, as between outer Newton iterates
        for delta in [1e-2, 1e-5, 1e-9] {
            let mut warm = vec![Node::default(); n + 1];
            run(&q0, true, &mut warm);
            assert!(warm[..n].iter().all(|nd| nd.warm));
            let q1 = q0.map(|x| x + delta * (1.0 + x));
            run(&q1, true, &mut warm);
            let mut cold = vec![Node::default(); n + 1];
            run(&q1, true, &mut cold);
            for (w, c) in warm.iter().zip(&cold) {
                for i in 0..NQ {
                    assert!((w.q[i] - c.q[i]).abs() < 1e-13 * (1.0 + c.q[i].abs()));
                    assert!((w.f[i] - c.f[i]).abs() < 1e-12 * (1.0 + c.f[i].abs()));
                    for col in 0..NQ {
                        let (a, e) = (w.phi[col][i], c.phi[col][i]);
                        // Jacobians of the last evaluation: O(1e-9) off at most
                        assert!((a - e).abs() < 1e-8 * (1.0 + e.abs()), "{a} vs {e}");
                    }
                }
            }
        }
        // sensitivities of a warm evaluation against central differences
        let mut nodes = vec![Node::default(); n + 1];
        run(&q0.map(|x| x + 1e-4), true, &mut nodes);
        run(&q0, true, &mut nodes);
        let phi = nodes[n].phi;
        let d = 1e-6;
        for c in 0..NQ {
            let (mut a, mut m) = (q0, q0);
            a[c] += d;
            m[c] -= d;
            let (mut na, mut nm) = (nodes.clone(), nodes.clone());
            run(&a, false, &mut na);
            run(&m, false, &mut nm);
            for i in 0..NQ {
                let fd = (na[n].q[i] - nm[n].q[i]) / (2.0 * d);
                assert!((fd - phi[c][i]).abs() < 1e-7 * (1.0 + fd.abs()));
            }
        }
    }

    /// The discrete-gradient identity of the energy–momentum step at one
    /// point: `W₁ − W₀ = M Δκ + F·Δr_s − T Δψ` exactly (to roundoff), with
    /// `W = ½EIκ² + ½EAε² + ½κGAγ²`, `M = EI κ̄`, `r_s = (1+ε)(cos θ, sin θ)`,
    /// for large rotations over the step and every fidelity.
    #[test]
    fn energy_momentum_strains_satisfy_the_discrete_gradient_identity() {
        for sec in [
            timo(),
            Section { ea: None, ..timo() },
            Section {
                kga: None,
                ..timo()
            },
            Section {
                kga: None,
                ea: None,
                ..timo()
            },
        ] {
            let ea = sec.ea.unwrap_or(0.0);
            let kga = sec.kga.unwrap_or(0.0);
            for (psi1, m, h, v) in [
                (0.9, 0.7, -6.0, 9.0),
                (-0.4, -1.1, 3.0, 2.0),
                (0.3, 0.0, 1e-3, 0.0),
            ] {
                // previous fields from the standard relation at ψ₀ = 0.2
                let psi0 = 0.2;
                let s0 = sec.strain(psi0, 4.0, -5.0).unwrap();
                let p = Prev::new(0.3, s0.eps, psi0 + s0.gamma, s0.gamma);
                let st = sec.em_strain(psi1, h, v, &p).unwrap();
                let k1 = 2.0 * m / sec.ei - p.kappa;
                let g1 = st.theta - psi1;
                let w = |k: f64, e: f64, g: f64| 0.5 * (sec.ei * k * k + ea * e * e + kga * g * g);
                let dw = w(k1, st.eps, g1) - w(p.kappa, p.eps, p.gamma);
                let rs = |e: f64, t: f64| [(1.0 + e) * t.cos(), (1.0 + e) * t.sin()];
                let (a, b) = (rs(p.eps, p.theta), rs(st.eps, st.theta));
                let work = m * (k1 - p.kappa) + h * (b[0] - a[0]) + v * (b[1] - a[1])
                    - st.couple * (psi1 - psi0);
                assert!(
                    (dw - work).abs() < 1e-13 * (1.0 + dw.abs()),
                    "{sec:?}: ΔW {dw} vs {work}"
                );
                // the couple is the algorithmic κGA γ̄ when shearable
                if sec.kga.is_some() {
                    let gb = 0.5 * (p.gamma + g1);
                    assert!((kga * gb - st.couple).abs() < 1e-12 * (1.0 + st.couple.abs()));
                }
            }
        }
    }

    #[test]
    fn hermite_reproduces_cubics() {
        let p = |u: f64| 1.0 + 2.0 * u - u * u + 0.5 * u * u * u;
        let dp = |u: f64| 2.0 - 2.0 * u + 1.5 * u * u;
        let w = hermite_weights(0.3);
        let (u0, du) = (0.2, 0.5);
        let val = w[0] * p(u0) + w[1] * p(u0 + du) + du * (w[2] * dp(u0) + w[3] * dp(u0 + du));
        assert!((val - p(u0 + 0.3 * du)).abs() < 1e-14);
    }
}
