//! The phase of a complex determinant on [`SparseLu`]'s ordering: banded
//! LU with partial pivoting (LAPACK `zgbtf2`) in the band storage the
//! analysis laid out (its `kl` spare rows hold the pivoting fill), for
//! counting eigenvalues by the argument principle
//! (`crate::analysis::modes::eigen::count_in_disk`).

use super::{LinearError, SparseLu};
use nalgebra::Complex;

impl SparseLu {
    /// `arg det(M)` (rad, in `(−π, π]`) and `ln |det M|` of the complex
    /// matrix with this pattern and `values` (pattern order, duplicates
    /// summed), up to the constant sign of the analysis's row and column
    /// permutations, which cancels in any phase difference between two
    /// matrices of the same pattern.
    ///
    /// Errors: [`LinearError::Dimension`] for a wrong number of values,
    /// [`LinearError::NonFinite`] for NaN/∞, [`LinearError::Singular`]
    /// when a pivot column is exactly zero (`det M = 0`).
    pub fn determinant_phase(&self, values: &[Complex<f64>]) -> Result<(f64, f64), LinearError> {
        if values.len() != self.slot.len() {
            return Err(LinearError::Dimension(format!(
                "{} values for a pattern of {} entries",
                values.len(),
                self.slot.len()
            )));
        }
        if let Some(index) = values
            .iter()
            .position(|v| !(v.re.is_finite() && v.im.is_finite()))
        {
            return Err(LinearError::NonFinite { index });
        }
        let (n, kl, ku, kv, ldab) = (self.n, self.kl, self.ku, self.kv, self.ldab);
        let mut ab = vec![Complex::new(0.0, 0.0); ldab * n];
        for (&s, &v) in self.slot.iter().zip(values) {
            ab[s] += v;
        }
        // A(i, c) of the ordered matrix, for c − kv ≤ i ≤ c + kl
        let at = |i: usize, c: usize| c * ldab + kv + i - c;
        let (mut arg, mut log) = (0.0, 0.0);
        let mut last = 0; // last column touched by the pivots so far
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let mut p = 0;
            let mut big = 0.0;
            for k in 0..=km {
                let a = ab[at(j + k, j)].norm();
                if a > big {
                    (p, big) = (k, a);
                }
            }
            if big == 0.0 {
                return Err(LinearError::Singular {
                    row: self.row_at[j],
                    col: self.col_at[j],
                });
            }
            last = last.max((j + ku + p).min(n - 1));
            if p != 0 {
                arg += std::f64::consts::PI;
                for c in j..=last {
                    ab.swap(at(j, c), at(j + p, c));
                }
            }
            let d = ab[at(j, j)];
            arg += d.arg();
            log += d.norm().ln();
            for k in 1..=km {
                let l = ab[at(j + k, j)] / d;
                if l == Complex::new(0.0, 0.0) {
                    continue;
                }
                for c in j + 1..=last {
                    let u = ab[at(j, c)];
                    ab[at(j + k, c)] -= l * u;
                }
            }
        }
        let tau = std::f64::consts::TAU;
        let wrapped = arg - tau * (arg / tau).round();
        Ok((wrapped, log))
    }
}
