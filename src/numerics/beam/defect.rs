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

use super::collocation::{block_matrix_into, Blocks};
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
    /// `f(q)`, with its Jacobian blocks when `sens` (the energy–momentum
    /// relations' dense tangent in a scratch of its own: the standard
    /// relations' residual-only and block evaluations need none).
    #[inline(always)]
    fn eval_maybe_blocks(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        p: Option<&Prev>,
        sens: bool,
    ) -> Result<(State, Option<Blocks>), BeamError> {
        match (sens, p) {
            (false, _) => Ok((self.eval(q, k, b, p)?, None)),
            (true, None) => {
                let (f, bl) = self.rhs_blocks(q, k, b)?;
                Ok((f, Some(bl)))
            }
            (true, Some(_)) => {
                let mut jt = [[0.0; NQ]; NQ];
                let (f, bl) = self.eval_blocks(q, k, b, p, &mut jt)?;
                Ok((f, Some(bl)))
            }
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
///   `dphi = ∂E/∂q1 = Δu/6 (4 Jm (½ I − Δu/8 J1) + J1)`, both **row-major**
///   (`phi[i][c] = ∂E_i/∂q0_c`; every other node's sensitivities are
///   column-major).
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
    if sens {
        defect_in::<true>(sec, q0, q1, du, k, b, r, prev, carry, nodes)
    } else {
        defect_in::<false>(sec, q0, q1, du, k, b, r, prev, carry, nodes)
    }
}

/// `m = I`, by stores in place (the constant's copy is a `memcpy` call).
#[inline(always)]
fn set_identity(m: &mut Sens) {
    *m = [[0.0; NQ]; NQ];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
}

/// `a == b` bit for bit.
#[inline(always)]
fn same_bits(a: &State, b: &State) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// [`defect`] with `sens` known at compile time (the residual-only
/// evaluation carries no blocks).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn defect_in<const SENS: bool>(
    sec: &Section,
    q0: &State,
    q1: &State,
    du: f64,
    k: [f64; 2],
    b: &[Pt],
    r: &[[f64; 2]],
    prev: &[Prev],
    carry: &mut Option<DefectCarry>,
    nodes: &mut [Node],
) -> Result<(), BeamError> {
    let sens = SENS;
    let pv = |p: usize| prev.get(p);
    let slope = |f: &State, pt: &Pt| [f[X] + pt[3], f[Y] + pt[4]];
    let (mut q, mut qe) = (*q0, *q1);
    q[X] -= r[0][0];
    q[Y] -= r[0][1];
    qe[X] -= r[1][0];
    qe[Y] -= r[1][1];
    let (f0, b0) = match carry {
        // the same state bit for bit (the next unknown, less the same
        // reference), so the same evaluation
        Some(c) if same_bits(&c.q, &q) && (!sens || c.b.is_some()) => (c.f, c.b),
        _ => sec.eval_maybe_blocks(&q, k, b[0], pv(0), sens)?,
    };
    let (f1, b1) = sec.eval_maybe_blocks(&qe, k, b[3], pv(3), sens)?;
    let mut qm = [0.0; NQ];
    for i in 0..NQ {
        qm[i] = 0.5 * (q[i] + qe[i]) + du / 8.0 * (f0[i] - f1[i]);
    }
    let (fm, bm) = sec.eval_maybe_blocks(&qm, k, b[1], pv(1), sens)?;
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
        set_identity(&mut start.phi);
        for c in 0..NQ {
            start.dphi[c] = b0.mul(&IDENTITY[c]);
        }
        // `∂E/∂q0` and `I − ∂R/∂q1`, row-major as built (the end node of a
        // defect interval is read by rows: `Node::phi`)
        // (built in place: `step_matrix`, then `collocation_matrix` negated
        // off the diagonal and taken from 1 on it)
        let end = &mut nodes[1];
        block_matrix_into(du, 1.0, &b0, &bm, &mut end.phi);
        block_matrix_into(du, -1.0, &b1, &bm, &mut end.dphi);
        for i in 0..NQ {
            for c in 0..NQ {
                let a = end.dphi[i][c];
                end.dphi[i][c] = if i == c { 1.0 - a } else { -a };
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

/// The end node of a defect-form link (its terminal segment, no
/// interval): every node of `nodes` (the caller's one) holds the end state `q`
/// (absolute, the shooting unknowns) and `f(q)` (absolute slopes) at the
/// last interval's end stage source `b`, reference `r` and history `prev`,
/// with `sens` `phi = I`, `dphi = J(q)` (as at a defect interval's start);
/// the stage states are all `q` in displacement form. `carry` is the last
/// interval's end: used when it is this state bit for bit (it always is,
/// the same unknowns less the same reference).
#[allow(clippy::too_many_arguments)]
pub fn defect_end(
    sec: &Section,
    q: &State,
    k: [f64; 2],
    b: Pt,
    r: [f64; 2],
    prev: Option<&Prev>,
    sens: bool,
    carry: &Option<DefectCarry>,
    nodes: &mut [Node],
) -> Result<(), BeamError> {
    let mut qe = *q;
    qe[X] -= r[0];
    qe[Y] -= r[1];
    let (f, bl) = match carry {
        Some(c) if same_bits(&c.q, &qe) && (!sens || c.b.is_some()) => (c.f, c.b),
        _ => sec.eval_maybe_blocks(&qe, k, b, prev, sens)?,
    };
    let node = &mut nodes[0];
    node.q = *q;
    node.f = f;
    node.f[X] += b[3];
    node.f[Y] += b[4];
    node.sq = [qe; STAGES];
    node.ss = [[node.f[X], node.f[Y]]; STAGES];
    node.warm = false;
    if let (true, Some(bl)) = (sens, bl) {
        set_identity(&mut node.phi);
        for c in 0..NQ {
            node.dphi[c] = bl.mul(&IDENTITY[c]);
        }
    }
    if let [first, rest @ ..] = nodes {
        for n in rest {
            *n = *first;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `∂E/∂q0` (`nodes[1].phi`) and `∂E/∂q1` (`nodes[1].dphi`) against
    /// central differences of the explicit end `E`, for the standard and
    /// the energy–momentum relations, Timoshenko and shear-rigid: within
    /// `1e-7` of the entries' scale (the differences' error at a step of
    /// 1e-5 is `O(h²) ≈ 1e-10` on these O(1) functions, the roundoff
    /// `ε/h ≈ 1e-11`); `nodes[0].dphi` is `J(q0)` against differences of
    /// `f(q0)`; the carried start gives the same end bit for bit as the
    /// start evaluated afresh.
    #[test]
    fn defect_jacobian_matches_finite_differences() {
        let timo = Section {
            length: 1.3,
            ei: 2.0,
            ea: Some(500.0),
            kga: Some(80.0),
            rigid: false,
        };
        let rigid_shear = Section { kga: None, ..timo };
        let b: Vec<Pt> = (0..STAGES)
            .map(|i| [3.0 + 0.1 * i as f64, -2.0, 0.5, 0.9 - 0.05 * i as f64, 0.1])
            .collect();
        let r = [[0.02, -0.01], [0.21, 0.03]];
        let (k, du) = ([40.0, 0.3], 0.15);
        let q0 = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
        let q1 = [0.42, 1.3, -1.7, 3.2, 0.28, -0.15];
        let p = Prev::new(0.4, 2e-3, 0.25, 0.01);
        let prev = vec![p; STAGES];
        for sec in [timo, rigid_shear] {
            for em in [false, true] {
                let pv: &[Prev] = if em { &prev } else { &[] };
                let end = |a: &State, c: &State, sens: bool| {
                    let mut nodes = [Node::default(); 2];
                    defect(&sec, a, c, du, k, &b, &r, pv, sens, &mut None, &mut nodes).unwrap();
                    nodes
                };
                let nodes = end(&q0, &q1, true);
                let h = 1e-5;
                for c in 0..NQ {
                    let (mut ap, mut am, mut cp, mut cm) = (q0, q0, q1, q1);
                    ap[c] += h;
                    am[c] -= h;
                    cp[c] += h;
                    cm[c] -= h;
                    let (e0p, e0m) = (end(&ap, &q1, false)[1].q, end(&am, &q1, false)[1].q);
                    let (e1p, e1m) = (end(&q0, &cp, false)[1].q, end(&q0, &cm, false)[1].q);
                    let (f0p, f0m) = (end(&ap, &q1, false)[0].f, end(&am, &q1, false)[0].f);
                    for i in 0..NQ {
                        let fd = [
                            (e0p[i] - e0m[i]) / (2.0 * h),
                            (e1p[i] - e1m[i]) / (2.0 * h),
                            (f0p[i] - f0m[i]) / (2.0 * h),
                        ];
                        let an = [nodes[1].phi[i][c], nodes[1].dphi[i][c], nodes[0].dphi[c][i]];
                        for w in 0..3 {
                            assert!(
                                (fd[w] - an[w]).abs() <= 1e-7 * (1.0 + an[w].abs()),
                                "{sec:?} em {em} block {w} ({i},{c}): {} vs {}",
                                an[w],
                                fd[w]
                            );
                        }
                    }
                }
                // the carried start: the second interval from the first's end
                let mut carry = None;
                let mut a = [Node::default(); 2];
                defect(&sec, &q0, &q1, du, k, &b, &r, pv, true, &mut carry, &mut a).unwrap();
                let q2 = q1.map(|x| x + 0.05);
                let r2 = [r[1], [0.4, 0.05]];
                // the next interval's start sources are the last one's end
                // sources (the same point and history)
                let b = [b[3], b[1], b[2], b[0]];
                let mut with = [Node::default(); 2];
                let mut without = [Node::default(); 2];
                defect(
                    &sec, &q1, &q2, du, k, &b, &r2, pv, true, &mut carry, &mut with,
                )
                .unwrap();
                defect(
                    &sec,
                    &q1,
                    &q2,
                    du,
                    k,
                    &b,
                    &r2,
                    pv,
                    true,
                    &mut None,
                    &mut without,
                )
                .unwrap();
                assert_eq!(with[1].q.map(f64::to_bits), without[1].q.map(f64::to_bits));
            }
        }
    }
}
