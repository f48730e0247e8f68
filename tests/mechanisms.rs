//! Mechanisms: joints, closed chains, the paper's examples (built in code).
#![allow(clippy::expect_used, clippy::unwrap_used)]

use crate::common::*;
use cmech::analysis::testing::*;
use cmech::analysis::transient::{run, RunOptions};
use cmech::model::{
    End, Expr, Initial, JointKind, Link, LinkId, Load, Mechanism, Probe, ProbeKind, Profile,
    Scheme, Theory,
};
use std::f64::consts::FRAC_PI_2;

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };

fn probe(name: &str, kind: ProbeKind) -> Probe {
    Probe {
        name: name.into(),
        kind,
    }
}

fn steel(name: &str, length: f64, theory: Theory, start: [f64; 2], angle: f64) -> Link {
    rect_link(
        name,
        length,
        200e9,
        80e9,
        7850.0,
        0.0127,
        0.0032,
        fidelity(theory, true, true),
        start,
        angle,
    )
}

fn smooth_tip_force(on: cmech::model::LinkEnd, f0: f64) -> Load {
    let b = |e: Expr| Box::new(e);
    let shape = smooth_pulse();
    Load::Force {
        name: "F".into(),
        on,
        fx: Profile::Constant(0.3 * f0),
        fy: Profile::Expr(Expr::Mul(b(Expr::Num(f0)), b(shape))),
    }
}

/// One Timoshenko, extensible link of 1 m (40 intervals in 2 segments) and
/// the same as two 0.5 m links clamped end to end (20 intervals each): the
/// discrete problems are identical, so every tip value agrees to the Newton
/// tolerance.
fn single_and_split(static_load: bool) -> (Mechanism, Mechanism) {
    let mut one = steel("rod", 1.0, Theory::Timoshenko, [0.0, 0.0], 0.3);
    one.nodes = Some(40);
    one.segments = Some(2);
    let mut a = steel("a", 0.5, Theory::Timoshenko, [0.0, 0.0], 0.3);
    let mut b = steel(
        "b",
        0.5,
        Theory::Timoshenko,
        [0.5 * 0.3f64.cos(), 0.5 * 0.3f64.sin()],
        0.3,
    );
    a.nodes = Some(20);
    b.nodes = Some(20);
    a.segments = Some(1);
    b.segments = Some(1);
    let base = joint("base", clamp_at([0.0, 0.0]), vec![end(0, End::Start)]);
    let mut m1 = mechanism("one", vec![one], vec![base.clone()], Vec::new());
    let mut m2 = mechanism(
        "two",
        vec![a, b],
        vec![
            base,
            joint(
                "C",
                JointKind::Clamp,
                vec![end(0, End::End), end(1, End::Start)],
            ),
        ],
        Vec::new(),
    );
    let ei = m1.links[0].ei();
    for (m, tip) in [(&mut m1, 0u32), (&mut m2, 1u32)] {
        let on = end(tip, End::End);
        if static_load {
            m.initial = Initial::Static {
                loads: vec![force("P", on, 0.5 * ei, 2.0 * ei)],
                find: None,
            };
        } else {
            m.loads.push(smooth_tip_force(on, 1.0));
            m.sim = settings(0.05, 1e-3, GA, 40);
        }
        m.probes = vec![
            probe(
                "tip",
                ProbeKind::Point {
                    link: LinkId(tip),
                    u: 1.0,
                },
            ),
            probe(
                "a",
                ProbeKind::Angle {
                    link: LinkId(tip),
                    u: 1.0,
                },
            ),
            probe("base", ProbeKind::JointReaction(cmech::model::JointId(0))),
        ];
    }
    (m1, m2)
}

#[test]
fn two_clamped_links_equal_one_link_statics() {
    let (m1, m2) = single_and_split(true);
    let (r1, r2) = (solve(&m1), solve(&m2));
    for c in ["tip.x", "tip.y", "a.angle"] {
        let (a, b) = (series(&r1, c)[0], series(&r2, c)[0]);
        assert!((a - b).abs() < 1e-9, "{c}: {a} vs {b}");
    }
    // large deflection indeed
    assert!(
        series(&r1, "a.angle")[0] > 0.8,
        "{}",
        series(&r1, "a.angle")[0]
    );
}

#[test]
fn two_clamped_links_equal_one_link_dynamics() {
    let (m1, m2) = single_and_split(false);
    let (r1, r2) = (solve(&m1), solve(&m2));
    // compared in the units the Newton tolerance uses: L, 1 rad, EI/L
    let ei_l = m1.links[0].ei();
    for (c, unit) in [
        ("tip.x", 1.0),
        ("tip.y", 1.0),
        ("a.angle", 1.0),
        ("base.m", ei_l),
    ] {
        let (a, b) = (series(&r1, c), series(&r2, c));
        let scale = a.iter().fold(unit, |s: f64, x| s.max(x.abs()));
        for i in 0..a.len() {
            assert!(
                (a[i] - b[i]).abs() < 1e-9 * scale,
                "{c} at step {i}: {} vs {}",
                a[i],
                b[i]
            );
        }
    }
}

#[test]
fn pinned_joint_transmits_no_moment() {
    // A clamped at the origin, B pinned to A's end and to ground at
    // (1, 0): B is a two-force member, so a small vertical force at the pin
    // is carried by A alone, δ = PL³/3EI (EB, linear range), and both end
    // moments at the pin vanish. (Extensible: with both links inextensible
    // and collinear the axial force would be redundant — a singular
    // Jacobian, which the solver reports as such.)
    let a = steel("a", 0.5, Theory::EulerBernoulli, [0.0, 0.0], 0.0);
    let b = steel("b", 0.5, Theory::EulerBernoulli, [0.5, 0.0], 0.0);
    let ei = a.ei();
    let p = 1e-5 * 3.0 * ei / 0.25;
    let mut m = mechanism(
        "propped",
        vec![a, b],
        vec![
            joint("base", clamp_at([0.0, 0.0]), vec![end(0, End::Start)]),
            joint(
                "C",
                JointKind::Pin,
                vec![end(0, End::End), end(1, End::Start)],
            ),
            joint(
                "D",
                JointKind::GroundRevolute { at: [1.0, 0.0] },
                vec![end(1, End::End)],
            ),
        ],
        Vec::new(),
    );
    m.initial = Initial::Static {
        loads: vec![force("P", end(0, End::End), 0.0, p)],
        find: None,
    };
    m.probes = vec![
        probe(
            "c",
            ProbeKind::Point {
                link: LinkId(0),
                u: 1.0,
            },
        ),
        probe("ma", ProbeKind::EndMoment(end(0, End::End))),
        probe("mb", ProbeKind::EndMoment(end(1, End::Start))),
        probe("fa", ProbeKind::EndForce(end(0, End::End))),
        probe("fb", ProbeKind::EndForce(end(1, End::Start))),
    ];
    let r = solve(&m);
    let g = |c: &str| series(&r, c)[0];
    let m_scale = ei / 0.5;
    assert!(g("ma.m").abs() < 1e-9 * m_scale && g("mb.m").abs() < 1e-9 * m_scale);
    // force balance at C: f_a + f_b = applied
    let f_scale = ei / 0.25;
    assert!((g("fa.fx") + g("fb.fx")).abs() < 1e-9 * f_scale);
    assert!((g("fa.fy") + g("fb.fy") - p).abs() < 1e-9 * f_scale);
    let exact = p * 0.125 / (3.0 * ei);
    assert!(
        (g("c.y") / exact - 1.0).abs() < 1e-5,
        "{} vs {exact}",
        g("c.y")
    );
}

#[test]
fn determinate_frame_against_hand_calculation() {
    // An L frame: column A from a ground clamp at the origin straight up
    // (1 m), beam B clamped to its top, pointing +x (1 m), tip load (0, −P).
    // Linear EB: δy = −(P L³/3EI + P L³/EI), δx = +P L³/2EI (the column
    // under the end moment PL); exact global equilibrium of the reactions:
    // f = (0, P), m = P·x_tip.
    let mut a = steel("column", 1.0, Theory::EulerBernoulli, [0.0, 0.0], FRAC_PI_2);
    let mut b = steel("beam", 1.0, Theory::EulerBernoulli, [0.0, 1.0], 0.0);
    a.fidelity.extensible = false;
    b.fidelity.extensible = false;
    let ei = a.ei();
    let p = 1e-6 * ei;
    let mut m = mechanism(
        "frame",
        vec![a, b],
        vec![
            joint("O", clamp_at([0.0, 0.0]), vec![end(0, End::Start)]),
            joint(
                "K",
                JointKind::Clamp,
                vec![end(0, End::End), end(1, End::Start)],
            ),
        ],
        Vec::new(),
    );
    m.initial = Initial::Static {
        loads: vec![force("P", end(1, End::End), 0.0, -p)],
        find: None,
    };
    m.probes = vec![
        probe(
            "tip",
            ProbeKind::Point {
                link: LinkId(1),
                u: 1.0,
            },
        ),
        probe("o", ProbeKind::JointReaction(cmech::model::JointId(0))),
    ];
    let r = solve(&m);
    let g = |c: &str| series(&r, c)[0];
    let dy = -(p / (3.0 * ei) + p / ei);
    let dx = p / (2.0 * ei);
    assert!(
        ((g("tip.y") - 1.0) / dy - 1.0).abs() < 1e-5,
        "{} vs {dy}",
        g("tip.y") - 1.0
    );
    assert!(
        ((g("tip.x") - 1.0) / dx - 1.0).abs() < 1e-5,
        "{} vs {dx}",
        g("tip.x") - 1.0
    );
    assert!(g("o.fx").abs() < 1e-9 * ei);
    assert!((g("o.fy") - p).abs() < 1e-9 * ei);
    assert!((g("o.m") - p * g("tip.x")).abs() < 1e-9 * ei);
}

#[test]
fn slider_stays_on_its_line_and_carries_no_axial_force() {
    let mut m = slider_crank(5e-3, 0.6, GA, 40);
    m.probes
        .push(probe("s", ProbeKind::EndForce(end(1, End::End))));
    let r = solve(&m);
    let y = series(&r, "slider.y");
    let fx = series(&r, "s.fx");
    assert!(
        y.iter().all(|v| v.abs() < 1e-12),
        "{:?}",
        y.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    );
    assert!(
        fx.iter().all(|v| v.abs() < 1e-9),
        "{:?}",
        fx.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    );
    // the crank did turn and the slider moved
    assert!(series(&r, "crank.angle").last().unwrap() > &0.5);
    assert!(series(&r, "slider.x").last().unwrap() < &0.45);
}

#[test]
fn slider_crank_runs_from_dead_centre() {
    // The paper's Example I, 2 s at 5 ms with its own (½, ½): starts at
    // dead centre, straight, and must not break.
    let m = slider_crank(5e-3, 2.0, TRAP, 40);
    let r = solve(&m);
    let (k, v, w) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
    );
    let wmax = w.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let err = (0..k.len()).fold(0.0f64, |a, i| a.max((k[i] + v[i] - w[i]).abs()));
    assert!(err < 5e-3 * wmax, "energy error {}", err / wmax);
}

#[test]
fn four_bar_energy_balance() {
    // Conservative scheme over the smooth first 0.3 s (before the coupler
    // snaps through): |K + V − W| ≤ 1e-3 max W (measured 1.5e-5).
    let m = four_bar(2.5e-3, 0.3, TRAP, 40, Theory::Rigid, Theory::EulerBernoulli);
    let r = solve(&m);
    let (k, v, w) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
    );
    let wmax = w.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    assert!(wmax > 10.0);
    for i in 0..k.len() {
        assert!((k[i] + v[i] - w[i]).abs() <= 1e-3 * wmax, "step {i}");
    }
}

#[test]
fn four_bar_full_run_loss_is_reported() {
    // 1.5 s with generalized-α at 1 ms: the input work (≈ 187 J after the
    // torque ends at 0.6 s) is conserved up to the scheme's loss, reported
    // as W − (K + V) and bounded by 3 %; the kinetic energy dips as the
    // coupler stores most of it (the paper's t ≈ 0.95 s observation).
    let m = four_bar(1e-3, 1.5, GA, 40, Theory::Rigid, Theory::EulerBernoulli);
    let r = solve(&m);
    let (k, v, w) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
    );
    let n = k.len() - 1;
    let loss = w[n] - k[n] - v[n];
    assert!(loss > 0.0 && loss < 0.03 * w[n], "loss {}", loss / w[n]);
    assert!(
        (w[n] - w[700]).abs() < 1e-9 * w[n],
        "no work after the torque ends"
    );
    let kmin = k[700..].iter().fold(f64::INFINITY, |a, x| a.min(*x));
    assert!(kmin < 0.4 * w[n], "kinetic minimum {kmin}");
}

#[test]
fn rigid_links_match_stiff_flexible_links() {
    // Crank and rocker rigid vs Timoshenko steel (E = 2.1e11 Pa): the
    // crank angle at 0.25 s agrees to the links' compliance, |F| L²/EI ≈
    // 1e-3 relative.
    let angle = |t: Theory| {
        let m = four_bar(2.5e-3, 0.25, GA, 20, t, Theory::EulerBernoulli);
        *series(&solve(&m), "crank.angle").last().unwrap()
    };
    let (a, b) = (angle(Theory::Rigid), angle(Theory::Timoshenko));
    assert!(a > 0.1);
    assert!(((a - b) / a).abs() < 1e-2, "{a} vs {b}");
}

#[test]
fn redundant_axial_constraint_is_reported_as_singular() {
    let mut a = steel("a", 0.5, Theory::EulerBernoulli, [0.0, 0.0], 0.0);
    let mut b = steel("b", 0.5, Theory::EulerBernoulli, [0.5, 0.0], 0.0);
    a.fidelity.extensible = false;
    b.fidelity.extensible = false;
    let mut m = mechanism(
        "propped",
        vec![a, b],
        vec![
            joint("base", clamp_at([0.0, 0.0]), vec![end(0, End::Start)]),
            joint(
                "C",
                JointKind::Pin,
                vec![end(0, End::End), end(1, End::Start)],
            ),
            joint(
                "D",
                JointKind::GroundRevolute { at: [1.0, 0.0] },
                vec![end(1, End::End)],
            ),
        ],
        Vec::new(),
    );
    m.initial = Initial::Static {
        loads: vec![force("P", end(0, End::End), 0.0, 1.0)],
        find: None,
    };
    let r = run(&m, &RunOptions::default(), &mut ()).unwrap();
    let f = r.failure.expect("must fail");
    assert!(f.reason.contains("singular"), "{}", f.reason);
    assert!(f.worst_residual.is_some() && f.origin.is_some());
}

#[test]
fn failure_keeps_rows_and_names_the_link() {
    // The trapezoidal rule on the paper's four-bar at 5 ms passes the
    // coupler's snap-through (t ≈ 0.35 s) and then fails (measured at
    // t = 1.335 s: the rule's lack of energy conservation for the
    // nonlinear internal forces, see `transient::engine`): the rows so far are
    // returned with the time, the step and the declaration involved.
    // (the condensed form: the defect form, the default, passes this run)
    let mut m = four_bar(5e-3, 1.5, TRAP, 20, Theory::Rigid, Theory::EulerBernoulli);
    m.sim.defect = false;
    let r = run(&m, &RunOptions::default(), &mut ()).unwrap();
    let f = r.failure.expect("expected to fail");
    assert!(f.t > 0.3 && f.t < 1.5, "{}", f.t);
    assert_eq!(r.rows.len(), f.step);
    assert!((f.t - f.step as f64 * 5e-3).abs() < 1e-12, "{}", f.t);
    assert!(f.origin.is_some(), "{f:?}");
    assert!(!f.hint.is_empty());
}

#[test]
fn shapes_and_interruption() {
    struct StopAt(usize);
    impl cmech::analysis::transient::Observer for StopAt {
        fn on_step(&mut self, step: usize, _: usize, _: f64) -> std::ops::ControlFlow<()> {
            if step >= self.0 {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            }
        }
    }
    let m = slider_crank(5e-3, 0.5, GA, 10);
    let opts = RunOptions {
        shapes_every: Some(10),
    };
    let r = run(&m, &opts, &mut StopAt(25)).unwrap();
    assert!(r.interrupted && r.failure.is_none());
    assert_eq!(r.rows.len(), 26);
    // t = 0, steps 10 and 20
    assert_eq!(r.shapes.len(), 3);
    assert_eq!(r.shapes[0].links.len(), 2);
    let tip = r.shapes[1].links[1].last().unwrap();
    let slider = series(&r, "slider.x")[10];
    assert!((tip[0] - slider).abs() < 1e-12);
}

#[test]
#[allow(clippy::float_cmp)] // exact equality is the point
fn step_times_are_multiples_of_the_step_and_end_on_the_duration() {
    // t_k = k·Δt exactly (never an accumulated sum, which drifts by ~1e-16
    // per step: 0.89 would print as 0.8900000000000006), and the last step
    // is shortened to land on a duration that is not a multiple of Δt.
    let (dt, duration) = (5e-3, 0.1234);
    let m = slider_crank(dt, duration, GA, 10);
    let r = solve(&m);
    let n = r.times.len() - 1;
    assert_eq!(n, 25);
    for (k, t) in r.times.iter().enumerate().take(n) {
        assert_eq!(*t, k as f64 * dt, "step {k}");
    }
    assert_eq!(r.times[n], duration);
    // a multiple of Δt ends exactly on it too
    let r = solve(&slider_crank(1e-2, 0.3, GA, 10));
    assert_eq!(r.times.len(), 31);
    assert_eq!(*r.times.last().unwrap(), 0.3);
    assert_eq!(r.times[29], 29.0 * 1e-2);
}

/// The shipped `mechanisms/four_bar.mech` (Timoshenko inextensible coupler,
/// rigid crank and rocker),
/// with its step replaced by `step` and generalized-α (ρ∞ = 0.8).
fn shipped_four_bar(step: f64) -> Mechanism {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/four_bar.mech");
    let text = std::fs::read_to_string(path).unwrap();
    let src = cmech::SourceFile::new("four_bar.mech", text.as_str());
    let Ok(checked) = cmech::check::check(&src, &cmech::check::NoLibraries) else {
        panic!("four_bar.mech should check clean")
    };
    let mut m = checked.model;
    m.sim.step = step;
    m.sim.scheme = GA;
    m
}

#[test]
fn shipped_four_bar_runs_through_the_snap_through_at_5_ms() {
    // The coupler snaps through near t ≈ 0.35 s. With segments sized for
    // the step itself (λ ≈ 5 per segment) Newton stalled there at 5 ms and
    // step halving could not help (the halves' growth λ ∝ Δt^{-1/2} made
    // the same segments too long: overload at the first evaluation); with
    // segments sized for Δt/4 it converges in ≤ 5 iterations throughout.
    // Energy: generalized-α only loses energy, 0 ≤ W − (K + V) (−1e-4 for
    // roundoff of the energy sums) and ≤ 3 % of max W at every step
    // (measured 1.7 %, 0.15 % at the end); the input work agrees with the
    // 2 ms run to 1 % (measured 0.1 %: the coupler's response changes the
    // crank rotation under the torque only through the step's error).
    let r = solve(&shipped_four_bar(5e-3));
    assert_eq!(r.times.len(), 301);
    let (k, v, w) = (
        series(&r, "energy.kinetic"),
        series(&r, "energy.strain"),
        series(&r, "energy.work"),
    );
    let wmax = w.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    assert!(wmax > 150.0, "input work {wmax}");
    for i in 0..k.len() {
        let loss = (w[i] - k[i] - v[i]) / wmax;
        assert!((-1e-4..=0.03).contains(&loss), "step {i}: loss {loss}");
    }
    assert!(r.stats.max_newton_per_step <= 10, "{:?}", r.stats);
    let fine = solve(&shipped_four_bar(2e-3));
    let (a, b) = (
        *w.last().unwrap(),
        *series(&fine, "energy.work").last().unwrap(),
    );
    assert!((a - b).abs() < 1e-2 * b, "W {a} vs {b} at 2 ms");
}

#[test]
fn shipped_four_bar_kinetic_energy_vanishes_near_0_95_s_as_in_the_paper() {
    // Lan & Lee, Fig. 13 and its text: "the total kinetic energy is
    // converted to potential energy at t = 0.95 s". After the torque ends
    // (0.6 s) the kinetic energy's minimum must fall within ±0.05 s of
    // 0.95 s and be nearly all of the energy converted (below 1 % of the
    // peak kinetic energy; measured 0.29 % at 0.965 s with Δt = 5 ms).
    let r = solve(&shipped_four_bar(5e-3));
    let k = series(&r, "energy.kinetic");
    let kmax = k.iter().fold(0.0f64, |a, &x| a.max(x));
    let (i_min, k_min) = r
        .times
        .iter()
        .zip(&k)
        .enumerate()
        .filter(|(_, (t, _))| (0.7..1.4).contains(*t))
        .map(|(i, (_, &kk))| (i, kk))
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    let t_min = r.times[i_min];
    assert!((t_min - 0.95).abs() <= 0.05, "K minimum at t = {t_min} s");
    assert!(k_min < 1e-2 * kmax, "K minimum {k_min} J of peak {kmax} J");
}

#[test]
fn shipped_four_bar_rigid_crank_and_rocker_match_flexible_ones() {
    // The shipped file models the steel crank and rocker (E = 2.1e11 Pa,
    // 1000× the coupler's) as rigid. As the paper's Timoshenko links they
    // must move the crank angle by less than the 5 ms step's own error
    // before the near-stop at t ≈ 0.95 s, where the motion becomes
    // sensitive: measured 3.8e-3 rad up to 0.9 s, against 1.7e-2 rad
    // between the 5 ms and 1 ms runs. Asserted: ≤ 6e-3 rad up to 0.9 s.
    let rigid = shipped_four_bar(5e-3);
    let mut flexible = rigid.clone();
    for l in flexible.links.iter_mut().filter(|l| l.name != "coupler") {
        assert_eq!(l.fidelity.theory, Theory::Rigid, "{}", l.name);
        l.fidelity.theory = Theory::Timoshenko; // the paper's eq. (18)
        l.fidelity.extensible = false;
        l.fidelity.rotary_inertia = false;
    }
    let (a, b) = (solve(&rigid), solve(&flexible));
    assert!(a.failure.is_none() && b.failure.is_none());
    let (ca, cb) = (series(&a, "crank.angle"), series(&b, "crank.angle"));
    let mut worst = 0.0f64;
    for (i, &t) in a.times.iter().enumerate() {
        if t <= 0.9 + 1e-9 {
            worst = worst.max((ca[i] - cb[i]).abs());
        }
    }
    assert!(worst <= 6e-3, "crank angles differ by {worst:.3e} rad");
    assert!(worst > 0.0, "the flexible links must make some difference");
}

/// The default integrator, collocation, converges where RK4 stalls: the
/// slider-crank at Δt = 1.25 ms (generalized-α 0.8, 20 intervals requested;
/// the conrod's λ ≈ 21), 0.4 s. Collocation needs only λ intervals (21);
/// RK4 is raised to 4λ (84). Against collocation on 84 intervals,
/// `mid.deflection` is within 1e-4 of its maximum with the default
/// (measured 4.9e-5), where RK4 on its floor is off by 5.1e-3 (the Hermite
/// history's stall, docs/energy-growth.md §7).
#[test]
fn collocation_converges_where_rk4_stalls() {
    use cmech::analysis::transient::grid;
    use cmech::model::Integrator;
    let base = slider_crank(1.25e-3, 0.4, GA, 20);
    assert_eq!(base.sim.integrator, Integrator::Collocation);
    let g = grid(&base);
    assert_eq!(g[1].integrator, Integrator::Collocation);
    assert!((20..=28).contains(&g[1].intervals), "{:?}", g[1]);
    let mut rk4 = base.clone();
    rk4.sim.integrator = Integrator::Rk4;
    let rk4_conrod = grid(&rk4)[1].intervals;
    assert!(rk4_conrod >= 80, "RK4 floor {rk4_conrod}");
    let mut fine = base.clone();
    fine.sim.integrator = Integrator::Collocation;
    fine.links[1].nodes = Some(rk4_conrod as u32);
    let mid = |m: &Mechanism| series(&solve(m), "mid.deflection");
    let (a, r, f) = (mid(&base), mid(&rk4), mid(&fine));
    let scale = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = |s: &[f64]| {
        s.iter()
            .zip(&f)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale
    };
    let (ea, er) = (err(&a), err(&r));
    assert!(ea < 1e-4, "collocation {ea:.2e} (RK4 {er:.2e})");
    assert!(ea < 0.1 * er, "collocation {ea:.2e} against RK4 {er:.2e}");
}
