//! Equilibrium paths (`cmech static`): pseudo-arclength continuation
//! against exact references — the fixed–guided blade against the
//! elastica, a bistable element through both snap points and back, and
//! Euler loads from the bifurcations of a swept axial load.

use cmech::analysis::path::{trace, PathResult, PointKind};
use cmech::check::{check, NoLibraries};
use std::f64::consts::PI;

/// Carlson's `R_F(x, y, z)` (duplication, to roundoff).
fn rf(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    for _ in 0..60 {
        let l = (x * y).sqrt() + (y * z).sqrt() + (z * x).sqrt();
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
        z = 0.25 * (z + l);
    }
    1.0 / ((x + y + z) / 3.0).sqrt()
}

/// Carlson's `R_D(x, y, z)`.
fn rd(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    let (mut sum, mut f) = (0.0, 1.0);
    for _ in 0..60 {
        let l = (x * y).sqrt() + (y * z).sqrt() + (z * x).sqrt();
        sum += f / (z.sqrt() * (z + l));
        f *= 0.25;
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
        z = 0.25 * (z + l);
    }
    3.0 * sum + f * ((x + y + z) / 3.0).powf(-1.5)
}

/// Incomplete elliptic integrals `F(φ, k)` and `E(φ, k)` (modulus `k`).
fn elliptic(phi: f64, k: f64) -> (f64, f64) {
    let (s, c) = phi.sin_cos();
    let d = 1.0 - k * k * s * s;
    let f = s * rf(c * c, d, 1.0);
    (f, f - k * k * s.powi(3) * rd(c * c, d, 1.0) / 3.0)
}

/// The fixed–guided elastica (clamped at s = 0, the end at s = L kept at
/// its angle, free to translate, a transverse end force P): each half is a
/// cantilever of length L/2 with a tip force and no moment at the
/// inflection point. With the mid slope θ₀, `k² = (1 + sin θ₀)/2`,
/// `sin φ₁ = 1/(k√2)`, `α = K(k) − F(φ₁, k)`: `P = 4α² EI/L²`, the
/// transverse deflection `δ = L (1 − 2(E(k) − E(φ₁, k))/α)` and the end's
/// axial position `L √(2 sin θ₀)/α`. Returns `(δ/L, P L²/EI, x/L)`.
fn guided(theta0: f64) -> (f64, f64, f64) {
    let k = ((1.0 + theta0.sin()) / 2.0).sqrt();
    let phi1 = (1.0 / (k * 2f64.sqrt())).asin();
    let (kk, ee) = elliptic(PI / 2.0, k);
    let (f1, e1) = elliptic(phi1, k);
    let a = kk - f1;
    (
        1.0 - 2.0 * (ee - e1) / a,
        4.0 * a * a,
        (2.0 * theta0.sin()).sqrt() / a,
    )
}

/// `guided` at a given deflection `δ/L` (bisection on θ₀).
fn guided_at(d: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (1e-12, PI / 2.0 - 1e-9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if guided(mid).0 < d {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (_, p, x) = guided(0.5 * (lo + hi));
    (p, x)
}

fn model(text: &str) -> cmech::model::Mechanism {
    match check(
        &cmech::SourceFile::new("path.mech", text.to_string()),
        &NoLibraries,
    ) {
        Ok(c) => c.model,
        Err(e) => panic!("{e:?}"),
    }
}

fn traced(text: &str) -> PathResult {
    let r = trace(&model(text)).expect("setup");
    assert!(r.failure.is_none(), "{:?}", r.failure);
    r
}

fn col(r: &PathResult, name: &str) -> usize {
    r.columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

const BLADE: &str = "mechanism blade
material steel { E = 200 GPa; nu = 0.3; rho = 7800 kg/m^3 }
link blade {
    length = 50 mm; section = rect(width = 10 mm, thickness = 0.2 mm)
    material = steel; model = euler_bernoulli; extensible = off; angle = 0 deg
    nodes = NODES
}
ground base  = clamp at (0 m, 0 m) angle 0 deg holds blade.start
ground guide = guide holds blade.end
path { drive blade.end.y from 0 mm to TO }
simulate { duration = 1 ms; step = 0.1 ms; tolerance = 1e-12 }
probe tip = point(blade.end)
";

#[test]
fn fixed_guided_blade_follows_the_elastica() {
    let (l, ei) = (0.05f64, 200e9 * 0.01 * 0.0002f64.powi(3) / 12.0);
    // small deflection: 12 EI/L³ (the elastica's correction is O((δ/L)²))
    let r = traced(&BLADE.replace("NODES", "20").replace("TO", "0.01 mm"));
    let last = r.points.last().unwrap();
    let k = last.reaction.unwrap() / last.parameter;
    let k0 = 12.0 * ei / l.powi(3);
    assert!(
        r.complete && (k / k0 - 1.0).abs() < 1e-6,
        "stiffness {k} vs {k0}"
    );
    // large deflection, up to half the length
    let r = traced(&BLADE.replace("NODES", "40").replace("TO", "25 mm"));
    assert!(r.complete, "{} points", r.points.len());
    let tip_x = col(&r, "tip.x");
    let mut worst: (f64, f64) = (0.0, 0.0);
    for p in &r.points[1..] {
        let d = p.parameter / l;
        let (pref, xref) = guided_at(d);
        let f = p.reaction.unwrap() * l * l / ei;
        worst.0 = worst.0.max((f / pref - 1.0).abs());
        worst.1 = worst.1.max((p.values[tip_x] / l - xref).abs());
    }
    eprintln!(
        "guided: {} points, worst force {:.2e}, axial {:.2e}",
        r.points.len(),
        worst.0,
        worst.1
    );
    assert!(worst.0 < 1e-6 && worst.1 < 1e-6, "{worst:?}");
    assert!(r.points.iter().all(|p| p.kind == PointKind::Regular));
}
