//! Criterion benchmarks of `numerics::sparse` (release build): factor+solve
//! of shooting-like block chains (6×6 blocks, shuffled rows) against
//! nalgebra's dense LU. Regenerate the BENCHMARKS.md table with
//! `cargo bench --bench sparse`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use cmech::numerics::sparse::SparseLu;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector, Matrix6};

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn sym(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Open chain of `m` blocks: 3 base rows, continuity rows `[Q_j | −I]`
/// (orthogonal `Q_j`), 3 tip rows; rows in a pseudo-random order.
/// With `ring`, the last block connects back to the first instead of tip
/// and base rows (still square).
fn chain(m: usize, ring: bool) -> (usize, Vec<(usize, usize)>, Vec<f64>) {
    let mut rng = Rng(m as u64);
    let n = 6 * m;
    let mut pattern = Vec::new();
    let mut values = Vec::new();
    let mut row = 0;
    if !ring {
        for i in 0..3 {
            for k in 0..6 {
                pattern.push((i, k));
                values.push(rng.sym());
            }
        }
        row = 3;
    }
    let links = if ring { m } else { m - 1 };
    for j in 0..links {
        let q = Matrix6::from_fn(|_, _| rng.sym()).qr().q();
        let next = (j + 1) % m;
        for i in 0..6 {
            for k in 0..6 {
                pattern.push((row + i, 6 * j + k));
                values.push(q[(i, k)]);
            }
            pattern.push((row + i, 6 * next + i));
            values.push(-1.0);
        }
        row += 6;
    }
    if !ring {
        for i in 0..3 {
            for k in 0..6 {
                pattern.push((row + i, n - 6 + k));
                values.push(rng.sym());
            }
        }
    }
    // Rename rows by a multiplicative permutation (n and 7919 coprime).
    let perm = |r: usize| (r * 7919) % n;
    for e in &mut pattern {
        e.0 = perm(e.0);
    }
    (n, pattern, values)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sparse");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    for &m in &[10usize, 100, 1000] {
        for ring in [false, true] {
            let (n, pattern, values) = chain(m, ring);
            let kind = if ring { "ring" } else { "chain" };
            let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            g.bench_with_input(
                BenchmarkId::new(format!("analyse/{kind}"), m),
                &m,
                |bch, _| bch.iter(|| SparseLu::analyse(n, &pattern).unwrap()),
            );
            let mut lu = SparseLu::analyse(n, &pattern).unwrap();
            g.bench_with_input(
                BenchmarkId::new(format!("factor_solve/{kind}"), m),
                &m,
                |bch, _| {
                    bch.iter(|| {
                        lu.factor(&values).unwrap();
                        let mut x = b.clone();
                        lu.solve(&mut x).unwrap();
                        x
                    })
                },
            );
            if m <= 100 && !ring {
                g.bench_with_input(BenchmarkId::new("dense_lu/chain", m), &m, |bch, _| {
                    bch.iter(|| {
                        let mut a = DMatrix::zeros(n, n);
                        for (&(r, c), &v) in pattern.iter().zip(&values) {
                            a[(r, c)] += v;
                        }
                        a.lu().solve(&DVector::from_column_slice(&b)).unwrap()
                    })
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
