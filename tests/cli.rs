//! `cmech run` through the real binary: files and their contract, plots,
//! exit codes, failures and Ctrl-C.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cmech"))
}

fn mechanism(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("mechanisms")
        .join(name)
}

fn run(args: &[&str], out: &Path) -> Output {
    let mut c = bin();
    c.arg("run").args(args).arg("-o").arg(out);
    c.output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Parse `timeseries.csv`: header and numeric rows (every row as wide as
/// the header).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let s = std::fs::read_to_string(path).unwrap();
    let mut lines = s.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let r: Vec<f64> = l
                .split(',')
                .map(|v| v.parse().unwrap_or_else(|_| panic!("not a number: {v}")))
                .collect();
            assert_eq!(r.len(), header.len(), "row `{l}`");
            r
        })
        .collect();
    (header, rows)
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Parse an SVG and return its document text (panics if not well-formed).
fn assert_svg(path: &Path) -> String {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&s).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(doc.descendants().any(|n| n.has_tag_name("polyline")));
    s
}

const ENERGY: [&str; 4] = [
    "energy.kinetic",
    "energy.strain",
    "energy.work",
    "energy.dissipated",
];

#[test]
fn steel_rod_run_writes_the_contract_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rod");
    let o = run(
        &[
            mechanism("steel_rod.mech").to_str().unwrap(),
            "--duration",
            "0.05",
            "--dt",
            "0.01",
            "--nodes",
            "12",
            "--scheme",
            "newmark:0.5,0.5",
        ],
        &out,
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr:\n{err}");
    // Not a terminal: no progress bar.
    assert!(!err.contains("ETA"), "{err}");

    let (header, rows) = read_csv(&out.join("timeseries.csv"));
    assert_eq!(header[0], "t");
    assert_eq!(&header[1..3], ["tip.x", "tip.y"]);
    assert_eq!(&header[header.len() - 4..], ENERGY);
    // t = 0 and 5 steps of 0.01 s.
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[0][0].to_bits(), 0f64.to_bits(), "t starts at 0");
    assert!((rows[5][0] - 0.05).abs() < 1e-12, "{}", rows[5][0]);
    // Released from the target shape: tip.y starts at the target 0.4061 m
    // (the initial static search; tolerance of that search, 1 µm).
    assert!(
        (rows[0][2] - 0.4061).abs() < 1e-6,
        "tip.y(0) = {}",
        rows[0][2]
    );

    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["status"], "completed");
    assert_eq!(s["cmech_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(s["settings"]["duration_s"], 0.05);
    assert_eq!(s["settings"]["step_s"], 0.01);
    assert_eq!(s["settings"]["nodes"], 12);
    // the grid solved on: 12 collocation intervals (the default) over the
    // rod's segments (a multiple of their count)
    let g = &s["settings"]["grid"][0];
    assert_eq!(
        (g["link"].as_str(), g["integrator"].as_str()),
        (Some("rod"), Some("collocation"))
    );
    let (iv, seg) = (
        g["intervals"].as_u64().unwrap(),
        g["segments"].as_u64().unwrap(),
    );
    assert!(iv >= 12 && iv % seg == 0, "{g}");
    assert_eq!(s["overrides"]["duration_s"], 0.05);
    assert_eq!(s["overrides"]["step_s"], 0.01);
    assert_eq!(s["overrides"]["nodes"], 12);
    assert_eq!(s["overrides"]["scheme"]["kind"], "newmark");
    assert_eq!(s["settings"]["scheme"]["a1"], 0.5);
    assert!(s["overrides"].get("max_iterations").is_none());
    assert_eq!(s["steps"], 5);
    let total = s["newton_iterations"]["total"].as_u64().unwrap();
    let max = s["newton_iterations"]["max_per_step"].as_u64().unwrap();
    assert!(max >= 1 && total >= 5 && total >= max, "{total} {max}");
    assert!(s["wall_time_s"].as_f64().unwrap() >= 0.0);
    assert!(
        s["found_load"].as_f64().is_some(),
        "the tip load P is found"
    );
    assert!(s["failure"].is_null());
    let cols: Vec<(&str, &str)> = s["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["name"].as_str().unwrap(), c["unit"].as_str().unwrap()))
        .collect();
    assert_eq!(cols.len(), header.len());
    for (c, h) in cols.iter().zip(&header) {
        assert_eq!(c.0, h);
    }
    assert_eq!(cols[0], ("t", "s"));
    assert_eq!(cols[1], ("tip.x", "m"));
    assert_eq!(cols[cols.len() - 1], ("energy.dissipated", "J"));
    // The trapezoidal rule conserves the energy of a linear system exactly;
    // for this geometrically nonlinear, undamped rod the balance drifts only
    // through the nonlinearity and Newton's tolerance. Over 5 steps it must
    // hold to 1 % of the initial strain energy (measured: 8e-4).
    let eb = s["energy_balance_error"].as_f64().unwrap();
    assert!((0.0..0.01).contains(&eb), "energy balance error {eb}");

    // shapes.csv: t,link,i,x,y,psi,M,N,Q; t = 0 and the last step are
    // included.
    let shapes = std::fs::read_to_string(out.join("shapes.csv")).unwrap();
    let mut lines = shapes.lines();
    assert_eq!(lines.next(), Some("t,link,i,x,y,psi,M,N,Q"));
    let mut times = Vec::new();
    let mut first = Vec::new();
    for l in lines {
        let c: Vec<&str> = l.split(',').collect();
        assert_eq!(c.len(), 9);
        assert_eq!(c[1], "rod");
        let t: f64 = c[0].parse().unwrap();
        let _: usize = c[2].parse().unwrap();
        let v: Vec<f64> = c[3..].iter().map(|x| x.parse().unwrap()).collect();
        if t == 0.0 {
            first.push(v);
        }
        if times.last() != Some(&t) {
            times.push(t);
        }
    }
    assert_eq!(times.first(), Some(&0.0));
    assert!((times.last().unwrap() - 0.05).abs() < 1e-12);
    // At t = 0 the rod rests in equilibrium under the found vertical tip
    // force P: F ≡ (0, P), so M(s) = P (x_tip − x(s)) exactly (the
    // integrator keeps the linear invariant M + P x), to Newton's
    // tolerance 1e-10 EI/L (EI/L = 6.25 N·m).
    let p = s["found_load"].as_f64().unwrap();
    let x_tip = first.last().unwrap()[0];
    for v in &first {
        let hand = p * (x_tip - v[0]);
        assert!((v[3] - hand).abs() < 1e-9 * 6.25, "M {} vs {hand}", v[3]);
    }
    // Peak stress of the run, at the clamp: at least the t = 0 value
    // P x_tip c/I (c = 1.6 mm, I = 12.7 mm · (3.2 mm)³/12; N(0)/A adds
    // 2e-9 of it). Released, the higher modes of the loaded shape drift out
    // of phase and the root stress overshoots (measured 16 % at 0.04 s).
    let pk = &s["peak_stress"][0];
    assert_eq!(pk["link"], "rod");
    let i = 0.0127 * 0.0032f64.powi(3) / 12.0;
    let at_rest = p * x_tip * 0.0016 / i;
    let pa = pk["pa"].as_f64().unwrap();
    assert!(pa >= at_rest * (1.0 - 1e-9), "{pa} vs {at_rest} at t = 0");
    assert!(pa < 1.5 * at_rest, "{pa} vs {at_rest} at t = 0");
    assert_eq!(pk["u"], 0.0);

    for f in ["probe_tip.svg", "energy.svg", "snapshots.svg"] {
        assert_svg(&out.join(f));
    }
    let motion = assert_svg(&out.join("motion.svg"));
    assert!(motion.contains("<animate attributeName=\"points\""));
    let files: Vec<&str> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    for f in &files {
        assert!(out.join(f).is_file(), "{f} listed but missing");
    }
    assert!(files.contains(&"report.html"), "{files:?}");
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    // the summary's numbers, every plot inline, the scrubber
    assert!(page.contains("<tr><th>steps</th><td>5</td></tr>"));
    assert_eq!(
        page.matches("<figure><svg").count(),
        3,
        "probe, energy, snapshots"
    );
    assert!(page.contains("<input id=\"scrub\" type=\"range\""));
}

#[test]
fn report_of_a_2_s_run_of_every_shipped_mechanism_is_under_5_mb() {
    let dir = tempfile::tempdir().unwrap();
    let mut names: Vec<PathBuf> = std::fs::read_dir(mechanism(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mech"))
        .collect();
    names.sort();
    for file in names {
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.path().join(&stem);
        let o = run(&[file.to_str().unwrap(), "--duration", "2"], &out);
        // the four-bar's solver stops before 2 s (exit 3); its report is
        // written all the same
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{stem}: {}",
            text(&o.stderr)
        );
        let size = std::fs::metadata(out.join("report.html")).unwrap().len();
        assert!(size < 5 << 20, "{stem}: report.html is {size} bytes");
        // thinned frames, not thinned data: every row is in the CSV
        let s = read_json(&out.join("summary.json"));
        let (_, rows) = read_csv(&out.join("timeseries.csv"));
        assert_eq!(
            rows.len() as u64,
            s["steps"].as_u64().unwrap() + 1,
            "{stem}"
        );
    }
}

#[test]
fn default_folder_yaml_summary_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .current_dir(dir.path())
        .args(["run", mechanism("four_bar.mech").to_str().unwrap()])
        .args(["--duration", "0.02", "--nodes", "8"])
        .args([
            "--scheme",
            "gen-alpha:0.8",
            "--summary-format",
            "yaml",
            "--png",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = dir.path().join("out").join("four_bar");
    let y = std::fs::read_to_string(out.join("summary.yaml")).unwrap();
    let s: serde_json::Value = serde_saphyr::from_str(&y).unwrap();
    assert_eq!(s["status"], "completed");
    assert_eq!(s["settings"]["scheme"]["kind"], "gen-alpha");
    assert_eq!(s["settings"]["scheme"]["rho_inf"], 0.8);
    assert_eq!(s["overrides"]["scheme"]["kind"], "gen-alpha");
    assert!(!out.join("summary.json").exists());
    let (header, _) = read_csv(&out.join("timeseries.csv"));
    assert!(header.iter().any(|h| h == "mid.deflection"), "{header:?}");
    for f in ["probe_mid.png", "energy.png", "snapshots.png"] {
        let b = std::fs::read(out.join(f)).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{f}");
    }
}

#[test]
fn slider_crank_probes() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        &[
            mechanism("slider_crank.mech").to_str().unwrap(),
            "--duration",
            "0.02",
            "--nodes",
            "8",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let (header, rows) = read_csv(&dir.path().join("timeseries.csv"));
    for want in ["slider.x", "slider.y", "mid.deflection", "crank.angle"] {
        assert!(header.iter().any(|h| h == want), "{want} in {header:?}");
        assert_svg(
            &dir.path()
                .join(format!("probe_{}.svg", want.split('.').next().unwrap())),
        );
    }
    // Straight as assembled at t = 0: the slider sits at crank + conrod
    // lengths (152 + 304 mm) on the x axis.
    let k = header.iter().position(|h| h == "slider.x").unwrap();
    assert!(
        (rows[0][k] - 0.456).abs() < 1e-9,
        "slider.x(0) = {}",
        rows[0][k]
    );
}

#[test]
fn bad_file_exits_1_with_a_diagnostic() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(mechanism("steel_rod.mech")).unwrap();
    let bad = dir.path().join("broken.mech");
    std::fs::write(&bad, format!("{good}\nlink @@@ {{\n")).unwrap();
    let out = dir.path().join("o");
    let o = run(&[bad.to_str().unwrap()], &out);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("broken.mech"), "{err}");
    assert!(err.contains("@@@"), "the snippet shows the error: {err}");
    assert!(!out.join("timeseries.csv").exists());
}

#[test]
fn usage_and_io_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        &[dir.path().join("none.mech").to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("none.mech"));
    let o = run(
        &[mechanism("steel_rod.mech").to_str().unwrap(), "--dt", "-1"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    let o = run(
        &[
            mechanism("steel_rod.mech").to_str().unwrap(),
            "--scheme",
            "euler",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    // The output folder is a file: cannot be created.
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let o = run(&[mechanism("steel_rod.mech").to_str().unwrap()], &file);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("a_file"), "{err}");
}

/// The slider-crank with its torque replaced by a kick: the paper's ramp
/// until 0.03 s, then 50 N·m — 100× what bends the soft crank
/// (EI ≈ 0.49 N·m², so M/EI ≈ 100 /m on a 0.152 m link). With 5 ms steps
/// the first six steps' predictors are good (≤ 2 Newton iterations), and
/// step 6 (t = 0.03 s) cannot converge within 3.
fn kicked_slider_crank(dir: &Path) -> PathBuf {
    let s = std::fs::read_to_string(mechanism("slider_crank.mech")).unwrap();
    let i = s
        .find("input M = torque on crank at O")
        .expect("the torque input");
    let j = i + s[i..].find("}\n").unwrap() + 2;
    let kicked = format!(
        "{}input M = torque on crank at O = piecewise(t [s]) [N*m] {{\n    0 <= t < 0.03 : 0.02t\n    0.03 <= t : 50\n}}\n{}",
        &s[..i],
        &s[j..]
    );
    let path = dir.join("kicked.mech");
    std::fs::write(&path, kicked).unwrap();
    path
}

#[test]
fn solver_failure_keeps_partial_results_and_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let file = kicked_slider_crank(dir.path());
    let out = dir.path().join("o");
    let o = run(
        &[
            file.to_str().unwrap(),
            "--max-iterations",
            "3",
            "--duration",
            "0.1",
        ],
        &out,
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    // The message names the time, the step, the largest residual with its
    // declaration in the source, and what to try.
    assert!(err.contains("the solver failed at t = "), "{err}");
    assert!(err.contains("(step 6)"), "{err}");
    assert!(err.contains("largest residual"), "{err}");
    assert!(err.contains("kicked.mech:"), "source location: {err}");
    assert!(err.contains("help:"), "{err}");
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["status"], "failed");
    let f = &s["failure"];
    assert_eq!(f["step"], 6, "{f}");
    assert!(f["reason"].as_str().unwrap().len() > 5);
    assert!(f["worst_residual"].is_string(), "{f}");
    assert!(
        f["location"].as_str().unwrap().contains("kicked.mech:"),
        "{f}"
    );
    assert!(!f["hint"].as_str().unwrap().is_empty());
    assert_eq!(s["steps"], 5);
    // Rows up to the failing step are kept: t = 0, 0.005, …, 0.025.
    let (_, rows) = read_csv(&out.join("timeseries.csv"));
    assert_eq!(rows.len(), 6, "one row per completed step and t = 0");
    assert!((rows[5][0] - 0.025).abs() < 1e-12);
    assert!(f["t"].as_f64().unwrap() > rows[5][0]);
    for p in [
        "energy.svg",
        "snapshots.svg",
        "motion.svg",
        "probe_slider.svg",
    ] {
        assert_svg(&out.join(p));
    }
}

#[cfg(unix)]
#[test]
fn ctrl_c_writes_what_exists_and_exits_130() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let mut child = bin()
        .arg("run")
        .arg(mechanism("slider_crank.mech"))
        // Tiny steps: the run is far from done (and far from any trouble in
        // simulated time, < 0.1 s) when the signal comes.
        .args(["--duration", "1000", "--dt", "1e-5", "-o"])
        .arg(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Long enough to be past checking (milliseconds), early enough that the
    // run is far from done.
    std::thread::sleep(Duration::from_millis(500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("cmech did not stop within 60 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted at t = "), "{err}");
    let s = read_json(&dir.path().join("summary.json"));
    assert_eq!(s["status"], "interrupted");
    let (_, rows) = read_csv(&dir.path().join("timeseries.csv"));
    assert!(!rows.is_empty());
    let t_end = rows.last().unwrap()[0];
    assert!(t_end < 1000.0, "stopped early, at t = {t_end}");
    assert_eq!(s["t_end_s"].as_f64().unwrap().to_bits(), t_end.to_bits());
}

#[test]
fn every_shipped_mechanism_runs_briefly_with_valid_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let mut names: Vec<PathBuf> = std::fs::read_dir(mechanism(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mech"))
        .collect();
    names.sort();
    assert!(names.len() >= 3, "{names:?}");
    for file in names {
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.path().join(&stem);
        let o = run(&[file.to_str().unwrap(), "--duration", "0.02"], &out);
        assert_eq!(o.status.code(), Some(0), "{stem}: {}", text(&o.stderr));
        let s = read_json(&out.join("summary.json"));
        let (header, rows) = read_csv(&out.join("timeseries.csv"));
        let steps = s["steps"].as_u64().unwrap() as usize;
        assert!(steps >= 1, "{stem}");
        assert_eq!(rows.len(), steps + 1, "{stem}");
        // Unique column names, and the summary lists each with its unit.
        let mut sorted = header.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), header.len(), "{stem}: {header:?}");
        assert_eq!(s["columns"].as_array().unwrap().len(), header.len());
        // Every probe of the file has a plot (`probe name = ...` lines).
        let src = std::fs::read_to_string(&file).unwrap();
        for line in src.lines() {
            if let Some(rest) = line.trim_start().strip_prefix("probe ") {
                let name = rest.split('=').next().unwrap().trim();
                if name == "energy" {
                    continue; // the energy columns are plotted in energy.svg
                }
                assert_svg(&out.join(format!("probe_{name}.svg")));
                assert!(
                    header.iter().any(|h| h.starts_with(&format!("{name}."))),
                    "{stem}: {name} in {header:?}"
                );
            }
        }
        for f in ["energy.svg", "snapshots.svg", "motion.svg"] {
            assert_svg(&out.join(f));
        }
    }
}

#[test]
fn estimate_error_writes_estimates_that_track_the_true_error() {
    // Slider-crank, 0.6 s (the torque ramp and plateau) at 10 ms: the
    // estimate from one extra run at 5 ms must be within a factor 3 of
    // the true max-over-time error against a 1.25 ms run (for a second-
    // order scheme in its asymptotic range the ratio is near 1).
    let dir = tempfile::tempdir().unwrap();
    let sc = mechanism("slider_crank.mech");
    let args = |dt: &'static str| {
        [
            sc.to_str().unwrap().to_string(),
            "--duration".into(),
            "0.6".into(),
            "--dt".into(),
            dt.into(),
        ]
    };
    let a = args("0.01");
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let mut with_estimate = a.clone();
    with_estimate.push("--estimate-error");
    let o = run(&with_estimate, dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("crank.angle"),
        "{}",
        text(&o.stderr)
    );
    let est = read_json(&dir.path().join("error_estimate.json"));
    assert_eq!(est["order"].as_f64(), Some(2.0));
    let cols = est["columns"].as_array().unwrap();
    let estimate = cols
        .iter()
        .find(|c| c["column"] == "crank.angle")
        .and_then(|c| c["abs"].as_f64())
        .unwrap();
    // report.html carries the same numbers in its error section
    let page = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(page.contains("Time-discretisation error (order 2, from a run at Δt/2)"));
    assert!(!page.contains("not estimated"));
    assert!(page.contains(&format!("<td>crank.angle</td><td>{estimate:.3e} rad</td>")));

    let fine_dir = tempfile::tempdir().unwrap();
    let f = args("0.00125");
    let f: Vec<&str> = f.iter().map(String::as_str).collect();
    let o = run(&f, fine_dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let (h, coarse) = read_csv(&dir.path().join("timeseries.csv"));
    let (_, fine) = read_csv(&fine_dir.path().join("timeseries.csv"));
    let k = h.iter().position(|c| c == "crank.angle").unwrap();
    let truth = coarse
        .iter()
        .enumerate()
        .map(|(i, row)| (row[k] - fine[8 * i][k]).abs())
        .fold(0.0f64, f64::max);
    let ratio = estimate / truth;
    assert!(
        (1.0 / 3.0..=3.0).contains(&ratio),
        "estimate {estimate:.3e} vs true error {truth:.3e}"
    );
}
