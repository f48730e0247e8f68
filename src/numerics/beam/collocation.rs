//! Hermite–Simpson collocation (3-stage Lobatto IIIA) on a fixed grid with
//! sensitivities by the implicit function theorem.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::rk4::axpy;
use super::*;

/// LU factors of a 6×6 matrix by Gaussian elimination with partial
/// pivoting (row-major, unit lower factor below the diagonal).
#[derive(Debug, Clone, Copy)]
pub(super) struct Lu6 {
    m: [[f64; NQ]; NQ],
    perm: [usize; NQ],
}

impl Lu6 {
    /// Factor the column-major `a`; `None` when it is singular.
    pub(super) fn new(a: &Sens) -> Option<Lu6> {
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
    pub(super) fn solve(&self, v: &mut State) {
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
pub(super) const COLLOCATION_CORRECTION_MAX: f64 = 1e-9;

/// `J x` for a Jacobian `J` of the link ODE (column-major), using its
/// pattern: `ψ'` depends on `M` only, `h'` on `x`, `v'` on `y`, and `M'`,
/// `x'`, `y'` on `(ψ, h, v)` (see [`Section::rhs_tangent`],
/// [`Section::rhs_em_tangent`]; checked by a unit test).
pub(super) fn jac_vec(j: &Sens, x: &State) -> State {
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
pub(super) fn jac_mul(j: &Sens, b: &Sens) -> Sens {
    std::array::from_fn(|c| jac_vec(j, &b[c]))
}

/// Newton iterations allowed for one interval of [`collocate`].
pub(super) const COLLOCATION_ITERATIONS: usize = 12;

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
pub(super) fn collocation_matrix(du: f64, j1: &Sens, jm: &Sens) -> Sens {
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
pub(super) struct Interval<'a> {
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
pub(super) struct Solved {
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
    pub(super) fn solve(&self, mut q1: State) -> Result<Solved, BeamError> {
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
