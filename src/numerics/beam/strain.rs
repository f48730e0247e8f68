//! Standard constitutive relations: the shear/axial relation and its
//! guarded roots, the right-hand side of the link ODE and its tangent.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::collocation::Blocks;
use super::*;
use crate::numerics::trig::sin_cos;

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
pub(super) const OVERLOAD: f64 = 0.8;

/// Smallest accepted lower bound of `∂g/∂γ` of the shear relation, as a
/// fraction of `κGA` (uniqueness of the root).
pub(super) const SHEAR_MARGIN: f64 = 0.05;

impl Section {
    /// Shear angle and axial strain from `(ψ, h, v)`, with their derivatives
    /// (implicit function theorem on `κGA γ = (1+ε(θ)) Q(θ)`). Inlined: a
    /// caller that uses only `γ, ε, sin θ, cos θ` drops the derivatives.
    #[inline(always)]
    pub fn strain(&self, psi: f64, h: f64, v: f64) -> Result<Strain, BeamError> {
        if self.rigid {
            let (sin_t, cos_t) = sin_cos(psi);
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
                let (s, c) = sin_cos(psi);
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
            Some(kga) => match self.ea {
                Some(_) => shear_strain::<true>(psi, h, v, f, kga, inv_ea),
                None => shear_strain::<false>(psi, h, v, f, kga, 0.0),
            },
        }
    }

    /// Right-hand side `f(q)` of the ODE in `u`, with inertia `k = (k_xy,
    /// k_ψ)` and history `b = (b_x, b_y, b_ψ)` at this point.
    pub fn rhs(&self, q: &State, k: [f64; 2], b: Pt) -> Result<State, BeamError> {
        let st = self.strain(q[PSI], q[H], q[V])?;
        Ok(self.rhs_with(q, k, b, &st))
    }

    pub(super) fn rhs_with(&self, q: &State, k: [f64; 2], b: Pt, st: &Strain) -> State {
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

impl Section {
    /// `f(q)` and its Jacobian by the pattern's 3×3 blocks (`d`, `G` of
    /// [`Blocks`]): the entries [`Section::rhs_tangent`] gives for `dq = I`,
    /// the same floating-point operations without the zero products (equal
    /// up to the sign of zero entries), a sixth of the work.
    pub(super) fn rhs_blocks(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
    ) -> Result<(State, Blocks), BeamError> {
        let st = self.strain(q[PSI], q[H], q[V])?;
        let f = self.rhs_with(q, k, b, &st);
        let l = self.length;
        let (s, c) = (st.sin_t, st.cos_t);
        let e1 = 1.0 + st.eps;
        let n = q[H] * c + q[V] * s;
        let qq = q[V] * c - q[H] * s;
        let th_d = [1.0 + st.dgamma[0], st.dgamma[1], st.dgamma[2]];
        let ei_inv = if self.rigid { 0.0 } else { l / self.ei };
        let lk = l * k[0];
        // the columns (ψ, h, v): ∂Q/∂col beyond its θ term, and M''s k_ψ
        let dq_own = [0.0, -s, c];
        let k_own = [k[1], 0.0, 0.0];
        let mut g = [[0.0; 3]; 3];
        for col in 0..3 {
            let (dth, de) = (th_d[col], st.deps[col]);
            let dqq = -n * dth + dq_own[col];
            g[0][col] = l * (-(de * qq + e1 * dqq) + k_own[col]);
            g[1][col] = l * (c * de - e1 * s * dth);
            g[2][col] = l * (s * de + e1 * c * dth);
        }
        Ok((
            f,
            Blocks {
                d: [ei_inv, lk, lk],
                g,
            },
        ))
    }
}

/// `x/EA` for an extensible link (`EXT`); for an inextensible one the
/// zero that leaves the sum it enters unchanged, so that its terms fold
/// away at compile time: `+0` where it is subtracted (`a − 0 = a`), `−0`
/// where it is added (`−0 + a = a`). Same floating-point operations, in
/// the same order, as `x * inv_ea` with `inv_ea = 0` up to the sign of
/// zero terms.
#[inline(always)]
fn sub_ea<const EXT: bool>(x: f64, inv_ea: f64) -> f64 {
    if EXT {
        x * inv_ea
    } else {
        0.0
    }
}

/// See [`sub_ea`]: `x/EA · y`, or `−0` (added).
#[inline(always)]
fn add_ea<const EXT: bool>(x: f64, inv_ea: f64, y: f64) -> f64 {
    if EXT {
        x * inv_ea * y
    } else {
        -0.0
    }
}

/// [`Section::strain`] of a link with shear (`κGA`), extensible (`EXT`,
/// `inv_ea = 1/EA`) or not (`inv_ea = 0`), at `|F| = f` (finite).
#[inline(always)]
pub(super) fn shear_strain<const EXT: bool>(
    psi: f64,
    h: f64,
    v: f64,
    f: f64,
    kga: f64,
    inv_ea: f64,
) -> Result<Strain, BeamError> {
    // g'(γ) = κGA − Q²/EA + (1+N/EA) N ≥ κGA − F²/EA − (1+F/EA) F:
    // the root is unique while this bound stays positive; stop
    // when it falls below 5 % of κGA (|F| → κGA)
    let margin = kga - sub_ea::<EXT>(f * f, inv_ea) - (1.0 + add_ea::<EXT>(f, inv_ea, 1.0)) * f;
    if margin < SHEAR_MARGIN * kga {
        return Err(BeamError::Overload {
            force: f,
            stiffness: kga,
        });
    }
    let (s0, c0) = sin_cos(psi);
    let (gamma, s, c, n, q) = shear_root::<EXT>(s0, c0, h, v, kga, inv_ea, f);
    let e = 1.0 + add_ea::<EXT>(n, inv_ea, 1.0);
    // g = κGA γ − e Q
    let g_gamma = kga - sub_ea::<EXT>(q * q, inv_ea) + e * n;
    let g_psi = g_gamma - kga;
    let g_h = add_ea::<EXT>(-c, inv_ea, q) + e * s;
    let g_v = add_ea::<EXT>(-s, inv_ea, q) - e * c;
    let inv_g = -1.0 / g_gamma;
    let dgamma = [g_psi * inv_g, g_h * inv_g, g_v * inv_g];
    let deps = [
        sub_ea::<EXT>(q, inv_ea) * (1.0 + dgamma[0]),
        sub_ea::<EXT>(c + q * dgamma[1], inv_ea),
        sub_ea::<EXT>(s + q * dgamma[2], inv_ea),
    ];
    Ok(Strain {
        gamma,
        eps: sub_ea::<EXT>(n, inv_ea),
        dgamma,
        deps,
        sin_t: s,
        cos_t: c,
    })
}

/// Largest Newton correction of [`shear_root`] taken as converged \[rad\]:
/// the error left is `|g''/2g'| δ²` with `g'' = Q (e + 3N/EA)`, and
/// `|g''/g'| ≤ 20 (1 + 4F/EA) F/κGA ≤ 84` under the overload guards, so
/// at most 4.2e-17 rad — below the roundoff of `θ = ψ + γ`.
pub(super) const SHEAR_CORRECTION_MAX: f64 = 1e-9;

/// Shear angle `γ` with `sin θ`, `cos θ`, `N(θ)`, `Q(θ)` at `θ = ψ + γ`.
///
/// The root of `g(γ) = κGA γ − (1 + N/EA) Q` is linearised at `γ = 0`
/// (closed form, no trig: `N`, `Q` rotate with `γ` as `N = N₀ cos γ +
/// Q₀ sin γ`, `Q = Q₀ cos γ − N₀ sin γ`) and corrected by one Newton step;
/// when that correction is below [`SHEAR_CORRECTION_MAX`] the result is
/// converged (quadratic convergence) and the final rotation by the
/// correction is exact to `δ² ≤ 1e-18`. Otherwise (large shear) the
/// bracketed iteration [`solve_shear`] decides.
#[inline(always)]
pub(super) fn shear_root<const EXT: bool>(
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
    let e0 = 1.0 + add_ea::<EXT>(n0, inv_ea, 1.0);
    let g1 = e0 * q0 / (kga - sub_ea::<EXT>(q0 * q0, inv_ea) + e0 * n0);
    let bound = (1.0 + add_ea::<EXT>(f, inv_ea, 1.0)) * f / kga;
    if g1.abs() < 1e-2 && g1.abs() <= bound {
        let (sg, cg) = small_sin_cos(g1);
        let n1 = n0 * cg + q0 * sg;
        let q1 = q0 * cg - n0 * sg;
        let e1 = 1.0 + add_ea::<EXT>(n1, inv_ea, 1.0);
        let d = kga - sub_ea::<EXT>(q1 * q1, inv_ea) + e1 * n1;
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
pub(super) fn solve_shear(s0: f64, c0: f64, h: f64, v: f64, kga: f64, inv_ea: f64, f: f64) -> f64 {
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
pub(super) enum Root<T> {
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
pub(super) fn safeguarded_newton<T>(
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
#[inline(always)]
pub(super) fn small_sin_cos(g: f64) -> (f64, f64) {
    // reciprocals as constants: the compiler keeps a division by a literal
    // (it is not exact), and six of them showed as the hottest lines of
    // the shear relation (4 % of the slider-crank's run time)
    pub(super) const S3: f64 = 1.0 / 6.0;
    pub(super) const S5: f64 = 1.0 / 20.0;
    pub(super) const S7: f64 = 1.0 / 42.0;
    pub(super) const C4: f64 = 1.0 / 12.0;
    pub(super) const C6: f64 = 1.0 / 30.0;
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
