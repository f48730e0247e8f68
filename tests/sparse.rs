//! Sparse direct solver (`cmech::numerics::sparse`) on matrices built like
//! generalized-shooting Jacobians: chains and rings of dense 6×6 blocks,
//! continuity rows `[J_j | −I]`, pin-joint rows mixing block ends, rows in
//! random order (so the diagonal is mostly structurally zero).
//!
//! Oracles: the residual ‖Ax − b‖₂/‖b‖₂ (backward error of LU with partial
//! pivoting is O(n·ε·growth)), nalgebra's dense LU (forward error
//! O(cond·ε); the generators keep cond moderate by using orthogonal or
//! contractive transfer blocks), and exact small cases worked by hand.

// Helpers outside #[test] fns unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cmech::numerics::sparse::{LinearError, SparseLu};
use nalgebra::{DMatrix, DVector, Matrix6};
use proptest::prelude::*;

/// SplitMix64: small deterministic generator for test matrices.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    fn sym(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
    /// Random orthogonal 6×6 (Q factor of a random matrix).
    fn orthogonal(&mut self) -> Matrix6<f64> {
        let m = Matrix6::from_fn(|_, _| self.sym());
        m.qr().q()
    }
}

/// A square sparse matrix as (row, col) pattern plus values.
#[derive(Clone, Debug)]
struct Sys {
    n: usize,
    pattern: Vec<(usize, usize)>,
    values: Vec<f64>,
}

impl Sys {
    fn new(n: usize) -> Self {
        Sys {
            n,
            pattern: Vec::new(),
            values: Vec::new(),
        }
    }
    fn push(&mut self, r: usize, c: usize, v: f64) {
        self.pattern.push((r, c));
        self.values.push(v);
    }
    fn dense(&self) -> DMatrix<f64> {
        let mut a = DMatrix::zeros(self.n, self.n);
        for (&(r, c), &v) in self.pattern.iter().zip(&self.values) {
            a[(r, c)] += v;
        }
        a
    }
    fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        for (&(r, c), &v) in self.pattern.iter().zip(&self.values) {
            y[r] += v * x[c];
        }
        y
    }
    /// Rename rows by a random permutation and shuffle the entry order.
    fn shuffled(mut self, rng: &mut Rng) -> Self {
        let mut perm: Vec<usize> = (0..self.n).collect();
        rng.shuffle(&mut perm);
        let mut entries: Vec<((usize, usize), f64)> = self
            .pattern
            .iter()
            .map(|&(r, c)| (perm[r], c))
            .zip(self.values.iter().copied())
            .collect();
        rng.shuffle(&mut entries);
        self.pattern = entries.iter().map(|e| e.0).collect();
        self.values = entries.iter().map(|e| e.1).collect();
        self
    }
}

/// Rows expressing block `a`'s end state `J x_a` against block `b`'s start
/// unknowns `x_b`, appended from row `row`: either continuity (`J x_a − x_b`,
/// 6 rows) or a pin joint (positions 0,1 and forces 3,4 continuous, end
/// moment of `a` and start moment of `b` zero, angle 2 free; 6 rows).
fn boundary(sys: &mut Sys, row: usize, a: usize, b: usize, j: &Matrix6<f64>, pin: bool) {
    let (ca, cb) = (6 * a, 6 * b);
    if !pin {
        for i in 0..6 {
            for k in 0..6 {
                sys.push(row + i, ca + k, j[(i, k)]);
            }
            sys.push(row + i, cb + i, -1.0);
        }
        return;
    }
    for (t, &i) in [0usize, 1, 3, 4].iter().enumerate() {
        for k in 0..6 {
            sys.push(row + t, ca + k, j[(i, k)]);
        }
        sys.push(row + t, cb + i, -1.0);
    }
    for k in 0..6 {
        sys.push(row + 4, ca + k, j[(5, k)]);
    }
    sys.push(row + 5, cb + 5, 1.0);
}

/// Open chain of `m` blocks: 3 base rows on block 0, boundaries j → j+1
/// (every fifth-ish one a pin joint), 3 tip rows on block m−1. Transfer
/// blocks are orthogonal, so the chain neither amplifies nor damps.
fn chain(m: usize, seed: u64) -> Sys {
    let mut rng = Rng(seed);
    let mut sys = Sys::new(6 * m);
    for i in 0..3 {
        for k in 0..6 {
            sys.push(i, k, rng.sym());
        }
    }
    for jb in 0..m - 1 {
        let q = rng.orthogonal();
        let pin = rng.below(5) == 0;
        boundary(&mut sys, 3 + 6 * jb, jb, jb + 1, &q, pin);
    }
    let last = 6 * (m - 1);
    for i in 0..3 {
        for k in 0..6 {
            sys.push(3 + last + i, last + k, rng.sym());
        }
    }
    sys.shuffled(&mut rng)
}

/// Closed loop of `m ≥ 2` blocks: boundaries j → (j+1) mod m with
/// orthogonal transfer blocks and a pin joint at block 0 (so the loop
/// product cannot make `I − ∏J` singular), further pins at random.
fn ring(m: usize, seed: u64) -> Sys {
    let mut rng = Rng(seed);
    let mut sys = Sys::new(6 * m);
    for jb in 0..m {
        let q = rng.orthogonal();
        let pin = jb == m - 1 || rng.below(5) == 0;
        boundary(&mut sys, 6 * jb, jb, (jb + 1) % m, &q, pin);
    }
    sys.shuffled(&mut rng)
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn rhs(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng(seed ^ 0xABCD);
    (0..n).map(|_| rng.sym()).collect()
}

/// Solve with SparseLu; return (x, relative residual).
fn sparse_solve(sys: &Sys, b: &[f64]) -> (Vec<f64>, f64) {
    let mut lu = SparseLu::analyse(sys.n, &sys.pattern).unwrap();
    lu.factor(&sys.values).unwrap();
    let mut x = b.to_vec();
    lu.solve(&mut x).unwrap();
    let ax = sys.apply(&x);
    let r: Vec<f64> = ax.iter().zip(b).map(|(a, b)| a - b).collect();
    (x, norm(&r) / norm(b))
}

fn check_against_dense(sys: &Sys, seed: u64) {
    let b = rhs(sys.n, seed);
    let (x, res) = sparse_solve(sys, &b);
    assert!(res < 1e-12, "n = {}: residual {res:e}", sys.n);
    let xd = sys
        .dense()
        .lu()
        .solve(&DVector::from_column_slice(&b))
        .expect("dense LU: singular test matrix");
    let diff: Vec<f64> = x.iter().zip(xd.iter()).map(|(a, b)| a - b).collect();
    let rel = norm(&diff) / xd.norm();
    assert!(rel < 1e-10, "n = {}: sparse vs dense {rel:e}", sys.n);
}

#[test]
fn chains_match_dense_lu() {
    for seed in 0..4 {
        for m in [1, 2, 3, 10, 40] {
            check_against_dense(&chain(m, seed * 100 + m as u64), seed);
        }
    }
}

#[test]
fn rings_match_dense_lu() {
    for seed in 0..4 {
        for m in [2, 3, 10, 40] {
            check_against_dense(&ring(m, seed * 100 + m as u64 + 7), seed);
        }
    }
}

#[test]
fn shuffled_rows_have_zero_diagonal() {
    // The generators must actually exercise the matching: many structural
    // zeros on the diagonal of the raw matrix.
    let sys = chain(40, 3);
    let n = sys.n;
    let on_diag = (0..n).filter(|&i| sys.pattern.contains(&(i, i))).count();
    assert!(on_diag < n / 2, "{on_diag} of {n} diagonal entries present");
}

#[test]
fn bandwidth_independent_of_length() {
    // A chain of blocks is a path in the block graph: RCM levels hold about
    // one block pair, so the band stays within two blocks (12) whatever
    // the length. A ring's BFS levels contain two blocks (one per side):
    // band within four blocks (24).
    for m in [10, 100, 1000] {
        let c = chain(m, 11 + m as u64);
        let lu = SparseLu::analyse(c.n, &c.pattern).unwrap();
        let (kl, ku) = lu.bandwidth();
        assert!(kl.max(ku) <= 12, "chain m = {m}: ({kl}, {ku})");
        let r = ring(m, 13 + m as u64);
        let lu = SparseLu::analyse(r.n, &r.pattern).unwrap();
        let (kl, ku) = lu.bandwidth();
        assert!(kl.max(ku) <= 24, "ring m = {m}: ({kl}, {ku})");
    }
}

#[test]
fn long_chain_and_ring_residual() {
    // n = 6000: dense LU would need ~1.4e11 flops; the band solver checks
    // itself by residual.
    for sys in [chain(1000, 5), ring(1000, 6)] {
        let b = rhs(sys.n, 1);
        let (_, res) = sparse_solve(&sys, &b);
        assert!(res < 1e-12, "n = {}: residual {res:e}", sys.n);
    }
}

#[test]
fn refactor_reuses_analysis() {
    // Same pattern, new values (a Newton iteration): the band storage must
    // be cleared between factorisations.
    let a = chain(20, 1);
    let mut b = a.clone();
    let mut rng = Rng(99);
    for v in b.values.iter_mut() {
        *v *= 1.0 + 0.1 * rng.sym();
    }
    let mut lu = SparseLu::analyse(a.n, &a.pattern).unwrap();
    for sys in [&a, &b, &a] {
        lu.factor(&sys.values).unwrap();
        let rhs = rhs(sys.n, 3);
        let mut x = rhs.clone();
        lu.solve(&mut x).unwrap();
        let r: Vec<f64> = sys.apply(&x).iter().zip(&rhs).map(|(p, q)| p - q).collect();
        assert!(norm(&r) / norm(&rhs) < 1e-12);
    }
}

#[test]
fn badly_scaled_rows_and_columns() {
    // Row i scaled by 1.37·10^(±6), column j by 10^(±4): the solution of
    // D_r A D_c y = D_r b is y = D_c⁻¹ x. Equilibration keeps the relative
    // error at the well-scaled level (cond(A)·ε ≪ 1e-10).
    let sys = chain(30, 8);
    let b = rhs(sys.n, 8);
    let (x, _) = sparse_solve(&sys, &b);
    let mut rng = Rng(4);
    let dr: Vec<f64> = (0..sys.n)
        .map(|_| 1.37 * 10f64.powi(rng.below(13) as i32 - 6))
        .collect();
    let dc: Vec<f64> = (0..sys.n)
        .map(|_| 10f64.powi(rng.below(9) as i32 - 4))
        .collect();
    let mut scaled = sys.clone();
    for (&(r, c), v) in scaled.pattern.iter().zip(scaled.values.iter_mut()) {
        *v *= dr[r] * dc[c];
    }
    let bs: Vec<f64> = b.iter().zip(&dr).map(|(b, d)| b * d).collect();
    let mut lu = SparseLu::analyse(scaled.n, &scaled.pattern).unwrap();
    lu.factor(&scaled.values).unwrap();
    let mut y = bs;
    lu.solve(&mut y).unwrap();
    let xs: Vec<f64> = y.iter().zip(&dc).map(|(y, d)| y * d).collect();
    let diff: Vec<f64> = xs.iter().zip(&x).map(|(a, b)| a - b).collect();
    assert!(
        norm(&diff) / norm(&x) < 1e-10,
        "{:e}",
        norm(&diff) / norm(&x)
    );
}

#[test]
fn duplicates_are_summed() {
    // Split every value v into 0.25 v + 0.75 v (exact in binary), as two
    // entries in random order: same matrix, so the same solution bit for
    // bit up to summation order (≤ a few ulps).
    let sys = chain(15, 2);
    let mut split = Sys::new(sys.n);
    for (&(r, c), &v) in sys.pattern.iter().zip(&sys.values) {
        split.push(r, c, 0.25 * v);
        split.push(r, c, 0.75 * v);
    }
    let mut rng = Rng(5);
    let mut order: Vec<usize> = (0..split.pattern.len()).collect();
    rng.shuffle(&mut order);
    let split = Sys {
        n: split.n,
        pattern: order.iter().map(|&k| split.pattern[k]).collect(),
        values: order.iter().map(|&k| split.values[k]).collect(),
    };
    let b = rhs(sys.n, 2);
    let (x1, _) = sparse_solve(&sys, &b);
    let (x2, res) = sparse_solve(&split, &b);
    assert!(res < 1e-12);
    let diff: Vec<f64> = x1.iter().zip(&x2).map(|(a, b)| a - b).collect();
    assert!(
        norm(&diff) / norm(&x1) < 1e-13,
        "{:e}",
        norm(&diff) / norm(&x1)
    );
    // A pattern entry repeated with values (1, -1) sums to zero: that
    // column of a 1×1 system is numerically zero.
    let mut lu = SparseLu::analyse(1, &[(0, 0), (0, 0)]).unwrap();
    assert_eq!(
        lu.factor(&[1.0, -1.0]),
        Err(LinearError::Singular { row: 0, col: 0 })
    );
    lu.factor(&[1.0, 3.0]).unwrap();
    let mut x = [8.0];
    lu.solve(&mut x).unwrap();
    assert!((x[0] - 2.0).abs() < 1e-15);
}

#[test]
fn structurally_singular_small_exact() {
    // Rows 0,1 only touch column 0 (two equations, one unknown:
    // overdetermined); rows 2,3 touch columns 1..=3 (two equations, three
    // unknowns: underdetermined); row 4 ↔ column 4 is well determined and
    // is not reported although row 4 also touches column 0.
    let pattern = [
        (0, 0),
        (1, 0),
        (2, 1),
        (2, 2),
        (2, 3),
        (3, 1),
        (3, 3),
        (4, 4),
        (4, 0),
    ];
    let err = SparseLu::analyse(5, &pattern).unwrap_err();
    assert_eq!(
        err,
        LinearError::StructurallySingular {
            rows: vec![0, 1, 2, 3],
            cols: vec![0, 1, 2, 3],
        }
    );
    // An empty column and an empty row.
    let err = SparseLu::analyse(3, &[(0, 0), (1, 1), (0, 1)]).unwrap_err();
    assert_eq!(
        err,
        LinearError::StructurallySingular {
            rows: vec![2],
            cols: vec![2],
        }
    );
}

#[test]
fn structurally_singular_chain_names_missing_unknown() {
    // Remove every entry of one unknown column from a shuffled chain: that
    // column must be reported, and every reported index must be in range.
    for m in [3, 20] {
        let sys = chain(m, 21);
        let gone = 6 * (m / 2) + 2;
        let pattern: Vec<(usize, usize)> = sys
            .pattern
            .iter()
            .copied()
            .filter(|&(_, c)| c != gone)
            .collect();
        match SparseLu::analyse(sys.n, &pattern) {
            Err(LinearError::StructurallySingular { rows, cols }) => {
                assert!(cols.contains(&gone), "{cols:?}");
                assert!(!rows.is_empty());
                assert!(rows.iter().chain(&cols).all(|&k| k < sys.n));
            }
            other => panic!("expected StructurallySingular, got {other:?}"),
        }
    }
}

#[test]
fn singular_zero_column_and_row() {
    let sys = chain(10, 31);
    // Column 23 numerically zero (structure kept).
    let col = 23;
    let mut v = sys.values.clone();
    for (k, &(_, c)) in sys.pattern.iter().enumerate() {
        if c == col {
            v[k] = 0.0;
        }
    }
    let mut lu = SparseLu::analyse(sys.n, &sys.pattern).unwrap();
    match lu.factor(&v) {
        Err(LinearError::Singular { row, col: c }) => {
            assert_eq!(c, col);
            assert!(sys.pattern.contains(&(row, col)));
        }
        other => panic!("expected Singular, got {other:?}"),
    }
    // Row 17 numerically zero.
    let row = 17;
    let mut v = sys.values.clone();
    for (k, &(r, _)) in sys.pattern.iter().enumerate() {
        if r == row {
            v[k] = 0.0;
        }
    }
    match lu.factor(&v) {
        Err(LinearError::Singular { row: r, col }) => {
            assert_eq!(r, row);
            assert!(sys.pattern.contains(&(row, col)));
        }
        other => panic!("expected Singular, got {other:?}"),
    }
    // A failed factorisation cannot be used.
    let mut b = vec![1.0; sys.n];
    assert!(matches!(lu.solve(&mut b), Err(LinearError::Dimension(_))));
}

/// Ring of orthogonal blocks whose loop product is `(I + δ E) ∏` with the
/// last block chosen to close the loop: δ = 0 gives `∏ J = I`, so every
/// constant state solves the homogeneous system (rank deficiency 6).
fn closed_ring(m: usize, delta: f64) -> Sys {
    let mut rng = Rng(77);
    let mut qs: Vec<Matrix6<f64>> = (0..m - 1).map(|_| rng.orthogonal()).collect();
    let mut prod = Matrix6::identity();
    for q in &qs {
        prod = q * prod;
    }
    let e = Matrix6::from_fn(|_, _| rng.sym());
    qs.push((Matrix6::identity() + e * delta) * prod.transpose());
    let mut sys = Sys::new(6 * m);
    for (jb, q) in qs.iter().enumerate() {
        boundary(&mut sys, 6 * jb, jb, (jb + 1) % m, q, false);
    }
    sys.shuffled(&mut rng)
}

#[test]
fn singular_closed_loop_detected() {
    // δ = 0: exactly singular up to rounding (pivots ~1e-16 relative).
    let sys = closed_ring(12, 0.0);
    let mut lu = SparseLu::analyse(sys.n, &sys.pattern).unwrap();
    match lu.factor(&sys.values) {
        Err(LinearError::Singular { row, col }) => assert!(row < sys.n && col < sys.n),
        other => panic!("expected Singular, got {other:?}"),
    }
    // δ = 1e-6: nonsingular with smallest singular value ~1e-6, well above
    // the 1e-13 threshold: no error, and a backward error at rounding level
    // (‖Ax − b‖ ≤ 1e-14 ‖A‖_F ‖x‖; the plain residual ‖Ax − b‖/‖b‖ grows
    // with cond ≈ 1e6 and is no oracle here).
    let sys = closed_ring(12, 1e-6);
    let b = rhs(sys.n, 4);
    let (x, res) = sparse_solve(&sys, &b);
    let af = sys.values.iter().map(|v| v * v).sum::<f64>().sqrt();
    let backward = res * norm(&b) / (af * norm(&x));
    assert!(backward < 1e-14, "{backward:e}");
}

#[test]
fn non_finite_rejected() {
    let sys = chain(4, 41);
    let mut lu = SparseLu::analyse(sys.n, &sys.pattern).unwrap();
    for (k, bad) in [
        (5usize, f64::NAN),
        (17, f64::INFINITY),
        (0, f64::NEG_INFINITY),
    ] {
        let mut v = sys.values.clone();
        v[k] = bad;
        assert_eq!(lu.factor(&v), Err(LinearError::NonFinite { index: k }));
    }
    // Finite duplicates whose sum overflows.
    let mut lu2 = SparseLu::analyse(2, &[(0, 1), (1, 0), (1, 0)]).unwrap();
    assert_eq!(
        lu2.factor(&[1.0, 1e308, 1e308]),
        Err(LinearError::NonFinite { index: 1 })
    );
    lu.factor(&sys.values).unwrap();
    let mut b = vec![0.5; sys.n];
    b[7] = f64::NAN;
    assert_eq!(lu.solve(&mut b), Err(LinearError::NonFinite { index: 7 }));
}

#[test]
fn dimension_errors() {
    assert!(matches!(
        SparseLu::analyse(3, &[(0, 0), (3, 1)]),
        Err(LinearError::Dimension(_))
    ));
    let mut lu = SparseLu::analyse(2, &[(0, 1), (1, 0)]).unwrap();
    let mut b = [1.0, 2.0];
    assert!(matches!(lu.solve(&mut b), Err(LinearError::Dimension(_))));
    assert!(matches!(lu.factor(&[1.0]), Err(LinearError::Dimension(_))));
    lu.factor(&[2.0, 4.0]).unwrap();
    let mut short = [1.0];
    assert!(matches!(
        lu.solve(&mut short),
        Err(LinearError::Dimension(_))
    ));
    lu.solve(&mut b).unwrap();
    // [[0, 2], [4, 0]] x = (1, 2): x = (0.5, 0.5).
    assert!((b[0] - 0.5).abs() < 1e-15 && (b[1] - 0.5).abs() < 1e-15);
    // The empty system is fine.
    let mut lu = SparseLu::analyse(0, &[]).unwrap();
    lu.factor(&[]).unwrap();
    lu.solve(&mut []).unwrap();
}

/// Size of a maximum matching by simple augmenting paths (Kuhn), as an
/// independent oracle for structural singularity.
fn kuhn(n: usize, pattern: &[(usize, usize)]) -> usize {
    let mut adj = vec![Vec::new(); n];
    for &(r, c) in pattern {
        adj[r].push(c);
    }
    fn try_row(r: usize, adj: &[Vec<usize>], seen: &mut [bool], mc: &mut [Option<usize>]) -> bool {
        for &c in &adj[r] {
            if !seen[c] {
                seen[c] = true;
                if mc[c].is_none_or(|r2| try_row(r2, adj, seen, mc)) {
                    mc[c] = Some(r);
                    return true;
                }
            }
        }
        false
    }
    let mut mc = vec![None; n];
    (0..n)
        .filter(|&r| try_row(r, &adj, &mut vec![false; n], &mut mc))
        .count()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn random_patterns_never_panic(
        n in 0usize..12,
        raw in prop::collection::vec((0usize..12, 0usize..12, -3i32..4), 0..60),
        rhs_seed in 0u64..1000,
    ) {
        let pattern: Vec<(usize, usize)> = raw.iter().map(|&(r, c, _)| (r % n.max(1), c % n.max(1))).collect();
        let values: Vec<f64> = raw.iter().map(|&(_, _, v)| v as f64 * 0.75).collect();
        let pattern = if n == 0 { Vec::new() } else { pattern };
        let values = if n == 0 { Vec::new() } else { values };
        let matched = kuhn(n, &pattern);
        match SparseLu::analyse(n, &pattern) {
            Err(LinearError::StructurallySingular { rows, cols }) => {
                prop_assert!(matched < n);
                prop_assert!(rows.len() + cols.len() > 0);
                prop_assert!(rows.iter().chain(&cols).all(|&k| k < n));
            }
            Err(e) => prop_assert!(false, "unexpected {e:?}"),
            Ok(mut lu) => {
                prop_assert_eq!(matched, n);
                if lu.factor(&values).is_ok() {
                    let sys = Sys { n, pattern: pattern.clone(), values: values.clone() };
                    let b = rhs(n, rhs_seed);
                    let mut x = b.clone();
                    lu.solve(&mut x).unwrap();
                    // Backward error of partial pivoting: ‖Ax−b‖∞ ≤ c n ε (‖A‖∞‖x‖∞ + ‖b‖∞).
                    let a = sys.dense();
                    let anorm = (0..n).map(|i| a.row(i).iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
                    let xn = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let bn = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let r = sys.apply(&x).iter().zip(&b).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                    prop_assert!(r <= 1e-12 * (anorm * xn + bn), "residual {} vs {} {} {}", r, anorm, xn, bn);
                }
            }
        }
    }
}

/// Mechanism-like block graph: block `b` gets one 6-row block
/// `x_b − Σ_p (0.5/k) Q_pb x_p` over its `k` parents `p` (a joint mixing
/// the ends of several links). The block-row sum of off-diagonal norms is
/// 0.5, so `A = I − T` with `‖T‖ ≤ 0.5` in the block ∞-norm: `‖A⁻¹‖ ≤ 2`,
/// `‖A‖ ≤ 1.5`, cond ≤ 3 whatever the topology (trees, rings, many loops).
fn graph_system(parents: &[Vec<usize>], seed: u64) -> Sys {
    let mut rng = Rng(seed);
    let m = parents.len();
    let mut sys = Sys::new(6 * m);
    for (b, ps) in parents.iter().enumerate() {
        let w = 0.5 / ps.len().max(1) as f64;
        for &p in ps {
            let q = rng.orthogonal() * w;
            for i in 0..6 {
                for k in 0..6 {
                    sys.push(6 * b + i, 6 * p + k, q[(i, k)]);
                }
            }
        }
        for i in 0..6 {
            sys.push(6 * b + i, 6 * b + i, -1.0);
        }
    }
    sys.shuffled(&mut rng)
}

/// Ring of `m` blocks plus a chord from block 0 into block m/2: two
/// independent loops (a theta graph, like a six-bar linkage).
fn theta(m: usize) -> Vec<Vec<usize>> {
    (0..m)
        .map(|b| match b {
            0 => vec![m - 1],
            b if b == m / 2 => vec![b - 1, 0],
            b => vec![b - 1],
        })
        .collect()
}

#[test]
fn two_loops_bandwidth_bounded() {
    // Every BFS level of a theta graph meets each of its three paths in at
    // most one block: levels hold ≤ 3 blocks, the band ≤ 2 levels = 36.
    for m in [30, 300] {
        let sys = graph_system(&theta(m), m as u64);
        let lu = SparseLu::analyse(sys.n, &sys.pattern).unwrap();
        let (kl, ku) = lu.bandwidth();
        assert!(kl.max(ku) <= 36, "m = {m}: ({kl}, {ku})");
        if m == 30 {
            check_against_dense(&sys, 3);
        } else {
            let b = rhs(sys.n, 3);
            let (_, res) = sparse_solve(&sys, &b);
            assert!(res < 1e-12, "{res:e}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_topologies_match_dense(
        raw in prop::collection::vec(prop::collection::vec(0usize..1000, 1..4), 1..25),
        seed in 0u64..1000,
    ) {
        // Random parents (self-loops and repeats allowed): arbitrary trees,
        // cycles and long-range couplings; cond ≤ 3 (see graph_system).
        let m = raw.len();
        let parents: Vec<Vec<usize>> = raw.iter().map(|ps| {
            let mut ps: Vec<usize> = ps.iter().map(|p| p % m).collect();
            ps.sort_unstable();
            ps.dedup();
            ps
        }).collect();
        let sys = graph_system(&parents, seed);
        let b = rhs(sys.n, seed);
        let (x, res) = sparse_solve(&sys, &b);
        prop_assert!(res < 1e-12, "residual {:e}", res);
        let xd = sys.dense().lu().solve(&DVector::from_column_slice(&b)).unwrap();
        let diff: Vec<f64> = x.iter().zip(xd.iter()).map(|(a, b)| a - b).collect();
        prop_assert!(norm(&diff) / xd.norm() < 1e-10);
    }
}

#[test]
fn diagonal_ratio_bounds_condition() {
    // 1/ratio ≤ cond₂ of the equilibrated matrix. Graph systems have
    // every row and column maximum equal to 1 (the −I entries; the others
    // are ≤ 0.5), so equilibration leaves them alone and cond ≤ 3 gives a
    // ratio ≥ 1/3. The near-singular loop (σ_min ≈ 1e-6) must show a ratio
    // below 1e-4.
    let sys = graph_system(&theta(40), 5);
    let mut lu = SparseLu::analyse(sys.n, &sys.pattern).unwrap();
    lu.factor(&sys.values).unwrap();
    assert!(lu.diagonal_ratio() >= 1.0 / 3.0, "{}", lu.diagonal_ratio());
    let sys = closed_ring(12, 1e-6);
    let mut lu = SparseLu::analyse(sys.n, &sys.pattern).unwrap();
    lu.factor(&sys.values).unwrap();
    assert!(lu.diagonal_ratio() < 1e-4, "{}", lu.diagonal_ratio());
}

#[test]
fn huge_band_is_refused() {
    // A star (row 0 couples every column, every row couples column 0)
    // has kl + ku ≥ n − 1 under any symmetric ordering (the centre's row
    // and column reach both ends), so the storage is ≥ n² = 4e8 entries
    // > 2^27: refused before allocating. A 20000-cycle closed by one long
    // edge has bandwidth 2 under RCM and is fine.
    let n = 20_000;
    let mut star: Vec<(usize, usize)> = (0..n).map(|c| (0, c)).collect();
    star.extend((1..n).map(|r| (r, 0)));
    star.extend((1..n).map(|r| (r, r)));
    assert!(matches!(
        SparseLu::analyse(n, &star),
        Err(LinearError::Dimension(_))
    ));
    let cycle: Vec<(usize, usize)> = (0..n).flat_map(|i| [(i, i), (i, (i + 1) % n)]).collect();
    let lu = SparseLu::analyse(n, &cycle).unwrap();
    let (kl, ku) = lu.bandwidth();
    assert!(kl.max(ku) <= 2, "({kl}, {ku})");
}
