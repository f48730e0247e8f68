//! `find` across a bifurcation: the pinned–roller column asked for a
//! post-buckled shape solves on the buckled branch (seeded from the first
//! buckling mode), against Euler's elastica.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use cmech::analysis::transient::run;
use cmech::check::{check, NoLibraries};
use std::f64::consts::PI;

/// `K(m)` and `E(m)`, complete elliptic integrals of the parameter `m`,
/// by the arithmetic–geometric mean (to roundoff).
fn elliptic(m: f64) -> (f64, f64) {
    let (mut a, mut g) = (1.0f64, (1.0 - m).sqrt());
    let mut sum = 0.5 * m;
    let mut p = 0.5;
    for _ in 0..30 {
        let an = 0.5 * (a + g);
        let cn = 0.5 * (a - g);
        g = (a * g).sqrt();
        a = an;
        p *= 2.0;
        let c2 = cn * cn;
        sum += p * c2;
        if c2 < 1e-32 {
            break;
        }
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

#[test]
fn post_buckled_pinned_column_found_by_its_mid_deflection_is_the_elastica() {
    // EI = 200 GPa · 20 mm · (2 mm)³/12, L = 1 m; end rotation α,
    // k = sin(α/2), m = k²: P/P_E = (2K/π)², mid deflection kL/K, end
    // shortening 2L(1 − E/K).
    let (k0, e0) = elliptic(0.25);
    assert!((k0 - 1.685750354812596).abs() < 1e-14 && (e0 - 1.467462209339427).abs() < 1e-14);
    let ei = 200e9 * 0.02 * 0.002f64.powi(3) / 12.0;
    let pe = PI * PI * ei;
    // Measured on 40 intervals: P/P_E within 2.4e-7, shortening 2.9e-7 L,
    // end rotation 2.2e-7 rad, mid deflection 2.3e-8 L.
    // Found by the mid deflection (the form) up to 90°, and by the
    // end rotation at every angle: the mid deflection kL/K(m) peaks at
    // α = 113.7° (0.40314 L), so from there on two shapes share one (see
    // the test below).
    let cases = [10.0f64, 30.0, 60.0, 90.0]
        .map(|d| (d, true))
        .into_iter()
        .chain([10.0f64, 30.0, 60.0, 90.0, 120.0].map(|d| (d, false)));
    for (deg, by_mid) in cases {
        let k = (deg.to_radians() / 2.0).sin();
        let (kk, ee) = elliptic(k * k);
        let mid = k / kk;
        let target = if by_mid {
            format!("col.mid.y = {mid:.17e} m")
        } else {
            format!("col.start.angle = {:.17e} rad", deg.to_radians())
        };
        let text = column_text(&target);
        let mut m = check(&cmech::SourceFile::new("column.mech", text), &NoLibraries)
            .unwrap()
            .model;
        m.sim.duration = 0.0;
        let r = run(&m, &Default::default(), &mut ()).unwrap();
        assert!(r.failure.is_none(), "{deg}°: {:?}", r.failure);
        let p = -r.found_load.unwrap();
        let row = &r.rows[0];
        let col = |n: &str| row[r.columns.iter().position(|c| c.name == n).unwrap()];
        let short = 1.0 - col("tip.x");
        let turn = col("turn.angle");
        let centre = col("centre.y");
        let (p_ref, s_ref) = ((2.0 * kk / PI).powi(2), 2.0 * (1.0 - ee / kk));
        assert!(
            (p / pe - p_ref).abs() < 1e-6,
            "{deg}°: P/P_E = {}, elastica {p_ref}",
            p / pe
        );
        assert!(
            (short - s_ref).abs() < 1e-6,
            "{deg}°: shortening {short}, elastica {s_ref}"
        );
        assert!(
            (turn.abs() - deg.to_radians()).abs() < 1e-6,
            "{deg}°: end rotation {turn}"
        );
        assert!(
            (centre.abs() - mid).abs() < 1e-6,
            "{deg}°: mid deflection {centre}"
        );
    }
}

/// The pinned–roller column, its post-buckled shape found by `target`.
fn column_text(target: &str) -> String {
    format!(
        "mechanism column
material steel {{ E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }}
link col {{
    length = 1 m; section = rect(width = 20 mm, thickness = 2 mm); angle = 0 deg
    material = steel; model = euler_bernoulli; nodes = 40
}}
ground left = revolute at (0 m, 0 m) holds col.start
ground right = slider along x at (1 m, 0 m) holds col.end
initial static {{
    load F = force on col.end = (P, 0 N)
    find P from -11 N such that {target}
}}
simulate {{ duration = 1 s; step = 1 s; tolerance = 1e-12 }}
probe tip = point(col.end)
probe turn = angle(col.start)
probe centre = point(col.mid)"
    )
}

/// The post-buckled pinned–roller column of [`post_buckled_pinned_column_found_by_its_mid_deflection_is_the_elastica`]
/// found by `target`: `(P/P_E, end shortening / L, end rotation)`.
fn column_found_by(target: &str) -> (f64, f64, f64) {
    let text = column_text(target);
    let mut m = check(&cmech::SourceFile::new("column.mech", text), &NoLibraries)
        .unwrap()
        .model;
    m.sim.duration = 0.0;
    let r = run(&m, &Default::default(), &mut ()).unwrap();
    assert!(r.failure.is_none(), "{target}: {:?}", r.failure);
    let pe = PI * PI * 200e9 * 0.02 * 0.002f64.powi(3) / 12.0;
    let row = &r.rows[0];
    let col = |n: &str| row[r.columns.iter().position(|c| c.name == n).unwrap()];
    (
        -r.found_load.unwrap() / pe,
        1.0 - col("tip.x"),
        col("turn.angle").abs(),
    )
}

#[test]
fn a_mid_deflection_two_elastica_share_gives_the_first_along_the_branch() {
    // The 120° elastica's mid deflection kL/K = 0.4015855 L is also that
    // of the 107.45° one (the deflection peaks at 113.7°). The search
    // follows the buckled branch from the bifurcation with the target
    // ramped from 0, so it stops at the first shape with that deflection:
    // the 107.45° elastica, exactly (k from kL/K by bisection below the
    // peak). The 120° shape is reached by its end rotation (above).
    let k120 = (60.0f64.to_radians()).sin();
    let mid = k120 / elliptic(k120 * k120).0;
    let peak = (113.7f64.to_radians() / 2.0).sin();
    let (mut lo, mut hi) = (0.1f64, peak);
    for _ in 0..100 {
        let k = 0.5 * (lo + hi);
        if k / elliptic(k * k).0 < mid {
            lo = k;
        } else {
            hi = k;
        }
    }
    let (kk, ee) = elliptic(lo * lo);
    let alpha = 2.0 * lo.asin();
    assert!(
        (alpha.to_degrees() - 107.45).abs() < 0.01,
        "{}",
        alpha.to_degrees()
    );
    let (p, short, turn) = column_found_by(&format!("col.mid.y = {mid:.17e} m"));
    assert!((p - (2.0 * kk / PI).powi(2)).abs() < 1e-6, "P/P_E = {p}");
    assert!(
        (short - 2.0 * (1.0 - ee / kk)).abs() < 1e-6,
        "shortening {short}"
    );
    assert!(
        (turn - alpha).abs() < 1e-6,
        "end rotation {turn}, elastica {alpha}"
    );
}

#[test]
fn shipped_bistable_arch_is_the_clamped_clamped_elastica() {
    // mechanisms/bistable_beam.mech: a clamped–clamped strip (two halves
    // clamped at the apex) found by its apex δ = 3 mm (L = 60 mm). Four quarter-waves of the elastica:
    // δ = kL/K(m), P = (2K/π)² · 4π²EI/L². The strip is Timoshenko
    // (L/t = 200): shear lowers P by about P/κGA = 2.5e-4 (measured
    // 2.4e-4 on the shipped grid); the Euler–Bernoulli strip is compared
    // (on 40 intervals 1.4e-6 from the elastica, on 80 below 1e-6).
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mechanisms/bistable_beam.mech"
    ))
    .unwrap();
    let shipped = check(
        &cmech::SourceFile::new("bistable_beam.mech", text),
        &NoLibraries,
    )
    .unwrap()
    .model;
    let push = |theory: cmech::model::Theory| {
        let mut m = shipped.clone();
        m.sim.duration = 0.0;
        m.sim.newton_tol = 1e-12;
        // two halves clamped at the apex: 40 intervals each
        for l in &mut m.links {
            l.fidelity.theory = theory;
            l.nodes = Some(40);
        }
        let r = run(&m, &Default::default(), &mut ()).unwrap();
        assert!(r.failure.is_none(), "{:?}", r.failure);
        let row = &r.rows[0];
        let apex = row[r.columns.iter().position(|c| c.name == "apex.y").unwrap()];
        assert!((apex - 3e-3).abs() < 1e-12, "apex {apex}");
        -r.found_load.unwrap()
    };
    let l = &shipped.links[0];
    let (ll, ei, kga) = (l.length * shipped.links.len() as f64, l.ei(), l.kga());
    // k from kL/K = δ by bisection (k/K rises with k up to α ≈ 130°)
    let (mut lo, mut hi) = (1e-6f64, 0.8f64);
    for _ in 0..100 {
        let k = 0.5 * (lo + hi);
        if k * ll / elliptic(k * k).0 < 3e-3 {
            lo = k;
        } else {
            hi = k;
        }
    }
    let kk = elliptic(lo * lo).0;
    let exact = (2.0 * kk / PI).powi(2) * 4.0 * PI * PI * ei / (ll * ll);
    let p = push(cmech::model::Theory::EulerBernoulli);
    assert!(
        (p / exact - 1.0).abs() < 1e-6,
        "push {p} N, elastica {exact} N"
    );
    // the shipped Timoshenko strip: lower by about P/κGA (2.5e-4)
    let pt = push(cmech::model::Theory::Timoshenko);
    let shift = (p - pt) / p / (p / kga);
    assert!((0.5..1.5).contains(&shift), "shear shift {shift} × P/κGA");
}

#[test]
fn the_bistable_arch_is_found_on_an_adaptive_runs_own_grid() {
    // An accuracy run sizes its own grid (finer segments and nodes for its
    // smallest steps); the arch's search across the bifurcation is seeded
    // from the buckling mode on the file's grid and read onto that one
    // (it failed at start-up before: `cmech run bistable_beam.mech
    // --accuracy 1e-3`). Same arch: the found push agrees with the file's
    // grid to its spatial error (measured 5.7e-7 relative).
    use cmech::analysis::adaptive::{self, AdaptiveSettings};
    use cmech::analysis::transient::{grid, grid_sized};
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mechanisms/bistable_beam.mech"
    ))
    .unwrap();
    let mut m = check(
        &cmech::SourceFile::new("bistable_beam.mech", text),
        &NoLibraries,
    )
    .unwrap()
    .model;
    // the file's 5 ms run sizes the grid; only its start is solved here
    let set = AdaptiveSettings::new(&m, 1e-3);
    m.sim.duration = 0.0;
    let own = grid_sized(&m, set.size_nodes, set.size_segments);
    assert_ne!(
        own,
        grid(&m),
        "the adaptive grid should differ from the file's"
    );
    let fixed = run(&m, &Default::default(), &mut ()).unwrap();
    let a = adaptive::run(&m, &Default::default(), &set, &mut ()).unwrap();
    assert!(a.result.failure.is_none(), "{:?}", a.result.failure);
    let apex = |r: &cmech::analysis::transient::SimResult| {
        r.rows[0][r.columns.iter().position(|c| c.name == "apex.y").unwrap()]
    };
    assert!(
        (apex(&a.result) - 3e-3).abs() < 1e-12,
        "apex {}",
        apex(&a.result)
    );
    let (pf, pa) = (fixed.found_load.unwrap(), a.result.found_load.unwrap());
    assert!(
        (pa / pf - 1.0).abs() < 1e-5,
        "push {pa} N, file's grid {pf} N"
    );
}
