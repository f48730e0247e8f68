//! Unit tests of the Newton service: Newton on Rosenbrock's residuals, the
//! pattern-aware LU against the textbook LU, the QR fallback.

use super::*;

struct Rosen;
impl System for Rosen {
    fn dim(&self) -> usize {
        2
    }
    fn pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 0), (1, 1)]
    }
    fn eval(&mut self, z: &[f64], r: &mut [f64], j: Option<&mut [f64]>) -> Result<(), String> {
        r[0] = 1.0 - z[0];
        r[1] = 10.0 * (z[1] - z[0] * z[0]);
        if let Some(j) = j {
            j[0] = -1.0;
            j[1] = -20.0 * z[0];
            j[2] = 10.0;
        }
        Ok(())
    }
}

#[test]
fn newton_solves_rosenbrock_residuals() {
    let mut s = Rosen;
    let p = s.pattern();
    let mut lin = Linear::new(2, &p);
    let mut z = [-1.2, 1.0];
    let rep = solve(
        &mut s,
        &mut lin,
        &p,
        &mut z,
        &NewtonSettings {
            tol: 1e-12,
            max_iterations: 30,
            floor: 0.0,
        },
    );
    assert_eq!(rep.termination, Termination::Converged);
    assert!((z[0] - 1.0).abs() < 1e-12 && (z[1] - 1.0).abs() < 1e-12);
    assert!(rep.iterations <= 30, "{}", rep.iterations);
}

/// A linear system whose inner equations settle only after `open`
/// evaluations: Newton does not report convergence before (it evaluates
/// again at the converged point), and does once they have settled.
struct Unsettled {
    open: usize,
    evals: usize,
}
impl System for Unsettled {
    fn dim(&self) -> usize {
        1
    }
    fn pattern(&self) -> Vec<(usize, usize)> {
        vec![(0, 0)]
    }
    fn eval(&mut self, z: &[f64], r: &mut [f64], j: Option<&mut [f64]>) -> Result<(), String> {
        self.evals += 1;
        r[0] = 2.0 * z[0] - 1.0;
        if let Some(j) = j {
            j[0] = 2.0;
        }
        Ok(())
    }
    fn settled(&self) -> bool {
        self.evals > self.open
    }
}

#[test]
fn newton_converges_only_when_the_inner_equations_have_settled() {
    let settings = NewtonSettings {
        tol: 1e-12,
        max_iterations: 10,
        floor: 0.0,
    };
    for (open, evals) in [(0, 2), (2, 3), (4, 5)] {
        let mut s = Unsettled { open, evals: 0 };
        let p = s.pattern();
        let mut lin = Linear::new(1, &p);
        let mut z = [3.0];
        let rep = solve(&mut s, &mut lin, &p, &mut z, &settings);
        assert_eq!(rep.termination, Termination::Converged, "open {open}");
        assert!((z[0] - 0.5).abs() < 1e-15);
        // one Newton step (2 evaluations), then re-evaluations at z until
        // settled
        assert_eq!((s.evals, rep.evaluations), (evals, evals), "open {open}");
        assert!(s.settled());
    }
}

#[test]
fn dense_lu_solves_and_names_singular_pivot() {
    let p = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)];
    let lu = DenseLu::factor(3, &p, &[2.0, 1.0, 1.0, 3.0, 4.0]).unwrap();
    let mut b = [3.0, 4.0, 8.0];
    lu.solve(&mut b).unwrap();
    assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14);
    assert!((b[2] - 2.0).abs() < 1e-14);
    // rows 0 and 1 are parallel: after pivoting on row 1, row 0 is left
    // with nothing in column 1
    let err = DenseLu::factor(3, &p, &[1.0, 1.0, 2.0, 2.0, 4.0]).unwrap_err();
    assert_eq!(err, LinearError::Singular { row: 0, col: 1 });
}

#[test]
fn dense_lu_determinant_sign_follows_pivoting_and_diagonal() {
    // det [[2, 1], [1, 3]] ⊕ [4] = 20 > 0 (no row exchange);
    // [[1, 3], [2, 1]] ⊕ [4] = −20 (row exchange on the pivot 2);
    // [[0, 1], [1, 0]] ⊕ [−1] = +1 (one exchange, one negative pivot)
    let p = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)];
    for (v, sign) in [
        ([2.0, 1.0, 1.0, 3.0, 4.0], 1.0),
        ([1.0, 3.0, 2.0, 1.0, 4.0], -1.0),
        ([0.0, 1.0, 1.0, 0.0, -1.0], 1.0),
    ] {
        let lu = DenseLu::factor(3, &p, &v).unwrap();
        assert_eq!(lu.det_sign(), Some(sign), "{v:?}");
    }
}

/// The textbook right-looking LU with partial pivoting (column-major,
/// every column updated: the implementation `DenseLu` replaced), with
/// its solve; the reference the pattern-aware one must match bit for
/// bit.
fn textbook(
    n: usize,
    pattern: &[(usize, usize)],
    values: &[f64],
    b: &[f64],
) -> Result<Vec<f64>, LinearError> {
    let mut a = vec![0.0; n * n];
    for (&(r, c), &v) in pattern.iter().zip(values) {
        a[c * n + r] += v;
    }
    let amax = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let tiny = 1e-14 * amax.max(f64::MIN_POSITIVE);
    let mut perm: Vec<usize> = (0..n).collect();
    for k in 0..n {
        let (mut p, mut best) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            if a[k * n + i].abs() > best {
                best = a[k * n + i].abs();
                p = i;
            }
        }
        if best.is_nan() || best <= tiny {
            return Err(LinearError::Singular {
                row: perm[p],
                col: k,
            });
        }
        perm.swap(p, k);
        for c in 0..n {
            a.swap(c * n + p, c * n + k);
        }
        let piv = a[k * n + k];
        for i in k + 1..n {
            a[k * n + i] /= piv;
        }
        for c in k + 1..n {
            let akc = a[c * n + k];
            if akc != 0.0 {
                for i in k + 1..n {
                    a[c * n + i] -= a[k * n + i] * akc;
                }
            }
        }
    }
    let mut y: Vec<f64> = perm.iter().map(|&p| b[p]).collect();
    for c in 0..n {
        for i in c + 1..n {
            y[i] -= a[c * n + i] * y[c];
        }
    }
    for c in (0..n).rev() {
        y[c] /= a[c * n + c];
        for i in 0..c {
            y[i] -= a[c * n + i] * y[c];
        }
    }
    Ok(y)
}

/// SplitMix64 in [-1, 1).
struct Rng(u64);
impl Rng {
    fn sym(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A multiple-shooting Jacobian: `m` segments of 6 unknowns, continuity
/// rows `[G_j | −I]` with dense `G_j` scaled by `gain` (the growth of a
/// stiff segment), 3 base rows on segment 0 and 3 tip rows on segment
/// m−1 placed after the continuity rows (as the shooting layout does);
/// with `ring` the base and tip rows couple segment 0 and m−1 instead,
/// a closed loop. Rows are renamed by `r ↦ 7r mod n` if `shuffle`.
fn chain(m: usize, gain: f64, ring: bool, shuffle: bool, seed: u64) -> Sys {
    let Sys {
        n,
        mut pattern,
        mut values,
    } = staircase(m, 6, gain, ring, seed);
    // a duplicate entry (summed)
    pattern.push((0, 0));
    values.push(0.25);
    if shuffle && !n.is_multiple_of(7) {
        for e in &mut pattern {
            e.0 = (7 * e.0) % n;
        }
    }
    Sys { n, pattern, values }
}

/// The rows of [`chain`] and [`defect_chain`]: each continuity row's first
/// `width` columns from its segment's start (6: its own block, 12: its
/// block and the next's) scaled by `gain`, its `−1` on the next segment's
/// diagonal, then the base and tip rows (with `ring`, the tip rows also on
/// segment 0).
fn staircase(m: usize, width: usize, gain: f64, ring: bool, seed: u64) -> Sys {
    let n = 6 * m;
    let mut rng = Rng(seed);
    let (mut pattern, mut values) = (Vec::new(), Vec::new());
    for j in 0..m - 1 {
        for i in 0..6 {
            for k in 0..width {
                pattern.push((6 * j + i, 6 * j + k));
                values.push(gain * rng.sym());
            }
            pattern.push((6 * j + i, 6 * (j + 1) + i));
            values.push(-1.0);
        }
    }
    let base = 6 * (m - 1);
    for i in 0..3 {
        for k in [0, 2, 4] {
            pattern.push((base + i, k + (i % 2)));
            values.push(rng.sym());
        }
        for k in 0..6 {
            pattern.push((base + 3 + i, n - 6 + k));
            values.push(rng.sym());
            if ring {
                pattern.push((base + 3 + i, k));
                values.push(rng.sym());
            }
        }
    }
    Sys { n, pattern, values }
}

struct Sys {
    n: usize,
    pattern: Vec<(usize, usize)>,
    values: Vec<f64>,
}

#[test]
fn pattern_lu_is_bit_identical_to_the_textbook_lu() {
    for (m, gain, ring, shuffle) in [
        (1, 1.0, false, false),
        (4, 1.0, false, false),
        (8, 30.0, false, false),
        (8, 1.0, true, false),
        (9, 5.0, false, true),
        (13, 1.0, true, true),
    ] {
        let sys = chain(m, gain, ring, shuffle, m as u64);
        let b: Vec<f64> = (0..sys.n).map(|k| (k as f64 * 0.7).sin()).collect();
        let want = textbook(sys.n, &sys.pattern, &sys.values, &b).unwrap();
        let mut lu = DenseLu::new(sys.n, &sys.pattern);
        // refactor twice: the second must not see the fill of the first
        let other: Vec<f64> = sys.values.iter().map(|v| v * 1.5 - 0.1).collect();
        lu.refactor(&other).unwrap();
        lu.refactor(&sys.values).unwrap();
        let mut x = b.clone();
        lu.solve(&mut x).unwrap();
        for (k, (x, w)) in x.iter().zip(&want).enumerate() {
            assert_eq!(
                x.to_bits(),
                w.to_bits(),
                "m {m} ring {ring}: x[{k}] {x} vs {w}"
            );
        }
        // and it solves: ‖A x − b‖∞ at roundoff of ‖A‖‖x‖
        let mut ax = vec![0.0; sys.n];
        for (&(r, c), &v) in sys.pattern.iter().zip(&sys.values) {
            ax[r] += v * x[c];
        }
        let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = ax
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(err < 1e-12 * gain * xmax.max(1.0), "m {m}: residual {err}");
    }
}

#[test]
fn pattern_lu_names_the_same_singular_pivot_as_the_textbook_lu() {
    let b = vec![1.0; 48];
    // a tip row that repeats another one: dependent rows
    let mut sys = chain(8, 2.0, false, false, 3);
    let tip0: Vec<usize> = (0..sys.pattern.len())
        .filter(|&e| sys.pattern[e].0 == 45)
        .collect();
    let tip1: Vec<usize> = (0..sys.pattern.len())
        .filter(|&e| sys.pattern[e].0 == 46)
        .collect();
    for (&e0, &e1) in tip0.iter().zip(&tip1) {
        sys.values[e1] = 2.0 * sys.values[e0];
    }
    // a zero column (unknown 9) and a zero residual (row 3)
    let mut zero_col = chain(8, 2.0, false, false, 4);
    for (e, &(r, c)) in zero_col.pattern.iter().enumerate() {
        if c == 9 || r == 3 {
            zero_col.values[e] = 0.0;
        }
    }
    // an all-zero residual row, and a NaN entry
    let mut zero_row = chain(8, 2.0, true, true, 5);
    let mut nan = chain(8, 2.0, false, false, 6);
    for (e, &(r, _)) in zero_row.pattern.iter().enumerate() {
        if r == 17 {
            zero_row.values[e] = 0.0;
        }
    }
    for (e, &(r, c)) in nan.pattern.iter().enumerate() {
        if (r, c) == (7, 7) {
            nan.values[e] = f64::NAN;
        }
    }
    for sys in [sys, zero_col, zero_row, nan] {
        let want = textbook(sys.n, &sys.pattern, &sys.values, &b).unwrap_err();
        let got = DenseLu::factor(sys.n, &sys.pattern, &sys.values).unwrap_err();
        assert_eq!(got, want);
        assert!(matches!(got, LinearError::Singular { .. }), "{got:?}");
    }
}

#[test]
fn dense_lu_refuses_bad_sizes_and_stale_solves() {
    let mut lu = DenseLu::new(2, &[(0, 0), (1, 2)]);
    assert!(matches!(
        lu.refactor(&[1.0, 1.0]),
        Err(LinearError::Dimension(_))
    ));
    let mut lu = DenseLu::new(2, &[(0, 0), (1, 1)]);
    assert!(matches!(
        lu.refactor(&[1.0]),
        Err(LinearError::Dimension(_))
    ));
    let mut b = [1.0, 2.0];
    assert!(matches!(lu.solve(&mut b), Err(LinearError::Dimension(_))));
    lu.refactor(&[2.0, 4.0]).unwrap();
    assert!(matches!(
        lu.solve(&mut [1.0]),
        Err(LinearError::Dimension(_))
    ));
    lu.solve(&mut b).unwrap();
    // x = (1/2, 2/4), exact in binary
    assert_eq!(b.map(f64::to_bits), [0.5f64.to_bits(); 2]);
    // a failed factorisation invalidates the last one
    assert!(lu.refactor(&[2.0, 0.0]).is_err());
    assert!(matches!(lu.solve(&mut b), Err(LinearError::Dimension(_))));
}

#[test]
fn large_growth_falls_back_to_the_qr() {
    // Wilkinson's matrix: 1 on the diagonal and in the last column, −1
    // below the diagonal. Partial pivoting does not swap, and the last
    // column doubles at every step: U_{n−1,n−1} = 2^{n−1}, growth
    // 2^{n−1} exactly (Higham 2002, §9.4). With x = (1, …, 1),
    // b_i = 2 − i for i < n−1 and b_{n−1} = 2 − n.
    let n = 60;
    let mut pattern = Vec::new();
    let mut values = Vec::new();
    for i in 0..n {
        for j in 0..i {
            pattern.push((i, j));
            values.push(-1.0);
        }
        pattern.push((i, i));
        values.push(1.0);
        if i + 1 < n {
            pattern.push((i, n - 1));
            values.push(1.0);
        }
    }
    let b: Vec<f64> = (0..n)
        .map(|i| {
            if i + 1 < n {
                2.0 - i as f64
            } else {
                2.0 - n as f64
            }
        })
        .collect();
    let lu = DenseLu::factor(n, &pattern, &values).unwrap();
    assert_eq!(lu.growth().to_bits(), 2f64.powi(n as i32 - 1).to_bits());
    let mut lin = Linear::new(n, &pattern);
    lin.factor(&values).unwrap();
    assert!(lin.fell_back());
    let mut x = b.clone();
    lin.apply(&mut x).unwrap();
    let err = x.iter().fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
    assert!(err < 1e-12, "QR error {err}");
    // the LU alone loses the solution (2^59 ε ≫ 1)
    let mut y = b;
    lu.solve(&mut y).unwrap();
    let err_lu = y.iter().fold(0.0f64, |m, v| m.max((v - 1.0).abs()));
    assert!(err_lu > 1e-3, "LU error {err_lu}");
    // a benign chain stays with the LU
    let sys = chain(8, 3.0, true, true, 9);
    let mut lin = Linear::new(sys.n, &sys.pattern);
    lin.factor(&sys.values).unwrap();
    assert!(!lin.fell_back());
}

#[test]
fn block_lu_is_bit_identical_to_the_textbook_lu_on_staircases() {
    for (m, gain, shuffle) in [
        (1, 1.0, false),
        (4, 1.0, false),
        (8, 30.0, false),
        (9, 5.0, true),
        (13, 1.0, true),
    ] {
        let sys = chain(m, gain, false, shuffle, m as u64);
        let b: Vec<f64> = (0..sys.n).map(|k| (k as f64 * 0.7).sin()).collect();
        let want = textbook(sys.n, &sys.pattern, &sys.values, &b).unwrap();
        let mut lu = BlockLu::new(sys.n, &sys.pattern).expect("a staircase fits");
        // refactor twice: the second must not see the first's values
        let other: Vec<f64> = sys.values.iter().map(|v| v * 1.5 - 0.1).collect();
        assert!(lu.refactor(&other));
        assert!(lu.refactor(&sys.values));
        let mut x = b.clone();
        assert!(lu.solve(&mut x));
        for (k, (x, w)) in x.iter().zip(&want).enumerate() {
            assert_eq!(x.to_bits(), w.to_bits(), "m {m}: x[{k}] {x} vs {w}");
        }
        let dense = DenseLu::factor(sys.n, &sys.pattern, &sys.values).unwrap();
        let rel = (lu.growth() - dense.growth()).abs() / dense.growth();
        // the block LU takes max |A| before duplicates are summed
        assert!(
            rel < 0.1,
            "m {m}: growth {} vs {}",
            lu.growth(),
            dense.growth()
        );
        // Linear takes the block LU and solves the same
        let mut lin = Linear::new(sys.n, &sys.pattern);
        lin.factor(&sys.values).unwrap();
        let mut y = b.clone();
        lin.apply(&mut y).unwrap();
        assert_eq!(x, y);
        let mut short = vec![0.0; sys.n - 1];
        assert!(!lu.solve(&mut short));
    }
}

#[test]
fn block_lu_refuses_what_does_not_fit_and_leaves_singular_pivots_to_the_dense_lu() {
    // a ring couples the last block with the first
    let sys = chain(8, 1.0, true, false, 2);
    assert!(BlockLu::new(sys.n, &sys.pattern).is_none());
    // n not a multiple of 6, an entry outside the matrix
    assert!(BlockLu::new(5, &[(0, 0)]).is_none());
    assert!(BlockLu::new(6, &[(0, 6)]).is_none());
    // a tip row repeating another: the block LU fails, Linear reports the
    // dense LU's pivot
    let mut sys = chain(8, 2.0, false, false, 3);
    let row = |sys: &Sys, r| -> Vec<usize> {
        (0..sys.pattern.len())
            .filter(|&e| sys.pattern[e].0 == r)
            .collect()
    };
    for (e0, e1) in row(&sys, 45).into_iter().zip(row(&sys, 46)) {
        sys.values[e1] = 2.0 * sys.values[e0];
    }
    let mut lu = BlockLu::new(sys.n, &sys.pattern).unwrap();
    assert!(!lu.refactor(&sys.values));
    let mut x = vec![1.0; sys.n];
    assert!(!lu.solve(&mut x));
    let want = DenseLu::factor(sys.n, &sys.pattern, &sys.values).unwrap_err();
    let mut lin = Linear::new(sys.n, &sys.pattern);
    assert_eq!(lin.factor(&sys.values).unwrap_err(), want);
    // a NaN fails the block LU too
    let mut nan = chain(4, 1.0, false, false, 5);
    nan.values[3] = f64::NAN;
    let mut lu = BlockLu::new(nan.n, &nan.pattern).unwrap();
    assert!(!lu.refactor(&nan.values));
}

#[test]
fn block_lu_refuses_a_non_finite_value_anywhere_and_leaves_no_trace() {
    let sys = chain(4, 1.0, false, false, 6);
    let b: Vec<f64> = (0..sys.n).map(|k| (k as f64 * 0.3).cos()).collect();
    let want = textbook(sys.n, &sys.pattern, &sys.values, &b).unwrap();
    let mut lu = BlockLu::new(sys.n, &sys.pattern).unwrap();
    // every position: the four folding lanes and the remainder
    for e in 0..sys.values.len() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = sys.values.clone();
            v[e] = bad;
            assert!(!lu.refactor(&v), "entry {e} = {bad} accepted");
            let mut x = b.clone();
            assert!(!lu.solve(&mut x), "solve after a refused factorisation");
        }
    }
    // the next finite factorisation is the textbook's, bit for bit
    assert!(lu.refactor(&sys.values));
    let mut x = b.clone();
    assert!(lu.solve(&mut x));
    for (k, (x, w)) in x.iter().zip(&want).enumerate() {
        assert_eq!(x.to_bits(), w.to_bits(), "x[{k}] {x} vs {w}");
    }
}

/// A defect-form staircase (the shooting Jacobian of a collocated link):
/// continuity rows `[G_j | H_j]` over two whole blocks in column order
/// with the `−I` of the next start a second entry on the diagonal of
/// `H_j`, 3 base rows on segment 0 and 3 tip rows on segment m−1.
fn defect_chain(m: usize, seed: u64) -> Sys {
    staircase(m, 12, 1.0, false, seed)
}

#[test]
fn block_lu_is_bit_identical_to_the_textbook_lu_on_defect_staircases() {
    for m in [2, 5, 9] {
        let sys = defect_chain(m, 40 + m as u64);
        let b: Vec<f64> = (0..sys.n).map(|k| (k as f64 * 0.9).cos()).collect();
        let want = textbook(sys.n, &sys.pattern, &sys.values, &b).unwrap();
        let mut lu = BlockLu::new(sys.n, &sys.pattern).expect("a staircase fits");
        // a NaN inside a whole-window run is refused; a factorisation of
        // other values in between leaves no trace
        let mut bad = sys.values.clone();
        bad[7] = f64::NAN;
        assert!(!lu.refactor(&bad), "m {m}: NaN accepted");
        let other: Vec<f64> = sys.values.iter().map(|v| v * 0.5 + 0.3).collect();
        assert!(lu.refactor(&other));
        assert!(lu.refactor(&sys.values));
        let mut x = b.clone();
        assert!(lu.solve(&mut x));
        for (k, (x, w)) in x.iter().zip(&want).enumerate() {
            assert_eq!(x.to_bits(), w.to_bits(), "m {m}: x[{k}] {x} vs {w}");
        }
        // and the residual is round-off: ‖A x − b‖∞ ≤ 1e-12 ‖b‖∞ · n
        let mut ax = vec![0.0; sys.n];
        for (&(r, c), v) in sys.pattern.iter().zip(&sys.values) {
            ax[r] += v * x[c];
        }
        let res = ax
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(res < 1e-12 * sys.n as f64, "m {m}: residual {res}");
    }
}
