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

const BISTABLE: &str = "mechanism bistable
material steel { E = 200 GPa; nu = 0.3; rho = 7800 kg/m^3 }
link left {
    length = 30 mm; section = rect(width = 10 mm, thickness = 0.3 mm)
    material = steel; model = euler_bernoulli; angle = 0 deg; nodes = NODES
}
link right {
    length = 30 mm; section = rect(width = 10 mm, thickness = 0.3 mm)
    material = steel; model = euler_bernoulli; angle = 0 deg; nodes = NODES
}
ground base  = clamp at (0 m, 0 m) angle 0 deg holds left.start
joint  apex  = clamp(left.end, right.start)
ground guide = slider along x at (60 mm, 0 mm) clamped holds right.end
initial static {
    load P = force on right.end = (F, 0 N)
    find F from -10 N such that left.end.y = 3 mm
}
path { drive left.end.y from FROM to TO }
simulate { duration = 10 ms; step = 1 ms; tolerance = 1e-12 }
probe apex = point(left.end)
";

fn bistable(nodes: u32, from: &str, to: &str) -> PathResult {
    traced(
        &BISTABLE
            .replace("NODES", &nodes.to_string())
            .replace("FROM", from)
            .replace("TO", to),
    )
}

/// (driven coordinate, reaction) at the limit points.
fn limits(r: &PathResult) -> Vec<(f64, f64)> {
    r.points
        .iter()
        .filter(|p| p.kind == PointKind::Limit)
        .map(|p| (p.parameter, p.reaction.unwrap()))
        .collect()
}

#[test]
fn bistable_element_snaps_at_both_limit_points_without_hysteresis() {
    let fwd = bistable(20, "3 mm", "-3 mm");
    let back = bistable(20, "-3 mm", "3 mm");
    assert!(fwd.complete && back.complete);
    let (lf, lb) = (limits(&fwd), limits(&back));
    eprintln!("forward limits {lf:?}\nbackward limits {lb:?}");
    assert_eq!((lf.len(), lb.len()), (2, 2), "{lf:?} {lb:?}");
    let fmax = fwd
        .points
        .iter()
        .map(|p| p.reaction.unwrap().abs())
        .fold(0.0, f64::max);
    // the snap loads are the force extrema, of opposite sign (symmetry)
    assert!((lf[0].1 + lf[1].1).abs() < 1e-6 * fmax, "{lf:?}");
    assert!((lf[0].1.abs() - fmax).abs() < 1e-9 * fmax);
    // continuous: no jump in the force or the coordinate between points
    let jump = fwd
        .points
        .windows(2)
        .map(|w| (w[1].reaction.unwrap() - w[0].reaction.unwrap()).abs())
        .fold(0.0, f64::max);
    let gap = fwd
        .points
        .windows(2)
        .map(|w| (w[1].parameter - w[0].parameter).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "largest force step {:.3} of the peak, coordinate step {gap:.2e} m",
        jump / fmax
    );
    assert!(jump < 0.3 * fmax && gap < 0.006 / 20.0, "{jump} {gap}");
    // no hysteresis: backward meets the same limit points, and its force
    // at every forward coordinate (linear between its points) the same
    for (a, b) in lf.iter().zip(lb.iter().rev()) {
        assert!(
            (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-7 * fmax,
            "{a:?} {b:?}"
        );
    }
    let mut worst = 0.0f64;
    for p in &fwd.points {
        let d = p.parameter;
        let k = back
            .points
            .windows(2)
            .position(|w| (w[0].parameter - d) * (w[1].parameter - d) <= 0.0)
            .unwrap();
        let (a, b) = (&back.points[k], &back.points[k + 1]);
        let w = (d - a.parameter) / (b.parameter - a.parameter);
        let f = a.reaction.unwrap() + w * (b.reaction.unwrap() - a.reaction.unwrap());
        worst = worst.max((f - p.reaction.unwrap()).abs());
    }
    eprintln!(
        "forward–backward force difference {:.2e} of the peak",
        worst / fmax
    );
    // (the linear interpolation between points, 1.5e-4 m apart)
    assert!(worst < 1e-2 * fmax);
    // the snap loads on a grid twice as fine
    let fine = limits(&bistable(40, "3 mm", "-3 mm"));
    eprintln!("fine limits {fine:?}");
    for (a, b) in lf.iter().zip(&fine) {
        assert!(
            (a.1 / b.1 - 1.0).abs() < 1e-5 && (a.0 - b.0).abs() < 1e-8,
            "{a:?} {b:?}"
        );
    }
}

const COLUMN: &str = "mechanism column
material steel { E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }
link col {
    length = 1 m; section = rect(width = 20 mm, thickness = 2 mm); angle = 0 deg
    material = steel; model = euler_bernoulli; nodes = NODES
}
SUPPORTS
path {
    load F = force on col.end = (P, 0 N)
    vary P from 0 N to TO
    BRANCH
}
simulate { duration = 1 s; step = 1 s; tolerance = 1e-12 }
probe centre = point(col.mid)
probe tip = point(col.end)
";

fn column(supports: &str, nodes: u32, to: f64, branch: &str) -> PathResult {
    traced(
        &COLUMN
            .replace("SUPPORTS", supports)
            .replace("NODES", &nodes.to_string())
            .replace("TO", &format!("{to:e} N"))
            .replace("BRANCH", branch),
    )
}

fn bifurcations(r: &PathResult) -> Vec<f64> {
    r.points
        .iter()
        .filter(|p| p.kind == PointKind::Bifurcation)
        .map(|p| p.parameter)
        .collect()
}

#[test]
fn euler_loads_are_path_bifurcations() {
    // Measured: pinned–pinned 1.7e-6 on 20 intervals, 1.1e-7 on 40;
    // clamped–free 1.1e-7 and 6.6e-9 (fourth order: Richardson over the
    // pair removes the grid error).
    let ei = 200e9 * 0.02 * 0.002f64.powi(3) / 12.0;
    let pe = PI * PI * ei;
    let free = "ground base = clamp at (0 m, 0 m) angle 0 deg holds col.start";
    let clamped = "ground base = clamp at (0 m, 0 m) angle 0 deg holds col.start
ground right = slider along x at (1 m, 0 m) clamped holds col.end";
    // Clamped–clamped (4π²EI/L², a wavier mode): 2.7e-5 on 20 intervals,
    // 1.7e-6 on 40, extrapolated 7.8e-9 (measured); its pair is 40/80.
    for (supports, exact, n) in [
        (PINNED, pe, 20),
        (free, pe / 4.0, 20),
        (clamped, 4.0 * pe, 40),
    ] {
        let at = |nodes| {
            let r = column(supports, nodes, -1.2 * exact, "");
            assert!(r.complete);
            let b = bifurcations(&r);
            assert_eq!(b.len(), 1, "{b:?}");
            -b[0]
        };
        let (p20, p40) = (at(n), at(2 * n));
        let extrapolated = p40 + (p40 - p20) / 15.0;
        assert!((p40 / exact - 1.0).abs() < 1e-6, "{p40} vs {exact}");
        assert!(
            (extrapolated / exact - 1.0).abs() < 1e-8,
            "{extrapolated} vs {exact}"
        );
    }
}

const PINNED: &str = "ground left = revolute at (0 m, 0 m) holds col.start
ground right = slider along x at (1 m, 0 m) holds col.end
probe turn = angle(col.start)";

#[test]
fn secondary_branch_is_the_post_buckled_elastica() {
    // Past the bifurcation the path follows the buckled column: with the
    // end rotation α, k = sin(α/2): P/P_E = (2K(k)/π)², mid deflection
    // kL/K(k) (Euler's elastica).
    let ei = 200e9 * 0.02 * 0.002f64.powi(3) / 12.0;
    let pe = PI * PI * ei;
    let r = column(PINNED, 40, -1.2 * pe, "branch = secondary");
    assert!(r.complete && r.switched, "{} points", r.points.len());
    let b = r
        .points
        .iter()
        .position(|p| p.kind == PointKind::Bifurcation)
        .unwrap();
    let (turn, centre) = (col(&r, "turn.angle"), col(&r, "centre.y"));
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    assert!(r.points[b + 1..]
        .iter()
        .all(|p| p.kind == PointKind::Regular));
    for p in &r.points[b + 1..] {
        let alpha = p.values[turn].abs();
        let k = (alpha / 2.0).sin();
        let (kk, _) = elliptic(PI / 2.0, k);
        let pref = (2.0 * kk / PI).powi(2);
        worst.0 = worst.0.max((-p.parameter / pe - pref).abs());
        worst.1 = worst.1.max((p.values[centre].abs() - k / kk).abs());
        worst.2 = worst.2.max(alpha);
    }
    eprintln!(
        "post-buckled: worst P/P_E {:.2e}, mid {:.2e} L, up to α = {:.1}°",
        worst.0,
        worst.1,
        worst.2.to_degrees()
    );
    assert!(worst.0 < 1e-6 && worst.1 < 1e-6, "{worst:?}");
    assert!(worst.2 > 60f64.to_radians(), "reached α = {}", worst.2);
}

#[test]
fn cli_static_writes_the_bistable_path_with_its_snap_points() {
    use std::process::Command;
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/mechanisms/bistable_beam.mech");
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args(["static", file, "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("path.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("left.end.y,apex.x,apex.y,push.fx,push.fy,left.end.fy,energy.strain,arc,point")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let num = |r: &[&str], c: usize| r[c].parse::<f64>().unwrap();
    // the driven coordinate from 3 mm to −3 mm, the probe follows it
    assert!((num(&rows[0], 0) - 3e-3).abs() < 1e-12);
    assert!((num(rows.last().unwrap(), 0) + 3e-3).abs() < 1e-12);
    for r in &rows {
        assert_eq!(r.len(), 9);
        assert!((num(r, 0) - num(r, 2)).abs() < 1e-9, "{r:?}");
    }
    let limits: Vec<&Vec<&str>> = rows.iter().filter(|r| r[8] == "limit").collect();
    assert_eq!(limits.len(), 2);
    assert!(rows.iter().all(|r| r[8].is_empty() || r[8] == "limit"));
    // the snap forces: the extremes of the reaction, opposite in sign
    let f: Vec<f64> = rows.iter().map(|r| num(r, 5)).collect();
    let (lo, hi) = f
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
    assert!((num(limits[0], 5) - lo).abs() < 1e-12 && (num(limits[1], 5) - hi).abs() < 1e-12);
    let shapes = std::fs::read_to_string(dir.path().join("path_shapes.csv")).unwrap();
    assert!(shapes.starts_with("point,parameter,link,i,x,y,psi,M,N,Q\n"));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["complete"], true);
    assert_eq!(summary["special"].as_array().unwrap().len(), 2);
    for name in ["force_deflection.svg", "path_snapshots.svg", "report.html"] {
        let text = std::fs::read_to_string(dir.path().join(name)).unwrap();
        assert!(text.contains("<svg"), "{name}");
    }
}

#[test]
fn path_misuse_is_diagnosed_with_a_hint() {
    let base = BLADE.replace("NODES", "20");
    let cases = [
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.tip.y from 0 mm to 1 mm",
            "tip",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.end.z from 0 mm to 1 mm",
            "z",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.end.y from 0 mm to 1 N",
            "N",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.end.y from 1 mm to 1 mm",
            "empty",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.end.angle from 0 deg to 1 deg",
            "holds",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.start.x from 0 mm to 1 mm",
            "holds",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade[u = 0.5].y from 0 mm to 1 mm",
            "link end",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "vary Q from 0 N to 1 N",
            "Q",
        ),
        ("drive blade.end.y from 0 mm to TO", "", "vary"),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.end.y from 0 mm to 1 mm\n drive blade.end.x from 0 mm to 1 mm",
            "one control",
        ),
        (
            "drive blade.end.y from 0 mm to TO",
            "drive blade.end.y from 0 mm to 1 mm\n branch = sideways",
            "branch",
        ),
    ];
    for (from, to, word) in cases {
        let text = base.replace(from, to);
        let err = check(
            &cmech::SourceFile::new("bad.mech", text.clone()),
            &NoLibraries,
        )
        .err()
        .unwrap_or_else(|| panic!("accepted: {to}"));
        let shown = format!("{err:?}");
        assert!(shown.contains(word), "{to}: {shown}");
    }
}

#[test]
fn an_unreachable_drive_keeps_the_path_it_traced_and_says_where_it_stopped() {
    // a 50 mm cantilever's tip driven to 60 mm: the force grows without
    // bound as the tip nears 50 mm, and the path stops there
    let text = BLADE
        .replace("NODES", "20")
        .replace("ground guide = guide holds blade.end\n", "")
        .replace("TO", "60 mm");
    let r = trace(&model(&text)).expect("setup");
    let f = r.failure.as_ref().expect("stops early");
    assert!(
        !r.complete && r.points.len() > 10,
        "{} points",
        r.points.len()
    );
    let last = r.points.last().unwrap().parameter;
    assert!(last > 0.045 && last < 0.05, "reached {last} m");
    assert!(
        f.reason.starts_with("the path stopped at arclength"),
        "{}",
        f.reason
    );
    assert!(!f.hint.is_empty());
}
