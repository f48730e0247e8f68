//! The energy–momentum (discrete-gradient) constitutive relations: strains
//! from the previous step's fields, the right-hand side and its tangent,
//! and the dispatch between the two right-hand sides.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::strain::*;
use super::*;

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
pub(super) fn sinc(x: f64, s: f64, c: f64) -> (f64, f64) {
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
pub(super) struct EmTrial {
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
    pub(super) fn advance(self, d: f64) -> EmTrial {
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
    pub(super) fn em_trial(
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
    pub(super) fn em_shear(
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

    pub(super) fn rhs_em_with(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        p: &Prev,
        st: &EmStrain,
    ) -> State {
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
    pub(super) fn eval(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        p: Option<&Prev>,
    ) -> Result<State, BeamError> {
        match p {
            Some(p) => self.rhs_em(q, k, b, p),
            None => self.rhs(q, k, b),
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn eval_tangent(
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
