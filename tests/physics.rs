//! Physics oracles for one link: exact static solutions, vibration periods,
//! convergence orders, energy behaviour, the paper's rod.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use crate::common::*;
use cmech::analysis::testing::*;
use cmech::analysis::transient::engine::{Engine, Start};
use cmech::analysis::transient::{run, RunOptions};
use cmech::model::{End, Initial, JointId, Load, Mechanism, Profile, Scheme, Theory};

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.9 };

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
    (
        row[col(&r, "tip.x")],
        row[col(&r, "tip.y")],
        row[col(&r, "a.angle")],
    )
}

#[test]
fn elastica_under_vertical_tip_load() {
    // Euler–Bernoulli, inextensible: the elastica. 120 intervals
    // (collocation, the default; RK4's order is checked below).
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
    // full circle. 200 intervals: the error of a fourth-order rule
    // (RK4, Hermite–Simpson: Simpson's ≈ (κL/200)⁴/2880) ≈ 1e-10.
    for frac in [0.25, 0.5, 1.0] {
        let m = bar(Theory::EulerBernoulli, false, 0.005, 200);
        let ei = m.links[0].ei();
        let kl = std::f64::consts::TAU * frac;
        let torque = Load::Torque {
            name: "M".into(),
            joint: Some(JointId(0)),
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
    assert!(
        (y / exact - 1.0).abs() < 1e-6,
        "euler-bernoulli {y} vs {exact}"
    );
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

/// Upward crossings of `y − mean(y)`, linearly interpolated.
fn crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let mut c = Vec::new();
    for i in 1..y.len() {
        if y[i - 1] < mean && y[i] >= mean {
            let f = (mean - y[i - 1]) / (y[i] - y[i - 1]);
            c.push(t[i - 1] + f * (t[i] - t[i - 1]));
        }
    }
    c
}

/// Least-squares slope of crossing time against crossing index.
fn period(c: &[f64]) -> f64 {
    let n = c.len() as f64;
    let mi = (n - 1.0) / 2.0;
    let mt = c.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, t) in c.iter().enumerate() {
        sxy += (i as f64 - mi) * (t - mt);
        sxx += (i as f64 - mi).powi(2);
    }
    sxy / sxx
}

/// The paper's rod as a straight cantilever set vibrating by switching on a
/// small gravity at t = 0 (a smooth, consistent start: ẍ₀ = g everywhere).
fn gravity_rod(
    theory: Theory,
    rotary: bool,
    nodes: u32,
    step: f64,
    duration: f64,
    scheme: Scheme,
) -> Mechanism {
    let g = -0.01;
    let mut m = steel_rod(step, duration, scheme, nodes);
    m.initial = Initial::Straight;
    m.links[0].fidelity.theory = theory;
    m.links[0].fidelity.rotary_inertia = rotary;
    m.gravity = [0.0, g];
    m
}

fn eb_period(m: &Mechanism) -> f64 {
    let l = &m.links[0];
    let b1 = 1.875_104_068_711_961f64;
    std::f64::consts::TAU / (b1 * b1 * (l.ei() / (l.rho_a() * l.length.powi(4))).sqrt())
}

#[test]
fn first_period_matches_euler_bernoulli() {
    // Shear and rotary inertia off, small amplitude (tip ≈ 1e-4 L): the
    // period is 2π/(β₁² √(EI/ρAL⁴)), β₁L = 1.875104. Generalized-α
    // (ρ∞ = 0.9) at Δt = T/236: period error O((ωΔt)²) ≈ 1e-4.
    let m0 = gravity_rod(Theory::EulerBernoulli, false, 40, 0.002, 3.0, GA);
    let r = solve(&m0);
    let p = period(&crossings(&r.times, &series(&r, "tip.y")));
    let exact = eb_period(&m0);
    assert!((p / exact - 1.0).abs() < 1e-3, "period {p} vs {exact}");
}

#[test]
fn trapezoidal_conserves_energy_small_amplitude() {
    // K + V − W (work of the smooth tip force) over 10 periods with the
    // trapezoidal rule, tip amplitude ≈ 1e-3 L. What drifts is the space–
    // time discretisation (the integrator in u is not symplectic, so the
    // discrete dynamic stiffness is not exactly symmetric): measured with
    // RK4 6.5e-5 at 40 intervals, 1.7e-6 at 80; with collocation (the
    // default, run here) 1.3e-7 at 40, 1.5e-7 at 80 and 120.
    let m = forced_rod(0.005, 0.005, 4.8, TRAP, 40);
    let r = solve(&m);
    let (k, v, w) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
    );
    let scale = w.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let drift = (0..k.len()).fold(0.0f64, |a, i| a.max((k[i] + v[i] - w[i]).abs()));
    assert!(scale > 0.0);
    assert!(drift / scale < 1e-6, "relative drift {}", drift / scale);
}

#[test]
fn generalized_alpha_loss_is_reported_and_bounded() {
    // The paper's rod released from its tip-loaded shape at Δt = 10 ms with
    // ρ∞ = 0.8: the numerical loss E₀ + W − D − (K + V) is positive, grows,
    // and stays below 3 % of E₀ over 2 s (measured 0.83 %, 0.41 % of it in
    // the release step: see release_does_no_work_and_its_first_step_loss_shrinks).
    let m = steel_rod(0.01, 2.0, Scheme::GeneralizedAlpha { rho_inf: 0.8 }, 40);
    let r = solve(&m);
    let (k, v, w, d) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
        series(&r, "energy.dissipated"),
    );
    let e0 = v[0];
    let n = k.len() - 1;
    let loss = e0 + w[n] - d[n] - (k[n] + v[n]);
    assert!(loss > 0.0 && loss / e0 < 0.03, "loss {}", loss / e0);
    let half = e0 + w[n / 2] - d[n / 2] - (k[n / 2] + v[n / 2]);
    assert!(half > 0.0 && half < loss, "{half} {loss}");
}

#[test]
fn spatial_convergence_is_fourth_order() {
    // Elastica α = 5, tip y error against the exact solution: RK4 and
    // Hermite–Simpson collocation (the default) give ~16× less per halving
    // of the grid.
    for integrator in [
        cmech::model::Integrator::Rk4,
        cmech::model::Integrator::Collocation,
    ] {
        elastica_order(integrator);
    }
}

fn elastica_order(integrator: cmech::model::Integrator) {
    let (_, ye, _) = elastica(5.0);
    let err = |n: u32| {
        // a static problem: the 1 s step only keeps the dynamic node floor
        // (4λ, λ ∝ Δt^-1/2) below the coarsest grid measured here
        let mut m = bar(Theory::EulerBernoulli, false, 1.0, n);
        m.sim.integrator = integrator;
        m.sim.newton_tol = 1e-13;
        let p = 5.0 * m.links[0].ei();
        let (_, y, _) = tip_state(&with_preload(m, vec![force("P", end(0, End::End), 0.0, p)]));
        (y - ye).abs()
    };
    // RK4 measured 20.6, 18.7, 17.4 for 12 → 96: the ratio approaches 16
    let (e1, e2, e3) = (err(24), err(48), err(96));
    for r in [e1 / e2, e2 / e3] {
        assert!(
            (r / 16.0 - 1.0).abs() < 0.2,
            "{integrator:?}: ratio {r} ({e1:e} {e2:e} {e3:e})"
        );
    }
}

#[test]
fn temporal_convergence_is_second_order() {
    // Tip y at t = 0.3 s (tip ≈ 0.15 L), fixed spatial grid (160 RK4
    // intervals): differences of successive halvings of Δt shrink ~4×
    // (measured 3.96/3.97 for generalized-α).
    let y = |dt: f64, s: Scheme| {
        let mut m = forced_rod(0.5, dt, 0.3, s, 160);
        m.links[0].segments = Some(4);
        let r = solve(&m);
        *series(&r, "tip.y").last().unwrap()
    };
    for s in [TRAP, Scheme::GeneralizedAlpha { rho_inf: 0.8 }] {
        let (a, b, c) = (y(0.005, s), y(0.0025, s), y(0.00125, s));
        let r = (a - b) / (b - c);
        assert!((r / 4.0 - 1.0).abs() < 0.1, "{s:?}: ratio {r}");
    }
}

#[test]
fn multiple_shooting_at_small_steps() {
    // Δt = 1e-4 s: λ ≈ 75, single shooting is hopeless (e^75); the solver
    // picks ⌈λ/6⌉ segments. Tip y at 0.02 s agrees with the 1e-3 s run to
    // the temporal error Richardson estimates from 1e-3 and 5e-4 s
    // (second order: e(1e-3) ≈ 4/3 (y(1e-3) − y(5e-4))).
    let y = |dt: f64, segments: Option<u32>| {
        let mut m = forced_rod(2.0, dt, 0.02, TRAP, 320);
        m.links[0].segments = segments;
        let r = run(&m, &RunOptions::default(), &mut ()).unwrap();
        (
            r.failure.is_none(),
            r.rows.last().map(|row| row[1]).unwrap_or(f64::NAN),
        )
    };
    let (ok, _) = y(1e-4, Some(1));
    assert!(!ok, "single shooting should fail at Δt = 1e-4 s");
    let (_, a) = y(1e-3, None);
    let (_, b) = y(5e-4, None);
    let (ok, c) = y(1e-4, None);
    assert!(ok);
    let est = (a - b) * 4.0 / 3.0 * (1.0 - 0.01);
    assert!(
        ((a - c) / est - 1.0).abs() < 0.1,
        "{a} {b} {c}: {} vs {est}",
        a - c
    );
}

#[test]
fn paper_rod_found_shape_and_period() {
    // Table 1 rod, Timoshenko, inextensible; vertical tip force found so the
    // tip is at y = 0.4061 m. Its x comes out 1.0164 m (paper: 1.0177 m,
    // which a purely vertical load cannot reproduce exactly). Released at
    // rest with generalized-α (ρ∞ = 0.8), Δt = 10 ms: period within 1 % of
    // the small-amplitude Euler–Bernoulli value 0.4722 s (paper: 0.49 s
    // simulated, 0.485 s measured).
    let m = steel_rod(0.01, 2.0, Scheme::GeneralizedAlpha { rho_inf: 0.8 }, 40);
    let r = solve(&m);
    let p = r.found_load.unwrap();
    assert!((p - 7.187).abs() < 2e-3, "found load {p}");
    let x0 = series(&r, "tip.x")[0];
    let y0 = series(&r, "tip.y")[0];
    assert!(
        (y0 - 0.4061).abs() < 1e-9 && (x0 - 1.0177).abs() < 2e-3,
        "{x0} {y0}"
    );
    let per = period(&crossings(&r.times, &series(&r, "tip.y")));
    let eb = eb_period(&m);
    assert!((per / eb - 1.0).abs() < 0.01, "period {per} vs {eb}");
}

#[test]
fn trapezoidal_runs_the_papers_cycle_at_10ms() {
    // physics.md trap 2: with (½, ½) at Δt = 10 ms the rod's first cycle
    // (what the paper's Fig. 3 shows) runs, energy within 2 % (measured
    // 1.36 %, 0.41 % of it in the release step); later the
    // rule's non-conservation for the geometrically nonlinear, stiff
    // (inextensible) link lets a step-to-step oscillation grow (measured:
    // Newton fails near t ≈ 0.9 s) while generalized-α runs the full 2 s.
    let m = steel_rod(0.01, 0.5, TRAP, 40);
    let r = solve(&m);
    let (k, v, w) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
    );
    let e0 = v[0];
    for i in 0..k.len() {
        assert!(
            (k[i] + v[i] - w[i] - e0).abs() < 0.02 * e0,
            "step {i}: {} {} {} {e0}",
            k[i],
            v[i],
            w[i]
        );
    }
}

/// Tip `y` at every output step of `m` (t = 0 first), the engine driven
/// directly so the start can be chosen.
fn tip_series(m: &Mechanism, start: Start) -> Vec<f64> {
    let mut eng = Engine::new(m).expect("setup");
    eng.start = start;
    assert!(eng.initialize().is_ok(), "initial state");
    let tip = |eng: &Engine| eng.end_state(end(0, End::End))[cmech::numerics::beam::Y];
    let mut y = vec![tip(&eng)];
    for k in 0..eng.total_steps() {
        assert!(eng.step().is_ok(), "step {k} failed");
        y.push(tip(&eng));
    }
    y
}

/// `∫ w y dt / ∫ w dt` over the run with the smooth window
/// `w = sin⁴(πt/T)` (trapezoidal sum: `w`, `w'` vanish at both ends).
fn windowed_mean(y: &[f64]) -> f64 {
    let n = (y.len() - 1) as f64;
    let (mut s, mut ws) = (0.0, 0.0);
    for (i, v) in y.iter().enumerate() {
        let w = (std::f64::consts::PI * i as f64 / n).sin().powi(4);
        s += w * v;
        ws += w;
    }
    s / ws
}

/// Observed order from three values at Δt, Δt/2, Δt/4.
fn observed_order(a: f64, b: f64, c: f64) -> f64 {
    ((a - b) / (b - c)).abs().log2()
}

#[test]
fn released_rod_converges_at_the_schemes_order() {
    // Issues 3 and 6: the paper's rod released from its point-loaded
    // static shape. At a fixed time no start shows a clean order: the
    // release puts a tip amplitude ∝ ω⁻² in every mode while the phase
    // error grows as ω³Δt²t, so the error at a fixed time is dominated by
    // the highest, marginally resolved mode and jumps about with Δt (the
    // same on a linear 40-mode model with the exact, delta-carrying start;
    // module doc of transient::engine). A smooth functional of the history
    // filters those modes: the mean of tip.y under the window sin⁴(πt/T),
    // T = 1 s. With the default start (first step by Newmark (½, 1)) its
    // differences over Δt = 10, 5, 2.5 ms shrink at order 2 (measured
    // 2.03 for generalized-α ρ∞ = 0.8, 2.01 for the trapezoidal rule over
    // 0.5 s); the old start (the load dropping over the first step) gives
    // 1.26 (0.78 trapezoidal), the first order of its impulse error
    // ≈ α_f P₀ Δt. 160 fixed
    // intervals keep the spatial error out of the differences.
    let ga = Scheme::GeneralizedAlpha { rho_inf: 0.8 };
    let w = |dt: f64, t: f64, s: Scheme, start: Start| {
        windowed_mean(&tip_series(&steel_rod(dt, t, s, 160), start))
    };
    let order = |t: f64, s: Scheme, start: Start| {
        observed_order(
            w(0.01, t, s, start),
            w(0.005, t, s, start),
            w(0.0025, t, s, start),
        )
    };
    let p = order(1.0, ga, Start::Release);
    assert!((1.8..2.3).contains(&p), "generalized-α: order {p}");
    let p = order(0.5, TRAP, Start::Release);
    assert!((1.8..2.3).contains(&p), "trapezoidal: order {p}");
    let p = order(1.0, ga, Start::Jump);
    assert!(p < 1.5, "old start: order {p}");
}

#[test]
fn release_does_no_work_and_its_first_step_loss_shrinks() {
    // An instantaneous release does no work: energy.work stays 0 (no
    // dynamic load, no gravity). The first step, Newmark (½, 1), removes
    // the energy of the modes it cannot resolve (ω ≳ 1/Δt; the tip-load
    // shape's modal energy there ∝ Δt^1.5): measured K + V − E₀ =
    // −4.08e-3, −1.49e-3, −5.22e-4 E₀ after the first step at 10, 5,
    // 2.5 ms (generalized-α 0.8, 40 nodes).
    let loss = |dt: f64| {
        let r = solve(&steel_rod(
            dt,
            dt,
            Scheme::GeneralizedAlpha { rho_inf: 0.8 },
            40,
        ));
        let (k, v, w) = (
            series(&r, "energy.kinetic"),
            series(&r, "energy.strain"),
            series(&r, "energy.work"),
        );
        assert!(w.iter().all(|w| w.abs() < 1e-300), "work {w:?}");
        (v[0] - k[1] - v[1]) / v[0]
    };
    let (a, b, c) = (loss(0.01), loss(0.005), loss(0.0025));
    assert!(a > 0.0 && a < 6e-3, "{a}");
    for (x, y) in [(a, b), (b, c)] {
        let r = x / y;
        assert!((2.4..3.4).contains(&r), "loss ratio {r} ({a} {b} {c})");
    }
}

#[test]
fn start_is_unchanged_without_a_released_preload() {
    // Straight at rest under a smooth tip force, and a static start under
    // gravity alone: nothing is released, so every start gives the
    // scheme's own steps, bit for bit.
    let ga = Scheme::GeneralizedAlpha { rho_inf: 0.8 };
    let mut g = steel_rod(0.005, 0.1, ga, 40);
    g.initial = Initial::Static {
        loads: Vec::new(),
        find: None,
    };
    g.gravity = [0.0, -9.81];
    for m in [forced_rod(0.5, 0.005, 0.1, ga, 40), g] {
        let rows = |start: Start| {
            let mut eng = Engine::new(&m).expect("setup");
            eng.start = start;
            assert!(eng.initialize().is_ok());
            let mut rows = vec![eng.row()];
            for _ in 0..eng.total_steps() {
                assert!(eng.step().is_ok());
                rows.push(eng.row());
            }
            rows.concat()
                .iter()
                .map(|x| x.to_bits())
                .collect::<Vec<_>>()
        };
        let a = rows(Start::Release);
        assert_eq!(a, rows(Start::Jump), "{}", m.name);
        assert_eq!(a, rows(Start::Graded(2)), "{}", m.name);
    }
}
