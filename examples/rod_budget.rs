//! Accuracy-vs-cost budget for issue 3's speed target: the paper's steel
//! rod (`mechanisms/steel_rod.mech`, cantilever L = 1.11 m released from a
//! tip-loaded static shape with tip y₀ = 0.4061 m), 2 s simulated, at the
//! settings giving ≤ 1e-3 m error in `tip.y` at t = 1 s, in ≤ 30 ms.
//!
//! A linear Euler–Bernoulli modal model of the released cantilever (exact
//! β_kL roots, the first [`MODES`] modes, ω₁ from the measured nonlinear
//! period) gives each time scheme's error in `tip.y` at t = 1 s and over the
//! window t ∈ [0.9, 1.1] s; a cost model calibrated on two measured
//! generalized-α runs gives its wall time, with the node count the solver
//! itself would choose (`shooting::Layout`). The tables and conclusions
//! are in `docs/rod-budget.md`.
//!
//! ```text
//! cargo run --release --example rod_budget
//! ```
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::testing::steel_rod;
use cmech::analysis::transient::engine::{segment_c, SEGMENT_HALVINGS};
use cmech::model::{Mechanism, Scheme};
use cmech::numerics::scheme::SchemeParams;
use cmech::shooting::Layout;
use nalgebra::{Complex, Matrix3, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Instant;

/// Rod length \[m\].
const L: f64 = 1.11;
/// Tip y of the static shape the rod is released from \[m\].
const TIP0: f64 = 0.4061;
/// Measured nonlinear first period of the released rod \[s\] (BENCHMARKS.md).
const PERIOD1: f64 = 0.4727;
/// Modes in the model.
const MODES: usize = 8;
/// Simulated time \[s\].
const DURATION: f64 = 2.0;
/// Accuracy target on `tip.y` at t = 1 s \[m\].
const TOL: f64 = 1e-3;
/// Issue 3's wall-time target \[ms\] (and its aim, 10 ms).
const TARGET_MS: f64 = 30.0;
/// The window around t = 1 s over which the honest error is the maximum \[s\].
const WINDOW: (f64, f64) = (0.9, 1.1);
/// Time steps of the tables \[ms\].
const DTS_MS: [f64; 13] = [
    10.0, 8.0, 6.0, 5.0, 4.0, 3.0, 2.5, 2.0, 1.5, 1.0, 0.8, 0.625, 0.5,
];
/// Residual evaluations per implicit solve (a generalized-α step of the rod:
/// ≈ 3 Newton iterations, ≈ 4 evaluations; BENCHMARKS.md).
const EVALS_PER_SOLVE: f64 = 4.0;

type Cx = Complex<f64>;

/// β L, the k-th root (k ≥ 1) of the cantilever's 1 + cos β cosh β = 0
/// (Newton on the well-scaled cos β + 1/cosh β).
fn beta_root(k: usize) -> f64 {
    let mut b = (2.0 * k as f64 - 1.0) * FRAC_PI_2;
    for _ in 0..60 {
        let f = b.cos() + 1.0 / b.cosh();
        let df = -b.sin() - b.tanh() / b.cosh();
        let db = f / df;
        b -= db;
        if db.abs() < 1e-15 * b {
            break;
        }
    }
    b
}

/// Tip value φ(1) of the cantilever mode `cosh βx − cos βx − σ(sinh βx −
/// sin βx)` (∫₀¹ φ² = 1), with `cosh β − σ sinh β` written without the
/// cancellation of large terms.
fn phi_tip(b: f64) -> f64 {
    let den = b.sinh() + b.sin();
    let sigma = (b.cosh() + b.cos()) / den;
    (b.cosh() * b.sin() - b.cos() * b.sinh()) / den - b.cos() + sigma * b.sin()
}

/// The released cantilever: tip y(t) = Σ A_k cos ω_k t.
struct Modal {
    /// β_k L.
    beta: Vec<f64>,
    /// Tip amplitudes \[m\], Σ A_k = y₀.
    amp: Vec<f64>,
    /// Angular frequencies \[rad/s\].
    omega: Vec<f64>,
}

impl Modal {
    /// `n` modes; `scale_high` multiplies ω_k for k ≥ 2 (robustness check).
    fn new(n: usize, scale_high: f64) -> Modal {
        let beta: Vec<f64> = (1..=n).map(beta_root).collect();
        // tip-load static shape: modal weights φ_k(L)²/(β_k L)⁴ (Σ over all = 1/3)
        let w: Vec<f64> = beta
            .iter()
            .map(|&b| phi_tip(b).powi(2) / b.powi(4))
            .collect();
        let tot: f64 = w.iter().sum();
        let amp = w.iter().map(|x| TIP0 * x / tot).collect();
        let w1 = 2.0 * PI / PERIOD1;
        let omega = beta
            .iter()
            .enumerate()
            .map(|(k, b)| w1 * (b / beta[0]).powi(2) * if k > 0 { scale_high } else { 1.0 })
            .collect();
        Modal { beta, amp, omega }
    }
    fn exact(&self, t: f64) -> f64 {
        self.amp
            .iter()
            .zip(&self.omega)
            .map(|(a, w)| a * (w * t).cos())
            .sum()
    }
}

/// How a scheme advances one mode.
#[derive(Clone)]
enum Kind {
    /// Runge–Kutta tableau `(A, b)` on the first-order form.
    Rk(Vec<Vec<f64>>, Vec<f64>),
    /// Composition of trapezoidal sub-steps `x_i Δt`.
    TrapComposition(Vec<f64>),
    /// Generalized-α (Newmark when α = 0) on the second-order form.
    Alpha(SchemeParams),
}

/// A time scheme with its cost data.
#[derive(Clone)]
struct Method {
    name: &'static str,
    kind: Kind,
    /// Implicit (Newton) solves per step, in generalized-α-step equivalents.
    solves: f64,
    /// Inertia coefficient of a solve times Δt² (the `c` the nodes are sized
    /// for: the largest one a step uses).
    c_dt2: f64,
}

/// How a second-order scheme starts from the released shape.
#[derive(Clone, Copy, PartialEq)]
enum Start {
    /// The consistent modal state `(A, 0, −ω²A)`.
    Exact,
    /// The solver's default: the first step by Newmark `(β, γ) = (½, 1)`.
    Release,
}

/// `R(z) = 1 + z bᵀ (I − zA)⁻¹ 1`.
fn rk_stability(a: &[Vec<f64>], b: &[f64], z: Cx) -> Cx {
    let s = b.len();
    let one = Cx::new(1.0, 0.0);
    let mut m: Vec<Vec<Cx>> = a
        .iter()
        .enumerate()
        .map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(|(j, &aij)| if i == j { one } else { Cx::new(0.0, 0.0) } - z * aij)
                .collect()
        })
        .collect();
    let mut r = vec![one; s];
    // Gaussian elimination with partial pivoting (s ≤ 5)
    for col in 0..s {
        let p = (col..s)
            .max_by(|&i, &j| m[i][col].norm().total_cmp(&m[j][col].norm()))
            .unwrap();
        m.swap(col, p);
        r.swap(col, p);
        let (top, rest) = m.split_at_mut(col + 1);
        let pivot = &top[col];
        for (k, row) in rest.iter_mut().enumerate() {
            let f = row[col] / pivot[col];
            for (x, y) in row.iter_mut().zip(pivot).skip(col) {
                *x -= f * y;
            }
            let rc = r[col];
            r[col + 1 + k] -= f * rc;
        }
    }
    for col in (0..s).rev() {
        let acc = (col + 1..s).fold(r[col], |acc, k| acc - m[col][k] * r[k]);
        r[col] = acc / m[col][col];
    }
    one + z * b.iter().zip(&r).map(|(bi, ri)| ri * bi).sum::<Cx>()
}

fn trap_r(z: Cx) -> Cx {
    (1.0 + z / 2.0) / (1.0 - z / 2.0)
}

/// Generalized-α amplification of `(q, v, a)` for `q̈ + ω² q = 0`:
/// `(1−α_m) a₁ + α_m a₀ + ω²((1−α_f) q₁ + α_f q₀) = 0` with Newmark's
/// `q₁ = q₀ + Δt v₀ + Δt²((½−β) a₀ + β a₁)`, `v₁ = v₀ + Δt((1−γ) a₀ + γ a₁)`.
fn alpha_matrix(p: &SchemeParams, w: f64, dt: f64) -> Matrix3<f64> {
    let SchemeParams {
        alpha_m: am,
        alpha_f: af,
        beta: b,
        gamma: g,
    } = *p;
    let w2 = w * w;
    #[rustfmt::skip]
    let lhs = Matrix3::new(
        1.0, 0.0, -b * dt * dt,
        0.0, 1.0, -g * dt,
        w2 * (1.0 - af), 0.0, 1.0 - am,
    );
    #[rustfmt::skip]
    let rhs = Matrix3::new(
        1.0, dt, (0.5 - b) * dt * dt,
        0.0, 1.0, (1.0 - g) * dt,
        -w2 * af, 0.0, -am,
    );
    lhs.try_inverse().unwrap() * rhs
}

impl Method {
    /// Stability function at `z` (one-step RK-type schemes only).
    fn r(&self, z: Cx) -> Option<Cx> {
        match &self.kind {
            Kind::Rk(a, b) => Some(rk_stability(a, b, z)),
            Kind::TrapComposition(x) => Some(x.iter().map(|&xi| trap_r(z * xi)).product()),
            Kind::Alpha(_) => None,
        }
    }

    /// Numerical tip y at steps `n0..=n1` of size `dt`.
    fn tip_series(&self, md: &Modal, dt: f64, n0: usize, n1: usize, start: Start) -> Vec<f64> {
        let mut out = vec![0.0; n1 + 1 - n0];
        for (&amp, &w) in md.amp.iter().zip(&md.omega) {
            match &self.kind {
                Kind::Alpha(p) => {
                    let t = alpha_matrix(p, w, dt);
                    let mut x = Vector3::new(amp, 0.0, -w * w * amp);
                    let mut first = 0;
                    if start == Start::Release {
                        let q1 = amp / (1.0 + 0.5 * w * w * dt * dt);
                        let a1 = -w * w * q1;
                        x = Vector3::new(q1, dt * a1, a1);
                        first = 1;
                        if n0 <= 1 {
                            out[1 - n0] += q1;
                        }
                    }
                    if n0 == 0 {
                        out[0] += amp;
                    }
                    for n in first..n1 {
                        x = t * x;
                        if n + 1 >= n0 {
                            out[n + 1 - n0] += x[0];
                        }
                    }
                }
                _ => {
                    let r = self.r(Cx::new(0.0, w * dt)).unwrap();
                    let mut u = Cx::new(amp, 0.0);
                    for n in 0..=n1 {
                        if n >= n0 {
                            out[n - n0] += u.re;
                        }
                        u *= r;
                    }
                }
            }
        }
        out
    }

    /// Errors at the step nearest t = 1 s and the maximum over the window.
    fn errors(&self, md: &Modal, dt: f64, start: Start) -> Errors {
        let n_at = (1.0 / dt).round() as usize;
        let n0 = ((WINDOW.0 / dt) - 1e-9).ceil() as usize;
        let n1 = ((WINDOW.1 / dt) + 1e-9).floor() as usize;
        let (lo, hi) = (n0.min(n_at), n1.max(n_at));
        let y = self.tip_series(md, dt, lo, hi, start);
        let e = |n: usize| (y[n - lo] - md.exact(n as f64 * dt)).abs();
        Errors {
            at_1s: e(n_at),
            t_at: n_at as f64 * dt,
            window: (n0..=n1).map(e).fold(0.0, f64::max),
        }
    }

    /// `|R(i∞)|` (`ρ∞` of a second-order scheme).
    fn r_inf(&self) -> f64 {
        match &self.kind {
            Kind::Alpha(p) => {
                let t = alpha_matrix(p, 1e8, 1.0);
                t.complex_eigenvalues()
                    .iter()
                    .map(|l| l.norm())
                    .fold(0.0, f64::max)
            }
            _ => self.r(Cx::new(0.0, 1e8)).unwrap().norm(),
        }
    }

    /// Order measured from the global error of `q̈ + q = 0` at t = 1 with
    /// `h` = 0.02 and 0.01: `log₂(E(h)/E(h/2))`.
    fn order(&self) -> f64 {
        let md = Modal {
            beta: vec![1.0],
            amp: vec![1.0],
            omega: vec![1.0],
        };
        let e = |h: f64| {
            let n = (1.0 / h).round() as usize;
            (self.tip_series(&md, h, n, n, Start::Exact)[0] - 1f64.cos()).abs()
        };
        (e(0.02) / e(0.01)).log2()
    }
}

struct Errors {
    at_1s: f64,
    t_at: f64,
    window: f64,
}

fn methods() -> Vec<Method> {
    let ga = |name, rho_inf| {
        let p = SchemeParams::from_scheme(&Scheme::GeneralizedAlpha { rho_inf });
        Method {
            name,
            kind: Kind::Alpha(p),
            solves: 1.0,
            c_dt2: p.step(1.0, 0.0).c(),
        }
    };
    let trap = SchemeParams::from_scheme(&Scheme::Newmark { a1: 0.5, a2: 0.5 });
    // Hairer & Wanner (1996) IV.6 Table 6.5: 5-stage L-stable SDIRK, order 4, γ = ¼
    let hw: Vec<Vec<f64>> = vec![
        vec![0.25, 0.0, 0.0, 0.0, 0.0],
        vec![0.5, 0.25, 0.0, 0.0, 0.0],
        vec![17.0 / 50.0, -1.0 / 25.0, 0.25, 0.0, 0.0],
        vec![371.0 / 1360.0, -137.0 / 2720.0, 15.0 / 544.0, 0.25, 0.0],
        vec![25.0 / 24.0, -49.0 / 48.0, 125.0 / 16.0, -85.0 / 12.0, 0.25],
    ];
    let hw_b = hw[4].clone();
    // Yoshida (1990) triple jump: x₁, x₀, x₁ with 2x₁ + x₀ = 1, 2x₁³ + x₀³ = 0
    let x1 = 1.0 / (2.0 - 2f64.powf(1.0 / 3.0));
    let x0 = 1.0 - 2.0 * x1;
    // Gauss–Legendre, 2 stages (order 4)
    let s3 = 3f64.sqrt();
    let gauss = vec![vec![0.25, 0.25 - s3 / 6.0], vec![0.25 + s3 / 6.0, 0.25]];
    // Alexander (1977): 3-stage L-stable SDIRK, order 3
    // γ: the root in (⅙, ½) of γ³ − 3γ² + 3γ/2 − ⅙ = 0 (L-stability), ≈ 0.4358665
    let g = (0..8).fold(0.4358665f64, |g, _| {
        g - (g.powi(3) - 3.0 * g * g + 1.5 * g - 1.0 / 6.0) / (3.0 * g * g - 6.0 * g + 1.5)
    });
    let t2 = (1.0 + g) / 2.0;
    let b1 = -(6.0 * g * g - 16.0 * g + 1.0) / 4.0;
    let b2 = (6.0 * g * g - 20.0 * g + 5.0) / 4.0;
    let alex = vec![vec![g, 0.0, 0.0], vec![t2 - g, g, 0.0], vec![b1, b2, g]];
    let alex_b = alex[2].clone();
    vec![
        Method {
            name: "trapezoidal",
            kind: Kind::Rk(vec![vec![0.0, 0.0], vec![0.5, 0.5]], vec![0.5, 0.5]),
            solves: 1.0,
            c_dt2: trap.step(1.0, 0.0).c(),
        },
        ga("gen-α 0.9", 0.9),
        ga("gen-α 0.8", 0.8),
        ga("gen-α 0.6", 0.6),
        Method {
            name: "HW SDIRK4 (5 st.)",
            kind: Kind::Rk(hw, hw_b),
            solves: 5.0,
            c_dt2: 1.0 / 0.25f64.powi(2),
        },
        Method {
            name: "Yoshida4 (trap.)",
            kind: Kind::TrapComposition(vec![x1, x0, x1]),
            solves: 3.0,
            // one grid serves all three sub-steps: the shortest |x_i Δt|
            // (x₁ = 1.351) has the largest c = 4/(x₁Δt)²
            c_dt2: 4.0 / (x1.abs().min(x0.abs())).powi(2),
        },
        Method {
            name: "Gauss2",
            kind: Kind::Rk(gauss, vec![0.5, 0.5]),
            solves: 4.0,
            c_dt2: 12.0,
        },
        Method {
            name: "Alexander SDIRK3",
            kind: Kind::Rk(alex, alex_b),
            solves: 3.0,
            c_dt2: 1.0 / (g * g),
        },
    ]
}

/// The cost model: µs per (residual evaluation × RK4 interval), and the
/// solver's own node rule.
struct Cost {
    mech: Mechanism,
    us_per_eval_interval: f64,
}

impl Cost {
    /// RK4 intervals the solver chooses for inertia coefficient `c` \[1/s²\]
    /// (segments sized for the step-halving reserve `4^SEGMENT_HALVINGS c`).
    fn intervals(&self, c: f64) -> usize {
        let c_seg = c * 4f64.powi(SEGMENT_HALVINGS as i32);
        let lay = Layout::with_segment_c(&self.mech, c, c_seg, false).unwrap();
        lay.links[0].intervals()
    }
    fn steps(dt: f64) -> f64 {
        (DURATION / dt).round()
    }
    /// (intervals, predicted wall time \[ms\]) of a 2 s run.
    fn wall(&self, m: &Method, dt: f64) -> (usize, f64) {
        let iv = self.intervals(m.c_dt2 / (dt * dt));
        let ms = self.us_per_eval_interval
            * EVALS_PER_SOLVE
            * m.solves
            * Self::steps(dt)
            * iv as f64
            * 1e-3;
        (iv, ms)
    }
}

fn fmt_dt(dt: f64) -> String {
    let ms = dt * 1e3;
    if (ms - ms.round()).abs() < 1e-9 {
        format!("{ms:.0}")
    } else {
        format!("{}", (ms * 1e4).round() / 1e4)
    }
}

fn main() {
    let t_start = Instant::now();
    let md = Modal::new(MODES, 1.0);
    // the cost model is calibrated on RK4 runs (40 nodes, its 4λ floor):
    // size the grids as those runs did
    let mut mech = steel_rod(
        0.01,
        DURATION,
        Scheme::GeneralizedAlpha { rho_inf: 0.8 },
        40,
    );
    mech.sim.integrator = cmech::model::Integrator::Rk4;
    let link = &mech.links[0];
    let (ra, ei) = (link.rho_a(), link.ei());

    println!("# Steel-rod budget (issue 3): modal model × cost model\n");
    println!("## The modal model\n");
    println!(
        "ρA = {ra:.5} kg/m, EI = {ei:.4} N·m², ρA/EI = {:.5} s²/m⁴, ρA L⁴/EI = {:.5} s²",
        ra / ei,
        ra * L.powi(4) / ei
    );
    let w1_eb = md.beta[0].powi(2) * (ei / (ra * L.powi(4))).sqrt();
    println!(
        "ω₁ = 2π/{PERIOD1} s = {:.4} rad/s (small-amplitude Euler–Bernoulli: {w1_eb:.4} rad/s, period {:.4} s); ω_k = ω₁ (β_k/β₁)²\n",
        md.omega[0],
        2.0 * PI / w1_eb
    );
    println!("| k | β_kL | φ_k(L)² | A_k [m] | A_k/y₀ | ω_k [rad/s] | ω_k Δt at 1 ms |");
    println!("|--:|--:|--:|--:|--:|--:|--:|");
    for k in 0..MODES {
        println!(
            "| {} | {:.10} | {:.6} | {:.3e} | {:.2e} | {:.1} | {:.3} |",
            k + 1,
            md.beta[k],
            phi_tip(md.beta[k]).powi(2),
            md.amp[k],
            md.amp[k] / TIP0,
            md.omega[k],
            md.omega[k] * 1e-3
        );
    }
    let w_sum: f64 = md
        .beta
        .iter()
        .map(|&b| phi_tip(b).powi(2) / b.powi(4))
        .sum();
    let tail = TIP0 * (1.0 / 3.0 - w_sum) / w_sum;
    println!(
        "\nΣ_k≤{MODES} φ_k(L)²/(β_kL)⁴ = {w_sum:.8} (all modes: 1/3): the modes beyond {MODES} carry {tail:.1e} m of tip amplitude, so they can add at most {:.1e} m of error.",
        2.0 * tail
    );
    let upper: f64 = md.amp[3..].iter().sum();
    println!(
        "Modes ≥ 4 carry {upper:.2e} m: a scheme that gets their phase wrong (2A_k each at worst) can lose {:.2e} m, one that damps them away {upper:.2e} m.",
        2.0 * upper
    );
    println!(
        "Model tip y(1 s) = {:.5} m (nonlinear rod: 0.29295 ± 3e-4 m; linear model, only ω₁ fitted).\n",
        md.exact(1.0)
    );

    let ms = methods();
    println!("## The schemes\n");
    println!(
        "| scheme | solves/step | c·Δt² of the node rule | ρ∞ = \\|R(i∞)\\| | order (measured) |"
    );
    println!("|---|--:|--:|--:|--:|");
    for m in &ms {
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.2} |",
            m.name,
            m.solves,
            m.c_dt2,
            m.r_inf(),
            m.order()
        );
    }
    // self-check: the trapezoidal rule as Newmark (¼, ½) in the 3×3 form
    let nm = Method {
        name: "newmark",
        kind: Kind::Alpha(SchemeParams::from_scheme(&Scheme::Newmark {
            a1: 0.5,
            a2: 0.5,
        })),
        solves: 1.0,
        c_dt2: 4.0,
    };
    let d = (nm.tip_series(&md, 2e-3, 0, 550, Start::Exact)[500]
        - ms[0].tip_series(&md, 2e-3, 0, 550, Start::Exact)[500])
        .abs();
    println!("\nCheck: Newmark (¼, ½) in the 3×3 form against R(z) of the trapezoidal rule, tip y(1 s) at 2 ms: |difference| = {d:.1e} m.\n");

    // ---- cost model calibration
    let mut cost = Cost {
        mech,
        us_per_eval_interval: 1.0,
    };
    let ga9 = &ms[1];
    let ga8 = &ms[2];
    let cal = [
        (ga9, 1e-3, 479.0, 96usize, "gen-α 0.9, 1 ms"),
        (ga8, 10e-3, 20.9, 42, "gen-α 0.8, 10 ms"),
    ];
    println!("## Cost model\n");
    println!("wall = k × {EVALS_PER_SOLVE} evaluations/solve × solves/step × steps × intervals; intervals from the solver's node rule (`shooting::Layout`: max(40, ⌈4λL⌉), λL = (ρA c L⁴/EI)^¼, rounded up to a multiple of the segment count sized for 4^{SEGMENT_HALVINGS}·c).\n");
    if let Kind::Alpha(p) = &ga9.kind {
        // the reserve is the solver's own (`transient::engine::segment_c`)
        let c = ga9.c_dt2 / 1e-6;
        let rel = segment_c(p, 1e-3) / (c * 4f64.powi(SEGMENT_HALVINGS as i32)) - 1.0;
        assert!(rel.abs() < 1e-12, "segment reserve {rel}");
    }
    let mut ks = Vec::new();
    for (m, dt, wall, iv_expected, label) in cal {
        let iv = cost.intervals(m.c_dt2 / (dt * dt));
        assert_eq!(iv, iv_expected, "{label}: node rule");
        let k = wall * 1e3 / (EVALS_PER_SOLVE * Cost::steps(dt) * iv as f64);
        println!(
            "- {label}: {} steps × {iv} intervals × {EVALS_PER_SOLVE} = {wall} ms measured → k = {k:.4} µs",
            Cost::steps(dt)
        );
        ks.push(k);
    }
    let k = 0.5 * (ks[0] + ks[1]);
    cost.us_per_eval_interval = k;
    println!(
        "\nThe two agree to {:.1} %: k = {k:.4} µs per (evaluation × interval), {:.3} µs per (solve × interval).\n",
        100.0 * (ks[0] - ks[1]).abs() / k,
        k * EVALS_PER_SOLVE
    );
    // measured rows of BENCHMARKS.md (2026-12-13 16:36 UTC, rod 2 s, 40 nodes)
    let measured: [(usize, f64, usize, f64); 16] = [
        (1, 10e-3, 42, 24.3),
        (1, 5e-3, 44, 47.9),
        (1, 2.5e-3, 60, 123.4),
        (1, 1.25e-3, 84, 339.6),
        (1, 0.625e-3, 120, 998.6),
        (2, 10e-3, 42, 20.9),
        (2, 5e-3, 44, 44.4),
        (2, 2.5e-3, 60, 118.0),
        (2, 1.25e-3, 84, 336.7),
        (2, 0.8e-3, 108, 682.0),
        (2, 0.625e-3, 120, 987.1),
        (3, 10e-3, 42, 20.1),
        (3, 5e-3, 44, 43.1),
        (3, 2.5e-3, 60, 115.8),
        (3, 1.25e-3, 84, 334.7),
        (3, 0.625e-3, 120, 902.1),
    ];
    println!("Check against the other measured runs (BENCHMARKS.md):\n");
    println!("| scheme | Δt [ms] | intervals (measured / rule) | wall measured [ms] | model [ms] | model/measured |");
    println!("|---|--:|--:|--:|--:|--:|");
    for (i, dt, iv_m, wall_m) in measured {
        let (iv, w) = cost.wall(&ms[i], dt);
        println!(
            "| {} | {} | {iv_m} / {iv} | {wall_m} | {w:.1} | {:.2} |",
            ms[i].name,
            fmt_dt(dt),
            w / wall_m
        );
    }
    println!();

    // ---- per-scheme tables
    println!("## Error and cost per scheme and step\n");
    println!("Errors of the modal model (exact start) at the step nearest t = 1 s (* where that step is not 1 s) and the maximum over t ∈ [{}, {}] s; predicted wall time of the 2 s run.\n", WINDOW.0, WINDOW.1);
    struct Best {
        point: Option<(f64, f64)>,
        window: Option<(f64, f64)>,
    }
    let mut bests = Vec::new();
    for m in &ms {
        println!("### {}\n", m.name);
        println!(
            "| Δt [ms] | ω₃Δt | intervals | wall [ms] | err(1 s) [m] | max err [0.9, 1.1] s [m] |"
        );
        println!("|--:|--:|--:|--:|--:|--:|");
        let mut best = Best {
            point: None,
            window: None,
        };
        for &dms in &DTS_MS {
            let dt = dms * 1e-3;
            let e = m.errors(&md, dt, Start::Exact);
            let (iv, w) = cost.wall(m, dt);
            let star = if (e.t_at - 1.0).abs() > 1e-9 { "*" } else { "" };
            println!(
                "| {} | {:.3} | {iv} | {w:.1} | {:.2e}{star} | {:.2e} |",
                fmt_dt(dt),
                md.omega[2] * dt,
                e.at_1s,
                e.window
            );
            if e.at_1s <= TOL && best.point.is_none_or(|(_, bw)| w < bw) {
                best.point = Some((dt, w));
            }
            if e.window <= TOL && best.window.is_none_or(|(_, bw)| w < bw) {
                best.window = Some((dt, w));
            }
        }
        println!();
        bests.push(best);
    }

    // ---- fine scan for the windowed criterion
    // the largest Δt (1 % log grid, 0.1–12 ms) below which every scanned Δt
    // meets the windowed criterion
    let scan: Vec<f64> = {
        let mut v = Vec::new();
        let mut dt = 0.1e-3;
        while dt <= 12e-3 {
            v.push(dt);
            dt *= 1.01;
        }
        v
    };
    let robust: Vec<Option<(f64, f64)>> = ms
        .iter()
        .map(|m| {
            let mut last = None;
            for &dt in &scan {
                if m.errors(&md, dt, Start::Exact).window > TOL {
                    break;
                }
                last = Some(dt);
            }
            last.map(|dt| (dt, cost.wall(m, dt).1))
        })
        .collect();

    println!("## Cheapest settings meeting 1e-3 m\n");
    println!("(a) on the table's steps, pointwise at t = 1 s; (b) on the table's steps, the maximum over [0.9, 1.1] s; (c) the largest Δt on a 1 % grid (0.1–12 ms) below which every step meets (b). Wall: the cost model; ×30 ms: the ratio to issue 3's target.\n");
    println!("| scheme | (a) Δt [ms] | wall [ms] | ×30 ms | (b) Δt [ms] | wall [ms] | ×30 ms | (c) Δt [ms] | wall [ms] | ×30 ms |");
    println!("|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|");
    let cell = |b: Option<(f64, f64)>| match b {
        Some((dt, w)) => format!(
            "{} | {w:.0} | {:.1}",
            (dt * 1e6).round() / 1e3,
            w / TARGET_MS
        ),
        None => "none | - | -".to_string(),
    };
    for ((m, b), r) in ms.iter().zip(&bests).zip(&robust) {
        println!(
            "| {} | {} | {} | {} |",
            m.name,
            cell(b.point),
            cell(b.window),
            cell(*r)
        );
    }
    println!();

    // ---- what the target would need
    println!("## What 30 ms allows\n");
    let units = TARGET_MS * 1e3 / (k * EVALS_PER_SOLVE);
    println!(
        "30 ms buys {units:.0} (solve × interval) units: at the 40-interval floor {:.0} solves in 2 s, {:.0} solves per simulated second, i.e. Δt = {:.2} ms for one solve per step (ω₂Δt = {:.2}, ω₃Δt = {:.2}).\n",
        units / 40.0,
        units / 40.0 / DURATION,
        1e3 * DURATION * 40.0 / units,
        md.omega[1] * DURATION * 40.0 / units,
        md.omega[2] * DURATION * 40.0 / units
    );
    println!("Per scheme, the Δt at which the predicted wall time is 30 ms (with the node rule), the errors there, and the ω₃Δt the scheme needs (setting (c) above):\n");
    println!("| scheme | Δt(30 ms) [ms] | intervals | ω₁Δt | ω₂Δt | ω₃Δt | err(1 s) [m] | max err [m] | max err / 1e-3 | ω₃Δt needed (c) |");
    println!("|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|");
    for (m, r) in ms.iter().zip(&robust) {
        // wall time falls monotonically with Δt: bisect in log Δt
        let at = |target: f64| {
            let (mut lo, mut hi) = (1e-5f64, 1.0f64);
            for _ in 0..60 {
                let mid = (lo * hi).sqrt();
                if cost.wall(m, mid).1 > target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            hi
        };
        let dt = at(TARGET_MS);
        let e = m.errors(&md, dt, Start::Exact);
        let need = r.map_or("-".to_string(), |(d, _)| format!("{:.3}", md.omega[2] * d));
        println!(
            "| {} | {:.2} | {} | {:.3} | {:.2} | {:.2} | {:.2e} | {:.2e} | {:.1} | {need} |",
            m.name,
            dt * 1e3,
            cost.wall(m, dt).0,
            md.omega[0] * dt,
            md.omega[1] * dt,
            md.omega[2] * dt,
            e.at_1s,
            e.window,
            e.window / TOL,
        );
    }
    println!();

    // ---- validation against the measured nonlinear errors
    // the higher modes' frequencies, scaled: ω_k (k ≥ 2) × [0.98, 1.02]
    let scaled: Vec<Modal> = (0..=40)
        .map(|i| Modal::new(MODES, 0.98 + 0.001 * i as f64))
        .collect();
    let range = |m: &Method, dt: f64, start: Start| {
        scaled.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            let e = m.errors(v, dt, start).at_1s;
            (lo.min(e), hi.max(e))
        })
    };
    println!("## The model against the measured nonlinear rod\n");
    println!("Measured: |tip.y(1 s) − 0.29295 m| (reference ± 3e-4 m), the Timoshenko rod of `steel_rod.mech` with the solver's release start and node rule; sources in docs/rod-budget.md. Model: the same scheme with the release start (first step Newmark (½, 1)) and with the exact start; the range of the release-start value when ω_k (k ≥ 2) is scaled by 0.98…1.02; the model's maximum over [0.9, 1.1] s.\n");
    println!("| scheme | Δt [ms] | measured [m] | model, release [m] | model, exact [m] | model range, ω_k≥2 ± 2 % [m] | model max err [0.9, 1.1] s [m] |");
    println!("|---|--:|--:|--:|--:|--:|--:|");
    // |tip.y(1 s) − 0.29295| of `cmech run mechanisms/steel_rod.mech --scheme
    // gen-alpha:RHO --dt DT` at commit 2f5bcb5 (docs/rod-budget.md)
    let nonlinear: [(usize, f64, f64); 12] = [
        (2, 10e-3, 3.19e-3),
        (2, 5e-3, 5.94e-3),
        (2, 2.5e-3, 1.84e-3),
        (2, 2e-3, 3.16e-3),
        (2, 1.25e-3, 2.11e-3),
        (2, 1e-3, 1.02e-3),
        (2, 0.8e-3, 2.89e-4),
        (2, 0.625e-3, 1.97e-4),
        (1, 2e-3, 3.33e-3),
        (1, 1e-3, 8.79e-4),
        (3, 10e-3, 3.31e-3),
        (3, 8e-3, 5.14e-3),
    ];
    for (i, dt, meas) in nonlinear {
        let er = ms[i].errors(&md, dt, Start::Release);
        let ee = ms[i].errors(&md, dt, Start::Exact);
        let (lo, hi) = range(&ms[i], dt, Start::Release);
        println!(
            "| {} | {} | {meas:.2e} | {:.2e} | {:.2e} | {lo:.1e} … {hi:.1e} | {:.2e} |",
            ms[i].name,
            fmt_dt(dt),
            er.at_1s,
            ee.at_1s,
            er.window
        );
    }
    println!();

    // max over [0.9, 1.1] s of |tip.y − reference|, the same runs against
    // gen-alpha:0.8 at Δt = 0.15625 ms (linearly interpolated)
    let windowed: [(usize, f64, f64); 14] = [
        (2, 10e-3, 2.02e-2),
        (2, 5e-3, 1.39e-2),
        (2, 2.5e-3, 3.98e-3),
        (2, 2e-3, 4.92e-3),
        (2, 1.25e-3, 3.14e-3),
        (2, 1e-3, 2.79e-3),
        (2, 0.8e-3, 1.95e-3),
        (2, 0.625e-3, 1.81e-3),
        (2, 0.3125e-3, 8.58e-4),
        (1, 2e-3, 4.78e-3),
        (1, 1e-3, 2.82e-3),
        (1, 0.458e-3, 1.18e-3),
        (3, 10e-3, 1.70e-2),
        (3, 8e-3, 2.33e-2),
    ];
    println!("The honest measure on the nonlinear rod: max over [0.9, 1.1] s of |tip.y − reference|, the reference the same rod at Δt = 0.15625 ms (gen-α 0.8; its own error ≈ 3e-4, from its difference to 0.3125 ms), against the model's maximum over the window (release start):\n");
    println!("| scheme | Δt [ms] | measured max err [m] | model max err [m] | model/measured |");
    println!("|---|--:|--:|--:|--:|");
    for (i, dt, meas) in windowed {
        let e = ms[i].errors(&md, dt, Start::Release).window;
        println!(
            "| {} | {} | {meas:.2e} | {e:.2e} | {:.2} |",
            ms[i].name,
            fmt_dt(dt),
            e / meas
        );
    }
    println!();

    // ---- robustness of the pointwise verdicts
    println!("## Robustness of the pointwise errors\n");
    println!("Error at t = 1 s at each scheme's setting (a), with ω_k (k ≥ 2) scaled by 0.98…1.02 (41 values): its range and the share of scalings that still meet 1e-3 m:\n");
    println!("| scheme | Δt [ms] | err(1 s), ω as modelled [m] | range [m] | share ≤ 1e-3 |");
    println!("|---|--:|--:|--:|--:|");
    for (m, b) in ms.iter().zip(&bests) {
        if let Some((dt, _)) = b.point {
            let (lo, hi) = range(m, dt, Start::Exact);
            let share = scaled
                .iter()
                .filter(|v| m.errors(v, dt, Start::Exact).at_1s <= TOL)
                .count() as f64
                / scaled.len() as f64;
            println!(
                "| {} | {} | {:.2e} | {lo:.1e} … {hi:.1e} | {:.0} % |",
                m.name,
                fmt_dt(dt),
                m.errors(&md, dt, Start::Exact).at_1s,
                100.0 * share
            );
        }
    }
    println!();

    // ---- robustness of the windowed verdicts
    println!("## Robustness of the windowed errors\n");
    println!("Max error over [0.9, 1.1] s at each scheme's setting (c), with ω_k (k ≥ 2) scaled by 0.98 / 1 / 1.02 (the nonlinear, Timoshenko rod's higher modes are not exactly at (β_k/β₁)²ω₁), and with 16 modes:\n");
    println!("| scheme | Δt [ms] | ×0.98 | ×1 | ×1.02 | 16 modes |");
    println!("|---|--:|--:|--:|--:|--:|");
    let variants = [
        Modal::new(MODES, 0.98),
        Modal::new(MODES, 1.0),
        Modal::new(MODES, 1.02),
        Modal::new(16, 1.0),
    ];
    for (m, r) in ms.iter().zip(&robust) {
        if let Some((dt, _)) = r {
            let cells: Vec<String> = variants
                .iter()
                .map(|v| format!("{:.2e}", m.errors(v, *dt, Start::Exact).window))
                .collect();
            println!(
                "| {} | {} | {} |",
                m.name,
                (dt * 1e6).round() / 1e3,
                cells.join(" | ")
            );
        }
    }
    println!("\n(run time {:.2} s)", t_start.elapsed().as_secs_f64());
}
