//! Stresses and internal resultants against exact static solutions: the
//! `stress` probe, `shapes.csv`'s `psi,M,N,Q` columns, the per-link peak of
//! the run summary, and the front end's fibre distances.
// Exact equalities where they are the point: `at` on a grid node, a zero
// load, the peak being one recorded value.
#![allow(clippy::float_cmp)]

use cmech::analysis::testing::*;
use cmech::analysis::transient::{run, RunOptions, SimResult};
use cmech::check::NoLibraries;
use cmech::model::{
    End, Initial, JointId, Link, LinkId, Load, Mechanism, Probe, ProbeKind, Profile, Theory,
};
use cmech::SourceFile;

/// The common L = 1 m steel cantilever (c = thickness/2) with a
/// `s = stress(bar)` probe.
fn bar(theory: Theory, extensible: bool, thickness: f64, nodes: u32) -> Mechanism {
    let mut m = crate::common::bar(theory, extensible, thickness, nodes);
    m.probes.push(Probe {
        name: "s".into(),
        kind: ProbeKind::Stress(LinkId(0)),
    });
    m
}

/// The static state under `loads` (duration 0: the t = 0 row only), with
/// shapes recorded, on the requested grid, with Newton's scaled tolerance
/// tightened to 1e-13: end forces hold to 1e-13 EI/L², moments to
/// 1e-13 EI/L, which is what bounds the tests below at small loads.
fn statics(mut m: Mechanism, loads: Vec<Load>) -> SimResult {
    m.initial = Initial::Static { loads, find: None };
    m.sim.newton_tol = 1e-13;
    // no time step is taken; a long one keeps the grid as requested (the
    // solver raises the node count to 4λ of the step)
    m.sim.step = 1.0;
    let r = run(
        &m,
        &RunOptions {
            shapes_every: Some(1),
        },
        &mut (),
    )
    .expect("setup");
    assert!(r.failure.is_none(), "{:?}", r.failure);
    assert_eq!(r.rows.len(), 1);
    r
}

fn value(r: &SimResult, name: &str) -> f64 {
    let k = r
        .columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    r.rows[0][k]
}

fn section(l: &Link) -> (f64, f64, f64) {
    (l.area, l.second_moment, l.fibre_distance.unwrap())
}

#[test]
fn stress_columns_and_units() {
    let r = statics(bar(Theory::EulerBernoulli, false, 0.005, 8), Vec::new());
    let cols: Vec<(&str, &str)> = r
        .columns
        .iter()
        .map(|c| (c.name.as_str(), c.unit))
        .collect();
    assert!(cols.contains(&("s.max", "Pa")));
    assert!(cols.contains(&("s.at", "-")));
    assert!(cols.contains(&("s.shear", "Pa")));
    // unloaded: no stress anywhere
    assert_eq!(value(&r, "s.max"), 0.0);
    assert_eq!(value(&r, "s.shear"), 0.0);
}

#[test]
fn tip_force_root_stress_is_plc_over_i() {
    // Linear theory: M(s) = P(L − s), σ_max = PLc/I at the clamp (u = 0),
    // τ_max = 3/2 P/A. PL²/EI = 1e-4: the geometric nonlinearity shortens
    // the lever arm x_tip by ~(PL²/EI)² ≈ 1e-8 relative, so 1e-6 is safe.
    // Exact for the nonlinear statics (no distributed load): F ≡ (0, P)
    // and M' = −P x' along the link, which RK4 and collocation keep exactly
    // (a linear invariant of the same stages), so M(0) = P x_tip to Newton's
    // tolerance: 1e-13 EI/L on M(1), 1e-9 of M(0) = 1e-4 EI/L.
    for theory in [Theory::EulerBernoulli, Theory::Timoshenko] {
        let m = bar(theory, false, 0.005, 40);
        let (a, i, c) = section(&m.links[0]);
        let p = 1e-4 * m.links[0].ei();
        let r = statics(m, vec![force("P", end(0, End::End), 0.0, p)]);
        let (max, at, shear) = (value(&r, "s.max"), value(&r, "s.at"), value(&r, "s.shear"));
        let linear = p * 1.0 * c / i;
        assert!(
            (max / linear - 1.0).abs() < 1e-6,
            "{theory:?}: {max} vs {linear}"
        );
        assert_eq!(at, 0.0, "{theory:?}: peak at the clamp");
        let x_tip = value(&r, "tip.x");
        // Timoshenko: θ(0) = γ(0) ≈ P/κGA, so N(0)/A = P sin γ/A ≈ 2e-10 σ
        let exact = p * x_tip * c / i;
        assert!(
            (max / exact - 1.0).abs() < 1e-8,
            "{theory:?}: {max} vs {exact}"
        );
        // |Q| = P |cos θ| ≤ P, equal at the clamp (θ = γ(0) ≈ 3e-9 rad); the
        // tip force balance holds to 1e-13 EI/L² = 1e-9 P
        let tau = 1.5 * p / a;
        assert!(
            (shear / tau - 1.0).abs() < 1e-8,
            "{theory:?}: {shear} vs {tau}"
        );
    }
}

#[test]
fn large_deflection_root_stress_is_p_x_tip_c_over_i() {
    // The elastica at PL²/EI = 2 (tip rotation ≈ 0.9 rad): the lever arm
    // x_tip is 18 % shorter than L, so linear theory would be 22 % high;
    // σ_max = P x_tip c/I exactly (EB, inextensible: N(0) = P sin 0 = 0).
    let m = bar(Theory::EulerBernoulli, false, 0.005, 120);
    let (_, i, c) = section(&m.links[0]);
    let p = 2.0 * m.links[0].ei();
    let r = statics(m, vec![force("P", end(0, End::End), 0.0, p)]);
    let (x_tip, _, _) = elastica(2.0);
    assert!((value(&r, "tip.x") - x_tip).abs() < 1e-6);
    // to Newton's tolerance: the free-end condition M(1) = 0 holds to
    // 1e-13 EI/L, i.e. 6e-14 of M(0) ≈ 1.6 EI/L
    let exact = p * value(&r, "tip.x") * c / i;
    let max = value(&r, "s.max");
    assert!((max / exact - 1.0).abs() < 1e-9, "{max} vs {exact}");
    assert!((max / (p * x_tip * c / i) - 1.0).abs() < 1e-6);
    assert_eq!(value(&r, "s.at"), 0.0);
}

#[test]
fn tip_moment_stress_is_uniform() {
    // Pure bending (the circular arc, exact at any rotation): F ≡ 0 and
    // M ≡ M₀, so σ = |M₀| c/I at every point and no shear. κL = −0.5 rad
    // (negative, clockwise: |M| is what counts).
    for theory in [Theory::EulerBernoulli, Theory::Timoshenko] {
        let m = bar(theory, false, 0.005, 40);
        let (_, i, c) = section(&m.links[0]);
        let m0 = -0.5 * m.links[0].ei();
        let torque = Load::Torque {
            name: "M".into(),
            joint: Some(JointId(0)),
            on: end(0, End::End),
            reaction: None,
            value: Profile::Constant(m0),
        };
        let r = statics(m, vec![torque]);
        let sigma = m0.abs() * c / i;
        let max = value(&r, "s.max");
        assert!(
            (max / sigma - 1.0).abs() < 1e-9,
            "{theory:?}: {max} vs {sigma}"
        );
        assert!(value(&r, "s.shear") < 1e-9 * sigma, "{theory:?}");
        // every node carries M₀, no axial or shear force
        let res = &r.shapes[0].resultants[0];
        assert_eq!(res.len(), 41);
        for (k, [_, mm, n, q]) in res.iter().enumerate() {
            assert!((mm / m0 - 1.0).abs() < 1e-9, "{theory:?} node {k}: M {mm}");
            assert!(n.abs() < 1e-9 * m0.abs() && q.abs() < 1e-9 * m0.abs());
        }
        // ψ grows linearly to κL at the tip (the arc)
        let psi_tip = res[40][0];
        assert!((psi_tip + 0.5).abs() < 1e-9, "{theory:?}: ψ(1) {psi_tip}");
    }
}

#[test]
fn axial_bar_stress_is_p_over_a() {
    // Tension P = 1e-3 EA along the axis: N ≡ P, M ≡ 0, σ = P/A everywhere.
    for theory in [Theory::EulerBernoulli, Theory::Timoshenko] {
        let m = bar(theory, true, 0.01, 10);
        let (a, _, _) = section(&m.links[0]);
        let p = 1e-3 * m.links[0].ea();
        let r = statics(m, vec![force("P", end(0, End::End), p, 0.0)]);
        let max = value(&r, "s.max");
        assert!((max / (p / a) - 1.0).abs() < 1e-12, "{theory:?}: {max}");
        assert!(value(&r, "s.shear").abs() < 1e-12 * p / a);
        for [psi, mm, n, q] in &r.shapes[0].resultants[0] {
            assert!((n / p - 1.0).abs() < 1e-12);
            assert!(psi.abs() < 1e-15 && mm.abs() < 1e-12 && q.abs() < 1e-12 * p);
        }
    }
}

#[test]
fn shapes_csv_header_and_root_moment() {
    // shapes.csv of the tip-loaded cantilever at t = 0: the clamp row
    // (i = 0) has M = P·L (linear theory, PL²/EI = 1e-4: 1e-6), N ≈ 0 and
    // Q = P; the tip row has M = 0.
    let m = bar(Theory::EulerBernoulli, false, 0.005, 20);
    let r_ei = m.links[0].ei();
    let p = 1e-4 * r_ei;
    let r = statics(m, vec![force("P", end(0, End::End), 0.0, p)]);
    let mut buf = Vec::new();
    cmech::output::table::write_shapes(&mut buf, &r, &["bar".to_string()]).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,link,i,x,y,psi,M,N,Q");
    assert_eq!(lines.len(), 1 + 21);
    let cells = |l: &str| -> Vec<f64> {
        l.split(',')
            .enumerate()
            .filter(|(k, _)| *k != 1)
            .map(|(_, v)| v.parse().unwrap())
            .collect()
    };
    let root = cells(lines[1]);
    // t, i, x, y, psi, M, N, Q
    // t and i exact; the clamped root at (0, 0) to round-off (the defect
    // form's Newton leaves ~1e-29 m)
    assert_eq!(&root[..2], &[0.0, 0.0]);
    assert!(root[2].abs() < 1e-15 && root[3].abs() < 1e-15, "{root:?}");
    assert!(
        (root[5] / p - 1.0).abs() < 1e-6,
        "M(0) = {} vs PL = {p}",
        root[5]
    );
    assert!(root[6].abs() < 1e-12 * p, "N(0) = {}", root[6]);
    assert!((root[7] / p - 1.0).abs() < 1e-8, "Q(0) = {}", root[7]);
    let tip = cells(lines[21]);
    assert_eq!(tip[1], 20.0);
    // the free-end condition, to Newton's tolerance 1e-13 EI/L
    assert!(tip[5].abs() < 1e-13 * r_ei, "M(1) = {}", tip[5]);
    // half-way: M = P L/2
    let mid = cells(lines[11]);
    assert!((mid[5] / (0.5 * p) - 1.0).abs() < 1e-6, "M(½) = {}", mid[5]);
}

#[test]
fn peak_stress_is_the_largest_probe_value_over_the_run() {
    // A tip force switched on at t = 0 on the straight cantilever: the root
    // stress overshoots its static value (dynamic amplification). The
    // run's peak must be the largest `s.max` of any recorded row, at that
    // row's time and `u`.
    let mut m = bar(Theory::EulerBernoulli, false, 0.005, 20);
    let p = 1e-3 * m.links[0].ei();
    m.loads.push(force("P", end(0, End::End), 0.0, p));
    // first period 0.245 s (1.875² √(EI/ρAL⁴)/2π = 4.08 Hz): the root
    // stress peaks near half of it
    m.sim.duration = 0.2;
    m.sim.step = 5e-3;
    let r = run(&m, &RunOptions::default(), &mut ()).expect("setup");
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let k = |n: &str| r.columns.iter().position(|c| c.name == n).unwrap();
    let (kmax, kat) = (k("s.max"), k("s.at"));
    let (best, row) = r
        .rows
        .iter()
        .enumerate()
        .max_by(|a, b| a.1[kmax].total_cmp(&b.1[kmax]))
        .map(|(i, row)| (i, row.clone()))
        .unwrap();
    assert_eq!(r.peak_stress.len(), 1);
    let pk = &r.peak_stress[0];
    assert_eq!(pk.link, "bar");
    assert_eq!(pk.pa, row[kmax]);
    assert_eq!(pk.t, r.times[best]);
    assert_eq!(pk.u, row[kat]);
    // At the clamp, near half the first period (T₁/2 = 0.1225 s), about
    // twice the static root stress P L c/I: a suddenly applied load doubles
    // each mode's static share; the higher modes' shares add to the first's
    // at the root (measured 2.34 at t = 0.125 s).
    let (_, i, c) = section(&m.links[0]);
    let st = p * c / i;
    assert_eq!(pk.u, 0.0);
    assert!((pk.t - 0.1225).abs() <= 2.0 * m.sim.step, "t = {}", pk.t);
    assert!(
        pk.pa > 1.8 * st && pk.pa < 3.0 * st,
        "{} vs static {st}",
        pk.pa
    );
}

fn check(text: &str) -> Result<cmech::check::Checked, cmech::diag::Diagnostics> {
    cmech::check(&SourceFile::new("s.mech", text), &NoLibraries)
}

const HEAD: &str = "mechanism s
material steel { E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }
ground base = clamp at (0 m, 0 m) angle 0 deg holds beam.start
simulate { duration = 1 s; step = 1 ms }
probe s = stress(beam)
";

#[test]
fn sections_give_fibre_distance_and_shear_peak() {
    for (sec, c, tau) in [
        // bending in the thickness: c = t/2, τ_max = 3/2 Q/A
        ("rect(width = 10 mm, thickness = 2 mm)", 1e-3, 1.5),
        // c = d/2, τ_max = 4/3 Q/A (Jourawski)
        ("circle(d = 10 mm)", 5e-3, 4.0 / 3.0),
        // c = D/2, τ_max = 4/3 (1 + m + m²)/(1 + m²) Q/A; m = 1/2: 28/15
        ("tube(outer = 20 mm, inner = 10 mm)", 10e-3, 28.0 / 15.0),
        (
            "explicit(A = 2e-5 m^2, I = 6.7e-12 m^4, kappa = 0.85, c = 1 mm, shear_peak = 1.5)",
            1e-3,
            1.5,
        ),
    ] {
        let text =
            format!("{HEAD}link beam {{ length = 1 m; material = steel; section = {sec} }}\n");
        let c_ok = check(&text).unwrap_or_else(|d| panic!("{sec}: {d:?}"));
        let l = &c_ok.model.links[0];
        assert!((l.fibre_distance.unwrap() / c - 1.0).abs() < 1e-15, "{sec}");
        assert!((l.shear_peak.unwrap() / tau - 1.0).abs() < 1e-15, "{sec}");
        assert_eq!(c_ok.model.probes[0].kind, ProbeKind::Stress(LinkId(0)));
    }
}

#[test]
fn stress_on_an_explicit_section_without_fibre_distance_is_an_error() {
    let missing = |sec: &str| -> String {
        let text =
            format!("{HEAD}link beam {{ length = 1 m; material = steel; section = {sec} }}\n");
        let d = check(&text).expect_err("an error");
        assert_eq!(d.items.len(), 1, "{d:?}");
        match &d.items[0] {
            cmech::diag::MechError::MissingProperty {
                owner,
                property,
                help,
                ..
            } => {
                assert_eq!(owner, "the section of link `beam`");
                assert!(help.as_ref().unwrap().contains("stress(beam)"));
                property.clone()
            }
            e => panic!("{e:?}"),
        }
    };
    assert_eq!(
        missing("explicit(A = 2e-5 m^2, I = 6.7e-12 m^4, kappa = 0.85)"),
        "c"
    );
    assert_eq!(
        missing("explicit(A = 2e-5 m^2, I = 6.7e-12 m^4, kappa = 0.85, c = 1 mm)"),
        "shear_peak"
    );
    // without a stress probe the explicit section needs neither
    let text = format!(
        "{}link beam {{ length = 1 m; material = steel; section = explicit(A = 2e-5 m^2, I = 6.7e-12 m^4, kappa = 0.85) }}\n",
        HEAD.replace("probe s = stress(beam)\n", "")
    );
    let ok = check(&text).unwrap_or_else(|d| panic!("{d:?}"));
    assert_eq!(ok.model.links[0].fibre_distance, None);
    // a misspelled kind gets "did you mean `stress`"
    let text = format!(
        "{}link beam {{ length = 1 m; material = steel; section = rect(width = 10 mm, thickness = 1 mm) }}\n",
        HEAD.replace("stress(beam)", "stres(beam)")
    );
    let d = check(&text).expect_err("an error");
    let help = format!("{:?}", d.items[0]);
    assert!(help.contains("stress"), "{help}");
}

#[test]
fn parallel_flexure_blade_stress_matches_guided_beam_theory() {
    // The shipped stage under a small static side force F = 20 mN (δ/L ≈
    // 2e-3): each guided blade carries F/2 of shear and end moments F L/4
    // (linear theory), and the overturning moment F L/2 left over by the
    // blade ends is an axial couple ±N over the blade spacing d = 50 mm,
    // N = F L/(2d) = F. So σ_max = F L c/(4I) + F/A at a blade end. The
    // axial forces change the blades' bending (P-δ), one up and one down:
    // the 2e-3 tolerance covers it (measured ±7.2e-4).
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mechanisms/parallel_flexure.mech"
    ))
    .unwrap();
    let mut m = cmech::check(
        &SourceFile::new("parallel_flexure.mech", text),
        &NoLibraries,
    )
    .unwrap_or_else(|d| panic!("{d:?}"))
    .model;
    let f = 0.02;
    let Load::Force { name, on, .. } = m.loads[0].clone() else {
        panic!("the push is a force")
    };
    m.loads.clear();
    m.initial = Initial::Static {
        loads: vec![Load::Force {
            name,
            on,
            fx: Profile::Constant(f),
            fy: Profile::Constant(0.0),
        }],
        find: None,
    };
    m.sim.duration = 0.0;
    m.probes.push(Probe {
        name: "r".into(),
        kind: ProbeKind::Stress(LinkId(1)),
    });
    let r = run(&m, &RunOptions::default(), &mut ()).expect("setup");
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let blade = &m.links[0];
    let (a, i, c) = section(blade);
    // c = 0.15 mm, I = 10 mm · (0.3 mm)³/12, L = 100 mm
    assert!((c - 0.15e-3).abs() < 1e-18 && (i / 2.25e-14 - 1.0).abs() < 1e-12);
    let hand = f * 0.1 * c / (4.0 * i) + f / a;
    for p in ["bending", "r"] {
        let max = value(&r, &format!("{p}.max"));
        assert!((max / hand - 1.0).abs() < 2e-3, "{p}: {max} vs {hand}");
        let at = value(&r, &format!("{p}.at"));
        assert!(at == 0.0 || at == 1.0, "{p}: at a blade end, not {at}");
    }
    // the P-δ moments are opposite in the compressed and the stretched blade
    // (measured +7.2e-4 and −7.2e-4): their mean is the linear value to
    // O((δ/L)²)
    let mean = 0.5 * (value(&r, "bending.max") + value(&r, "r.max"));
    assert!((mean / hand - 1.0).abs() < 1e-4, "{mean} vs {hand}");
    // the peak of the run (one row) is each blade's stress; the rigid stage
    // is listed too
    let names: Vec<&str> = r.peak_stress.iter().map(|p| p.link.as_str()).collect();
    assert_eq!(names, ["left", "right", "stage"]);
    assert_eq!(r.peak_stress[0].pa, value(&r, "bending.max"));
}

#[test]
fn interior_peak_between_grid_points_is_found() {
    // A beam pinned at the origin, its end on a frictionless slider along x,
    // under a uniform load q (gravity) and an end moment M₁ = q L²/80:
    // M(s) = q s (L − s)/2 + M₁ s/L, largest at s* = L/2 + M₁/(qL) =
    // 0.5125 L, a quarter interval from the nearest node (u = 0.5) and the
    // nearest midpoint (0.525) of the 20-interval grid: sampling there
    // would miss q (L/80)²/2 = 6e-4 of the peak. M is quadratic in s, which
    // both integrators and the Hermite cubic reproduce exactly, so the extremum of the
    // interpolant is the exact peak; q is small (mid-span deflection 2.4e-6
    // L: geometric nonlinearity ~1e-11), and the end moment holds to Newton's
    // 1e-13 EI/L = 4e-9 M*: hence 1e-8.
    use cmech::model::{JointKind, SliderAngle};
    let mut l = rect_link(
        "beam",
        1.0,
        200e9,
        80e9,
        7850.0,
        0.02,
        0.005,
        fidelity(Theory::EulerBernoulli, false, false),
        [0.0, 0.0],
        0.0,
    );
    l.nodes = Some(20);
    let (a, i, c) = section(&l);
    let g = 9.81e-3;
    let q = l.rho_a() * g;
    let m1 = q / 80.0;
    let mut m = mechanism(
        "pinned",
        vec![l],
        vec![
            joint(
                "O",
                JointKind::GroundRevolute { at: [0.0, 0.0] },
                vec![end(0, End::Start)],
            ),
            joint(
                "S",
                JointKind::GroundSlider {
                    through: [1.0, 0.0],
                    direction: 0.0,
                    angle: SliderAngle::Revolute,
                },
                vec![end(0, End::End)],
            ),
        ],
        Vec::new(),
    );
    m.gravity = [0.0, -g];
    m.probes.push(Probe {
        name: "s".into(),
        kind: ProbeKind::Stress(LinkId(0)),
    });
    let torque = Load::Torque {
        name: "M1".into(),
        joint: Some(JointId(1)),
        on: end(0, End::End),
        reaction: None,
        value: Profile::Constant(m1),
    };
    let r = statics(m, vec![torque]);
    let s_star = 0.5 + m1 / q;
    let m_star = q * s_star * (1.0 - s_star) / 2.0 + m1 * s_star;
    let exact = m_star * c / i;
    let (max, at) = (value(&r, "s.max"), value(&r, "s.at"));
    assert!((max / exact - 1.0).abs() < 1e-8, "{max} vs {exact}");
    assert!((at - s_star).abs() < 1e-6, "at {at} vs {s_star}");
    // the grid samples alone fall short by ~6e-4
    let res = &r.shapes[0].resultants[0];
    let node_max = res.iter().map(|r| r[1].abs()).fold(0.0, f64::max) * c / i;
    assert!(node_max < exact * (1.0 - 5e-4), "{node_max} vs {exact}");
    // Q = −dM/ds: q L/2 + M₁/L at the pin, q L/2 − M₁/L at the slider
    let tau = 1.5 * (q / 2.0 + m1) / a;
    let shear = value(&r, "s.shear");
    assert!((shear / tau - 1.0).abs() < 1e-8, "{shear} vs {tau}");
}

#[test]
fn features_fixture_stress_probes() {
    // `tests/fixtures/ok/features.mech`: a positional explicit section with
    // `c` and `shear_peak`, and a 12/10 mm tube (c = D/2 = 6 mm, peak shear
    // 4/3 (1 + m + m²)/(1 + m²) at m = 5/6: 4/3 · (91/36)/(61/36) = 364/183).
    struct Libs;
    impl cmech::check::LibraryLoader for Libs {
        fn load(&self, name: &str) -> Result<String, String> {
            let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/fixtures/ok")
                .join(name);
            std::fs::read_to_string(p).map_err(|e| e.to_string())
        }
    }
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/ok/features.mech"
    ))
    .unwrap();
    let m = cmech::check(&SourceFile::new("features.mech", text), &Libs)
        .unwrap_or_else(|d| panic!("{d:?}"))
        .model;
    let (a, d) = (&m.links[0], &m.links[3]);
    assert_eq!(d.fibre_distance, Some(1e-3));
    assert_eq!(d.shear_peak, Some(1.5));
    assert!((d.area / 20e-6 - 1.0).abs() < 1e-15 && (d.shear_factor - 0.8).abs() < 1e-15);
    assert!((a.fibre_distance.unwrap() - 6e-3).abs() < 1e-18);
    assert!((a.shear_peak.unwrap() / (364.0 / 183.0) - 1.0).abs() < 1e-14);
    // b's explicit section has no c: stresses unknown, not probed
    assert_eq!(m.links[1].fibre_distance, None);
    let kinds: Vec<ProbeKind> = m.probes.iter().map(|p| p.kind).collect();
    assert!(kinds.contains(&ProbeKind::Stress(LinkId(3))));
    assert!(kinds.contains(&ProbeKind::Stress(LinkId(0))));
}
