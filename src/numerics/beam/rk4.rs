//! Classical RK4 on a fixed grid with the exact derivative of the discrete
//! map (sensitivities).

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::*;

pub(super) fn axpy(q: &State, a: f64, k: &State) -> State {
    let mut r = *q;
    for i in 0..NQ {
        r[i] += a * k[i];
    }
    r
}

pub(super) fn axpy_s(q: &Sens, a: f64, k: &Sens) -> Sens {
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
