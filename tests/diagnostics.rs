//! Front end through the public API: every shipped mechanism checks clean
//! with the expected SI numbers; every diagnostic kind has a fixture in
//! `tests/fixtures/err/<code>.mech` whose rendering is snapshotted.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers

use cmech::check::{check, check_with, Checked, LibraryLoader, NoLibraries};
use cmech::model::*;
use cmech::SourceFile;
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::path::Path;

/// Loads libraries from `tests/fixtures/ok/`.
struct FixtureLibs;

impl LibraryLoader for FixtureLibs {
    fn load(&self, name: &str) -> Result<String, String> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/ok")
            .join(name);
        std::fs::read_to_string(&p).map_err(|e| e.to_string())
    }
}

fn check_text(name: &str, text: &str) -> Result<Checked, cmech::diag::Diagnostics> {
    check(&SourceFile::new(name, text), &FixtureLibs)
}

fn check_file(path: &Path) -> Checked {
    let text = std::fs::read_to_string(path).unwrap();
    match check_text(&path.file_name().unwrap().to_string_lossy(), &text) {
        Ok(c) => c,
        Err(d) => panic!("{} should check clean:\n{}", path.display(), render(&d)),
    }
}

fn mechanism(name: &str) -> Mechanism {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("mechanisms")
        .join(name);
    check_file(&p).model
}

fn render(d: &dyn miette::Diagnostic) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .without_syntax_highlighting()
        .with_width(80)
        .render_report(&mut out, d)
        .unwrap();
    out
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn every_shipped_file_checks_clean() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    for dir in ["mechanisms", "tests/fixtures/ok"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "mech") {
                let c = check_file(&p);
                assert!(c.warnings.is_none(), "{} has warnings", p.display());
                n += 1;
            }
        }
    }
    assert!(n >= 5, "only {n} files found");
}

#[test]
fn steel_rod_numbers() {
    let m = mechanism("steel_rod.mech");
    let rod = &m.links[0];
    // Table 1: 1.11 × 0.0127 × 0.0032 m, E 200 GPa, G 80 GPa, ρ 7850 kg/m³.
    assert!(rel(rod.length, 1.11) < 1e-15);
    assert!(rel(rod.area, 0.0127 * 0.0032) < 1e-14);
    assert!(rel(rod.ei(), 200e9 * 0.0127 * 0.0032f64.powi(3) / 12.0) < 1e-14);
    assert!(rel(rod.shear_modulus, 80e9) < 1e-15);
    assert!(rel(rod.density, 7850.0) < 1e-15);
    assert!(rel(rod.shear_factor, 5.0 / 6.0) < 1e-15);
    assert_eq!(
        rod.fidelity,
        Fidelity {
            theory: Theory::Timoshenko,
            extensible: false,
            rotary_inertia: true
        }
    );
    assert_eq!(
        rod.placement,
        Placement {
            start: [0.0, 0.0],
            angle: 0.0
        }
    );
    assert!(matches!(
        m.joints[0].kind,
        JointKind::GroundClamp { at: [0.0, 0.0], rotation: Profile::Constant(r) } if r == 0.0
    ));
    let Initial::Static {
        loads,
        find: Some(find),
    } = &m.initial
    else {
        panic!("not static: {:?}", m.initial)
    };
    assert_eq!(loads.len(), 1);
    assert!(
        matches!(&loads[0], Load::Force { fy: Profile::Constant(g), .. } if (*g - 6.0).abs() < 1e-12)
    );
    assert_eq!(find.component, LoadComponent::Fy);
    assert_eq!(find.coord, Coord::Y);
    assert!((find.u - 1.0).abs() < 1e-15 && (find.value - 0.4061).abs() < 1e-15);
    assert_eq!(m.sim.scheme, Scheme::GeneralizedAlpha { rho_inf: 0.8 });
    assert!(rel(m.sim.step, 0.01) < 1e-15 && rel(m.sim.duration, 2.0) < 1e-15);
    assert_eq!(m.sim.nodes, 20);
    assert_eq!(m.probes[0].name, "tip");
    assert_eq!(
        m.probes[0].kind,
        ProbeKind::Point {
            link: LinkId(0),
            u: 1.0
        }
    );
}

#[test]
fn slider_crank_numbers() {
    let m = mechanism("slider_crank.mech");
    let (crank, conrod) = (&m.links[0], &m.links[1]);
    // Table 4: A = 7.854e-5 m², I = 4.909e-10 m⁴ (4 digits), E 1 GPa / 50 MPa.
    assert!(rel(crank.area, 7.854e-5) < 1e-4);
    assert!(rel(crank.second_moment, 4.909e-10) < 1e-4);
    assert!(rel(crank.youngs_modulus, 1e9) < 1e-15);
    assert!(rel(conrod.youngs_modulus, 5e7) < 1e-15);
    // ν = 0.3 kept through the override: G = E / 2.6.
    assert!(rel(conrod.shear_modulus, 5e7 / 2.6) < 1e-14);
    assert!(!crank.fidelity.rotary_inertia && !crank.fidelity.extensible);
    assert!(rel(conrod.placement.start[0], 0.152) < 1e-14);
    assert!(conrod.placement.angle.abs() < 1e-15);
    assert!(matches!(
        m.joints[2].kind,
        JointKind::GroundSlider { direction, angle: SliderAngle::Revolute, .. } if direction == 0.0
    ));
    let Load::Torque {
        value,
        reaction,
        on,
        ..
    } = &m.loads[0]
    else {
        panic!()
    };
    assert_eq!(*reaction, None);
    assert_eq!(
        *on,
        LinkEnd {
            link: LinkId(0),
            end: End::Start
        }
    );
    // The paper's M(t) at a point of each piece.
    for (t, v) in [(0.25, 0.005), (0.6, 0.01), (0.95, 0.005), (1.5, 0.0)] {
        assert!(
            (value.eval(t) - v).abs() < 1e-15,
            "M({t}) = {}",
            value.eval(t)
        );
    }
    let names: Vec<&str> = m.probes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["slider", "mid", "crank", "energy"]);
    assert_eq!(m.probes[1].kind, ProbeKind::MidDeflection(LinkId(1)));
}

#[test]
fn four_bar_numbers() {
    let m = mechanism("four_bar.mech");
    // Table 5: A = 1.257e-3 m², I = 1.257e-7 m⁴ (4 digits).
    for l in &m.links {
        assert!(rel(l.area, 1.257e-3) < 1e-3);
        assert!(rel(l.second_moment, 1.257e-7) < 1e-3);
    }
    assert!(rel(m.links[1].youngs_modulus, 2.1e8) < 1e-15);
    let p = m.links[2].placement;
    assert!((p.start[0] - 0.75).abs() < 1e-12 && (p.start[1] - 0.9375f64.sqrt()).abs() < 1e-9);
    // The rocker's end lands on the ground pivot (1, 0) within 1e-9 m.
    let end = [p.start[0] + p.angle.cos(), p.start[1] + p.angle.sin()];
    assert!((end[0] - 1.0).abs() < 1e-9 && end[1].abs() < 1e-9);
    let Load::Torque { value, .. } = &m.loads[0] else {
        panic!()
    };
    for (t, v) in [(0.1, 50.0), (0.3, 100.0), (0.5, 50.0), (0.7, 0.0)] {
        assert!(
            (value.eval(t) - v).abs() < 1e-12,
            "M({t}) = {}",
            value.eval(t)
        );
    }
    assert_eq!(
        m.probes[0].kind,
        ProbeKind::Angle {
            link: LinkId(0),
            u: 0.0
        }
    );
}

#[test]
fn units_through_the_pipeline() {
    let base = |len: &str, e: &str, step: &str| {
        format!(
            "mechanism u\nmaterial m {{ E = {e}; nu = 0.25; rho = 1 g/cm^3 }}\n\
             link a {{ length = {len}; material = m; section = explicit(A = 2 mm^2, I = 3 mm^4, kappa = 0.8) }}\n\
             ground g = clamp at (0 m, 0 m) angle 90 deg holds a.start\n\
             simulate {{ duration = 1 min; step = {step} }}\n"
        )
    };
    let m = check_text("u.mech", &base("250 mm", "3.5 GPa", "2 ms"))
        .unwrap()
        .model;
    let a = &m.links[0];
    assert!(rel(a.length, 0.25) < 1e-15);
    assert!(rel(a.youngs_modulus, 3.5e9) < 1e-15);
    assert!(rel(a.density, 1000.0) < 1e-12);
    assert!(rel(a.area, 2e-6) < 1e-15);
    assert!(rel(a.second_moment, 3e-12) < 1e-15);
    assert!(rel(a.placement.angle, std::f64::consts::FRAC_PI_2) < 1e-15);
    assert!(rel(m.sim.duration, 60.0) < 1e-15 && rel(m.sim.step, 2e-3) < 1e-15);
    // Scheme default.
    assert_eq!(m.sim.scheme, Scheme::GeneralizedAlpha { rho_inf: 0.8 });
    let m2 = check_text("u.mech", &base("25 cm", "3500 MPa", "2000 us"))
        .unwrap()
        .model;
    assert!(rel(m2.links[0].length, 0.25) < 1e-15);
    assert!(rel(m2.sim.step, 2e-3) < 1e-15);
    // Profile units: t in ms and value in mN*m are converted to SI.
    let text = base("1 m", "1 GPa", "1 ms")
        + "input T = force on a.end = (formula(t [ms]) [mN] { 2t }, 0 N)\n";
    let m3 = check_text("u.mech", &text).unwrap().model;
    let Load::Force { fx, .. } = &m3.loads[0] else {
        panic!()
    };
    // 2 · (0.5 s in ms) mN = 1000 mN = 1 N.
    assert!((fx.eval(0.5) - 1.0).abs() < 1e-12);
}

/// `<code>[__case].mech` must produce a diagnostic whose code ends in
/// `::<code>` (`syntax` stands for `cmech::syntax::error`).
#[test]
fn diagnostics_snapshots() {
    insta::glob!("fixtures/err/*.mech", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let stem = name.trim_end_matches(".mech");
        let code = stem.split("__").next().unwrap();
        let code = if code == "syntax" {
            "syntax::error"
        } else {
            code
        };
        // A first line `// --set NAME=VALUE ...` is the command line's.
        let sets: Vec<cmech::check::ParamSet> = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("// --set "))
            .map(|l| {
                l.split(" --set ")
                    .map(|s| {
                        let (n, v) = s.trim().split_once('=').unwrap();
                        cmech::check::ParamSet::parse(n, v).unwrap()
                    })
                    .collect()
            })
            .unwrap_or_default();
        let d = match check_with(&SourceFile::new(&name, text.as_str()), &FixtureLibs, &sets) {
            Err(d) => d,
            Ok(c) => c
                .warnings
                .unwrap_or_else(|| panic!("{name} should produce a diagnostic")),
        };
        let out = render(&d);
        assert!(
            d.items.iter().any(|e| {
                miette::Diagnostic::code(e)
                    .is_some_and(|c| c.to_string().ends_with(&format!("::{code}")))
            }),
            "{name} does not produce a `{code}` diagnostic:\n{out}"
        );
        insta::assert_snapshot!(out);
    });
}

#[test]
fn no_libraries_loader_reports_a_library_error() {
    let text = "mechanism m\nlibrary shop = \"shop.yaml\"\n";
    let e = check(&SourceFile::new("m.mech", text), &NoLibraries).unwrap_err();
    assert!(e
        .items
        .iter()
        .any(|i| matches!(i, cmech::diag::MechError::Library { .. })));
}

#[test]
fn features_fixture_numbers() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ok/features.mech");
    let m = check_file(&p).model;
    let [a, b, c, d] = &m.links[..] else {
        panic!("four links expected")
    };
    // User YAML library: PETG E = 2.1 GPa, ν = 0.38 → G = E / 2.76.
    assert!(rel(a.youngs_modulus, 2.1e9) < 1e-15);
    assert!(rel(a.shear_modulus, 2.1e9 / 2.76) < 1e-14);
    // Override of a built-in material: ρ = 1.01 g/cm³ = 1010 kg/m³.
    assert!(rel(b.density, 1010.0) < 1e-12);
    // Tube 12/10 mm: A = π(D² − d²)/4, I = π(D⁴ − d⁴)/64.
    let pi = std::f64::consts::PI;
    assert!(rel(a.area, pi * (0.012f64.powi(2) - 0.010f64.powi(2)) / 4.0) < 1e-14);
    assert!(
        rel(
            a.second_moment,
            pi * (0.012f64.powi(4) - 0.010f64.powi(4)) / 64.0
        ) < 1e-12
    );
    assert!(a.shear_factor > 0.5 && a.shear_factor < 0.9);
    assert_eq!(
        a.fidelity,
        Fidelity {
            theory: Theory::Timoshenko,
            extensible: true,
            rotary_inertia: false
        }
    );
    assert_eq!((a.nodes, a.segments), (Some(20), Some(2)));
    assert!(rel(b.area, 20e-6) < 1e-15 && rel(b.shear_factor, 0.8) < 1e-15);
    assert!(rel(c.placement.angle, -pi / 2.0) < 1e-15);
    assert_eq!(d.fidelity.theory, Theory::EulerBernoulli);
    // d starts where b ends: (0.2, 0.2) m.
    assert!(
        (d.placement.start[0] - 0.2).abs() < 1e-12 && (d.placement.start[1] - 0.2).abs() < 1e-12
    );
    assert_eq!(m.joints[1].ends.len(), 3);
    assert!(matches!(
        m.joints[2].kind,
        JointKind::GroundSlider {
            angle: SliderAngle::Clamped,
            ..
        }
    ));
    let Load::Torque {
        value,
        reaction,
        on,
        ..
    } = &m.loads[0]
    else {
        panic!()
    };
    assert_eq!(
        *on,
        LinkEnd {
            link: LinkId(1),
            end: End::Start
        }
    );
    assert_eq!(
        *reaction,
        Some(LinkEnd {
            link: LinkId(0),
            end: End::End
        })
    );
    // 5 mN·m · sin(2π · 2 Hz · t + 90°) at t = 0 is 5 mN·m.
    assert!((value.eval(0.0) - 5e-3).abs() < 1e-15);
    let Load::Force { fx, fy, .. } = &m.loads[1] else {
        panic!()
    };
    assert!((fx.eval(0.05) - 0.5).abs() < 1e-12 && (fx.eval(0.2) - 0.5).abs() < 1e-12);
    // −0.5 √(t in ms) mN at t = 4 ms: −1 mN.
    assert!((fy.eval(0.004) + 1e-3).abs() < 1e-15);
    let Initial::Static {
        loads,
        find: Some(f),
    } = &m.initial
    else {
        panic!()
    };
    assert_eq!(loads.len(), 2);
    assert_eq!(
        (f.load, f.component, f.coord),
        (1, LoadComponent::Fy, Coord::X)
    );
    assert!((f.u - 0.5).abs() < 1e-15 && (f.value - 0.201).abs() < 1e-15);
    assert_eq!(m.sim.scheme, Scheme::Newmark { a1: 0.6, a2: 0.605 });
    assert_eq!(m.sim.max_iterations, 20);
    assert!(rel(m.sim.newton_tol, 1e-9) < 1e-15);
    assert_eq!(m.probes[3].kind, ProbeKind::JointReaction(JointId(2)));
}

#[test]
fn all_semantic_errors_in_one_run() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/err/unknown_property__several_problems.mech");
    let d = check_text("several.mech", &std::fs::read_to_string(p).unwrap()).unwrap_err();
    let codes: Vec<String> = d
        .items
        .iter()
        .filter_map(|e| miette::Diagnostic::code(e).map(|c| c.to_string()))
        .collect();
    for want in [
        "wrong_dimension",
        "unknown_property",
        "unknown_name",
        "missing_unit",
        "out_of_range",
        "unknown_probe_target",
    ] {
        assert!(
            codes.iter().any(|c| c.ends_with(want)),
            "missing {want} in {codes:?}"
        );
    }
}

#[test]
fn span_table_points_at_declarations() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/slider_crank.mech");
    let text = std::fs::read_to_string(&p).unwrap();
    let c = check_file(&p);
    let at = |s: miette::SourceSpan| &text[s.offset()..s.offset() + s.len()];
    assert!(at(c.spans.links[1]).starts_with("link conrod"));
    assert!(at(c.spans.joints[1]).starts_with("joint  C = pin"));
    assert!(at(c.spans.loads[0]).starts_with("input M = torque"));
    assert!(at(c.spans.loads[0]).ends_with('}'));
    assert!(at(c.spans.probes[0]).starts_with("probe slider"));
    assert_eq!(at(c.spans.initial.unwrap()), "initial straight");
    assert!(at(c.spans.simulate.unwrap()).starts_with("simulate {"));
    assert_eq!(
        c.spans.span(Origin::Joint(JointId(2))),
        Some(c.spans.joints[2])
    );
}

#[test]
fn cli_check_exit_codes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = |args: &[&Path]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_cmech"))
            .arg("check")
            .args(args)
            .output()
            .unwrap()
    };
    let ok = run(&[
        &root.join("mechanisms/steel_rod.mech"),
        &root.join("mechanisms/four_bar.mech"),
    ]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let warn = run(&[&root.join("tests/fixtures/err/newmark_unstable.mech")]);
    assert_eq!(warn.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&warn.stderr).contains("newmark_unstable"));
    let bad = run(&[&root.join("tests/fixtures/err/no_ground.mech")]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no joint to ground"));
    let missing = run(&[
        &root.join("tests/fixtures/err/no_ground.mech"),
        &root.join("no/such.mech"),
    ]);
    assert_eq!(missing.status.code(), Some(2));
    // A user library next to the file is found by the CLI's loader.
    let lib = run(&[&root.join("tests/fixtures/ok/features.mech")]);
    assert_eq!(
        lib.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&lib.stderr)
    );
}

#[test]
fn extra_mechanisms_numbers() {
    let m = mechanism("base_rotation.mech");
    let JointKind::GroundClamp { rotation, .. } = &m.joints[0].kind else {
        panic!("hub is not a clamp")
    };
    let quarter = std::f64::consts::FRAC_PI_4;
    assert!(rotation.eval(0.0).abs() < 1e-15);
    // φ(0.5) = 45° · (0.5 − sin(π)/(2π)) = 22.5°.
    assert!((rotation.eval(0.5) - quarter / 2.0).abs() < 1e-12);
    assert!((rotation.eval(2.0) - quarter).abs() < 1e-15);
    assert!(m.gravity[0].abs() < 1e-15 && (m.gravity[1] + 9.81).abs() < 1e-15);
    assert_eq!(
        m.initial,
        Initial::Static {
            loads: vec![],
            find: None
        }
    );

    let m = mechanism("parallel_flexure.mech");
    let stage = &m.links[2];
    assert_eq!(stage.fidelity.theory, Theory::Rigid);
    assert!(
        (stage.placement.start[0]).abs() < 1e-15 && (stage.placement.start[1] - 0.1).abs() < 1e-15
    );
    assert!(stage.placement.angle.abs() < 1e-12);
    assert!(rel(m.links[0].damping, 2.0) < 1e-15);
    assert!(rel(m.links[0].placement.angle, std::f64::consts::FRAC_PI_2) < 1e-15);
    // Built-in spring steel (EN 13906-1): E = 206 GPa, G = 81.5 GPa.
    assert!(rel(m.links[0].youngs_modulus, 206e9) < 1e-12);
    assert!(rel(m.links[0].shear_modulus, 81.5e9) < 1e-12);
    let Load::Force { fx, .. } = &m.loads[0] else {
        panic!()
    };
    assert!((fx.eval(0.25) - 1.0).abs() < 1e-15 && (fx.eval(1.0) - 2.0).abs() < 1e-15);
}
