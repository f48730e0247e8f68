//! Issue 18 through the real binary: profiles not finite in the run,
//! implausible values, closed pipes, singular Jacobians, and the inputs the
//! fuzz campaign found.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn fixture(rel: &str) -> PathBuf {
    root().join("tests/fixtures").join(rel)
}

fn cmech(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args(args)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn a_profile_dividing_by_zero_inside_its_piece_is_a_located_error() {
    let f = fixture("err/invalid__profile_pole.mech");
    for cmd in ["check", "run"] {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec![cmd, f.to_str().unwrap()];
        if cmd == "run" {
            args.extend(["-o", dir.path().to_str().unwrap()]);
        }
        let o = cmech(&args);
        let err = text(&o.stderr);
        // A model error (1), found before any step is taken (not 3).
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(
            err.contains("input `M` divides by zero at t = 0.9 s"),
            "{err}"
        );
        // Line 41, column 46: the denominator `(t - 0.9)`'s inside.
        assert!(err.contains("invalid__profile_pole.mech:41:46"), "{err}");
        assert!(err.contains("this is 0 at t = 0.9 s"), "{err}");
        assert!(
            err.contains("help: the piece 0.7 ≤ t < 1.2 s holds t = 0.9 s"),
            "{err}"
        );
    }
}

#[test]
fn domain_faults_are_reported_and_benign_singularities_are_not() {
    let o = cmech(&[
        "check",
        fixture("err/invalid__profile_domain.mech")
            .to_str()
            .unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    for want in [
        "input `ln0` (x) takes `ln` of a number ≤ 0 at t = 0 s",
        "input `root` (y) takes `sqrt` of a negative number at t = 500 ms",
        "input `zero` (x) is 0/0 at t = 0 s",
        // exp(800 t) overflows at t = ln(f64::MAX)/800 = 0.887228 s
        "input `boom` (x) overflows at t = 0.887228 s",
    ] {
        assert!(err.contains(want), "missing `{want}` in\n{err}");
    }
    assert!(err.contains("4 problem(s)"), "{err}");
    assert!(!err.contains("`late`") && !err.contains("`fine`"), "{err}");
}

#[test]
fn implausible_values_warn_and_keep_exit_code_0() {
    let o = cmech(&[
        "check",
        fixture("err/suspicious__implausible_values.mech")
            .to_str()
            .unwrap(),
    ]);
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(out.contains("6 warning(s)"), "{out}");
    for want in [
        "Young's modulus 2.100e-11 Pa is far outside the usual range",
        "usual range 1 kPa – 2 TPa",
        "the density 7850 g/cm^3 (= 7850000 kg/m^3)",
        "usual range 1 – 25 000 kg/m^3",
        "Poisson's ratio -0.2",
        "the link length 1.5 km",
        "a section size 0.1 um (= 100 nm)",
        "the step 200 ms is more than a tenth of the duration (1 s)",
        "implausible_values.mech:4:22",
    ] {
        assert!(err.contains(want), "missing `{want}` in\n{err}");
    }
    // Every shipped mechanism checks without a warning.
    for e in std::fs::read_dir(root().join("mechanisms")).unwrap() {
        let p = e.unwrap().path();
        let o = cmech(&["check", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0));
        assert!(!text(&o.stdout).contains("warning"), "{}", p.display());
        assert!(o.stderr.is_empty(), "{}: {}", p.display(), text(&o.stderr));
    }
}

/// A user library's implausible values warn too, at the reference to the
/// material, naming the library, the material and the value; a sane one
/// of the same library does not.
#[test]
fn implausible_library_values_warn_at_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("shop.yaml"),
        "slip:\n  E: 2.1e-11 Pa\n  nu: 0.3\n  rho: 7850 g/cm^3\n  source: \"typo\"\n\
         fine:\n  E: 2.1 GPa\n  nu: 0.38\n  rho: 1270 kg/m^3\n  source: \"datasheet\"\n",
    )
    .unwrap();
    let rod = std::fs::read_to_string(root().join("mechanisms/steel_rod.mech")).unwrap();
    let i = rod.find("material").unwrap();
    let line_end = i + rod[i..].find('}').unwrap() + 1;
    let with = |m: &str| {
        format!(
            "{}library shop = \"shop.yaml\"\nmaterial steel = shop.{m}{}",
            &rod[..i],
            &rod[line_end..]
        )
    };
    let file = dir.path().join("rod.mech");
    std::fs::write(&file, with("slip")).unwrap();
    let o = cmech(&["check", file.to_str().unwrap()]);
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(out.contains("2 warning(s)"), "{out}\n{err}");
    for want in [
        // (miette wraps at 80 columns)
        "library `shop` gives material `slip` Young's modulus 2.100e-11 Pa,",
        "library `shop` gives material `slip` the density 7850000 kg/m^3,",
        "a slip of the exponent or the unit in the library file?",
        "rod.mech:8:18",
    ] {
        assert!(err.contains(want), "missing `{want}` in\n{err}");
    }
    std::fs::write(&file, with("fine")).unwrap();
    let o = cmech(&["check", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    assert!(!text(&o.stdout).contains("warning"), "{}", text(&o.stdout));
}

#[test]
fn run_prints_the_warnings_and_succeeds() {
    let dir = tempfile::tempdir().unwrap();
    let s = std::fs::read_to_string(root().join("mechanisms/steel_rod.mech")).unwrap();
    assert!(s.contains("duration = 2 s"));
    let file = dir.path().join("short.mech");
    // 10 ms steps over 50 ms: more than a tenth of the run per step.
    std::fs::write(&file, s.replace("duration = 2 s", "duration = 50 ms")).unwrap();
    let o = cmech(&[
        "run",
        file.to_str().unwrap(),
        "-o",
        dir.path().join("o").to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("cmech::check::suspicious"), "{err}");
    assert!(
        err.contains("the step 10 ms is more than a tenth of the duration (50 ms)"),
        "{err}"
    );
}

/// Run `cmech args` with stdout and stderr on a pipe whose reader is
/// already gone: every write fails with a broken pipe.
#[cfg(unix)]
fn closed_pipe(args: &[&str]) -> Option<i32> {
    let (r, w) = std::io::pipe().unwrap();
    drop(r);
    let status = Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(w.try_clone().unwrap())
        .stderr(w)
        .status()
        .unwrap();
    status.code()
}

#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_output_and_keeps_the_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    // The slider-crank kicked by 50 N·m at 0.03 s: the solver fails (exit 3)
    // and cmech has a long diagnostic to write.
    let s = std::fs::read_to_string(root().join("mechanisms/slider_crank.mech")).unwrap();
    let i = s.find("input M = torque on crank at O").unwrap();
    let j = i + s[i..].find("}\n").unwrap() + 2;
    let kicked = format!(
        "{}input M = torque on crank at O = piecewise(t [s]) [N*m] {{\n    0 <= t < 0.03 : 0.02t\n    0.03 <= t : 50\n}}\n{}",
        &s[..i],
        &s[j..]
    );
    let file = dir.path().join("kicked.mech");
    std::fs::write(&file, kicked).unwrap();
    let out = dir.path().join("o");
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let ok = root().join("mechanisms/four_bar.mech");
    let bad = fixture("err/no_ground.mech");
    let (ok, bad) = (ok.to_str().unwrap(), bad.to_str().unwrap());
    let cases: [(&[&str], i32); 7] = [
        (
            &[
                "run",
                f,
                "--max-iterations",
                "3",
                "--duration",
                "0.1",
                "-o",
                o,
            ],
            3,
        ),
        (&["run", bad, "-o", o], 1),
        (&["check", bad], 1),
        (&["check", ok], 0),
        (&["compile", ok], 0),
        (&["study", bad], 1),
        (&["study", ok, "--tol", "-1"], 2),
    ];
    for (args, code) in cases {
        assert_eq!(closed_pipe(args), Some(code), "{args:?}");
    }
}

#[test]
fn a_singular_jacobian_is_named_and_explained() {
    let dir = tempfile::tempdir().unwrap();
    let go = |name: &str| {
        let o = cmech(&[
            "run",
            fixture(&format!("run/{name}.mech")).to_str().unwrap(),
            "-o",
            dir.path().join(name).to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
        let err = text(&o.stderr);
        // No internal indices.
        assert!(!err.contains("(unknown "), "{err}");
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(name).join("summary.json")).unwrap(),
        )
        .unwrap();
        (err, summary["failure"].clone())
    };
    // Issue 14's column at its bifurcation no longer fails: the target
    // search restarts on the buckled branch (`analysis::branch`) and finds
    // the elastica's load, P = -1.1517 P_E (P_E = pi^2 EI / L^2 = 1.6449 N).
    let col = dir.path().join("singular_column");
    let o = cmech(&[
        "run",
        fixture("run/singular_column.mech").to_str().unwrap(),
        "-o",
        col.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(col.join("summary.json")).unwrap()).unwrap();
    let p_e = std::f64::consts::PI.powi(2) * 200e9 * (0.010 * 0.001f64.powi(3) / 12.0);
    let p = summary["found_load"].as_f64().unwrap();
    assert!((p / p_e + 1.1517).abs() < 1e-3, "P / P_E = {}", p / p_e);
    let (err, f) = go("singular_locked");
    let reason = f["reason"].as_str().unwrap();
    assert!(
        reason.contains("the Jacobian is singular: unknown `bar."),
        "{reason}"
    );
    assert!(reason.contains("(link `bar`)"), "{reason}");
    assert!(!reason.contains("(unknown "), "{reason}");
    assert!(err.contains("singular_locked.mech:6:1"), "the link: {err}");
    assert!(
        err.contains("a rigid link between two fixed points"),
        "{err}"
    );
    assert!(err.contains("cmech::run::solver_failed"), "{err}");
    assert!(
        f["hint"].as_str().unwrap().contains("by `a` and `b`"),
        "{f}"
    );
    assert!(
        f["location"]
            .as_str()
            .unwrap()
            .contains("singular_locked.mech:6"),
        "{f}"
    );
}
