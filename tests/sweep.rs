//! Parameters and design sweeps: parameters reach every kind of value, a
//! `--set` changes only what it names, the sweep's shards merge into the
//! unsharded table, a failing case is reported while the rest complete, and
//! a physical check — a thicker flexure blade deflects less, by the t³ law.

use cmech::analysis::sweep::{self, Axis};
use cmech::analysis::transient::{run, RunOptions};
use cmech::check::{check, check_with, NoLibraries, ParamSet};
use cmech::SourceFile;
use std::path::{Path, PathBuf};
use std::process::Command;

fn flexure_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/parallel_flexure.mech")
}

fn checked(text: &str, sets: &[ParamSet]) -> cmech::model::Mechanism {
    match check_with(&SourceFile::new("p.mech", text), &NoLibraries, sets) {
        Ok(c) => {
            assert!(c.warnings.is_none(), "{:?}", c.warnings);
            c.model
        }
        Err(d) => panic!("{:?}", miette::Report::new(d)),
    }
}

/// One file with every kind of value written through parameters, one with
/// the same values written out: the same model, to the bit.
#[test]
fn parameters_reach_sections_materials_lengths_profiles_and_loads() {
    let with = r#"
mechanism m
param L0 = 250 mm
param E0 = 70 GPa
param rho0 = 2700 kg/m^3
param w = 12 mm
param ratio = 0.25
param tk = 0.25 w
param P = 3 N
param T0 = 0.1 s
param theta = 30 deg
param M0 = 2 mN*m
material alu { E = E0; nu = 0.3; rho = rho0 }
material soft = alu { E = 0.5 E0 }
section s = rect(width = w, thickness = tk)
link a { length = 2 L0; material = alu; section = s; angle = 1 theta }
link b { length = L0; material = soft; section = tube(outer = w, inner = 0.75 w); model = rigid; angle = 2 theta }
ground g = clamp at (0 m, 0 m) angle 1 theta holds a.start
joint j = pin(a.end, b.start)
input push = force on b.end = (ramp(from = 0 N, to = P, start = 0 s, end = T0), table { 0 s: 0 N, 1 T0: 1 P })
input twist = torque on b at j = sine(amplitude = M0, frequency = 2 Hz)
simulate { duration = 2 T0; step = 0.125 T0 }
probe tip = point(b[u = 2 ratio])
"#;
    let without = r#"
mechanism m
material alu { E = 70 GPa; nu = 0.3; rho = 2700 kg/m^3 }
material soft = alu { E = 35 GPa }
section s = rect(width = 12 mm, thickness = 3 mm)
link a { length = 500 mm; material = alu; section = s; angle = 30 deg }
link b { length = 250 mm; material = soft; section = tube(outer = 12 mm, inner = 9 mm); model = rigid; angle = 60 deg }
ground g = clamp at (0 m, 0 m) angle 30 deg holds a.start
joint j = pin(a.end, b.start)
input push = force on b.end = (ramp(from = 0 N, to = 3 N, start = 0 s, end = 0.1 s), table { 0 s: 0 N, 0.1 s: 3 N })
input twist = torque on b at j = sine(amplitude = 2 mN*m, frequency = 2 Hz)
simulate { duration = 0.2 s; step = 0.0125 s }
probe tip = point(b[u = 0.5])
"#;
    let a = checked(with, &[]);
    let b = checked(without, &[]);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    // A `--set` changes what it names (here a length, an angle, a force)
    // and nothing else.
    let sets = [
        ParamSet::parse("L0", "0.3m").unwrap(),
        ParamSet::parse("P", "5 N").unwrap(),
    ];
    let c = checked(with, &sets);
    assert!((c.links[0].length - 0.6).abs() < 1e-15);
    assert!((c.links[1].length - 0.3).abs() < 1e-15);
    assert_eq!(c.links[0].area.to_bits(), a.links[0].area.to_bits());
    let d = checked(
        &without
            .replace("to = 3 N", "to = 5 N")
            .replace("3 N }", "5 N }"),
        &[],
    );
    assert_eq!(
        serde_json::to_string(&c.loads).unwrap(),
        serde_json::to_string(&d.loads).unwrap()
    );
}

/// Parameters inside `piecewise` and `formula` expressions stand for their
/// number in the profile's units (an amplitude in the value unit, a rate
/// per time unit, a slope in value per time, a pure number): the profiles
/// equal the ones written out, at every sampled time, to round-off; and a
/// `--set` of a rate changes the profile as a written rate would.
#[test]
fn parameters_in_piecewise_and_formula_profiles_are_read_in_the_heads_units() {
    let frame = |torque: &str, twist: &str, params: &str| {
        format!(
            r#"
mechanism m
{params}
material alu {{ E = 70 GPa; nu = 0.3; rho = 2700 kg/m^3 }}
link a {{ length = 0.5 m; material = alu; section = rect(width = 12 mm, thickness = 3 mm) }}
ground g = clamp at (0 m, 0 m) angle 0 deg rotation = {twist} holds a.start
input push = moment on a.end = {torque}
simulate {{ duration = 1 s; step = 10 ms }}
probe tip = point(a.end)
"#
        )
    };
    let with = frame(
        "piecewise(t [ms]) [mN*m] { 0 <= t < 500 : slope t  500 <= t : M0 (1 + 0.5 sin(w t)) }",
        "formula(t [s]) [deg] { A sin(w t) + k t }",
        "param slope = 0.02 N*m/s\nparam M0 = 10 mN*m\nparam w = 2 rad/s\nparam A = 0.5 rad\nparam k = 3 deg/s",
    );
    let without = frame(
        "piecewise(t [ms]) [mN*m] { 0 <= t < 500 : 0.02 t  500 <= t : 10 (1 + 0.5 sin(0.002 t)) }",
        "formula(t [s]) [deg] { 28.64788975654116 sin(2 t) + 3 t }",
        "",
    );
    let profiles = |m: &cmech::model::Mechanism| {
        let torque = match &m.loads[0] {
            cmech::model::Load::Torque { value, .. } => value.clone(),
            other => panic!("{other:?}"),
        };
        let twist = m
            .joints
            .iter()
            .find_map(|j| match &j.kind {
                cmech::model::JointKind::GroundClamp { rotation, .. } => Some(rotation.clone()),
                _ => None,
            })
            .unwrap();
        (torque, twist)
    };
    let (a, b) = (checked(&with, &[]), checked(&without, &[]));
    let ((ta, ra), (tb, rb)) = (profiles(&a), profiles(&b));
    for i in 0..=1000 {
        let t = 1e-3 * f64::from(i);
        // (round-off of the unit conversions, against each profile's peak)
        for (x, y, peak) in [
            (ta.eval(t), tb.eval(t), 0.015),
            (ra.eval(t), rb.eval(t), 0.6),
        ] {
            assert!((x - y).abs() <= 1e-14 * peak, "t = {t}: {x} vs {y}");
        }
    }
    // the torque reaches 10 mN·m at 0.5 s, the twist 0.5 sin(2) rad + 3° at 1 s
    assert!((ta.eval(0.5) - 0.01 * (1.0 + 0.5 * 1f64.sin())).abs() < 1e-15);
    let twist_1s = 0.5 * 2f64.sin() + 3f64.to_radians();
    assert!((ra.eval(1.0) - twist_1s).abs() < 1e-14, "{}", ra.eval(1.0));
    // a --set of the rate: the profile as if 4 were written
    let c = checked(&with, &[ParamSet::parse("w", "4 rad/s").unwrap()]);
    let (_, rc) = profiles(&c);
    let want = 0.5 * 4f64.sin() + 3f64.to_radians();
    assert!((rc.eval(1.0) - want).abs() < 1e-14, "{}", rc.eval(1.0));
}

/// A parameter of a dimension no number of the profile can have, and a
/// name that is no parameter, are errors at the name, with a hint.
#[test]
fn a_parameter_of_the_wrong_dimension_in_a_profile_is_an_error_at_its_use() {
    let text = r#"
mechanism m
param F = 2 N
material alu { E = 70 GPa; nu = 0.3; rho = 2700 kg/m^3 }
link a { length = 0.5 m; material = alu; section = rect(width = 12 mm, thickness = 3 mm) }
ground g = clamp at (0 m, 0 m) angle 0 deg holds a.start
input push = moment on a.end = formula(t [s]) [N*m] { F sin(2 t) + Fo }
simulate { duration = 1 s; step = 10 ms }
probe tip = point(a.end)
"#;
    let Err(d) = check_with(&SourceFile::new("p.mech", text), &NoLibraries, &[]) else {
        panic!("accepted a force in a torque profile");
    };
    let shown = format!("{:?}", miette::Report::new(d));
    assert!(shown.contains("this parameter is a force"), "{shown}");
    assert!(
        shown.contains("a parameter is a pure number, [N*m]"),
        "{shown}"
    );
    assert!(shown.contains("unknown parameter `Fo`"), "{shown}");
    assert!(shown.contains("did you mean `F`?"), "{shown}");
    assert_eq!(shown.matches("× ").count(), 3, "{shown}"); // header + 2, none twice
}

/// The shipped flexure's thickness is a `param t`: the file with it and
/// the one with `0.3 mm` written out give the same model.
#[test]
fn shipped_flexure_thickness_is_a_parameter_with_unchanged_model() {
    let text = std::fs::read_to_string(flexure_path()).unwrap();
    assert!(text.contains("param t = 0.3 mm"));
    let lib = |t: &str| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms");
        check(&SourceFile::new("p.mech", t), &Fs(dir))
            .unwrap()
            .model
    };
    let literal = text
        .replace("param t = 0.3 mm", "")
        .replace("thickness = t)", "thickness = 0.3 mm)");
    assert_eq!(
        serde_json::to_string(&lib(&text)).unwrap(),
        serde_json::to_string(&lib(&literal)).unwrap()
    );
}

struct Fs(PathBuf);
impl cmech::check::LibraryLoader for Fs {
    fn load(&self, name: &str) -> Result<String, String> {
        std::fs::read_to_string(self.0.join(name)).map_err(|e| e.to_string())
    }
}

/// Two parallel clamped–guided blades under a small side force F deflect
/// by δ = F L³ / (2 E w t³) (each blade 12 E I / L³, I = w t³ / 12), so
/// δ t³ is the same for every thickness. The flexure with F = 20 mN
/// (δ/L ≤ 0.6 %: the small-deflection regime) is run for t = 0.2, 0.3,
/// 0.4 mm with the sweep's case runner; δ is the stage's mean offset over
/// the last second of a 3 s run (the ramp's residual vibration has decayed
/// to below 1 % by the damping e^{-t} and averages out over ≥ 7 periods).
#[test]
fn thicker_blades_deflect_less_by_the_cube_law() {
    let text = std::fs::read_to_string(flexure_path())
        .unwrap()
        .replace("to = 2 N", "to = 20 mN");
    let src = SourceFile::new("flexure.mech", text);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms");
    let cases = sweep::grid(&[Axis::parse("t=0.2mm..0.4mm:3").unwrap()]);
    let results = sweep::run_concurrently(
        &cases,
        2,
        |case| {
            let mut m = check_with(&src, &Fs(dir.clone()), &case.sets)
                .unwrap()
                .model;
            m.sim.duration = 3.0;
            let r = run(&m, &RunOptions::default(), &mut ()).unwrap();
            assert!(r.failure.is_none());
            let x = r
                .columns
                .iter()
                .position(|c| c.name == "stage_pos.x")
                .unwrap();
            let x0 = r.rows[0][x];
            let tail: Vec<f64> = r
                .times
                .iter()
                .zip(&r.rows)
                .filter(|(t, _)| **t >= 2.0)
                .map(|(_, row)| row[x] - x0)
                .collect();
            (
                case.sets[0].si,
                tail.iter().sum::<f64>() / tail.len() as f64,
            )
        },
        |_, _| {},
    );
    let (f, l, e, w): (f64, f64, f64, f64) = (0.02, 0.1, 206e9, 0.01);
    let mut prev = f64::INFINITY;
    for r in &results {
        let (t, delta) = r.unwrap();
        let closed = f * l.powi(3) / (2.0 * e * w * t.powi(3));
        let rel = (delta - closed) / closed;
        eprintln!("t = {t:e} m: δ = {delta:.6e} m, F L³/(2 E w t³) = {closed:.6e} m ({rel:+.4})");
        assert!(delta > 0.0 && delta < prev, "a thicker blade deflects less");
        assert!(rel.abs() < 0.01, "t = {t}: δ {delta} vs {closed}");
        prev = delta;
    }
    // The law itself, free of the closed form's constants: δ t³ constant.
    let dt3: Vec<f64> = results
        .iter()
        .map(|r| r.unwrap())
        .map(|(t, d)| d * t.powi(3))
        .collect();
    for k in &dt3[1..] {
        assert!((k / dt3[0] - 1.0).abs() < 0.005, "δ t³: {dt3:?}");
    }
}

/// `dir/report.html`, checked to load nothing from elsewhere.
fn report(dir: &Path) -> String {
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        !page.contains("src=\"http") && !page.contains(" src="),
        "loads nothing"
    );
    assert_eq!(
        page.matches("<link").count(),
        1,
        "only the inline data: icon"
    );
    assert!(page.contains("<link rel=\"icon\" href=\"data:,\">"));
    page
}

fn cmech(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args(args)
        .output()
        .unwrap()
}

/// `sweep.csv` without its `wall_s` column.
fn table_without_wall(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_s").unwrap();
    text.lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(wall);
            f.join(",")
        })
        .collect()
}

#[test]
fn sharded_and_merged_sweep_equals_the_unsharded_one() {
    let tmp = tempfile::tempdir().unwrap();
    let file = flexure_path();
    let file = file.to_str().unwrap();
    let out = |name: &str| tmp.path().join(name).to_string_lossy().into_owned();
    let common = [file, "--set", "t=0.2mm..0.35mm:4", "--duration", "0.1s"];
    let full = cmech(
        &[
            &["sweep"][..],
            &common,
            &["--jobs", "2", "-o", &out("full")],
        ]
        .concat(),
    );
    assert!(
        full.status.success(),
        "{}",
        String::from_utf8_lossy(&full.stderr)
    );
    let mut shards = Vec::new();
    for k in 1..=3 {
        let o = out(&format!("shard{k}"));
        let s = format!("{k}/3");
        let r = cmech(
            &[
                &["sweep"][..],
                &common,
                &["--jobs", "1", "--shard", &s, "-o", &o],
            ]
            .concat(),
        );
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        shards.push(o);
    }
    // shard 1/3 runs cases 1 and 4
    let s1 = table_without_wall(Path::new(&shards[0]));
    assert_eq!(s1.len(), 3);
    assert!(s1[1].starts_with("1,") && s1[2].starts_with("4,"), "{s1:?}");
    let m = cmech(
        &[
            &["merge"][..],
            &shards.iter().map(String::as_str).collect::<Vec<_>>(),
            &["-o", &out("merged")],
        ]
        .concat(),
    );
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    let a = table_without_wall(&tmp.path().join("full"));
    let b = table_without_wall(&tmp.path().join("merged"));
    assert_eq!(a.len(), 5, "{a:?}");
    assert_eq!(a, b);
    assert!(a[1].starts_with("1,0.0002,completed,"), "{}", a[1]);
    assert!(a[3].starts_with("3,0.0003,completed,"), "{}", a[3]);
    // each case has its own outputs, and a one-parameter sweep a chart
    // per probe
    let case3 = tmp.path().join("full/cases/3");
    for f in ["timeseries.csv", "summary.json", "probe_stage_pos.svg"] {
        assert!(case3.join(f).is_file(), "{f}");
    }
    let svg = std::fs::read_to_string(tmp.path().join("full/sweep_stage_pos.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(svg.contains("stage_pos.x.max"));
    // report.html: the swept values, every case, the chart inline; the
    // merged table has its own page with the same rows
    let page = report(&tmp.path().join("full"));
    assert!(page.contains("<tr><th>t [m]</th><td>"), "{page}");
    assert!(page.contains("<tr><th>cases in the grid</th><td>4</td></tr>"));
    assert!(page.contains("<th>t (SI)</th><th>status</th>"));
    assert!(page.contains("<tr><td>3</td><td>0.0003</td><td>completed</td><td></td><td>"));
    assert_eq!(page.matches("<td>completed</td>").count(), 4);
    assert!(page.contains(&format!("<figure>{}", svg.trim_end())));
    let merged = report(&tmp.path().join("merged"));
    for case in 1..=4 {
        assert!(merged.contains(&format!("<tr><td>{case}</td><td>0.000")));
    }
    assert!(merged.contains("<tr><th>shards merged</th><td>3</td></tr>"));
    // `cmech run --set` runs that one case: the same time series
    let one = out("one");
    let r = cmech(&[
        "run",
        file,
        "--set",
        "t=0.3mm",
        "--duration",
        "0.1s",
        "-o",
        &one,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(
        std::fs::read_to_string(case3.join("timeseries.csv")).unwrap(),
        std::fs::read_to_string(Path::new(&one).join("timeseries.csv")).unwrap()
    );
    // the maximum of the stage's x falls with the thickness
    let header: Vec<&str> = a[0].split(',').collect();
    let k = header.iter().position(|h| *h == "stage_pos.x.max").unwrap();
    let xs: Vec<f64> = a[1..]
        .iter()
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect();
    assert!(xs.windows(2).all(|w| w[1] < w[0]), "{xs:?}");
}

#[test]
fn a_failing_case_is_reported_and_the_others_complete() {
    let tmp = tempfile::tempdir().unwrap();
    let file = flexure_path();
    let o = tmp.path().join("fail");
    // 0.05 mm blades buckle away under 2 N (the solver stops mid-run);
    // 0 mm is refused by the checker; 0.3 mm runs.
    let r = cmech(&[
        "sweep",
        file.to_str().unwrap(),
        "--set",
        "t=0.05mm,0mm,0.3mm",
        "--duration",
        "0.4s",
        "-o",
        o.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(3));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("case 1 (t=50 um): failed at t = "), "{err}");
    assert!(
        err.contains("case 2 (t=0 m): the model has errors"),
        "{err}"
    );
    assert!(err.contains("1 completed, 2 failed"), "{err}");
    let rows = table_without_wall(&o);
    let f: Vec<&str> = rows[1].split(',').collect();
    assert_eq!((f[0], f[2]), ("1", "failed"));
    assert_eq!(
        f[1].parse::<f64>().unwrap().to_bits(),
        5e-5f64.to_bits(),
        "{}",
        f[1]
    );
    let t_fail: f64 = f[3].parse().unwrap();
    assert!(t_fail > 0.0 && t_fail < 0.4, "{t_fail}");
    assert!(rows[2].starts_with("2,0.0,failed,,,"), "{}", rows[2]);
    assert!(rows[3].starts_with("3,0.0003,completed,,"), "{}", rows[3]);
    assert!(o.join("cases/2/error.txt").is_file());
    assert!(
        o.join("cases/1/timeseries.csv").is_file(),
        "partial results of the failed run"
    );
    assert!(o.join("cases/3/timeseries.csv").is_file());
    let page = report(&o);
    assert!(
        page.contains("<tr><th>failed</th><td>2</td></tr>"),
        "{page}"
    );
    assert!(page.contains(&format!(
        "<tr><td>1</td><td>{}</td><td>failed</td><td>{}</td>",
        f[1], f[3]
    )));
    assert!(page.contains("<tr><td>2</td><td>0.0</td><td>failed</td><td></td>"));
    assert!(page.contains("<tr><td>3</td><td>0.0003</td><td>completed</td>"));
    // a `--set` of a name that is no parameter stops before any case
    let r = cmech(&[
        "sweep",
        file.to_str().unwrap(),
        "--set",
        "tt=1mm,2mm",
        "-o",
        o.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("did you mean `t`?"));
}
