//! Moments as loads (`moment on LINK.END = PROFILE`): the roll-up of a
//! cantilever into a circle by a pure end couple (statics), and the work
//! of an end couple in a transient run (dynamics).
#![allow(clippy::expect_used, clippy::unwrap_used)]

use crate::common::*;
use cmech::check::{check, NoLibraries};
use cmech::model::Mechanism;
use cmech::SourceFile;
use std::f64::consts::PI;

/// `EI` of the test strip: E = 200 GPa, 20 mm × 2 mm \[N·m²\].
const EI: f64 = 200e9 * 0.02 * 0.002 * 0.002 * 0.002 / 12.0;

/// A 1 m steel strip clamped at the origin along +x on `nodes` intervals,
/// with the declarations `extra` (loads, initial, probes) appended.
fn strip(model: &str, nodes: u32, extra: &str) -> Mechanism {
    let text = format!(
        "mechanism strip
material steel {{ E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }}
link bar {{
    length = 1 m; section = rect(width = 20 mm, thickness = 2 mm)
    material = steel; model = {model}; rotary_inertia = off; nodes = {nodes}
}}
ground base = clamp at (0 m, 0 m) angle 0 deg holds bar.start
probe tip = point(bar.end)
probe turn = angle(bar.end)
{extra}"
    );
    match check(&SourceFile::new("strip.mech", text), &NoLibraries) {
        Ok(c) => c.model,
        Err(d) => panic!("{d:?}"),
    }
}

/// The static shape under an end couple `M = turns·2π EI/L` (t = 0 row).
fn rolled(model: &str, nodes: u32, ml_over_ei: f64) -> (f64, f64, f64) {
    let mut m = strip(
        model,
        nodes,
        &format!(
            "initial static {{ load C = moment on bar.end = {:.17e} N*m }}
simulate {{ duration = 1 s; step = 1 s; tolerance = 1e-13 }}",
            ml_over_ei * EI
        ),
    );
    m.sim.duration = 0.0;
    let r = solve(&m);
    let row = &r.rows[0];
    (
        row[col(&r, "tip.x")],
        row[col(&r, "tip.y")],
        row[col(&r, "turn.angle")],
    )
}

#[test]
fn end_couple_of_two_pi_rolls_the_strip_into_a_closed_circle() {
    // M L/EI = 2π: ψ = 2π s/L, the centre line a circle of radius L/2π
    // through the clamp, so the tip returns to the origin with ψ = 2π.
    // The couple makes M constant and F = 0 (no shear, no stretch), so
    // every model bends alike; on a full period the Simpson rule of the
    // collocation integrates cos ψ, sin ψ exactly (the trapezoid rule is
    // exact for trigonometric polynomials of degree below the interval
    // count), hence 1e-9 on the default 20 intervals.
    for model in ["euler_bernoulli", "timoshenko"] {
        let (x, y, a) = rolled(model, 20, 2.0 * PI);
        assert!(
            x.abs() < 1e-9 && y.abs() < 1e-9,
            "{model}: tip at ({x:e}, {y:e})"
        );
        assert!((a - 2.0 * PI).abs() < 1e-9, "{model}: tip angle {a}");
    }
}

#[test]
fn end_couple_of_three_pi_rolls_one_and_a_half_turns() {
    // M L/EI = 3π: radius R = L/3π, tip at (R sin 3π, R(1 − cos 3π)) =
    // (0, 2R) with ψ = 3π. The collocation integrates x' = L cos ψ,
    // y' = L sin ψ with ψ exact (linear) by Simpson's rule on each
    // interval h = 3π/n (in ψ): off a full period its error in y is
    // h⁴/2880 (f‴(b) − f‴(a)) R = 2h⁴R/2880 (x: f‴ ∝ sin vanishes at both
    // ends, no error). Measured: 3.634e-10 m at n = 200 (predicted
    // 3.634e-10), 2.271e-11 at 400.
    let r = 1.0 / (3.0 * PI);
    let err = |n: u32| {
        let (x, y, a) = rolled("euler_bernoulli", n, 3.0 * PI);
        assert!((a - 3.0 * PI).abs() < 1e-9, "tip angle {a}");
        assert!(x.abs() < 1e-9, "tip x {x:e}");
        y - 2.0 * r
    };
    for n in [100, 200] {
        let e = err(n);
        let h = 3.0 * PI / n as f64;
        let predicted = 2.0 * h.powi(4) * r / 2880.0;
        assert!(
            (e.abs() - predicted).abs() < 0.02 * predicted,
            "n = {n}: error {e:e}, Simpson's {predicted:e}"
        );
        if n == 200 {
            assert!(e.abs() < 1e-9, "error {e:e}");
        }
    }
}

#[test]
fn end_couple_in_a_transient_run_does_the_work_the_strip_stores() {
    // A couple ramped onto the free end over 0.2 s: energy–momentum makes
    // K + V − W_in a discrete invariant, so the couple's work (∫ M dψ_end)
    // must match the kinetic + strain energy to the Newton tolerance.
    let m = strip(
        "timoshenko",
        20,
        "input C = moment on bar.end = ramp(from = 0 N*m, to = 1 N*m, start = 0 s, end = 0.2 s)
simulate { duration = 0.4 s; step = 5 ms; scheme = energy_momentum }
probe e = energy",
    );
    let r = solve(&m);
    let (k, v, w) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
    );
    let n = k.len() - 1;
    // the static end angle under 1 N·m is L/EI = 0.375 rad: W ≈ ½ M ψ
    assert!(w[n] > 0.1, "work {}", w[n]);
    let defect = (0..=n).fold(0.0f64, |a, i| a.max((k[i] + v[i] - w[i]).abs()));
    // measured 3.2e-8 J of W = 0.46 J (Newton tolerance 1e-10)
    assert!(
        defect < 5e-7 * w[n],
        "K + V − W = {defect:e} of W = {}",
        w[n]
    );
    let turn = series(&r, "turn.angle");
    assert!(turn[n] > 0.2 && turn[n] < 0.8, "end angle {}", turn[n]);
}

#[test]
fn a_couple_on_a_held_angle_or_without_a_moment_unit_is_refused_at_its_span() {
    let base = |load: &str| {
        format!(
            "mechanism strip
material steel {{ E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }}
link bar {{ length = 1 m; section = rect(width = 20 mm, thickness = 2 mm); material = steel }}
ground base = clamp at (0 m, 0 m) angle 0 deg holds bar.start
{load}
simulate {{ duration = 1 s; step = 1 ms }}"
        )
    };
    let errs = |load: &str| -> Vec<(String, usize)> {
        let text = base(load);
        let at = text.find(load).unwrap();
        match check(&SourceFile::new("m.mech", text.clone()), &NoLibraries) {
            Ok(_) => panic!("accepted: {load}"),
            Err(d) => d
                .items
                .iter()
                .map(|e| {
                    let code = format!("{:?}", miette::Diagnostic::code(e).map(|c| c.to_string()));
                    let span = e.primary_span().map_or(0, |s| s.offset());
                    assert!(span >= at, "{code} points before the load");
                    (code, span)
                })
                .collect(),
        }
    };
    let e = errs("input C = moment on bar.start = 1 N*m");
    assert!(e[0].0.contains("torque_on_clamp"), "{e:?}");
    let e = errs("input C = moment on bar.end = 1 N");
    assert!(e[0].0.contains("wrong_dimension"), "{e:?}");
    let e = errs("input C = moment on bar.tip = 1 N*m");
    assert!(e[0].0.contains("unknown_name"), "{e:?}");
}
