//! Physics oracles for one link: exact static solutions, vibration periods,
//! convergence orders, energy behaviour, the paper's rod.

use cmech::model::{End, Initial, JointId, Load, Mechanism, Profile, Scheme, Theory};
use cmech::sim::testing::*;
use cmech::sim::{run, RunOptions, SimResult};

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };

fn solve(m: &Mechanism) -> SimResult {
    let r = run(m, &RunOptions::default(), &mut ()).expect("setup");
    assert!(r.failure.is_none(), "{:?}", r.failure);
    r
}

fn col(r: &SimResult, name: &str) -> usize {
    r.columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// A unit-ish cantilever: L = 1 m, steel-like, `theory`.
fn bar(theory: Theory, extensible: bool, thickness: f64, nodes: u32) -> Mechanism {
    let mut l = rect_link(
        "bar",
        1.0,
        200e9,
        80e9,
        7850.0,
        0.02,
        thickness,
        fidelity(theory, extensible, false),
        [0.0, 0.0],
        0.0,
    );
    l.nodes = Some(nodes);
    cantilever(l)
}

fn with_preload(mut m: Mechanism, loads: Vec<Load>) -> Mechanism {
    m.initial = Initial::Static { loads, find: None };
    m
}

fn tip_state(m: &Mechanism) -> (f64, f64, f64) {
    let mut m = m.clone();
    m.probes.push(cmech::model::Probe {
        name: "a".into(),
        kind: cmech::model::ProbeKind::Angle {
            link: cmech::model::LinkId(0),
            u: 1.0,
        },
    });
    let r = solve(&m);
    let row = &r.rows[0];
    (row[col(&r, "tip.x")], row[col(&r, "tip.y")], row[col(&r, "a.angle")])
}

/// Gauss–Legendre on `[a, b]` with `n` panels of 5 points (smooth integrands).
fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let x = [
        0.0,
        -0.538_469_310_105_683,
        0.538_469_310_105_683,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    let w = [
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
        0.236_926_885_056_189,
    ];
    let h = (b - a) / n as f64;
    let mut s = 0.0;
    for i in 0..n {
        let c = a + (i as f64 + 0.5) * h;
        for k in 0..5 {
            s += w[k] * f(c + 0.5 * h * x[k]) * 0.5 * h;
        }
    }
    s
}

/// Exact elastica of a cantilever under a tip force perpendicular to its
/// undeformed axis, α = PL²/EI (Bisshopp & Drucker 1945): with
/// k² = (1 + sin φ₀)/2 and sin φ₁ = 1/(k√2),
/// √α = K(k) − F(φ₁, k), x/L = √(2 sin φ₀/α),
/// y/L = 1 − (2/√α)(E(k) − E(φ₁, k)); φ₀ is the tip angle.
fn elastica(alpha: f64) -> (f64, f64, f64) {
    let parts = |phi0: f64| {
        let k2 = 0.5 * (1.0 + phi0.sin());
        let phi1 = (1.0 / (2.0 * k2).sqrt()).asin();
        let hp = std::f64::consts::FRAC_PI_2;
        let f = integrate(|p| 1.0 / (1.0 - k2 * p.sin().powi(2)).sqrt(), phi1, hp, 200);
        let e = integrate(|p| (1.0 - k2 * p.sin().powi(2)).sqrt(), phi1, hp, 200);
        (f, e)
    };
    let (mut lo, mut hi) = (1e-12, std::f64::consts::FRAC_PI_2 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if parts(mid).0 < alpha.sqrt() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let phi0 = 0.5 * (lo + hi);
    let (f, e) = parts(phi0);
    let p = alpha.sqrt();
    ((2.0 * phi0.sin() / alpha).sqrt(), (f - 2.0 * e) / p, phi0)
}

#[test]
fn elastica_under_vertical_tip_load() {
    // Euler–Bernoulli, inextensible: the elastica. 120 RK4 intervals.
    for alpha in [0.5, 1.0, 2.0, 5.0, 10.0] {
        let m = bar(Theory::EulerBernoulli, false, 0.005, 120);
        let ei = m.links[0].ei();
        let p = alpha * ei;
        let m = with_preload(m, vec![force("P", end(0, End::End), 0.0, p)]);
        let (x, y, a) = tip_state(&m);
        let (xe, ye, ae) = elastica(alpha);
        assert!((x - xe).abs() < 1e-6, "α {alpha}: x {x} vs {xe}");
        assert!((y - ye).abs() < 1e-6, "α {alpha}: y {y} vs {ye}");
        assert!((a - ae).abs() < 1e-6, "α {alpha}: angle {a} vs {ae}");
    }
}

#[test]
fn tip_moment_gives_circular_arc() {
    // κ = M/EI: tip at (sin κL/κ, (1 − cos κL)/κ), angle κL; exact up to a
    // full circle. 200 intervals: RK4 error ≈ (κL/200)⁴/2880 ≈ 1e-10.
    for frac in [0.25, 0.5, 1.0] {
        let m = bar(Theory::EulerBernoulli, false, 0.005, 200);
        let ei = m.links[0].ei();
        let kl = std::f64::consts::TAU * frac;
        let torque = Load::Torque {
            name: "M".into(),
            joint: JointId(0),
            on: end(0, End::End),
            reaction: None,
            value: Profile::Constant(kl * ei),
        };
        let (x, y, a) = tip_state(&with_preload(m, vec![torque]));
        assert!((x - kl.sin() / kl).abs() < 1e-9, "x {x}");
        assert!((y - (1.0 - kl.cos()) / kl).abs() < 1e-9, "y {y}");
        assert!((a - kl).abs() < 1e-9, "angle {a}");
    }
}

#[test]
fn thick_cantilever_bending_plus_shear() {
    // L/h = 5: δ = PL³/3EI + PL/κGA (Timoshenko); P small (δ/L ≈ 1e-5) so
    // the geometric nonlinearity (~(δ/L)²) is far below 1e-6.
    let m = bar(Theory::Timoshenko, false, 0.2, 40);
    let l = &m.links[0];
    let (ei, kga) = (l.ei(), l.kga());
    let p = 1e-5 * 3.0 * ei;
    let m = with_preload(m, vec![force("P", end(0, End::End), 0.0, p)]);
    let (_, y, _) = tip_state(&m);
    let exact = p / (3.0 * ei) + p / kga;
    assert!((y / exact - 1.0).abs() < 1e-6, "timoshenko {y} vs {exact}");
    let mut eb = m.clone();
    eb.links[0].fidelity.theory = Theory::EulerBernoulli;
    let (_, y, _) = tip_state(&eb);
    let exact = p / (3.0 * ei);
    assert!((y / exact - 1.0).abs() < 1e-6, "euler-bernoulli {y} vs {exact}");
}

#[test]
fn no_shear_locking_when_slender() {
    // L/h = 1000: the Timoshenko link must not stiffen (FE locking would);
    // it gives PL³/3EI + PL/κGA, within 1e-6 of Euler–Bernoulli.
    let m = bar(Theory::Timoshenko, false, 0.001, 40);
    let l = &m.links[0];
    let (ei, kga) = (l.ei(), l.kga());
    let p = 1e-5 * 3.0 * ei;
    let m = with_preload(m, vec![force("P", end(0, End::End), 0.0, p)]);
    let (_, yt, _) = tip_state(&m);
    assert!((yt / (p / (3.0 * ei) + p / kga) - 1.0).abs() < 1e-6);
    let mut eb = m.clone();
    eb.links[0].fidelity.theory = Theory::EulerBernoulli;
    let (_, ye, _) = tip_state(&eb);
    assert!((yt / ye - 1.0).abs() < 1e-6, "{yt} vs {ye}");
}

#[test]
fn axial_bar_stretches_pl_over_ea() {
    for theory in [Theory::EulerBernoulli, Theory::Timoshenko] {
        let m = bar(theory, true, 0.01, 10);
        let ea = m.links[0].ea();
        let p = 1e-3 * ea;
        let m = with_preload(m, vec![force("P", end(0, End::End), p, 0.0)]);
        let (x, y, _) = tip_state(&m);
        assert!((x - (1.0 + p / ea)).abs() < 1e-12, "{x}");
        assert!(y.abs() < 1e-12);
    }
}
