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
    /// The row-major matrix `m`, not yet factored.
    fn unfactored(m: [[f64; NQ]; NQ]) -> Lu6 {
        Lu6 {
            m,
            perm: [0, 1, 2, 3, 4, 5],
        }
    }

    /// Factor the matrix held (see [`Lu6::unfactored`]) in place; `false`
    /// when it is singular.
    fn factor(&mut self) -> bool {
        let (m, perm) = (&mut self.m, &mut self.perm);
        *perm = [0, 1, 2, 3, 4, 5];
        for col in 0..NQ {
            let mut piv = col;
            let mut big = m[col][col].abs();
            for i in col + 1..NQ {
                if m[i][col].abs() > big {
                    piv = i;
                    big = m[i][col].abs();
                }
            }
            // also false for a NaN pivot
            if !(big > 0.0 && big.is_finite()) {
                return false;
            }
            if piv != col {
                m.swap(col, piv);
                perm.swap(col, piv);
            }
            // the multipliers by the pivot's reciprocal (as LAPACK's
            // dgetf2 does: one division per column)
            let inv = 1.0 / m[col][col];
            let (top, rest) = m.split_at_mut(col + 1);
            let pr = &top[col];
            for row in rest.iter_mut() {
                let f = row[col] * inv;
                row[col] = f;
                for c in col + 1..NQ {
                    row[c] -= f * pr[c];
                }
            }
        }
        true
    }

    /// `v ↦ A⁻¹ v` (the back substitution divides by the pivots: with
    /// stored reciprocals instead, the rod at Δt = 1e-5 s fails to converge
    /// its collocation equations, `extremes::rod_from_tiny_to_huge_time_steps`).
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

    /// `X ↦ A⁻¹ X` for the row-major `x` (six right-hand sides at once,
    /// each column in the operation order of [`Lu6::solve`]).
    fn solve_rows(&self, x: &mut [[f64; NQ]; NQ]) {
        let m = &self.m;
        let mut y: [[f64; NQ]; NQ] = std::array::from_fn(|i| x[self.perm[i]]);
        for i in 0..NQ {
            for c in 0..i {
                let (f, yc) = (m[i][c], y[c]);
                for (a, b) in y[i].iter_mut().zip(&yc) {
                    *a -= f * b;
                }
            }
        }
        for i in (0..NQ).rev() {
            for c in i + 1..NQ {
                let (f, yc) = (m[i][c], y[c]);
                for (a, b) in y[i].iter_mut().zip(&yc) {
                    *a -= f * b;
                }
            }
            let d = m[i][i];
            for a in y[i].iter_mut() {
                *a /= d;
            }
        }
        *x = y;
    }
}

/// Largest relative Newton correction of [`collocate`]'s interval
/// equations taken as the last one (see `Interval::solve`).
pub(super) const COLLOCATION_CORRECTION_MAX: f64 = 1e-9;

/// The components `a = (ψ, h, v)` of a [`State`].
const IA: [usize; 3] = [PSI, H, V];
/// The components `b = (M, x, y)`, paired with [`IA`]: `ψ'` depends on
/// `M`, `h'` on `x`, `v'` on `y`.
const IB: [usize; 3] = [MOM, X, Y];

/// A Jacobian `J` of the link ODE by its pattern: `ψ'` depends on `M`
/// only, `h'` on `x`, `v'` on `y`, and `M'`, `x'`, `y'` on `(ψ, h, v)`
/// (see [`Section::rhs_tangent`], [`Section::rhs_em_tangent`]; checked by
/// a unit test). In the components `(a, b)` ([`IA`], [`IB`]) it is
/// `J = [[0, diag d], [G, 0]]`, so the products the collocation needs
/// (`Jm J1`, `Jm J0`) are block diagonal, `diag(d_m G_1, G_m diag d_1)`,
/// and every matrix of an interval is assembled from 3×3 blocks.
#[derive(Debug, Clone, Copy)]
pub(super) struct Blocks {
    /// `d[i] = ∂f_{a_i}/∂q_{b_i}`.
    pub(super) d: [f64; 3],
    /// `g[r][c] = ∂f_{b_r}/∂q_{a_c}`.
    pub(super) g: [[f64; 3]; 3],
}

impl Blocks {
    /// The blocks of the column-major `j` (entries outside the pattern
    /// are ignored).
    pub(super) fn of(j: &Sens) -> Blocks {
        Blocks {
            d: [j[MOM][PSI], j[X][H], j[Y][V]],
            g: std::array::from_fn(|r| std::array::from_fn(|c| j[IA[c]][IB[r]])),
        }
    }

    /// `J x`.
    pub(super) fn mul(&self, x: &State) -> State {
        let (p, h, v) = (x[PSI], x[H], x[V]);
        let row = |r: usize| self.g[r][0] * p + self.g[r][1] * h + self.g[r][2] * v;
        [
            self.d[0] * x[MOM],
            row(0),
            self.d[1] * x[X],
            self.d[2] * x[Y],
            row(1),
            row(2),
        ]
    }
}

impl Section {
    /// `f(q)` and its Jacobian blocks: directly for the standard relations
    /// ([`Section::rhs_blocks`]), from the dense tangent for the
    /// energy–momentum ones (`jt` is its scratch).
    pub(super) fn eval_blocks(
        &self,
        q: &State,
        k: [f64; 2],
        b: Pt,
        p: Option<&Prev>,
        jt: &mut Sens,
    ) -> Result<(State, Blocks), BeamError> {
        match p {
            None => self.rhs_blocks(q, k, b),
            Some(_) => {
                let f = self.eval_tangent(q, k, b, p, &IDENTITY, jt)?;
                Ok((f, Blocks::of(jt)))
            }
        }
    }
}

/// `J x` for a Jacobian `J` of the link ODE (column-major), using its
/// pattern ([`Blocks`]).
#[cfg(test)]
pub(super) fn jac_vec(j: &Sens, x: &State) -> State {
    Blocks::of(j).mul(x)
}

/// Largest relative correction of an interval's Newton round after which
/// the next round reuses its factors (a chord step): they are then at most
/// this far off the Jacobians, and so are the sensitivities when that round
/// ends the iteration (1e-6 relative in the outer Newton's Jacobian: its
/// residuals of 1e-4…1e-6 still fall below the 1e-10 tolerance at once).
pub(super) const CHORD_MAX: f64 = 1e-6;

/// Newton iterations allowed for one interval of [`collocate`].
pub(super) const COLLOCATION_ITERATIONS: usize = 12;

/// Largest relative correction of a warm-started interval's single Newton
/// round that [`collocate`] accepts in its `loose` mode (the outer Newton
/// iterates the interval equations together with the shooting residuals:
/// the next evaluation continues from the corrected end). Larger
/// corrections, far from the solution, iterate to convergence as in the
/// exact mode. Measured (instructions per step, rod 1 ms / slider-crank /
/// four-bar): 1e-3 851 k / 1 031 k / 1 354 k, 1e-1 833 k / 1 026 k /
/// 1 316 k, with the same outer iterations.
pub(super) const LOOSE_CORRECTION_MAX: f64 = 1e-1;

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
/// Each round assembles `∂R/∂q1` from the 3×3 blocks of the two
/// Jacobians (`Blocks`) and factors it once; the sensitivities reuse the
/// last round's factors when that round ended on a small correction (its
/// Jacobians are `O(δ)` off), else factor once more at the converged
/// Jacobians, and solve the six columns of `∂q_{j+1}/∂q_j` at once. The
/// interval's solution goes into one buffer reused along the link.
/// Measured (the steel rod at Δt = 1 ms, 24 intervals): collocation's own
/// arithmetic 44 % → ≈ 28 % of the run, wall 0.29 → 0.22 s, with the
/// same Newton rounds per interval and outer iterations.
///
/// `loose`: a warm-started interval takes one Newton round and passes its
/// corrected end on even when the correction was above
/// `COLLOCATION_CORRECTION_MAX` (up to `LOOSE_CORRECTION_MAX`; larger
/// ones iterate on): the caller's Newton then iterates the interval
/// unknowns with its own, and must repeat until the returned value — the
/// largest correction accepted so, 0 when every interval converged — is
/// 0. Measured on the rod at Δt = 1 ms: 1.80 → 1.20 rounds per interval,
/// the same outer iterations, 975 k → 833 k instructions per step
/// (issue 12, BENCHMARKS.md).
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
    loose: bool,
    nodes: &mut [Node],
) -> Result<f64, BeamError> {
    let n = nodes.len() - 1;
    // the largest correction accepted without convergence (loose mode)
    let mut open: f64 = 0.0;
    let rounds = if loose { 1 } else { COLLOCATION_ITERATIONS };
    let mut q = *q0;
    q[X] -= r[0][0];
    q[Y] -= r[0][1];
    let pv = |p: usize| prev.get(p);
    let slope = |f: &State, pt: &Pt| [f[X] + pt[3], f[Y] + pt[4]];
    // the Jacobians' scratch (every evaluation writes all of it) and the
    // interval's solution, reused over the intervals
    let mut jt = [[0.0; NQ]; NQ];
    let (mut f0, mut b0) = sec.eval_blocks(&q, k, b[0], pv(0), &mut jt)?;
    let mut sol = Solved::new(&q, &f0, &b0);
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
        let warm = old.warm && {
            let mut g = old.sq[3];
            for c in 0..NQ {
                let d = q[c] - old.sq[0][c];
                for i in 0..NQ {
                    g[i] += old.step[c][i] * d;
                }
            }
            iv.solve(g, rounds, &mut jt, &mut sol).is_ok()
        };
        if warm {
            open = open.max(sol.open);
        }
        if !warm {
            let mut q1 = axpy(&q, du, &f0);
            let fp = sec.eval(&q1, k, b[pe], pv(pe))?;
            for i in 0..NQ {
                q1[i] = q[i] + 0.5 * du * (f0[i] + fp[i]);
            }
            iv.solve(q1, COLLOCATION_ITERATIONS, &mut jt, &mut sol)?;
        }
        let (st0, stm, ste) = (b[STAGES * j], b[pm], b[pe]);
        let node = &mut nodes[j];
        node.q = q;
        node.q[X] += r[j][0];
        node.q[Y] += r[j][1];
        node.f = f0;
        node.f[X] += st0[3];
        node.f[Y] += st0[4];
        node.sq = [q, sol.qm, sol.qm, sol.q1];
        node.warm = true;
        let sm = slope(&sol.fm, &stm);
        node.ss = [slope(&f0, &st0), sm, sm, slope(&sol.f1, &ste)];
        if sens {
            node.phi = phi;
            for c in 0..NQ {
                node.dphi[c] = b0.mul(&phi[c]);
            }
            // ∂q1/∂q = A⁻¹ (I + Δu/6 (J0 + 4 Jm (½ I + Δu/8 J0))), A = ∂R/∂q1
            if !sol.factored {
                sol.lu = Lu6::unfactored(collocation_matrix(du, &sol.b1, &sol.bm));
                if !sol.lu.factor() {
                    return Err(BeamError::Collocation);
                }
            }
            let mut rows = step_matrix(du, &b0, &sol.bm);
            sol.lu.solve_rows(&mut rows);
            let step = &mut node.step;
            for c in 0..NQ {
                for i in 0..NQ {
                    step[c][i] = rows[i][c];
                }
            }
            if j == 0 {
                // a segment's first interval: `phi = I`, the product is
                // `step` (exactly, up to the sign of zeros)
                phi = *step;
            } else {
                for c in 0..NQ {
                    let mut r = [0.0; NQ];
                    for k in 0..NQ {
                        let bk = phi[c][k];
                        for i in 0..NQ {
                            r[i] += step[k][i] * bk;
                        }
                    }
                    phi[c] = r;
                }
            }
        }
        q = sol.q1;
        f0 = sol.f1;
        b0 = sol.b1;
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
        for c in 0..NQ {
            nodes[n].dphi[c] = b0.mul(&phi[c]);
        }
    }
    Ok(open)
}

/// `∂R/∂q1 = I − Δu/6 (4 Jm (½ I − Δu/8 J1) + J1)` of the collocation
/// residual `R = q1 − q − Δu (f0 + 4 fm + f1)/6`, row-major: by blocks
/// ([`Blocks`]), `I − Δu/6 (2 Jm + J1) + Δu²/12 Jm J1`.
pub(super) fn collocation_matrix(du: f64, j1: &Blocks, jm: &Blocks) -> [[f64; NQ]; NQ] {
    block_matrix(du, -1.0, j1, jm)
}

/// `I + Δu/6 (J0 + 4 Jm (½ I + Δu/8 J0))` (row-major), the derivative
/// of the collocation residual by the interval's start up to sign: by
/// blocks, `I + Δu/6 (J0 + 2 Jm) + Δu²/12 Jm J0`.
pub(super) fn step_matrix(du: f64, j0: &Blocks, jm: &Blocks) -> [[f64; NQ]; NQ] {
    block_matrix(du, 1.0, j0, jm)
}

/// `I + sign·Δu/6 (2 Jm + J) + Δu²/12 Jm J` (row-major) from the 3×3
/// blocks (`sign = ±1`: the negation is exact, so both matrices are the
/// products written out).
fn block_matrix(du: f64, sign: f64, j: &Blocks, jm: &Blocks) -> [[f64; NQ]; NQ] {
    let mut a = [[0.0; NQ]; NQ];
    block_matrix_into(du, sign, j, jm, &mut a);
    a
}

/// [`block_matrix`] written into `a` (every entry), so that a caller's
/// destination is filled in place rather than copied from a returned
/// matrix.
#[inline(always)]
pub(super) fn block_matrix_into(
    du: f64,
    sign: f64,
    j: &Blocks,
    jm: &Blocks,
    a: &mut [[f64; NQ]; NQ],
) {
    let (h6, c2) = (sign * du / 6.0, du * du / 12.0);
    *a = [[0.0; NQ]; NQ];
    for i in 0..3 {
        let (ai, bi) = (IA[i], IB[i]);
        for c in 0..3 {
            a[ai][IA[c]] = c2 * jm.d[i] * j.g[i][c];
            a[bi][IA[c]] = h6 * (2.0 * jm.g[i][c] + j.g[i][c]);
            a[bi][IB[c]] = c2 * jm.g[i][c] * j.d[c];
        }
        a[ai][bi] = h6 * (2.0 * jm.d[i] + j.d[i]);
        a[ai][ai] += 1.0;
        a[bi][bi] += 1.0;
    }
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
    b1: Blocks,
    bm: Blocks,
    /// The factors of `∂R/∂q1` at `b1`, `bm` when `factored` (the last
    /// round made them), else scratch.
    lu: Lu6,
    factored: bool,
    /// The last correction when it was accepted above
    /// [`COLLOCATION_CORRECTION_MAX`] (loose mode), else 0.
    open: f64,
}

impl Solved {
    /// Record the converged `[q1, f1, qm, fm]` with the Jacobian blocks of
    /// the end and midpoint; `factored` when `lu` holds their factors.
    fn accept(&mut self, [q1, f1, qm, fm]: [State; 4], b1: Blocks, bm: Blocks, factored: bool) {
        self.q1 = q1;
        self.f1 = f1;
        self.qm = qm;
        self.fm = fm;
        self.b1 = b1;
        self.bm = bm;
        self.factored = factored;
        self.open = 0.0;
    }

    /// A placeholder at `q` (every field is written before it is read).
    fn new(q: &State, f: &State, j: &Blocks) -> Solved {
        Solved {
            q1: *q,
            f1: *f,
            qm: *q,
            fm: *f,
            b1: *j,
            bm: *j,
            lu: Lu6::unfactored(IDENTITY),
            factored: false,
            open: 0.0,
        }
    }
}

impl Interval<'_> {
    /// Newton on the interval equations from the guess `q1`, into `out`
    /// (`jt` is scratch for the Jacobians); after `rounds` rounds a
    /// correction up to [`LOOSE_CORRECTION_MAX`] is accepted unconverged
    /// (`out.open`).
    pub(super) fn solve(
        &self,
        mut q1: State,
        rounds: usize,
        jt: &mut Sens,
        out: &mut Solved,
    ) -> Result<(), BeamError> {
        let (sec, q, f0, du, k) = (self.sec, self.q, self.f0, self.du, self.k);
        let mut last = f64::INFINITY;
        let mut chord = false;
        for it in 0..COLLOCATION_ITERATIONS {
            let (f1, b1) = sec.eval_blocks(&q1, k, self.be, self.pe, jt)?;
            let mut qm = [0.0; NQ];
            for i in 0..NQ {
                qm[i] = 0.5 * (q[i] + q1[i]) + du / 8.0 * (f0[i] - f1[i]);
            }
            let (fm, bm) = sec.eval_blocks(&qm, k, self.bm, self.pm, jt)?;
            // R = q1 − q − Δu (f0 + 4 fm + f1)/6 and its scale
            let mut res = [0.0; NQ];
            let mut scale = [0.0; NQ];
            let mut small = true;
            let mut norm: f64 = 0.0;
            for i in 0..NQ {
                res[i] = q1[i] - q[i] - du / 6.0 * (f0[i] + 4.0 * fm[i] + f1[i]);
                scale[i] = (q1[i].abs()
                    + q[i].abs()
                    + du / 6.0 * (f0[i].abs() + 4.0 * fm[i].abs() + f1[i].abs())
                    + self.floor[i])
                    .max(f64::MIN_POSITIVE);
                let rel = res[i].abs() / scale[i];
                norm = norm.max(rel);
                small &= rel <= 1e-14;
            }
            // converged: below roundoff, or stagnating there (quadratic
            // convergence no longer reduces it)
            if small || (it >= 2 && norm < 1e-11 && norm >= 0.5 * last) {
                out.accept([q1, f1, qm, fm], b1, bm, false);
                return Ok(());
            }
            last = norm;
            // after a correction below CHORD_MAX the last round's factors
            // are O(δ) off the Jacobians here: a chord step converges as
            // fast (error O(δ²)), without building and factoring ∂R/∂q1
            if !chord {
                out.lu = Lu6::unfactored(collocation_matrix(du, &b1, &bm));
                if !out.lu.factor() {
                    return Err(BeamError::Collocation);
                }
            }
            let mut d = res;
            out.lu.solve(&mut d);
            // a correction this small is the last: quadratic convergence
            // leaves an error C δ² below roundoff (C ≤ 1.1e2 measured on
            // the shipped mechanisms, so ≤ 1e-16 at δ = 1e-9), and f1, fm
            // follow to the same order by their tangents, without another
            // evaluation (the Jacobians stay those of the last one,
            // O(δ) off)
            let mut step: f64 = 0.0;
            for i in 0..NQ {
                step = step.max(d[i].abs() / scale[i]);
            }
            for i in 0..NQ {
                q1[i] -= d[i];
            }
            if !q1.iter().all(|x| x.is_finite()) {
                return Err(BeamError::NonFinite);
            }
            chord = step <= CHORD_MAX;
            let open = step > COLLOCATION_CORRECTION_MAX;
            if !open || (it + 1 >= rounds && step <= LOOSE_CORRECTION_MAX) {
                let d1 = b1.mul(&d);
                let mut dqm = [0.0; NQ];
                let mut f1n = f1;
                for i in 0..NQ {
                    f1n[i] -= d1[i];
                    dqm[i] = -0.5 * d[i] + du / 8.0 * d1[i];
                    qm[i] += dqm[i];
                }
                let dm = bm.mul(&dqm);
                let mut fmn = fm;
                for i in 0..NQ {
                    fmn[i] += dm[i];
                }
                out.accept([q1, f1n, qm, fmn], b1, bm, true);
                if open {
                    out.open = step;
                }
                return Ok(());
            }
        }
        Err(BeamError::Collocation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense `A B` of column-major matrices.
    fn dense_mul(a: &Sens, b: &Sens) -> Sens {
        std::array::from_fn(|c| std::array::from_fn(|i| (0..NQ).map(|k| a[k][i] * b[c][k]).sum()))
    }

    /// Jacobians of both right-hand sides at three points, for every
    /// fidelity (and statics, `k = 0`).
    fn jacobians() -> Vec<[Sens; 3]> {
        let base = Section {
            length: 1.3,
            ei: 2.0,
            ea: Some(500.0),
            kga: Some(80.0),
            rigid: false,
        };
        let secs = [
            base,
            Section { ea: None, ..base },
            Section {
                ea: None,
                kga: None,
                ..base
            },
            Section {
                rigid: true,
                ..base
            },
        ];
        let p = Prev::new(0.4, 2e-3, 0.25, 0.01);
        let pts = [
            [0.3, 1.5, -2.0, 3.0, 0.1, -0.2],
            [-0.7, 0.4, 1.0, -2.5, 0.6, 0.3],
            [1.9, -1.1, 4.0, 0.5, -0.4, 0.8],
        ];
        let mut out = Vec::new();
        for sec in secs {
            for em in [false, true] {
                for k in [[4.0, 0.3], [0.0, 0.0]] {
                    let pv = em.then_some(&p);
                    let js = pts.map(|q| {
                        let mut j = [[0.0; NQ]; NQ];
                        sec.eval_tangent(&q, k, [3.0, -2.0, 0.5, 0.9, 0.1], pv, &IDENTITY, &mut j)
                            .unwrap();
                        j
                    });
                    out.push(js);
                }
            }
        }
        out
    }

    /// The direct blocks of the standard relations are the dense
    /// tangent's, bit for bit (zeros up to sign), for every fidelity, with
    /// and without inertia, at points of both shear signs.
    #[test]
    fn direct_blocks_equal_the_dense_tangent() {
        let base = Section {
            length: 1.3,
            ei: 2.0,
            ea: Some(500.0),
            kga: Some(80.0),
            rigid: false,
        };
        let secs = [
            base,
            Section { ea: None, ..base },
            Section {
                ea: None,
                kga: None,
                ..base
            },
            Section {
                rigid: true,
                ..base
            },
        ];
        let pts = [
            [0.3, 1.5, -2.0, 3.0, 0.1, -0.2],
            [-0.7, 0.4, 1.0, -2.5, 0.6, 0.3],
            [1.9, -1.1, 4.0, 0.5, -0.4, 0.8],
        ];
        let bits = |x: f64| (x + 0.0).to_bits();
        for sec in secs {
            for k in [[4.0, 0.3], [0.0, 0.0]] {
                for q in pts {
                    let b = [3.0, -2.0, 0.5, 0.9, 0.1];
                    let mut j = [[0.0; NQ]; NQ];
                    let f = sec.rhs_tangent(&q, k, b, &IDENTITY, &mut j).unwrap();
                    let (fb, blocks) = sec.rhs_blocks(&q, k, b).unwrap();
                    let dense = Blocks::of(&j);
                    assert_eq!(f.map(bits), fb.map(bits));
                    assert_eq!(dense.d.map(bits), blocks.d.map(bits));
                    assert_eq!(dense.g.map(|r| r.map(bits)), blocks.g.map(|r| r.map(bits)));
                }
            }
        }
    }

    /// The block assembly of `∂R/∂q1` and of the step's right-hand side
    /// equals the dense products it replaces,
    /// `I − Δu/6 (4 Jm (½ I − Δu/8 J1) + J1)` and
    /// `I + Δu/6 (J0 + 4 Jm (½ I + Δu/8 J0))`, to roundoff (the entries
    /// are O(1), each a sum of at most a handful of products).
    #[test]
    fn block_matrices_match_the_dense_products() {
        let du = 0.37;
        for [j0, j1, jm] in jacobians() {
            let half = |j: &Sens, s: f64| -> Sens {
                std::array::from_fn(|c| {
                    std::array::from_fn(|i| s * du / 8.0 * j[c][i] + if c == i { 0.5 } else { 0.0 })
                })
            };
            let (a1, a0) = (
                dense_mul(&jm, &half(&j1, -1.0)),
                dense_mul(&jm, &half(&j0, 1.0)),
            );
            let a = collocation_matrix(du, &Blocks::of(&j1), &Blocks::of(&jm));
            let s = step_matrix(du, &Blocks::of(&j0), &Blocks::of(&jm));
            for c in 0..NQ {
                for i in 0..NQ {
                    let id = if c == i { 1.0 } else { 0.0 };
                    let ea = id - du / 6.0 * (4.0 * a1[c][i] + j1[c][i]);
                    let es = id + du / 6.0 * (j0[c][i] + 4.0 * a0[c][i]);
                    assert!(
                        (a[i][c] - ea).abs() <= 1e-14 * (1.0 + ea.abs()),
                        "A {i},{c}"
                    );
                    assert!(
                        (s[i][c] - es).abs() <= 1e-14 * (1.0 + es.abs()),
                        "B {i},{c}"
                    );
                }
            }
        }
    }

    /// `Lu6` solves `A x = b`: the residual `A x − b` is at roundoff
    /// relative to `|A| |x| + |b|` (backward stability of partial
    /// pivoting for 6×6), one column at a time and all six at once; a
    /// matrix that needs row exchanges (zero leading entries) is among the
    /// cases, and a singular one is refused.
    #[test]
    fn lu6_solves_one_and_six_right_hand_sides() {
        let mut mats: Vec<[[f64; NQ]; NQ]> = jacobians()
            .iter()
            .map(|[_, j1, jm]| collocation_matrix(0.9, &Blocks::of(j1), &Blocks::of(jm)))
            .collect();
        // a permuted, non-symmetric matrix: every pivot needs a swap
        let mut p = [[0.0; NQ]; NQ];
        for i in 0..NQ {
            for c in 0..NQ {
                p[i][c] = 0.1 * ((3 * i + 5 * c) % 7) as f64 - 0.2;
            }
            p[i][(i + 1) % NQ] += 3.0;
            p[i][i] = 0.0;
        }
        mats.push(p);
        let rhs: [[f64; NQ]; NQ] =
            std::array::from_fn(|i| std::array::from_fn(|c| ((i * 7 + c * 3) % 5) as f64 - 1.7));
        for a in mats {
            let mut lu = Lu6::unfactored(a);
            assert!(lu.factor());
            let mut x6 = rhs;
            lu.solve_rows(&mut x6);
            for c in 0..NQ {
                let b: State = std::array::from_fn(|i| rhs[i][c]);
                let mut x = b;
                lu.solve(&mut x);
                for i in 0..NQ {
                    let ax: f64 = (0..NQ).map(|k| a[i][k] * x[k]).sum();
                    let scale: f64 =
                        (0..NQ).map(|k| (a[i][k] * x[k]).abs()).sum::<f64>() + b[i].abs();
                    assert!(
                        (ax - b[i]).abs() <= 1e-14 * scale,
                        "row {i}: {ax} vs {}",
                        b[i]
                    );
                    // the same operations in the same order per column
                    assert!((x6[i][c] - x[i]).abs() <= 1e-15 * x[i].abs(), "col {c}");
                }
            }
        }
        let mut sing = p;
        sing[3] = sing[1];
        assert!(!Lu6::unfactored(sing).factor());
    }
}
