//! The speed/accuracy study on the paper's rod: observed orders, the
//! reference, the Pareto front and the cheap error estimate.

use cmech::analysis::study::{self, Ladder, Setting};
use cmech::analysis::testing::{end, steel_rod};
use cmech::model::{End, Initial, Load, Profile, Scheme};

const GA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.9 };

/// A fake clock: each reading advances by the work done (residual
/// evaluations are not visible here, so one tick per call) — the study's
/// logic must not depend on real time.
fn ticking() -> impl FnMut() -> f64 {
    let mut t = 0.0;
    move || {
        t += 1.0;
        t
    }
}

/// The rod clamped straight at rest, driven by a smooth tip force
/// `F_y = 0.5 N · sin(2π · 3 Hz · t)` (no release at t = 0).
fn driven_rod(step: f64, duration: f64, nodes: u32) -> cmech::model::Mechanism {
    let mut m = steel_rod(step, duration, GA, nodes);
    m.initial = Initial::Straight;
    m.loads = vec![Load::Force {
        name: "F".into(),
        on: end(0, End::End),
        fx: Profile::Constant(0.0),
        fy: Profile::Sine {
            amplitude: 0.5,
            frequency: 3.0,
            phase: 0.0,
            offset: 0.0,
        },
    }];
    m
}

fn order(s: &study::Study, param: &str, col: &str) -> f64 {
    s.richardson
        .iter()
        .find(|r| r.parameter == param && r.column == col)
        .and_then(|r| r.order)
        .unwrap_or_else(|| panic!("no {param} order for {col}: {:?}", s.richardson))
}

#[test]
fn temporal_order_is_two_for_smooth_forcing() {
    // Newmark/generalized-α are second order: halving Δt divides the error
    // by ~4. 160 intervals keep the spatial error (and its Δt dependence
    // through the boundary layers) far below the temporal one. Measured
    // 1.70 (pre-asymptotic at 4/2/1 ms); a first-order defect gives ≤ 1.1.
    let m = driven_rod(4e-3, 0.2, 160);
    let base = Setting::of(&m);
    let settings = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&step| Setting { step, ..base })
        .collect();
    let s = study::study(&m, &Ladder { settings }, &mut ticking(), &mut |_, _| {}).expect("study");
    assert!(
        s.runs.iter().all(|r| r.failure.is_none()),
        "{}",
        study::to_table(&s)
    );
    let p = order(&s, "step", "tip.y");
    assert!(
        (1.5..2.5).contains(&p),
        "temporal order {p}\n{}",
        study::to_table(&s)
    );
    // the errors against the finest run shrink with the step
    let e: Vec<f64> = s.runs.iter().filter_map(|r| r.error).collect();
    assert_eq!(e.len(), 2);
    assert!(e[1] < e[0] / 3.0, "{e:?}");
}

#[test]
fn spatial_order_is_four_for_both_integrators() {
    // The paper's rod at a fixed Δt = 4 ms (growth λ ≈ 11, so RK4's
    // minimum is 4λ ≈ 46 intervals): 48, 96, 192 intervals over 2
    // segments; RK4 and Hermite–Simpson collocation give ~16× per halving.
    for integrator in [
        cmech::model::Integrator::Rk4,
        cmech::model::Integrator::Collocation,
    ] {
        spatial_order_is_four(integrator);
    }
}

fn spatial_order_is_four(integrator: cmech::model::Integrator) {
    let mut m = steel_rod(4e-3, 0.1, GA, 48);
    m.sim.integrator = integrator;
    let base = Setting {
        segments: Some(2),
        ..Setting::of(&m)
    };
    let settings = [48, 96, 192]
        .iter()
        .map(|&nodes| Setting { nodes, ..base })
        .collect();
    let s = study::study(&m, &Ladder { settings }, &mut ticking(), &mut |_, _| {}).expect("study");
    let used: Vec<usize> = s.runs.iter().map(|r| r.intervals_used).collect();
    assert_eq!(used, vec![48, 96, 192]);
    let p = order(&s, "nodes", "tip.y");
    assert!(
        (3.3..4.7).contains(&p),
        "{integrator:?}: spatial order {p}\n{}",
        study::to_table(&s)
    );
}

#[test]
fn quick_study_of_the_rod_finds_reference_front_and_writes_files() {
    let m = steel_rod(1e-2, 0.2, GA, 20);
    let ladder = Ladder::default_for(&m, true);
    assert_eq!(ladder.settings.len(), 5);
    let mut seen = 0;
    let s = study::study(&m, &ladder, &mut ticking(), &mut |_, _| seen += 1).expect("study");
    assert_eq!(seen, 5);
    // the finest step (2.5 ms, at the base 20 nodes) is the reference
    let r = &s.runs[s.reference];
    assert!(
        (r.setting.step - 2.5e-3).abs() < 1e-15 && r.setting.nodes == 20,
        "{r:?}"
    );
    assert!(r.is_reference && r.error.is_none());
    assert!(!s.pareto.is_empty());
    assert!(s.pareto.iter().all(|&i| s.runs[i].error.is_some()));
    for (i, run) in s.runs.iter().enumerate() {
        if i != s.reference {
            let e = run.error.expect("every run completes");
            assert!(e.is_finite() && e > 0.0 && e < 0.5, "{e}");
        }
    }
    let csv = study::to_csv(&s);
    assert_eq!(csv.lines().count(), 6);
    assert!(csv
        .lines()
        .next()
        .is_some_and(|h| h.contains("tip.y.rel_error")));
    let svg = cmech::output::pareto::svg(&s, "rod").unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("<circle") && svg.trim_end().ends_with("</svg>")
    );
    // cheapest within a loose tolerance exists, within an impossible one not
    assert!(s.cheapest(1.0).is_some());
    assert!(s.cheapest(0.0).is_none());
}

#[test]
fn cheap_error_estimate_matches_the_true_error() {
    // One extra run at Δt/2 and Richardson with p = 2, against the true
    // error from a run at Δt/8: within a factor 2 for a smooth problem.
    let m = driven_rod(2e-3, 0.2, 160);
    let (base, est) = study::estimate_error(&m).expect("estimate");
    assert!(base.failure.is_none() && est.extra_failure.is_none());
    let mut fine = m.clone();
    fine.sim.step = m.sim.step / 8.0;
    let r = cmech::analysis::transient::run(
        &fine,
        &cmech::analysis::transient::RunOptions::default(),
        &mut (),
    )
    .expect("run");
    let truth = study::column_errors(&base, &r);
    let k = est
        .columns
        .iter()
        .position(|c| c.column == "tip.y")
        .expect("tip.y");
    let (e, t) = (est.columns[k].abs, truth[k].expect("error").abs);
    assert!(e > 0.5 * t && e < 2.0 * t, "estimate {e} vs true {t}");
    assert!((est.order - 2.0).abs() < 1e-12);
}

#[test]
fn cmech_study_cli_writes_table_csv_and_svg() {
    // The subcommand end to end on the shipped rod, shortened: exit 0, the
    // table on stdout, `study.csv` with a header and one row per run (the
    // quick ladder has 5), and a Pareto SVG.
    let dir = std::env::temp_dir().join(format!("cmech-study-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args([
            "study",
            "mechanisms/steel_rod.mech",
            "--quick",
            "--duration",
            "0.05",
            "-o",
        ])
        .arg(&dir)
        .output()
        .expect("run cmech");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("reference") && stdout.contains("rel error"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.join("study.csv")).expect("study.csv");
    assert_eq!(csv.lines().count(), 6, "{csv}");
    let svg = std::fs::read_to_string(dir.join("study_pareto.svg")).expect("svg");
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    // report.html: the printed table and the plot inline
    let page = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
    assert!(page.contains("<tr><th>runs</th><td>5</td></tr>"), "{page}");
    assert!(page.contains("<pre>") && page.contains("rel error"));
    assert!(page.contains(&format!("<figure>{}", svg.trim_end())));
    let _ = std::fs::remove_dir_all(&dir);
}
