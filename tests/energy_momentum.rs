//! The energy–momentum scheme (`scheme = energy_momentum`): energy balance
//! on the paper's problems where the trapezoidal rule fails or drifts, and
//! its temporal order.
//!
//! What makes the balance hold to the Newton tolerance (Simo & Tarnow 1992,
//! with the derivation in `numerics::beam::Section::em_strain`): mean
//! accelerations against discrete-gradient resultants, mean loads, and the
//! Hermite–Simpson collocation in `u` whose stage states are exactly the
//! states the history records (`numerics::beam::collocate`).
#![allow(clippy::expect_used, clippy::unwrap_used)]

use crate::common::*;
use cmech::analysis::testing::*;
use cmech::analysis::transient::SimResult;
use cmech::model::{End, JointKind, Mechanism, Scheme, Theory};

const EM: Scheme = Scheme::EnergyMomentum;
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };

/// `max_t |K + V + D − W − (K₀ + V₀)|` and the scale `max(K₀ + V₀,
/// max_t |W|)` \[J\].
fn balance(r: &SimResult) -> (f64, f64) {
    let (k, v, w, d) = (
        series(r, "energy.kinetic"),
        series(r, "energy.strain"),
        series(r, "energy.work"),
        series(r, "energy.dissipated"),
    );
    let e0 = k[0] + v[0];
    let defect = (0..k.len()).fold(0.0f64, |a, i| a.max((k[i] + v[i] + d[i] - w[i] - e0).abs()));
    let scale = w.iter().fold(e0, |a, x| a.max(x.abs()));
    (defect, scale)
}

#[test]
fn small_amplitude_rod_keeps_its_energy() {
    // The smoothly forced rod of physics::trapezoidal_conserves_energy_
    // small_amplitude (tip ≈ 1e-3 L, 10 periods, Δt = 5 ms): K + V − W
    // within 1e-7 of the work at 40 intervals (measured 1.2e-8; 8.9e-10 at
    // 80). The trapezoidal rule with RK4 needs 120 intervals for 4.7e-7.
    let r = solve(&forced_rod(0.005, 0.005, 4.8, EM, 40));
    let (d, s) = balance(&r);
    assert!(s > 0.0 && d / s < 1e-7, "relative drift {}", d / s);
}

#[test]
fn papers_rod_released_at_large_amplitude_keeps_its_energy() {
    // The paper's rod released from its tip-loaded shape (tip at y =
    // 0.4061 m), Δt = 10 ms for 2 s: the trapezoidal rule fails near
    // t ≈ 0.9 s there and generalized-α 0.8 loses 0.49 % (physics tests).
    // Energy–momentum: |K + V − E₀| ≤ 2e-6 E₀ (measured 9.1e-7: the first
    // step after the release is Newmark (½, 1), which from rest is this
    // scheme's own mean-acceleration step with the load already gone, so
    // the release does no work and nothing is lost), and the
    // period is the one generalized-α gives (within 1 % of the small-
    // amplitude Euler–Bernoulli 0.4722 s).
    let r = solve(&steel_rod(0.01, 2.0, EM, 40));
    let (d, s) = balance(&r);
    assert!(d / s < 2e-6, "relative drift {}", d / s);
    let y = series(&r, "tip.y");
    let crossings: Vec<f64> = (1..y.len())
        .filter(|&i| (y[i - 1] - 0.2) * (y[i] - 0.2) < 0.0)
        .map(|i| {
            let f = (0.2 - y[i - 1]) / (y[i] - y[i - 1]);
            r.times[i - 1] + f * (r.times[i] - r.times[i - 1])
        })
        .collect();
    let n = crossings.len();
    assert!(n >= 6, "{crossings:?}");
    let period = 2.0 * (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
    assert!((period / 0.4722 - 1.0).abs() < 0.01, "period {period}");
}

#[test]
fn four_bar_energy_balance_over_the_snap_through() {
    // Issue 4: the paper's four-bar with rigid crank and rocker and the
    // soft Timoshenko coupler, 1.5 s at Δt = 5 ms (the coupler snaps
    // through near t ≈ 0.35 s). Measured |K + V − W_in| / max W_in:
    // energy–momentum 5.3e-6 (10 ms: 1.6e-5, 2 ms: 7.4e-7, 1 ms: 1.4e-7);
    // trapezoidal fails at 1.2 s, generalized-α 0.8 loses 10.6 %.
    // Asserted: 5e-5, fifty times below the 1e-3.
    let m = four_bar(0.005, 1.5, EM, 40, Theory::Rigid, Theory::Timoshenko);
    let r = solve(&m);
    let (d, s) = balance(&r);
    assert!(s > 150.0, "work {s}");
    assert!(d / s < 5e-5, "relative defect {}", d / s);
}

#[test]
fn four_bar_motion_is_second_order() {
    // Crank angle at t = 0.4 s (just after the snap-through) on a fixed
    // 160-interval grid (above the 4λ floor at every step used):
    // differences of successive halvings 4 → 2 → 1 → 0.5 ms shrink ~4×
    // (measured 3.60 and 4.13), and the 1 ms value agrees with
    // generalized-α at 0.5 ms to its own temporal error (measured
    // 6e-4 rad; generalized-α's is the larger, 3.8e-4 rad at 0.5 ms).
    let angle = |dt: f64, s: Scheme| {
        let r = solve(&four_bar(
            dt,
            0.4,
            s,
            160,
            Theory::Rigid,
            Theory::Timoshenko,
        ));
        *series(&r, "crank.angle").last().unwrap()
    };
    let a: Vec<f64> = [0.004, 0.002, 0.001, 0.0005]
        .iter()
        .map(|&dt| angle(dt, EM))
        .collect();
    for i in 0..2 {
        let ratio = (a[i] - a[i + 1]) / (a[i + 1] - a[i + 2]);
        assert!((3.0..5.5).contains(&ratio), "ratio {ratio}: {a:?}");
    }
    let ga = angle(0.0005, GA);
    assert!((a[2] - ga).abs() < 1.5e-3, "{} vs {ga}", a[2]);
}

/// A rigid 1 m steel bar pinned to the ground at one end, released
/// horizontal under gravity: a large-amplitude pendulum.
fn pendulum(step: f64, scheme: Scheme) -> Mechanism {
    let bar = rect_link(
        "bar",
        1.0,
        200e9,
        80e9,
        7850.0,
        0.02,
        0.02,
        fidelity(Theory::Rigid, false, true),
        [0.0, 0.0],
        0.0,
    );
    let mut m = mechanism(
        "pendulum",
        vec![bar],
        vec![joint(
            "O",
            JointKind::GroundRevolute { at: [0.0, 0.0] },
            vec![end(0, End::Start)],
        )],
        Vec::new(),
    );
    m.gravity = [0.0, -9.81];
    m.sim = settings(4.0, step, scheme, 8);
    m
}

#[test]
fn rigid_pendulum_and_slider_crank_keep_energy_to_the_newton_tolerance() {
    // Rigid pendulum swinging through ±90°, Δt = 20 ms (≈ 1/80 period) for
    // 4 s: nothing spatial to discretise, so K + V − W_gravity is kept to
    // the Newton tolerance's scale (measured 2.2e-10 of W). The mean
    // acceleration does not use z̈₀, so the straight start's free-fall
    // z̈₀ = g (inconsistent at the pin) leaves no trace; the trapezoidal
    // rule carries it as an undamped velocity oscillation (measured
    // defect 29 times the energy scale).
    let r = solve(&pendulum(0.02, EM));
    let (d, s) = balance(&r);
    assert!(s > 10.0 && d / s < 1e-9, "pendulum: {} of {s} J", d / s);
    // The paper's slider-crank (extensible Timoshenko links, massless
    // slider), 1 s at 5 ms: measured 8.8e-10 of max W (trapezoidal
    // 2.8e-4, generalized-α 0.8 3.0e-4).
    let r = solve(&slider_crank(0.005, 1.0, EM, 40));
    let (d, s) = balance(&r);
    assert!(d / s < 1e-8, "slider-crank: {}", d / s);
}

#[test]
fn the_language_selects_the_scheme() {
    // `scheme = energy_momentum` (or with empty parentheses) in the
    // shipped four-bar lowers to the model's scheme.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/four_bar.mech");
    let text = std::fs::read_to_string(path).unwrap();
    let from = "scheme   = generalized_alpha(rho_inf = 0.8)";
    assert!(text.contains(from));
    for to in ["scheme = energy_momentum", "scheme = energy_momentum()"] {
        let src = cmech::SourceFile::new("four_bar.mech", text.replace(from, to));
        let checked = cmech::check::check(&src, &cmech::check::NoLibraries)
            .unwrap_or_else(|_| panic!("`{to}` should check clean"));
        assert_eq!(checked.model.sim.scheme, EM, "{to}");
    }
}

#[test]
fn the_language_selects_the_integrator() {
    // `integrator = collocation | rk4` in `simulate` (collocation by
    // default); energy–momentum refuses RK4 with a diagnostic on the value;
    // an unknown integrator is refused with the names in the help.
    use cmech::model::Integrator;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/four_bar.mech");
    let text = std::fs::read_to_string(path).unwrap();
    let from = "scheme   = generalized_alpha(rho_inf = 0.8)";
    let check = |to: &str| {
        let t = text.replace(from, to);
        let src = cmech::SourceFile::new("four_bar.mech", t.as_str());
        cmech::check::check(&src, &cmech::check::NoLibraries)
            .map(|c| c.model.sim.integrator)
            .map_err(|d| format!("{d:?}"))
    };
    assert_eq!(check(from), Ok(Integrator::Collocation));
    assert_eq!(
        check(&format!("{from}\n    integrator = rk4")),
        Ok(Integrator::Rk4)
    );
    assert_eq!(
        check(&format!("{from}\n    integrator = collocation")),
        Ok(Integrator::Collocation)
    );
    assert_eq!(
        check("scheme = energy_momentum"),
        Ok(Integrator::Collocation)
    );
    let e = check("scheme = energy_momentum\n    integrator = rk4").unwrap_err();
    assert!(e.contains("always integrates by collocation"), "{e}");
    let e = check(&format!("{from}\n    integrator = euler")).unwrap_err();
    assert!(e.contains("integrator = collocation"), "{e}");
    // per link: the coupler on RK4 (raised to its 4λ floor)
    let link_from = "link coupler {";
    let per_link = |sim: &str, link: &str| {
        let t = text
            .replace(from, sim)
            .replace(link_from, &format!("{link_from}\n    integrator = {link}"));
        let src = cmech::SourceFile::new("four_bar.mech", t.as_str());
        cmech::check::check(&src, &cmech::check::NoLibraries)
            .map(|c| c.model)
            .map_err(|d| format!("{d:?}"))
    };
    let m = per_link(from, "rk4").unwrap();
    assert_eq!(m.links[1].integrator, Some(Integrator::Rk4));
    let g = cmech::analysis::transient::grid(&m);
    assert_eq!(g[1].integrator, Integrator::Rk4);
    assert!(g[1].intervals >= 60, "{:?}", g[1]);
    let e = per_link("scheme = energy_momentum", "rk4").unwrap_err();
    assert!(e.contains("always integrates by collocation"), "{e}");
}
