//! The link equations linearized about a solution, as one sparse matrix
//! pencil `A + s C` (triplets: a chain of interval blocks closed by the
//! joint and end conditions).
//!
//! Every link is discretised on its own grid by Hermite–Simpson
//! collocation in separated form: unknowns are the node states `δq_j` and
//! the interval midpoints `δq_m`, residuals per interval are
//! `δq_m − (δq_j + δq_{j+1})/2 − Δu (δf_j − δf_{j+1})/8` and
//! `δq_{j+1} − δq_j − Δu (δf_j + 4 δf_m + δf_{j+1})/6` (the collocation
//! the time steps use, [`crate::numerics::beam::collocate`]), and the
//! layout's joint and end conditions ([`crate::shooting::EndCondition`])
//! close the system. The perturbed right-hand side is
//! `δf = J(q) δq + s · (L ρI δψ, L ρA δx, L ρA δy)` in the rows `M', h', v'`:
//! `J` the link ODE's tangent at the expanded state (so a preload's
//! internal forces stiffen or soften the links: geometric stiffness), and
//! `s` the inertia coefficient, `s = −ω²` for a motion `∝ e^{iωt}`.
//! Dead loads (forces in the inertial frame, couples, gravity, prescribed
//! rotations) are constants and drop out.
//!
//! Rows and unknowns are scaled as the shooting layout scales them
//! (lengths by `L`, moments by `EI/L`, forces by `EI/L²`).

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use crate::model::Mechanism;
use crate::numerics::beam::{BeamError, State, H, IDENTITY, MOM, NQ, PSI, V, X, Y};
use crate::shooting::{Layout, Workspace};
use nalgebra::DMatrix;

/// Per link plan, the expanded solution at its grid nodes: `(q, q')`.
pub type NodeStates = Vec<Vec<(State, State)>>;

/// A square sparse matrix as triplets `(row, column, value)` (duplicates
/// allowed, summed; no exact zeros stored).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sparse {
    /// Rows = columns.
    pub n: usize,
    /// The entries.
    pub entries: Vec<(usize, usize, f64)>,
}

impl Sparse {
    /// `y = M x`.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for &(r, c, v) in &self.entries {
            y[r] += v * x[c];
        }
    }

    /// `‖M‖∞`, the largest row sum of `|m_ij|`.
    pub fn norm_inf(&self) -> f64 {
        let mut rows = vec![0.0; self.n];
        for &(r, _, v) in &self.entries {
            rows[r] += v.abs();
        }
        rows.into_iter().fold(0.0, f64::max)
    }

    /// `self − other` (entries concatenated).
    pub fn minus(&self, other: &Sparse) -> Sparse {
        let mut entries = self.entries.clone();
        entries.extend(other.entries.iter().map(|&(r, c, v)| (r, c, -v)));
        Sparse { n: self.n, entries }
    }

    /// The dense matrix (for tests and small cross-checks).
    pub fn dense(&self) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for &(r, c, v) in &self.entries {
            m[(r, c)] += v;
        }
        m
    }
}

/// The linearized, scaled system `(A + s C) δ = 0`.
#[derive(Debug, Clone)]
pub struct Pencil {
    /// `∂R/∂δ` at `s = 0` (scaled): the tangent stiffness.
    pub a: Sparse,
    /// `∂R/∂s ∂δ` (scaled): the mass.
    pub c: Sparse,
    /// Per link plan, the index of node 0's first unknown; node `j` is at
    /// `offset + 12 j`, its following midpoint at `offset + 12 j + 6`.
    pub offset: Vec<usize>,
    /// SI value of one scaled unknown.
    pub scale: Vec<f64>,
}

/// Why a linearization could not be built.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearizeError(pub String);

/// The nodes of the current integration held by `ws`.
pub fn node_states(lay: &Layout, ws: &Workspace) -> NodeStates {
    (0..lay.links.len())
        .map(|lp| {
            (0..=lay.links[lp].intervals())
                .map(|i| {
                    let n = ws.node(lay, lp, i);
                    (n.q, n.f)
                })
                .collect()
        })
        .collect()
}

/// The unloaded assembled state (straight links as placed, no internal
/// forces) at the grid nodes.
pub fn straight_states(lay: &Layout, m: &Mechanism) -> Result<NodeStates, BeamError> {
    let mut out = Vec::new();
    for p in &lay.links {
        let l = &m.links[p.link.index()];
        let (sn, cs) = l.placement.angle.sin_cos();
        let n = p.intervals();
        let mut v = Vec::new();
        for i in 0..=n {
            let u = i as f64 / n as f64;
            let q = [
                l.placement.angle,
                0.0,
                0.0,
                0.0,
                l.placement.start[0] + u * l.length * cs,
                l.placement.start[1] + u * l.length * sn,
            ];
            let f = p.section.rhs(&q, [0.0, 0.0], [0.0; 5])?;
            v.push((q, f));
        }
        out.push(v);
    }
    Ok(out)
}

/// `J(q)` row-major: `j[i][c] = ∂f_i/∂q_c`.
fn tangent(sec: &crate::numerics::beam::Section, q: &State) -> Result<[[f64; NQ]; NQ], BeamError> {
    let mut df = [[0.0; NQ]; NQ];
    sec.rhs_tangent(q, [0.0, 0.0], [0.0; 5], &IDENTITY, &mut df)?;
    // df is by columns: df[c][i] = ∂f_i/∂q_c
    Ok(std::array::from_fn(|i| std::array::from_fn(|c| df[c][i])))
}

/// The pencil of `lay` about `states` (see the module doc).
pub fn pencil(lay: &Layout, m: &Mechanism, states: &NodeStates) -> Result<Pencil, LinearizeError> {
    let conds = lay.end_conditions().ok_or_else(|| {
        LinearizeError("a condition reads a point inside a link (a target search)".into())
    })?;
    let mut offset = Vec::new();
    let mut n_unk = 0;
    let mut n_int_rows = 0;
    for p in &lay.links {
        offset.push(n_unk);
        n_unk += 12 * p.intervals() + NQ;
        n_int_rows += 12 * p.intervals();
    }
    let n_rows = n_int_rows + conds.len();
    if n_rows != n_unk {
        return Err(LinearizeError(format!(
            "{n_unk} unknowns but {n_rows} conditions"
        )));
    }
    let mut scale = vec![0.0; n_unk];
    for (lp, p) in lay.links.iter().enumerate() {
        for k in 0..(2 * p.intervals() + 1) {
            for c in 0..NQ {
                scale[offset[lp] + NQ * k + c] = p.scale[c];
            }
        }
    }
    let mut a = Vec::new();
    let mut cm = Vec::new();
    // each row's divisor: the scale of its component
    let mut row_scale = vec![1.0; n_unk];
    let mut row = 0;
    for (lp, p) in lay.links.iter().enumerate() {
        let l = &m.links[p.link.index()];
        let st = &states[lp];
        let n = p.intervals();
        if st.len() != n + 1 {
            return Err(LinearizeError(format!(
                "link `{}`: {} states for {} nodes",
                p.name,
                st.len(),
                n + 1
            )));
        }
        let du = p.du();
        let ll = p.section.length;
        let ri = if l.fidelity.rotary_inertia {
            l.rho_i()
        } else {
            0.0
        };
        // (row, column it multiplies, coefficient) of the inertia
        let mass = [
            (MOM, PSI, ll * ri),
            (H, X, ll * l.rho_a()),
            (V, Y, ll * l.rho_a()),
        ];
        let err = |e: BeamError| LinearizeError(format!("link `{}`: {e}", p.name));
        let jn: Vec<_> = st
            .iter()
            .map(|(q, _)| tangent(&p.section, q))
            .collect::<Result<_, _>>()
            .map_err(err)?;
        for j in 0..n {
            let (q0, f0) = st[j];
            let (q1, f1) = st[j + 1];
            let qm: State =
                std::array::from_fn(|i| 0.5 * (q0[i] + q1[i]) + du * (f0[i] - f1[i]) / 8.0);
            let jm = tangent(&p.section, &qm).map_err(err)?;
            let c0 = offset[lp] + 12 * j;
            let cmid = c0 + NQ;
            let c1 = c0 + 12;
            // δf at a point contributes w·(J δq + s·mass δq) to a row
            let add_f = |a: &mut Vec<(usize, usize, f64)>,
                         cm: &mut Vec<(usize, usize, f64)>,
                         r: usize,
                         i: usize,
                         col: usize,
                         jac: &[[f64; NQ]; NQ],
                         w: f64| {
                for c in 0..NQ {
                    a.push((r, col + c, w * jac[i][c]));
                }
                for (mi, mc, mv) in mass {
                    if mi == i {
                        cm.push((r, col + mc, w * mv));
                    }
                }
            };
            for i in 0..NQ {
                // midpoint definition
                let r = row + i;
                a.extend([(r, cmid + i, 1.0), (r, c0 + i, -0.5), (r, c1 + i, -0.5)]);
                add_f(&mut a, &mut cm, r, i, c0, &jn[j], -du / 8.0);
                add_f(&mut a, &mut cm, r, i, c1, &jn[j + 1], du / 8.0);
                // Simpson's rule
                let r = row + NQ + i;
                a.extend([(r, c1 + i, 1.0), (r, c0 + i, -1.0)]);
                add_f(&mut a, &mut cm, r, i, c0, &jn[j], -du / 6.0);
                add_f(&mut a, &mut cm, r, i, cmid, &jm, -4.0 * du / 6.0);
                add_f(&mut a, &mut cm, r, i, c1, &jn[j + 1], -du / 6.0);
            }
            // row scales: the component's
            for i in 0..2 * NQ {
                row_scale[row + i] = p.scale[i % NQ];
            }
            row += 12;
        }
    }
    for cond in &conds {
        for t in &cond.terms {
            a.push((row, offset[t.plan] + 12 * t.node + t.comp, t.coef));
        }
        row_scale[row] = cond.scale;
        row += 1;
    }
    // row and unknown scales; exact zeros dropped
    let finish = |e: Vec<(usize, usize, f64)>| Sparse {
        n: n_unk,
        entries: e
            .into_iter()
            .filter(|t| t.2 != 0.0)
            .map(|(r, c, v)| (r, c, v / row_scale[r] * scale[c]))
            .collect(),
    };
    Ok(Pencil {
        a: finish(a),
        c: finish(cm),
        offset,
        scale,
    })
}
