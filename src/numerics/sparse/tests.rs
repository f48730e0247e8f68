//! Unit tests of the sparse solver: zero diagonals, permutations,
//! matching, power-of-two equilibration, a tridiagonal residual.

use super::band_qr::{pow2, rsqrt_exponent};
use super::ordering::{max_matching, Csr, Gather};
use super::*;

/// Dense product `A x` for a pattern/value list.
fn apply(n: usize, pattern: &[(usize, usize)], values: &[f64], x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; n];
    for (&(r, c), &v) in pattern.iter().zip(values) {
        y[r] += v * x[c];
    }
    y
}

#[test]
fn permutation_matrix_with_zero_diagonal() {
    // A = [[0, 2, 0], [0, 0, 3], [4, 0, 0]]: x = (b2/4, b0/2, b1/3).
    let pattern = [(0, 1), (1, 2), (2, 0)];
    let mut lu = SparseLu::analyse(3, &pattern).unwrap();
    lu.factor(&[2.0, 3.0, 4.0]).unwrap();
    let mut b = [1.0, 2.0, 3.0];
    lu.solve(&mut b).unwrap();
    let want = [0.75, 0.5, 2.0 / 3.0];
    for (x, w) in b.iter().zip(want) {
        assert!((x - w).abs() < 1e-15, "{x} vs {w}");
    }
}

#[test]
fn numerically_zero_matched_diagonal() {
    // Full 2×2 pattern, A = [[0, 1], [1, 0]]: the greedy matching pairs
    // row i with column i, whose values are 0. QR does not pivot on the
    // diagonal, so this is fine: x = (b1, b0).
    let pattern = [(0, 0), (0, 1), (1, 0), (1, 1)];
    let mut lu = SparseLu::analyse(2, &pattern).unwrap();
    lu.factor(&[0.0, 1.0, 1.0, 0.0]).unwrap();
    let mut b = [3.0, -5.0];
    lu.solve(&mut b).unwrap();
    assert!(
        (b[0] + 5.0).abs() < 1e-15 && (b[1] - 3.0).abs() < 1e-15,
        "{b:?}"
    );
}

#[test]
fn gather_matches_definition() {
    let map = vec![3, 0, 2, 4, 1, 5];
    let g = Gather::new(map.clone());
    let orig: Vec<f64> = (0..6).map(|k| k as f64 * 1.5).collect();
    let mut v = orig.clone();
    g.apply(&mut v);
    for k in 0..6 {
        assert_eq!(v[k].to_bits(), orig[map[k]].to_bits());
    }
}

#[test]
fn matching_is_perfect_when_it_must_be() {
    // Greedy takes (0,0) then row 1 only has column 0: needs augmenting.
    let pattern = [(0, 0), (0, 1), (1, 0), (2, 1), (2, 2)];
    let csr = Csr::from_pairs(3, pattern.iter().copied());
    let (mr, mc) = max_matching(&csr, 3);
    assert!(!mr.contains(&NONE));
    for r in 0..3 {
        assert_eq!(mc[mr[r]], r);
        assert!(pattern.contains(&(r, mr[r])));
    }
}

#[test]
fn pow2_scale_is_exact_power() {
    let boundaries = [0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
    for m in [1e-300, 3.0e-5, 0.7, 1.0, 1.5, 1.999_999, 6.0, 1e200, 1e-310]
        .into_iter()
        .chain(boundaries)
    {
        let e = rsqrt_exponent(m);
        let s = pow2(e);
        let f = s * s * m;
        if m > f64::MIN_POSITIVE {
            // 4^e·m ∈ [½, 2), and e is −⌊log2(m)/2 + ½⌋ (log2 is exact
            // on powers of two, and far from the boundaries elsewhere)
            assert!((0.5..2.0).contains(&f), "{m} {s} {f}");
            assert_eq!(e, -(m.log2() / 2.0 + 0.5).floor() as i32, "{m}");
        }
        assert_eq!(s.to_bits() & ((1u64 << 52) - 1), 0);
    }
}

#[test]
fn equilibration_settles_on_entries_that_are_powers_of_two() {
    // An entry that is the largest of its row and its column is scaled
    // by both at once (×4^e): 2 → ½ must stay, not flip back to 2.
    // The 1×1 block 2 and the 2×2 block [[8, 1], [1, 8]]: x = b / A.
    let pattern = [(0, 0), (1, 1), (1, 2), (2, 1), (2, 2)];
    let mut lu = SparseLu::analyse(3, &pattern).unwrap();
    lu.factor(&[2.0, 8.0, 1.0, 1.0, 8.0]).unwrap();
    assert!(lu.sweeps <= 3, "{} sweeps", lu.sweeps);
    let mut b = [1.0, 9.0, 9.0];
    lu.solve(&mut b).unwrap();
    for (x, w) in b.iter().zip([0.5, 1.0, 1.0]) {
        assert!((x - w).abs() < 1e-15, "{b:?}");
    }
}

#[test]
fn tridiagonal_residual() {
    // Shuffled tridiagonal with diagonal dominance: backward error of
    // Householder QR is O(n ε).
    let n = 50;
    let mut pattern = Vec::new();
    let mut values = Vec::new();
    for i in 0..n {
        let r = (i * 7) % n; // row permutation
        pattern.push((r, i));
        values.push(4.0 + i as f64 * 0.01);
        if i + 1 < n {
            pattern.push((r, i + 1));
            values.push(-1.0);
        }
        if i > 0 {
            pattern.push((r, i - 1));
            values.push(-1.5);
        }
    }
    let mut lu = SparseLu::analyse(n, &pattern).unwrap();
    let (kl, ku) = lu.bandwidth();
    // Every row couples columns i-1..=i+1 and is matched to one of them.
    assert!(kl + ku <= 4, "bandwidth {kl} {ku}");
    lu.factor(&values).unwrap();
    let b: Vec<f64> = (0..n).map(|k| (k as f64).sin()).collect();
    let mut x = b.clone();
    lu.solve(&mut x).unwrap();
    let ax = apply(n, &pattern, &values, &x);
    let err: f64 = ax
        .iter()
        .zip(&b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-14, "{err}");
}
