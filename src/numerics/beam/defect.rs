//! The Hermite–Simpson interval in the defect form: both end states are
//! given (shooting unknowns), and the interval returns its explicit end
//! `E = q_j + Δu (f_j + 4 f_m + f_{j+1})/6`, with
//! `q_m = (q_j + q_{j+1})/2 + Δu (f_j − f_{j+1})/8`, so that the defect
//! `R_j = q_{j+1} − E` is the caller's residual. No Newton inside the
//! interval, no 6×6 LU, no sensitivity products: two (with the carried
//! start, one and a half) constitutive evaluations and, with
//! sensitivities, the two 6×6 blocks `∂E/∂q_j`, `∂E/∂q_{j+1}` of the
//! residual's Jacobian (a staircase the block LU factors in linear cost).

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::collocation::{collocation_matrix, step_matrix, Blocks};
use super::*;

/// The end of the last defect interval, the next one's start (its state
/// in displacement form, `f` there and, when evaluated with
/// sensitivities, its Jacobian blocks): the next interval reuses them
/// instead of evaluating its start again.
#[derive(Debug, Clone, Copy)]
pub struct DefectCarry {
    q: State,
    f: State,
    b: Option<Blocks>,
}

impl Section {
    /// `f(q)`, with its Jacobian blocks when `sens`.
    fn eval_maybe_blocks(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        p: Option<&Prev>,
        sens: bool,
        jt: &mut Sens,
    ) -> Result<(State, Option<Blocks>), BeamError> {
        if sens {
            let (f, bl) = self.eval_blocks(q, k, b, p, jt)?;
            Ok((f, Some(bl)))
        } else {
            Ok((self.eval(q, k, b, p)?, None))
        }
    }
}

/// One collocation interval in the defect form, from its start `q0` and
/// end `q1` (absolute `x, y`, the shooting unknowns of this segment and the
/// next), stage sources `b` (4 slots), references `r` (2 nodes), the
/// energy–momentum history `prev` (4 slots or empty), into `nodes` (2):
///
/// - `nodes[0]`: `q0`, `f(q0)` (absolute slopes), the stage states
///   `[q0, q_m, q_m, q1]` in displacement form and their absolute slopes
///   (the history the time scheme records, as [`collocate`] leaves it),
///   with `sens` `phi = I`, `dphi = J(q0)`;
/// - `nodes[1]`: `q = E` (absolute), `f = f(q1)`, with `sens`
///   `phi = ∂E/∂q0 = I + Δu/6 (J0 + 4 Jm (½ I + Δu/8 J0))` and
///   `dphi = ∂E/∂q1 = Δu/6 (4 Jm (½ I − Δu/8 J1) + J1)` (column-major).
///
/// `carry` holds the last interval's end; it is used when it is this
/// interval's start (bitwise) and carries the Jacobian blocks `sens`
/// needs, and is replaced by this interval's end. The integration runs in
/// the displacement `ξ = x − r` as [`collocate`] does, so the converged
/// nodes are its solution on the same grid.
#[allow(clippy::too_many_arguments)]
pub fn defect(
    sec: &Section,
    q0: &State,
    q1: &State,
    du: f64,
    k: [f64; 2],
    b: &[Pt],
    r: &[[f64; 2]],
    prev: &[Prev],
    sens: bool,
    carry: &mut Option<DefectCarry>,
    nodes: &mut [Node],
) -> Result<(), BeamError> {
    let pv = |p: usize| prev.get(p);
    let slope = |f: &State, pt: &Pt| [f[X] + pt[3], f[Y] + pt[4]];
    let mut jt = [[0.0; NQ]; NQ];
    let (mut q, mut qe) = (*q0, *q1);
    q[X] -= r[0][0];
    q[Y] -= r[0][1];
    qe[X] -= r[1][0];
    qe[Y] -= r[1][1];
    let (f0, b0) = match carry {
        // the same state bit for bit (the next unknown, less the same
        // reference), so the same evaluation
        Some(c) if c.q.map(f64::to_bits) == q.map(f64::to_bits) && (!sens || c.b.is_some()) => {
            (c.f, c.b)
        }
        _ => sec.eval_maybe_blocks(&q, k, b[0], pv(0), sens, &mut jt)?,
    };
    let (f1, b1) = sec.eval_maybe_blocks(&qe, k, b[3], pv(3), sens, &mut jt)?;
    let mut qm = [0.0; NQ];
    for i in 0..NQ {
        qm[i] = 0.5 * (q[i] + qe[i]) + du / 8.0 * (f0[i] - f1[i]);
    }
    let (fm, bm) = sec.eval_maybe_blocks(&qm, k, b[1], pv(1), sens, &mut jt)?;
    let mut e = [0.0; NQ];
    for i in 0..NQ {
        e[i] = q[i] + du / 6.0 * (f0[i] + 4.0 * fm[i] + f1[i]);
    }
    if !e.iter().all(|x| x.is_finite()) {
        return Err(BeamError::NonFinite);
    }
    let start = &mut nodes[0];
    start.q = *q0;
    start.f = f0;
    start.f[X] += b[0][3];
    start.f[Y] += b[0][4];
    start.sq = [q, qm, qm, qe];
    let sm = slope(&fm, &b[1]);
    start.ss = [slope(&f0, &b[0]), sm, sm, slope(&f1, &b[3])];
    start.warm = false;
    let end = &mut nodes[1];
    end.q = e;
    end.q[X] += r[1][0];
    end.q[Y] += r[1][1];
    end.f = f1;
    end.f[X] += b[3][3];
    end.f[Y] += b[3][4];
    if let (true, Some(b0), Some(b1), Some(bm)) = (sens, b0, b1, bm) {
        let start = &mut nodes[0];
        start.phi = IDENTITY;
        for c in 0..NQ {
            start.dphi[c] = b0.mul(&IDENTITY[c]);
        }
        // row-major `∂E/∂q0` and `I − ∂R/∂q1` into column-major
        let (s, a) = (step_matrix(du, &b0, &bm), collocation_matrix(du, &b1, &bm));
        let end = &mut nodes[1];
        for c in 0..NQ {
            for i in 0..NQ {
                end.phi[c][i] = s[i][c];
                end.dphi[c][i] = if i == c { 1.0 - a[i][c] } else { -a[i][c] };
            }
        }
    }
    *carry = Some(DefectCarry {
        q: qe,
        f: f1,
        b: b1,
    });
    Ok(())
}
