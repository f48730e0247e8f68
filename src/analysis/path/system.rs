//! The bordered system of an equilibrium path: the static residuals of the
//! compiled shooting problem (its target search row prescribing the driven
//! coordinate, or dropped when a load is swept) plus one row that fixes
//! the path parameter or the pseudo-arclength, and the tangent and
//! determinant sign of its Jacobian.
//!
//! Unknowns `y` (all scaled): the static layout's `z` (its last entry the
//! found load: the swept load, or the drive's reaction), then for a drive
//! the driven coordinate divided by its length scale.

use crate::numerics::newton::{DenseLu, System};
use crate::shooting::{Layout, Problem, Workspace};

/// The extra row of the bordered system.
#[derive(Debug, Clone)]
pub(super) enum Row {
    /// `y[p] = value`: the parameter held (natural continuation).
    Fixed(f64),
    /// `t · (y − y0) = ds`: the pseudo-arclength constraint.
    Arc {
        /// The last converged point.
        y0: Vec<f64>,
        /// The unit tangent there.
        t: Vec<f64>,
        /// Arclength step (scaled).
        ds: f64,
    },
}

/// The bordered path system over one static layout.
#[derive(Debug)]
pub(super) struct PathSystem {
    /// The static layout with the path's loads and target search.
    pub lay: Layout,
    /// Its integration buffers (static forcing set by the caller).
    pub ws: Workspace,
    /// Length scale of the driven coordinate \[m or 1\], `None` when a
    /// load is swept.
    pub drive: Option<f64>,
    /// The extra row.
    pub row: Row,
    /// The layout's pattern entries kept (rows of the equilibrium).
    keep: Vec<usize>,
    base_len: usize,
    /// The bordered pattern.
    pub pattern: Vec<(usize, usize)>,
    /// Scale of the target row (drive).
    target_scale: f64,
}

impl PathSystem {
    pub(super) fn new(mut lay: Layout, ws: Workspace, drive: Option<f64>) -> Self {
        let n = lay.dim();
        let target_scale = if drive.is_some() {
            lay.set_target(0.0).unwrap_or(1.0)
        } else {
            1.0
        };
        let rows = if drive.is_some() { n } else { n - 1 };
        let dim = n + usize::from(drive.is_some());
        let base = lay.pattern();
        let keep: Vec<usize> = (0..base.len()).filter(|&k| base[k].0 < rows).collect();
        let mut pattern: Vec<(usize, usize)> = keep.iter().map(|&k| base[k]).collect();
        if drive.is_some() {
            pattern.push((n - 1, n));
        }
        pattern.extend((0..dim).map(|j| (dim - 1, j)));
        PathSystem {
            lay,
            ws,
            drive,
            row: Row::Fixed(0.0),
            keep,
            base_len: base.len(),
            pattern,
            target_scale,
        }
    }

    /// Index of the path parameter in `y`.
    pub(super) fn param(&self) -> usize {
        self.dim() - 1
    }

    /// Index of the load in `y`: the swept load, or the drive's reaction.
    pub(super) fn load(&self) -> usize {
        self.lay.dim() - 1
    }

    /// The tangent at a converged `y` oriented along `prev` (`t·prev > 0`),
    /// and whether the bordered Jacobian's determinant `det [J; prevᵀ]` is
    /// positive (its sign is that of `det [J; tᵀ]`, which changes at
    /// bifurcations, not at limit points); `None` if the matrix is singular.
    pub(super) fn tangent(&mut self, y: &[f64], prev: &[f64]) -> Option<(Vec<f64>, bool)> {
        let lu = self.bordered(y, prev)?;
        let n = self.dim();
        let mut x = vec![0.0; n];
        x[n - 1] = 1.0;
        lu.solve(&mut x).ok()?;
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !norm.is_finite() || norm == 0.0 {
            return None;
        }
        x.iter_mut().for_each(|v| *v /= norm);
        Some((x, lu.det_sign()? > 0.0))
    }

    /// The direction of the bordered matrix `[J; tᵀ]`'s null vector at a
    /// bifurcation (`J v = 0`, `t·v = 0`: the secondary branch), by
    /// inverse iteration.
    pub(super) fn null_direction(&mut self, y: &[f64], t: &[f64]) -> Option<Vec<f64>> {
        let lu = self.bordered(y, t)?;
        let n = self.dim();
        let mut v: Vec<f64> = (0..n).map(|i| ((i + 1) as f64).sin()).collect();
        for _ in 0..3 {
            lu.solve(&mut v).ok()?;
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if !norm.is_finite() || norm == 0.0 {
                return None;
            }
            v.iter_mut().for_each(|a| *a /= norm);
        }
        // remove what is left along t
        let along: f64 = v.iter().zip(t).map(|(a, b)| a * b).sum();
        v.iter_mut().zip(t).for_each(|(a, b)| *a -= along * b);
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        v.iter_mut().for_each(|a| *a /= norm);
        // a definite sign: its largest component positive
        let big = v
            .iter()
            .copied()
            .fold(0.0f64, |m, a| if a.abs() > m.abs() { a } else { m });
        if big < 0.0 {
            v.iter_mut().for_each(|a| *a = -*a);
        }
        Some(v)
    }

    fn bordered(&mut self, y: &[f64], last: &[f64]) -> Option<DenseLu> {
        let saved = std::mem::replace(
            &mut self.row,
            Row::Arc {
                y0: y.to_vec(),
                t: last.to_vec(),
                ds: 0.0,
            },
        );
        let n = self.dim();
        let mut r = vec![0.0; n];
        let mut jac = vec![0.0; self.pattern.len()];
        let ok = self.eval(y, &mut r, Some(&mut jac)).is_ok();
        self.row = saved;
        if !ok {
            return None;
        }
        DenseLu::factor(n, &self.pattern, &jac).ok()
    }
}

impl System for PathSystem {
    fn dim(&self) -> usize {
        self.lay.dim() + usize::from(self.drive.is_some())
    }
    fn pattern(&self) -> Vec<(usize, usize)> {
        self.pattern.clone()
    }
    fn eval(&mut self, y: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> Result<(), String> {
        let n = self.lay.dim();
        let dim = self.dim();
        if let Some(l) = self.drive {
            self.lay.set_target(y[n] * l);
        }
        let mut rfull = vec![0.0; n];
        let mut jfull = vec![0.0; self.base_len];
        let want = jac.is_some();
        let mut prob = Problem::at_full_load(&self.lay, &mut self.ws);
        prob.eval(&y[..n], &mut rfull, want.then_some(&mut jfull[..]))?;
        let rows = if self.drive.is_some() { n } else { n - 1 };
        r[..rows].copy_from_slice(&rfull[..rows]);
        let p = dim - 1;
        r[dim - 1] = match &self.row {
            Row::Fixed(v) => y[p] - v,
            Row::Arc { y0, t, ds } => {
                y.iter()
                    .zip(y0)
                    .zip(t)
                    .map(|((a, b), c)| c * (a - b))
                    .sum::<f64>()
                    - ds
            }
        };
        if let Some(j) = jac {
            let mut k = 0;
            for &idx in &self.keep {
                j[k] = jfull[idx];
                k += 1;
            }
            if let Some(l) = self.drive {
                j[k] = -l / self.target_scale;
                k += 1;
            }
            for c in 0..dim {
                j[k + c] = match &self.row {
                    Row::Fixed(_) => f64::from(u8::from(c == p)),
                    Row::Arc { t, .. } => t[c],
                };
            }
        }
        Ok(())
    }
}
