//! Accuracy-controlled runs (`--accuracy`, `simulate { accuracy }`): the
//! achieved error against converged fixed-step runs, determinism, the
//! extremes, and the CLI contract (summary, `error_estimate.json`,
//! `--output-every`, `--dt` unchanged).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers

use crate::common::{csv_times, load_shipped};
use cmech::analysis::transient::{RunOptions, SimResult};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mechanism(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("mechanisms")
        .join(name)
}

/// Run `name` for `duration` to `rel`; compare with a fixed-step run at a
/// quarter of the smallest adaptive step (at least `h_floor`); returns
/// The largest peak-relative error over the probe columns of `out`
/// against a fixed-step run of `reference` (its step the converged one).
fn true_error(reference: &cmech::model::Mechanism, out: &SimResult) -> f64 {
    let r = cmech::analysis::transient::run(reference, &RunOptions::default(), &mut ()).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let errs = cmech::analysis::study::column_errors(out, &r);
    cmech::analysis::study::probe_columns(&r)
        .into_iter()
        .map(|c| errs[c].map_or(f64::INFINITY, |e| e.rel))
        .fold(0.0, f64::max)
}

/// (estimated, true) largest relative errors over the probe columns.
fn achieved(name: &str, duration: f64, rel: f64, h_floor: f64) -> (f64, f64) {
    let m = load_shipped(name, duration);
    let run = cmech::analysis::accuracy::run(&m, rel, &RunOptions::default(), &mut ()).unwrap();
    assert!(run.result.failure.is_none(), "{:?}", run.result.failure);
    let mut mr = m.clone();
    mr.sim.step = (run.report.steps.smallest / 4.0).max(h_floor);
    let tru = true_error(&mr, &run.result);
    (run.report.achieved, tru)
}

/// The achieved error is within 2× of the request, and the stated
/// estimate is not optimistic by more than 2× (measured: estimate/true
/// 0.75–1.3 on these runs, BENCHMARKS.md).
fn assert_honest(name: &str, duration: f64, rel: f64, h_floor: f64) {
    let (est, tru) = achieved(name, duration, rel, h_floor);
    assert!(tru <= 2.0 * rel, "{name} at {rel}: true error {tru:.3e}");
    assert!(
        est >= 0.5 * tru,
        "{name} at {rel}: estimate {est:.3e} against true {tru:.3e}"
    );
}

#[test]
fn slider_crank_meets_1e_3_against_a_converged_run() {
    assert_honest("slider_crank.mech", 0.3, 1e-3, 1e-4);
}

/// The trapezoidal slider-crank at 1e-3 asks `τ ≈ 9e-8`; the one-step
/// Zienkiewicz–Xie estimate saw an unresolved mode's alternation of about
/// `6e-8 L` at any step from t ≈ 0.23 s and drove the steps to the minimum
/// (78 µs = `dt_max/64`, measured); the two-step estimate keeps them at the
/// finer run's cap (1.67 ms, measured over 1 s: 601 steps, 0 rejected).
#[test]
fn slider_crank_steps_stay_off_the_minimum_at_1e_3() {
    let m = load_shipped("slider_crank.mech", 0.4);
    let r = cmech::analysis::accuracy::run(&m, 1e-3, &RunOptions::default(), &mut ()).unwrap();
    assert!(r.result.failure.is_none(), "{:?}", r.result.failure);
    let s = r.report.steps;
    assert_eq!(s.at_minimum, 0, "{s:?}");
    assert!(s.smallest > m.sim.step / 8.0, "{s:?}");
    assert!(r.report.met, "{:?}", r.report);
}

#[test]
fn base_rotation_meets_3e_3_against_a_converged_run() {
    assert_honest("base_rotation.mech", 0.3, 3e-3, 1e-4);
}

#[test]
fn rod_meets_1e_2_against_a_converged_run() {
    // the release excites every mode: the reference needs small steps
    assert_honest("steel_rod.mech", 0.2, 1e-2, 1e-4);
}

/// The rod with a 20 ms largest step at 1e-3 over 0.2 s: the first pair's
/// runs hold every step at the minimum (20 ms / 64), so the pair is run
/// again with the minimum lowered 4× (the lowered finer run is held too,
/// the looser pair then decides); five runs, met, and the estimate holds
/// against a converged run (measured: runs of 640, 640, 1064, 2527 and
/// 364 steps; estimate 4.34e-4 against a true 4.24e-4).
#[test]
fn a_pair_held_at_the_minimum_is_rerun_with_it_lowered() {
    let mut m = load_shipped("steel_rod.mech", 0.2);
    m.sim.step = 0.02;
    let run = cmech::analysis::accuracy::run(&m, 1e-3, &RunOptions::default(), &mut ()).unwrap();
    assert!(run.result.failure.is_none(), "{:?}", run.result.failure);
    assert_eq!(run.report.runs, 5, "{:?}", run.report.run_steps);
    assert!(run.report.met, "{:?}", run.report);
    assert!(
        run.report.steps.smallest < 0.02 / 64.0 * 0.99,
        "{:?}",
        run.report.steps
    );
    let mut mr = m.clone();
    mr.sim.step = 4e-5;
    let tru = true_error(&mr, &run.result);
    let est = run.report.achieved;
    assert!(tru <= 2e-3, "true error {tru:.3e}");
    assert!(
        (0.5..=2.0).contains(&(est / tru)),
        "estimate {est:.3e} against true {tru:.3e}"
    );
}

/// Both blades flexible, the stage pushed by a ramp: the temporal pair
/// and the spatial check together (measured over 0.3 s: stated 9.5e-4,
/// of which the grid 7.9e-5, against a true 8.8e-4 from a 0.1 ms run).
#[test]
fn parallel_flexure_meets_1e_3_against_a_converged_run() {
    assert_honest("parallel_flexure.mech", 0.3, 1e-3, 1e-4);
}

#[test]
fn four_bar_meets_1e_2_against_a_converged_run() {
    assert_honest("four_bar.mech", 0.2, 1e-2, 1e-4);
}

#[test]
fn accuracy_runs_are_deterministic() {
    let m = load_shipped("slider_crank.mech", 0.1);
    let a = cmech::analysis::accuracy::run(&m, 1e-3, &RunOptions::default(), &mut ()).unwrap();
    let b = cmech::analysis::accuracy::run(&m, 1e-3, &RunOptions::default(), &mut ()).unwrap();
    let bits = |r: &cmech::analysis::transient::SimResult| -> Vec<u64> {
        r.times
            .iter()
            .chain(r.rows.iter().flatten())
            .map(|x| x.to_bits())
            .collect()
    };
    assert_eq!(bits(&a.result), bits(&b.result));
    assert_eq!(a.report, b.report);
}

#[test]
fn the_controller_rejects_and_varies_the_step() {
    // the released rod at 1e-2 over 0.3 s: measured 374 steps, 42
    // rejected, 0.40 … 1.08 ms
    let m = load_shipped("steel_rod.mech", 0.3);
    let r = cmech::analysis::accuracy::run(&m, 1e-2, &RunOptions::default(), &mut ()).unwrap();
    let s = r.report.steps;
    assert!(s.rejected > 0, "{s:?}");
    assert!(s.largest > 1.5 * s.smallest, "{s:?}");
    let t = &r.result.times;
    let (lo, hi) = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold((f64::INFINITY, 0.0f64), |(a, b), h| (a.min(h), b.max(h)));
    assert!((lo - s.smallest).abs() < 1e-15 && (hi - s.largest).abs() < 1e-15);
}

#[test]
fn piecewise_breakpoints_are_step_boundaries() {
    let m = load_shipped("base_rotation.mech", 1.2);
    assert_eq!(cmech::analysis::adaptive::breakpoints(&m), vec![1.0]);
    let r = cmech::analysis::accuracy::run(&m, 1e-2, &RunOptions::default(), &mut ()).unwrap();
    assert!(r.result.failure.is_none());
    assert!(
        r.result.times.contains(&1.0),
        "no step ends at the breakpoint"
    );
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cmech"))
}

fn run(args: &[&str], out: &Path) -> Output {
    let mut c = bin();
    c.arg("run").args(args).arg("-o").arg(out);
    c.output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn cli_accuracy_run_states_what_it_achieved() {
    let dir = tempfile::tempdir().unwrap();
    let file = mechanism("slider_crank.mech");
    let out = run(
        &[
            file.to_str().unwrap(),
            "--duration",
            "0.1",
            "--accuracy",
            "1e-3",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(
        err.contains("accuracy: requested 1.0e-3, achieved"),
        "{err}"
    );
    let s = json(&dir.path().join("summary.json"));
    let acc = &s["accuracy"];
    assert_eq!(acc["requested"], 1e-3);
    let achieved = acc["achieved"].as_f64().unwrap();
    assert!(achieved > 0.0 && achieved <= 1e-3, "{acc}");
    assert_eq!(acc["met"], true);
    assert!(acc["runs"].as_u64().unwrap() >= 2);
    assert!(acc["method"]
        .as_str()
        .unwrap()
        .contains("two adaptive runs"));
    let cols = acc["columns"].as_array().unwrap();
    assert!(cols.iter().any(|c| c["column"] == "crank.angle"), "{acc}");
    let st = &s["step_statistics"];
    assert!(st["accepted"].as_u64().unwrap() > 0);
    assert!(st["smallest"].as_f64().unwrap() <= st["largest"].as_f64().unwrap());
    let est = json(&dir.path().join("error_estimate.json"));
    assert_eq!(est["requested"], 1e-3);
    assert_eq!(est["achieved"], acc["achieved"]);
}

#[test]
fn cli_accuracy_extremes_finish_or_refuse_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let file = mechanism("slider_crank.mech");
    let f = file.to_str().unwrap();
    let loose = run(&[f, "--duration", "0.05", "--accuracy", "0.3"], dir.path());
    assert_eq!(loose.status.code(), Some(2));
    let err = text(&loose.stderr);
    assert!(
        err.contains("outside 1e-6 … 0.1") && err.contains("--dt"),
        "{err}"
    );
    let tight = run(&[f, "--duration", "0.05", "--accuracy", "1e-6"], dir.path());
    assert!(tight.status.success(), "{}", text(&tight.stderr));
    let s = json(&dir.path().join("summary.json"));
    // met, or the reason it was not stated
    let acc = &s["accuracy"];
    assert!(acc["met"] == true || acc["note"].is_string(), "{acc}");
}

#[test]
fn cli_accuracy_failure_below_the_minimum_step_names_the_time() {
    let dir = tempfile::tempdir().unwrap();
    let file = mechanism("slider_crank.mech");
    // one Newton iteration cannot converge on the condensed RK4 segments:
    // every step is rejected down to the minimum step, then the run fails
    // as a fixed-step run does (the collocation default's defect form
    // converges in one iteration once the step is small enough, 0.6 ms)
    let out = run(
        &[
            file.to_str().unwrap(),
            "--duration",
            "0.05",
            "--accuracy",
            "1e-2",
            "--max-iterations",
            "1",
            "--integrator",
            "rk4",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("the solver failed at t = "), "{err}");
    let s = json(&dir.path().join("summary.json"));
    assert_eq!(s["status"], "failed");
    assert!(s["failure"]["hint"].as_str().unwrap().contains("minimum"));
    assert!(dir.path().join("timeseries.csv").exists());
}

#[test]
fn cli_output_every_writes_uniform_rows() {
    let dir = tempfile::tempdir().unwrap();
    let file = mechanism("slider_crank.mech");
    let out = run(
        &[
            file.to_str().unwrap(),
            "--duration",
            "0.1",
            "--accuracy",
            "1e-3",
            "--output-every",
            "10ms",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let ts = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
    let t = csv_times(&ts);
    assert_eq!(t.len(), 11, "{t:?}");
    for (k, tk) in t.iter().enumerate() {
        assert!((tk - 0.01 * k as f64).abs() < 1e-12, "{t:?}");
    }
    let shapes = std::fs::read_to_string(dir.path().join("shapes.csv")).unwrap();
    let mut frames: Vec<&str> = shapes
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    frames.dedup();
    assert_eq!(frames.len(), 11);
}

#[test]
fn cli_dt_keeps_fixed_steps_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let plain = mechanism("slider_crank.mech");
    let text_in = std::fs::read_to_string(&plain).unwrap();
    let with = text_in.replacen("simulate {", "simulate {\n    accuracy = 1e-3", 1);
    assert_ne!(with, text_in);
    let acc_file = dir.path().join("slider_acc.mech");
    std::fs::write(&acc_file, with).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let args = ["--duration", "0.1", "--dt", "5ms"];
    let ra = run(&[&[plain.to_str().unwrap()], &args[..]].concat(), &a);
    let rb = run(&[&[acc_file.to_str().unwrap()], &args[..]].concat(), &b);
    assert!(ra.status.success() && rb.status.success());
    for f in ["timeseries.csv", "shapes.csv"] {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(x == y, "{f} differs");
    }
    let s = json(&b.join("summary.json"));
    assert!(s.get("accuracy").is_none() && s.get("step_statistics").is_none());
    assert!(!b.join("error_estimate.json").exists());
}

#[test]
fn simulate_accuracy_without_step_checks_and_bad_values_are_refused() {
    let base = std::fs::read_to_string(mechanism("slider_crank.mech")).unwrap();
    let start = base.find("simulate {").unwrap();
    let end = start + base[start..].find('}').unwrap();
    let with = |body: &str| {
        format!(
            "{}simulate {{\n{body}\n}}{}",
            &base[..start],
            &base[end + 1..]
        )
    };
    let ok = with("    duration = 1 s\n    accuracy = 1e-3");
    let src = cmech::SourceFile::new("a.mech", ok.as_str());
    let checked = cmech::check::check(&src, &cmech::check::NoLibraries)
        .unwrap_or_else(|_| panic!("should check"));
    assert_eq!(checked.model.sim.accuracy, Some(1e-3));
    assert!((checked.model.sim.step - 0.01).abs() < 1e-15);
    let bad = with("    duration = 1 s\n    accuracy = 0.5");
    let src = cmech::SourceFile::new("b.mech", bad.as_str());
    let Err(diags) = cmech::check::check(&src, &cmech::check::NoLibraries) else {
        panic!("accuracy 0.5 should be refused")
    };
    let msg = format!("{:?}", diags.items);
    assert!(msg.contains("outside"), "{msg}");
    // without either: step is still required
    let none = with("    duration = 1 s");
    let src = cmech::SourceFile::new("c.mech", none.as_str());
    assert!(cmech::check::check(&src, &cmech::check::NoLibraries).is_err());
}

/// The controller's dead band after a rejection (`Controller::hold`,
/// `hold_window`): on the released rod, whose highest modes make the plain
/// controller reject about 8 % of its steps, the band keeps steps instead
/// of chasing every proposal. Measured over 1 s at 1e-2 (BENCHMARKS.md):
/// 181 → 114 rejected, the true error 2.17e-3 → 1.72e-3. Here 0.5 s
/// (measured: 108 → 65 rejected, true error 1.29e-3 → 1.19e-3): fewer
/// rejections by at least a fifth, the error no larger than the plain
/// controller's bound 2e-3, the estimate not optimistic by more than 2×.
#[test]
fn the_dead_band_after_a_rejection_cuts_the_rods_rejections() {
    use cmech::analysis::accuracy::{run_with, Plan};
    let m = load_shipped("steel_rod.mech", 0.5);
    let opts = RunOptions::default();
    let band = Plan {
        spatial: false,
        ..Plan::default()
    };
    let mut plain = band;
    plain.controller.hold = [1.0, 1.0];
    let with = run_with(&m, 1e-2, &band, &opts, &mut ()).unwrap();
    let without = run_with(&m, 1e-2, &plain, &opts, &mut ()).unwrap();
    let (rb, rp) = (with.report.steps.rejected, without.report.steps.rejected);
    assert!(
        (rb as f64) < 0.8 * rp as f64,
        "rejected {rb} with the band, {rp} without"
    );
    let mut mr = m.clone();
    mr.sim.step = 5e-5;
    let tru = true_error(&mr, &with.result);
    assert!(tru <= 2e-3, "true error {tru:.3e} with the band");
    assert!(
        with.report.achieved >= 0.5 * tru,
        "estimate {:.3e} against true {tru:.3e}",
        with.report.achieved
    );
}
