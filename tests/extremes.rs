//! Stability at the extremes: each case gives a right answer or refuses with
//! a clear message (a `SimFailure` with a reason, or a `SetupError`) —
//! never NaN, never a silent wrong answer.
//!
//! "Right" is measured against exact solutions where they exist (stepped
//! and Timoshenko cantilevers, elastica, circular arc), against a converged
//! run, or by the energy balance `K + V − (K₀ + V₀) = W − D`.

use crate::common::*;
use cmech::analysis::failure::SimFailure;
use cmech::analysis::study;
use cmech::analysis::testing::*;
use cmech::analysis::transient::SimResult;
use cmech::model::{
    End, Initial, Integrator, JointId, JointKind, LinkId, Load, Mechanism, Probe, ProbeKind,
    Profile, Scheme, Theory,
};

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.9 };

/// Every recorded number is finite.
fn assert_finite(what: &str, r: &SimResult) {
    for (k, row) in r.rows.iter().enumerate() {
        assert!(
            row.iter().all(|v| v.is_finite()),
            "{what}: non-finite output at t = {}: {row:?}",
            r.times[k]
        );
    }
}

/// A refusal must say when, why, which residual and what to try.
fn assert_clear(what: &str, f: &SimFailure) {
    assert!(
        f.t.is_finite() && f.t >= 0.0,
        "{what}: failure time {}",
        f.t
    );
    assert!(!f.reason.trim().is_empty(), "{what}: empty reason");
    assert!(!f.hint.trim().is_empty(), "{what}: empty hint");
    assert!(
        f.worst_residual.is_some(),
        "{what}: no residual named: {f:?}"
    );
}

/// Energy balance over the run: the largest gain and the largest loss of
/// `K + V + D − W` against `K₀ + V₀`, relative to `K₀ + V₀` (or the largest
/// energy or work seen, if larger). Numerical dissipation (generalized-α)
/// shows as a loss; a gain is never physical.
fn energy_defect(r: &SimResult) -> (f64, f64) {
    energy_defect_after(r, 0)
}

/// As [`energy_defect`], against the balance at row `from` (e.g. after a
/// release step whose loss is accounted for separately).
fn energy_defect_after(r: &SimResult, from: usize) -> (f64, f64) {
    let (k, v, w, d) = (
        col(r, "energy.kinetic"),
        col(r, "energy.strain"),
        col(r, "energy.work"),
        col(r, "energy.dissipated"),
    );
    let at = &r.rows[from];
    let e0 = at[k] + at[v] + at[d] - at[w];
    let scale = r
        .rows
        .iter()
        .map(|x| x[k] + x[v])
        .fold(e0.abs(), f64::max)
        .max(r.rows.iter().map(|x| x[w].abs()).fold(0.0, f64::max));
    let mut gain = 0.0f64;
    let mut loss = 0.0f64;
    for x in &r.rows[from..] {
        let e = (x[k] + x[v] + x[d] - x[w] - e0) / scale;
        gain = gain.max(e);
        loss = loss.max(-e);
    }
    (gain, loss)
}

// ---------------------------------------------------------------- Δt range

#[test]
fn rod_from_tiny_to_huge_time_steps() {
    // The paper's rod (period ≈ 0.49 s, ω = 2π/0.49 s) at Δt from 1e-5 s
    // to 0.05 s with both schemes. At 1e-5 s the spatial growth rate is
    // λ ≈ 220, so only multiple shooting (≈ 37 segments) keeps it solvable.
    //
    // Right answer: the energy balance holds to a second-order bound
    // 0.2 (ωΔt)² + 1e-5 (measured: 6e-7 at 1e-5 s, 2e-5 at 1e-3 s,
    // 1.8e-3 at 1e-2 s), plus, for the loss only, what the release step
    // takes from the modes the step cannot resolve: the first step after a
    // released preload (Newmark (½, 1), `transient::engine`, "Releasing a
    // preload") damps them, 0.10 (ωΔt)^1.5 E₀ by a 400-mode linear model
    // (measured 1.5e-4 at 1 ms, 4.1e-3 at 10 ms); bounded with 0.15 (ωΔt)^1.5.
    // For Δt ≥ 0.01 s, where the answer is coarse, the
    // run's own error estimate (`study::estimate_error_with`) must not
    // claim more than 3× better than the true error against a converged
    // run (Δt = 1 ms), so a coarse answer is never presented as a good one.
    let omega = std::f64::consts::TAU / 0.49;
    let reference = go(&steel_rod(1e-3, 1.0, GA, 40));
    assert!(reference.failure.is_none());
    let ky = col(&reference, "tip.y");
    for (dt, dur) in [
        (1e-5, 2e-4),
        (1e-4, 5e-3),
        (1e-3, 0.05),
        (1e-2, 1.0),
        (2e-2, 1.0),
        (5e-2, 1.0),
    ] {
        for scheme in [TRAP, GA] {
            let what = format!("rod Δt = {dt} s, {}", study::scheme_label(&scheme));
            let m = steel_rod(dt, dur, scheme, 40);
            let r = go(&m);
            assert_finite(&what, &r);
            if let Some(f) = &r.failure {
                assert_clear(&what, f);
                continue;
            }
            let x = omega * dt;
            let (gain, loss) = energy_defect(&r);
            let defect = gain.max(loss);
            println!("{what}: gain {gain:.3e} loss {loss:.3e}");
            if dt <= 1e-2 {
                let bound = 0.2 * x * x + 1e-5;
                assert!(gain <= bound, "{what}: energy gain {gain:.3e}");
                let release = 0.15 * x.powf(1.5);
                let loss_bound = release
                    + if scheme == TRAP {
                        bound
                    } else {
                        0.5 * x * x + 1e-5
                    };
                assert!(loss <= loss_bound, "{what}: energy loss {loss:.3e}");
            }
            if dt >= 1e-2 {
                let truth = study::column_errors(&r, &reference)[ky].expect("overlap");
                let est = study::estimate_error_with(&m, &r, &mut ()).expect("setup");
                let e = est
                    .columns
                    .iter()
                    .find(|c| c.column == "tip.y")
                    .expect("tip.y estimated");
                assert!(e.abs.is_finite(), "{what}: estimate {e:?}");
                if est.extra_failure.is_none() {
                    assert!(
                        e.abs >= truth.abs / 3.0,
                        "{what}: estimate {:.3e} m hides the true error {:.3e} m (energy defect {defect:.3e})",
                        e.abs,
                        truth.abs
                    );
                }
            }
        }
    }
}

#[test]
fn rod_at_tiny_step_moves_like_the_finer_run() {
    // Over 2e-4 s the tip has barely started moving; the Δt = 2e-5 s and
    // 1e-5 s runs must agree to the temporal error, which here is dominated
    // by the half-step lag of the release (tip speed × Δt/2 ≈ 0.2 m/s ×
    // 1e-5 s = 2e-6 m): 5e-6 m allowed.
    let a = go(&steel_rod(2e-5, 2e-4, GA, 40));
    let b = go(&steel_rod(1e-5, 2e-4, GA, 40));
    assert!(a.failure.is_none() && b.failure.is_none());
    let ky = col(&a, "tip.y");
    let e = study::column_errors(&a, &b)[ky].expect("overlap");
    println!("tiny step: {e:?}");
    assert!(e.abs < 5e-6, "{e:?}");
    let y = series(&a, "tip.y");
    let moved = y[0] - y[y.len() - 1];
    assert!(moved > 0.0 && moved < 1e-4, "tip moved {moved} m in 0.2 ms");
}

// ---------------------------------------------------------- stiffness ratio

/// Two Euler–Bernoulli links of length `a` and `l − a` clamped end to end,
/// the first clamped to ground; bending stiffness of the second is `ratio`
/// times the first's.
fn stepped(ratio: f64, a: f64, l: f64) -> Mechanism {
    let f = fidelity(Theory::EulerBernoulli, false, false);
    let mut l1 = rect_link(
        "root",
        a,
        200e9,
        80e9,
        7850.0,
        0.02,
        0.01,
        f,
        [0.0, 0.0],
        0.0,
    );
    let mut l2 = rect_link(
        "tip",
        l - a,
        200e9 * ratio,
        80e9 * ratio,
        7850.0,
        0.02,
        0.01,
        f,
        [a, 0.0],
        0.0,
    );
    l1.nodes = Some(20);
    l2.nodes = Some(20);
    let mut m = mechanism(
        "stepped",
        vec![l1, l2],
        vec![
            joint("base", clamp_at([0.0, 0.0]), vec![end(0, End::Start)]),
            joint(
                "weld",
                JointKind::Clamp,
                vec![end(0, End::End), end(1, End::Start)],
            ),
        ],
        Vec::new(),
    );
    m.probes.push(Probe {
        name: "tip".into(),
        kind: ProbeKind::Point {
            link: LinkId(1),
            u: 1.0,
        },
    });
    m
}

#[test]
fn stiffness_ratio_1e4_between_joined_links() {
    // Static tip load P on a stepped cantilever (EI₁ on [0, a], EI₂ on
    // [a, L]): by the unit-load method δ = P[(L³ − (L−a)³)/(3EI₁) +
    // (L−a)³/(3EI₂)]. P is small (δ/L ~ 1e-5), so the geometric
    // nonlinearity (~(δ/L)²) is far below the 1e-6 tolerance.
    let (a, l) = (0.5, 1.0);
    for ratio in [1e4, 1e-4] {
        let m = stepped(ratio, a, l);
        let ei1 = m.links[0].ei();
        let ei2 = m.links[1].ei();
        let flex = (l * l * l - (l - a).powi(3)) / (3.0 * ei1) + (l - a).powi(3) / (3.0 * ei2);
        let p = 1e-5 * l / flex;
        let mut ms = m.clone();
        ms.initial = Initial::Static {
            loads: vec![force("P", end(1, End::End), 0.0, p)],
            find: None,
        };
        let r = go(&ms);
        assert!(r.failure.is_none(), "ratio {ratio}: {:?}", r.failure);
        let y = r.rows[0][col(&r, "tip.y")];
        let exact = p * flex;
        assert!(
            (y / exact - 1.0).abs() < 1e-6,
            "ratio {ratio}: {y} vs {exact}"
        );
    }
}

#[test]
fn stiffness_ratio_1e4_released_keeps_its_energy() {
    // The stepped cantilever above, released from the tip-loaded shape:
    // 10 ms (a fifth of the first period) at Δt = 0.2 ms and 0.05 ms. The
    // paper's rod at such steps keeps the balance to < 1e-5 (see
    // `rod_from_tiny_to_huge_time_steps`); an energy *gain* is never
    // physical and generalized-α can only lose. Allowed: gain < 1e-4.
    let (a, l) = (0.5, 1.0);
    for ratio in [1e4, 1e-4] {
        let m = stepped(ratio, a, l);
        let flex = (l * l * l - (l - a).powi(3)) / (3.0 * m.links[0].ei())
            + (l - a).powi(3) / (3.0 * m.links[1].ei());
        let p = 1e-5 * l / flex;
        let mut ms = m.clone();
        ms.initial = Initial::Static {
            loads: vec![force("P", end(1, End::End), 0.0, p)],
            find: None,
        };
        for dt in [2e-4, 5e-5] {
            ms.sim = settings(0.01, dt, GA, 20);
            let r = go(&ms);
            let what = format!("stepped {ratio} at Δt = {dt} s");
            assert_finite(&what, &r);
            match &r.failure {
                Some(f) => assert_clear(&what, f),
                None => {
                    let (gain, loss) = energy_defect(&r);
                    assert!(
                        gain < 1e-4 && loss < 1e-2,
                        "{what}: gain {gain:.3e} loss {loss:.3e}"
                    );
                }
            }
        }
    }
}

// --------------------------------------------------------------- slenderness

#[test]
fn slenderness_from_2_to_1e4() {
    // Timoshenko cantilever, tip load with δ/L = 1e-5: δ = PL³/3EI + PL/κGA
    // (exact for the linear Timoshenko beam; the link is geometrically
    // exact, the nonlinearity is ~(δ/L)² ≪ 1e-6). No shear locking: the
    // slender limit approaches Euler–Bernoulli, the thick one keeps the
    // shear term (at L/h = 2 it is 37 % of δ).
    for slender in [2.0, 5.0, 10.0, 100.0, 1e3, 1e4] {
        let h = 1.0 / slender;
        let mut link = rect_link(
            "bar",
            1.0,
            200e9,
            80e9,
            7850.0,
            0.02,
            h,
            fidelity(Theory::Timoshenko, false, false),
            [0.0, 0.0],
            0.0,
        );
        link.nodes = Some(20);
        let (ei, kga) = (link.ei(), link.kga());
        let exact_unit = 1.0 / (3.0 * ei) + 1.0 / kga;
        let p = 1e-5 / exact_unit;
        let mut m = cantilever(link);
        m.initial = Initial::Static {
            loads: vec![force("P", end(0, End::End), 0.0, p)],
            find: None,
        };
        let r = go(&m);
        assert!(r.failure.is_none(), "L/h {slender}: {:?}", r.failure);
        let y = r.rows[0][col(&r, "tip.y")];
        assert!(
            (y / (p * exact_unit) - 1.0).abs() < 1e-6,
            "L/h {slender}: {y} vs {}",
            p * exact_unit
        );
    }
}

// ------------------------------------------------------- large deflections

fn eb_bar(nodes: u32, fid: cmech::model::Fidelity) -> Mechanism {
    let mut l = rect_link(
        "bar",
        1.0,
        200e9,
        80e9,
        7850.0,
        0.02,
        0.005,
        fid,
        [0.0, 0.0],
        0.0,
    );
    l.nodes = Some(nodes);
    let mut m = cantilever(l);
    m.probes.push(Probe {
        name: "a".into(),
        kind: ProbeKind::Angle {
            link: LinkId(0),
            u: 1.0,
        },
    });
    m
}

#[test]
fn elastica_up_to_alpha_20() {
    // Beyond the physics tests' α ≤ 10: the tip turns past 80°, load
    // continuation must find the branch. 200 intervals; tolerance
    // 1e-6 of L.
    for alpha in [15.0, 20.0] {
        let mut m = eb_bar(200, fidelity(Theory::EulerBernoulli, false, false));
        let p = alpha * m.links[0].ei();
        m.initial = Initial::Static {
            loads: vec![force("P", end(0, End::End), 0.0, p)],
            find: None,
        };
        let r = go(&m);
        assert!(r.failure.is_none(), "α {alpha}: {:?}", r.failure);
        let row = &r.rows[0];
        let (x, y, a) = (
            row[col(&r, "tip.x")],
            row[col(&r, "tip.y")],
            row[col(&r, "a.angle")],
        );
        let (xe, ye, ae) = elastica(alpha);
        assert!((x - xe).abs() < 1e-6, "α {alpha}: x {x} vs {xe}");
        assert!((y - ye).abs() < 1e-6, "α {alpha}: y {y} vs {ye}");
        assert!((a - ae).abs() < 1e-6, "α {alpha}: angle {a} vs {ae}");
    }
}

#[test]
fn tip_moment_rolls_up_past_a_full_circle() {
    // Pure moment: κ = M/EI, an exact arc for every fidelity (no shear
    // force, no axial force). At 40 intervals a fourth-order rule's error
    // bound is (κL)⁴/(2880·40⁴) ≈ 2e-7 at one turn, 1e-6 at 1.5 turns.
    let full = fidelity(Theory::Timoshenko, true, true);
    for turns in [1.0, 1.5] {
        for fid in [fidelity(Theory::EulerBernoulli, false, false), full] {
            let mut m = eb_bar(40, fid);
            let kl = std::f64::consts::TAU * turns;
            m.initial = Initial::Static {
                loads: vec![Load::Torque {
                    name: "M".into(),
                    joint: Some(JointId(0)),
                    on: end(0, End::End),
                    reaction: None,
                    value: Profile::Constant(kl * m.links[0].ei()),
                }],
                find: None,
            };
            let r = go(&m);
            assert!(r.failure.is_none(), "{turns} turns: {:?}", r.failure);
            let row = &r.rows[0];
            let (x, y, a) = (
                row[col(&r, "tip.x")],
                row[col(&r, "tip.y")],
                row[col(&r, "a.angle")],
            );
            let tol = 2e-6;
            assert!(
                (x - kl.sin() / kl).abs() < tol,
                "{turns} turns {fid:?}: x {x}"
            );
            assert!(
                (y - (1.0 - kl.cos()) / kl).abs() < tol,
                "{turns} turns {fid:?}: y {y}"
            );
            assert!((a - kl).abs() < tol, "{turns} turns {fid:?}: angle {a}");
        }
    }
}

// ------------------------------------------------------------- long runs

/// A short steel strip (L = 0.2 m, 10 × 2 mm), Euler–Bernoulli, released
/// from a small tip deflection (δ/L = 1e-3). First period
/// T₁ = 2π/(1.875104² √(EI/ρAL⁴)) ≈ 24.5 ms.
fn strip(scheme: Scheme, periods: f64, steps_per_period: f64) -> (Mechanism, f64) {
    let mut l = rect_link(
        "strip",
        0.2,
        200e9,
        80e9,
        7850.0,
        0.01,
        0.002,
        fidelity(Theory::EulerBernoulli, false, false),
        [0.0, 0.0],
        0.0,
    );
    l.nodes = Some(8);
    let beta = 1.875_104_f64;
    let t1 =
        std::f64::consts::TAU / (beta * beta * (l.ei() / (l.rho_a() * l.length.powi(4))).sqrt());
    let p = 1e-3 * l.length * 3.0 * l.ei() / l.length.powi(3);
    let mut m = cantilever(l);
    m.initial = Initial::Static {
        loads: vec![force("P", end(0, End::End), 0.0, p)],
        find: None,
    };
    m.sim = settings(periods * t1, t1 / steps_per_period, scheme, 8);
    (m, t1)
}

/// Upward zero crossings of the tip deflection → mean period \[s\] and count.
fn tip_period(r: &SimResult) -> (f64, usize) {
    let y = series(r, "tip.y");
    let mut ups = Vec::new();
    for i in 1..y.len() {
        if y[i - 1] < 0.0 && y[i] >= 0.0 {
            let s = y[i - 1] / (y[i - 1] - y[i]);
            ups.push(r.times[i - 1] + s * (r.times[i] - r.times[i - 1]));
        }
    }
    if ups.len() < 2 {
        return (f64::NAN, ups.len());
    }
    (
        (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64,
        ups.len(),
    )
}

/// The strip released for 200 periods at 20 steps per period on 16
/// intervals; it must finish with finite numbers. Returns the run and T₁.
fn two_hundred_periods(scheme: Scheme, integrator: Integrator) -> (SimResult, f64) {
    let (mut m, t1) = strip(scheme, 200.0, 20.0);
    m.links[0].nodes = Some(16);
    m.sim.integrator = integrator;
    let r = go(&m);
    assert_finite("200 periods", &r);
    assert!(r.failure.is_none(), "{:?}", r.failure);
    (r, t1)
}

/// At least 195 upward crossings, mean period within 1 % of `t1`.
fn assert_period_near(r: &SimResult, t1: f64) {
    let (period, n) = tip_period(r);
    assert!(n >= 195, "{n} crossings");
    assert!((period / t1 - 1.0).abs() < 0.01, "period {period} vs {t1}");
}

#[test]
fn two_hundred_periods_generalized_alpha() {
    // 200 periods at 20 steps per period (4000 steps), 16 intervals.
    // Generalized-α (ρ∞ = 0.9) damps the release's high-frequency content
    // and barely touches the fundamental (ωΔt = 0.31): the balance may only
    // lose, by less than 5 % over 200 periods (measured 1.3 %), and never
    // gain more than 1e-4. The period stays within 1 % of T₁ (discrete
    // period error ~(ωΔt)²/12 ≈ 0.8 %).
    let (r, t1) = two_hundred_periods(GA, Integrator::Rk4);
    let (gain, loss) = energy_defect(&r);
    assert!(gain < 1e-4, "energy gain {gain:.3e}");
    assert!(loss < 0.05, "energy loss {loss:.3e}");
    assert_period_near(&r, t1);
}

#[test]
fn two_hundred_periods_energy_momentum() {
    // The conservative scheme: energy–momentum with Hermite–Simpson
    // collocation in u. The balance must neither fall nor rise by more than
    // 1e-4 over 200 periods (measured: gain 2.7e-5, no loss, and 2.8e-5
    // after 400 periods: bounded, not drifting), and the period is the
    // mean-acceleration rule's, within 1 % of T₁ (measured +0.8 % =
    // (ωΔt)²/12 at 20 steps per period).
    let (r, t1) = two_hundred_periods(Scheme::EnergyMomentum, Integrator::Collocation);
    let (gain, loss) = energy_defect(&r);
    assert!(
        gain < 1e-4 && loss < 1e-4,
        "gain {gain:.3e} loss {loss:.3e}"
    );
    assert_period_near(&r, t1);
}

#[test]
#[ignore = "known limit, kept as a measurement: the trapezoidal rule on the RK4 grid grows a parasitic mode (docs/energy-growth.md §2) and refuses near 140 periods; with `integrator = collocation` it only drifts (next test); energy_momentum is the conservative scheme"]
fn two_hundred_periods_trapezoidal_rk4() {
    let (r, _) = two_hundred_periods(TRAP, Integrator::Rk4);
    let (gain, loss) = energy_defect_after(&r, 1);
    assert!(
        gain < 1e-3 && loss < 1e-3,
        "gain {gain:.3e} loss {loss:.3e}"
    );
}

#[test]
fn two_hundred_periods_trapezoidal_collocation() {
    // The paper's trapezoidal rule with the links integrated by
    // Hermite–Simpson collocation (`integrator = collocation`). After the
    // release step (which damps the modes 20 steps per period cannot
    // resolve: 0.10 (ωΔt)^1.5 ≈ 1.8e-2 of E₀, measured 2.0e-2) the balance
    // drifts slowly instead of growing exponentially as on the RK4 grid
    // (previous test: refuses near 140 periods): measured 1.0e-4, 2.5e-4,
    // 7.3e-4, 3.2e-3 after 20, 50, 100, 200 periods — about t², so the
    // rule's own history (its accelerations) keeps a weak parasitic part
    // that collocation does not remove; the energy–momentum scheme (2.7e-5,
    // bounded) is the conservative choice. Asserted: below 5e-3 over 200
    // periods, no failure, the period within 1 % of T₁.
    let (r, t1) = two_hundred_periods(TRAP, Integrator::Collocation);
    let (gain, loss) = energy_defect_after(&r, 1);
    assert!(
        gain < 5e-3 && loss < 5e-3,
        "gain {gain:.3e} loss {loss:.3e}"
    );
    assert_period_near(&r, t1);
}

#[test]
fn coarse_grid_never_gains_energy() {
    // The strip asks for 8 intervals, coarser than the step's boundary
    // layers (λ·Δu > ¼): the solver raises it to its 4λ floor (8 intervals
    // as written gained 2 % in 40 periods, docs/energy-growth.md), and
    // generalized-α must then not create energy over 40 periods.
    let (m, _) = strip(GA, 40.0, 20.0);
    let r = go(&m);
    assert_finite("ga coarse", &r);
    if let Some(f) = &r.failure {
        assert_clear("ga coarse", f);
        return;
    }
    let (gain, _) = energy_defect(&r);
    assert!(gain < 1e-4, "energy gain {gain:.3e}");
}

// --------------------------------------------------------- mechanisms

#[test]
fn slider_crank_starts_from_dead_centre() {
    // The paper's slider-crank starts straight and at rest with crank and
    // connecting rod aligned: a rigid mechanism would be singular there
    // (the torque cannot move the slider to first order). The compliant
    // links must carry it through: 0.4 s at Δt = 1 ms, the crank turns
    // forward (M > 0), the slider can only come towards the pivot (it
    // starts at full reach 0.456 m; axial strain allowance 1e-3), and the
    // energy balance holds.
    let m = slider_crank(1e-3, 0.4, GA, 20);
    let r = go(&m);
    assert_finite("slider-crank", &r);
    if let Some(f) = &r.failure {
        assert_clear("slider-crank", f);
        panic!("slider-crank refused the dead-centre start: {f:?}");
    }
    let crank = series(&r, "crank.angle");
    let sx = series(&r, "slider.x");
    assert!(
        crank[crank.len() - 1] > 0.05,
        "crank turned {} rad",
        crank[crank.len() - 1]
    );
    assert!(
        sx.iter().all(|&x| x <= 0.456 * (1.0 + 1e-3)),
        "slider beyond reach"
    );
    assert!(sx[sx.len() - 1] < 0.456, "slider did not move");
    let (gain, loss) = energy_defect(&r);
    println!("slider-crank: gain {gain:.3e} loss {loss:.3e}");
    assert!(
        gain < 1e-3 && loss < 1e-2,
        "energy gain {gain:.3e} loss {loss:.3e}"
    );
}

#[test]
fn identical_runs_give_identical_outputs() {
    // Bitwise: same model, same options → same numbers and counters (no
    // hidden state, no time- or thread-dependent order of operations).
    for m in [
        steel_rod(1e-2, 0.3, GA, 20),
        slider_crank(2e-3, 0.1, TRAP, 10),
    ] {
        let a = go(&m);
        let b = go(&m);
        assert_eq!(a.stats, b.stats);
        assert_eq!(a.times.len(), b.times.len());
        for (ra, rb) in a.rows.iter().zip(&b.rows) {
            let ba: Vec<u64> = ra.iter().map(|x| x.to_bits()).collect();
            let bb: Vec<u64> = rb.iter().map(|x| x.to_bits()).collect();
            assert_eq!(ba, bb);
        }
        assert_eq!(format!("{:?}", a.failure), format!("{:?}", b.failure));
    }
}
