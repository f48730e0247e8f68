//! The numeric part of [`SparseLu`]: scatter of the values into band
//! storage, Ruiz equilibration by powers of two, the banded Householder QR
//! factorisation, and the solve (`Qᵀ`, back substitution, permutation).

use super::{LinearError, SparseLu, MAX_EQUILIBRATION_SWEEPS};

impl SparseLu {
    /// Numeric factorisation with values given in pattern order.
    ///
    /// Errors: [`LinearError::Dimension`] if `values.len()` differs from the
    /// pattern length, [`LinearError::NonFinite`] for NaN/∞ (also for a sum
    /// of duplicates that overflows), [`LinearError::Singular`] for an
    /// all-zero row or column or a pivot below the relative threshold
    /// ([`SparseLu::pivot_tolerance`]). After an error, [`SparseLu::solve`]
    /// refuses to run until a factorisation succeeds.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), LinearError> {
        self.factored = false;
        if values.len() != self.slot.len() {
            return Err(LinearError::Dimension(format!(
                "{} values for a pattern of {} entries",
                values.len(),
                self.slot.len()
            )));
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(LinearError::NonFinite { index });
        }
        let (n, kl, kv, ldab) = (self.n, self.kl, self.kv, self.ldab);
        let ab = &mut self.ab;
        ab.fill(0.0);
        for (&s, &v) in self.slot.iter().zip(values) {
            ab[s] += v;
        }

        // All-zero rows and columns, non-finite sums.
        let (rmax, cmax) = (&mut self.work_r, &mut self.work_c);
        rmax.fill(0.0);
        cmax.fill(0.0);
        for &(s, i, j) in &self.uniq {
            let a = ab[s];
            if !a.is_finite() {
                let index = self.slot.iter().position(|&t| t == s).unwrap_or(0);
                return Err(LinearError::NonFinite { index });
            }
            rmax[i] = rmax[i].max(a.abs());
            cmax[j] = cmax[j].max(a.abs());
        }
        let zero = |m: &[f64], at: &[usize]| {
            (0..n)
                .filter(|&i| m[i] < f64::MIN_POSITIVE)
                .min_by_key(|&i| at[i])
        };
        if let Some(i) = zero(rmax, &self.row_at) {
            return Err(LinearError::Singular {
                row: self.row_at[i],
                col: self.col_at[i],
            });
        }
        if let Some(j) = zero(cmax, &self.col_at) {
            return Err(LinearError::Singular {
                row: self.row_at[j],
                col: self.col_at[j],
            });
        }

        // Ruiz equilibration by powers of two (exact): scale rows and
        // columns by 1/√max until every row and column maximum lies in
        // [½, 2). Householder QR is invariant under column scaling but not
        // under row scaling; this removes the effect of mixed units.
        let (rs, cs) = (&mut self.row_scale, &mut self.col_scale);
        rs.fill(1.0);
        cs.fill(1.0);
        for sweep in 0..MAX_EQUILIBRATION_SWEEPS {
            self.sweeps = sweep + 1;
            if sweep > 0 {
                rmax.fill(0.0);
                cmax.fill(0.0);
                for &(s, i, j) in &self.uniq {
                    let a = ab[s].abs() * rs[i] * cs[j];
                    rmax[i] = rmax[i].max(a);
                    cmax[j] = cmax[j].max(a);
                }
            }
            let mut changed = false;
            for (r, &m) in rs.iter_mut().zip(rmax.iter()) {
                let e = rsqrt_exponent(m);
                changed |= e != 0;
                *r *= pow2(e);
            }
            for (c, &m) in cs.iter_mut().zip(cmax.iter()) {
                let e = rsqrt_exponent(m);
                changed |= e != 0;
                *c *= pow2(e);
            }
            if !changed {
                break;
            }
        }
        for &(s, i, j) in &self.uniq {
            ab[s] *= rs[i] * cs[j];
        }

        // Banded Householder QR (LAPACK dlarfg/dlarf conventions): the
        // reflector of column j acts on rows j..=j+km and on the columns
        // j+1..=j+kv that those rows can reach.
        let tol = self.pivot_tolerance;
        let (mut dmin, mut dmax) = (f64::INFINITY, 0.0f64);
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let base = j * ldab + kv;
            let (left, right) = ab.split_at_mut((j + 1) * ldab);
            let x = &mut left[base..=base + km];
            let alpha = x[0];
            let sigma: f64 = x[1..].iter().map(|v| v * v).sum();
            let norm = (alpha * alpha + sigma).sqrt();
            if norm.is_nan() || norm < tol {
                return Err(LinearError::Singular {
                    row: self.row_at[j],
                    col: self.col_at[j],
                });
            }
            dmin = dmin.min(norm);
            dmax = dmax.max(norm);
            if sigma == 0.0 {
                self.tau[j] = 0.0;
                continue;
            }
            let beta = if alpha >= 0.0 { -norm } else { norm };
            let tau = (beta - alpha) / beta;
            let scale = 1.0 / (alpha - beta);
            x[0] = beta;
            for v in &mut x[1..] {
                *v *= scale;
            }
            self.tau[j] = tau;
            let v = &x[1..];
            let jc = (j + kv).min(n - 1);
            for c in j + 1..=jc {
                let top = (c - j - 1) * ldab + kv + j - c;
                let col = &mut right[top..=top + km];
                let w = col[0] + col[1..].iter().zip(v).map(|(a, v)| a * v).sum::<f64>();
                let tw = tau * w;
                col[0] -= tw;
                for (a, &v) in col[1..].iter_mut().zip(v) {
                    *a -= tw * v;
                }
            }
        }
        self.diag_ratio = if n == 0 { 1.0 } else { dmin / dmax };
        self.factored = true;
        Ok(())
    }

    /// Solve A x = b in place (b becomes x), using the last factorisation.
    ///
    /// Errors: [`LinearError::Dimension`] if `rhs.len() != n` or no
    /// factorisation succeeded yet, [`LinearError::NonFinite`] for NaN/∞ in
    /// `rhs`.
    pub fn solve(&self, rhs: &mut [f64]) -> Result<(), LinearError> {
        if !self.factored {
            return Err(LinearError::Dimension(
                "solve needs a successful factor first".to_string(),
            ));
        }
        let (n, kl, kv, ldab) = (self.n, self.kl, self.kv, self.ldab);
        if rhs.len() != n {
            return Err(LinearError::Dimension(format!(
                "right-hand side of length {} for a {n}×{n} matrix",
                rhs.len()
            )));
        }
        if let Some(index) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(LinearError::NonFinite { index });
        }
        let ab = &self.ab;
        self.gather_rows.apply(rhs);
        for (y, &s) in rhs.iter_mut().zip(&self.row_scale) {
            *y *= s;
        }
        // y ← Qᵀ y, one reflector at a time.
        for k in 0..n {
            let tau = self.tau[k];
            if tau == 0.0 {
                continue;
            }
            let km = kl.min(n - 1 - k);
            let base = k * ldab + kv;
            let v = &ab[base + 1..=base + km];
            let y = &mut rhs[k..=k + km];
            let tw = tau * (y[0] + y[1..].iter().zip(v).map(|(a, v)| a * v).sum::<f64>());
            y[0] -= tw;
            for (a, &v) in y[1..].iter_mut().zip(v) {
                *a -= tw * v;
            }
        }
        // Backward: R with upper bandwidth kv, column by column.
        for k in (0..n).rev() {
            let base = k * ldab + kv;
            let yk = rhs[k] / ab[base];
            rhs[k] = yk;
            let m = kv.min(k);
            for (y, &u) in rhs[k - m..k].iter_mut().zip(&ab[base - m..base]) {
                *y -= u * yk;
            }
        }
        for (y, &s) in rhs.iter_mut().zip(&self.col_scale) {
            *y *= s;
        }
        self.gather_cols.apply(rhs);
        Ok(())
    }
}

/// `e = −⌊log2(m)/2 + ½⌋` for a positive finite `m`, so that `2^e ≈ 1/√m`
/// and `4^e·m ∈ [½, 2)`; zero exactly when `m ∈ [½, 2)`. Read off the
/// binary exponent `E` of `m = f·2^E` (`f ∈ [1, 2)`): `e = −⌈E/2⌉`.
///
/// Rounding half up (not half away from zero, as `f64::round` would)
/// matters: an entry that is the maximum of both its row and its column
/// and is scaled to exactly 2 would otherwise flip between 2 and ½ forever,
/// since both scalings act on it at once (measured: the rod's Jacobian at
/// Δt = 1 ms ran all 30 sweeps, flipping one tip row, instead of 6).
pub(super) fn rsqrt_exponent(m: f64) -> i32 {
    // biased exponent; subnormals count as the smallest normal exponent
    let biased = ((m.to_bits() >> 52) & 0x7ff).max(1) as i32;
    let e2 = biased - 1023;
    -((e2 + 1) >> 1).clamp(-500, 500)
}

/// `2^e`, exact, for `|e| ≤ 1000`.
pub(super) fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e.clamp(-1000, 1000)) as u64) << 52)
}
