//! `cmech run`: check a `.mech` file, apply command-line overrides, simulate,
//! and write the results into a folder.
//!
//! Files (names are a contract): `timeseries.csv`, `shapes.csv`,
//! `summary.json` (or `summary.yaml`), `probe_<name>.svg` per probe,
//! `energy.svg`, `snapshots.svg`, `motion.svg` (SMIL animation),
//! `report.html` (all of it on one page), and with `--png` also a `.png`
//! of every static plot. Results computed before a solver failure or
//! Ctrl-C are always written.
//!
//! This module is the dispatch: read and check the file, apply the
//! overrides (`args`), call [`cmech::analysis::transient::run`] with a
//! progress observer (`progress`), hand the result to the writers
//! (`files`) and report on the terminal (`words`, `diagnostics`).
//! These modules are the only ones of `cmech run` that touch the file system.

use crate::cli::FsLoader;
use clap::{Args, ValueEnum};
use cmech::analysis::failure::{SetupError, SimFailure};
use cmech::analysis::transient::{self, Observer, RunOptions, SimResult};
use cmech::check::ParamSet;
use cmech::model::{Mechanism, Origin, Scheme, Theory};
use cmech::output::summary::{self, Overrides, Summary};
use cmech::output::table;
use cmech::{Checked, SourceFile};
use indicatif::{ProgressBar, ProgressStyle};
use miette::{Diagnostic, LabeledSpan, NamedSource, SourceSpan};
use std::fs::File;
use std::io::{self, BufWriter, IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

mod args;
mod diagnostics;
mod files;
mod progress;
mod words;

#[cfg(test)]
use args::*;
pub(crate) use args::{
    apply_overrides, auto_shapes_every, positive_seconds, RunArgs, SummaryFormat,
};
use diagnostics::*;
use files::*;
pub(crate) use files::{write_all, OutDir};
use progress::*;
use words::*;

/// An energy gain above this fraction of the energy scale (see
/// `cmech::output::Energies::balance_gain`) is reported as a warning.
const ENERGY_GAIN_WARNING: f64 = 1e-2;

/// Run the subcommand.
pub(crate) fn execute(args: &RunArgs) -> ExitCode {
    // Installed first, so that Ctrl-C at any point is ours to handle.
    let stop = crate::cli::stop_on_ctrl_c("Ctrl-C will not save partial results");
    let path = &args.file;
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", path.display());
            return ExitCode::from(2);
        }
    };
    let src = SourceFile::new(path.display().to_string(), text);
    let mut sets = Vec::new();
    for s in &args.set {
        match s
            .split_once('=')
            .ok_or_else(|| format!("`--set {s}`: write NAME=VALUE, e.g. `--set t=0.25mm`"))
            .and_then(|(n, v)| ParamSet::parse(n.trim(), v))
        {
            Ok(p) => sets.push(p),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    let Checked {
        model: mut mech,
        spans,
        warnings,
    } = match cmech::check::check_with(&src, &FsLoader::for_file(path), &sets) {
        Ok(c) => c,
        Err(diags) => {
            if diags.items.is_empty() {
                eprintln!("error: `{}` could not be checked", src.name);
            } else {
                crate::cli::check::render(diags);
            }
            return ExitCode::from(1);
        }
    };
    if let Some(w) = warnings {
        if !w.items.is_empty() {
            crate::cli::check::render(w);
        }
    }
    let overrides = apply_overrides(&mut mech, args);

    let dir = match &args.out {
        Some(d) => d.clone(),
        None => {
            let stem = path
                .file_stem()
                .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
            Path::new("out").join(stem)
        }
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create `{}`: {e}", dir.display());
        return ExitCode::from(2);
    }

    if stop.load(Ordering::Relaxed) {
        eprintln!("interrupted before the run started; nothing was written");
        return ExitCode::from(130);
    }
    let opts = RunOptions {
        // resampled shapes need a frame at every step
        shapes_every: Some(args.output_every.map_or_else(
            || {
                args.shapes_every
                    .map_or_else(|| auto_shapes_every(&mech.sim), |k| k as usize)
            },
            |_| 1,
        )),
    };
    let mut progress = Progress::new(stop.clone());
    let started = Instant::now();
    let outcome = match mech.sim.accuracy {
        None => transient::run(&mech, &opts, &mut progress).map(|r| (r, None)),
        Some(rel) => cmech::analysis::accuracy::run(&mech, rel, &opts, &mut progress)
            .map(|a| (a.result, Some((a.report, a.grid)))),
    };
    let wall = started.elapsed().as_secs_f64();
    progress.finish();

    let (mut res, accuracy) = match outcome {
        Ok(res) => res,
        Err(e) => {
            report(setup_report(&e, &mech, &src, &spans));
            return ExitCode::from(1);
        }
    };
    if let Some(every) = args.output_every {
        res = cmech::analysis::resample::resample(&res, every);
    }

    // Column names must be unique in the CSV header.
    cmech::output::drop_duplicate_columns(&mut res);
    let failure_span = res
        .failure
        .as_ref()
        .and_then(|f| f.origin)
        .and_then(|o| spans.span(o));
    let location = failure_span.map(|s| {
        let (l, c) = line_col(&src.text, s.offset());
        format!("{}:{l}:{c}", src.name)
    });
    let mut summary = Summary::new(&res, &mech, &src.name, overrides, wall, location);
    let accuracy = accuracy.map(|(a, grid)| {
        summary.step_statistics = Some(a.steps);
        // the grid the output run used (the accuracy run chooses it)
        summary.settings.grid = grid;
        summary.accuracy = Some(a.clone());
        a
    });
    let balance = summary.energy_balance_error;
    let mut out = OutDir {
        dir: dir.clone(),
        files: Vec::new(),
    };
    if let Err(WriteError { path, err }) = write_all(
        &mut out,
        &res,
        &mech,
        args.png,
        args.summary_format,
        summary,
    ) {
        eprintln!("error: cannot write `{}`: {err}", path.display());
        return ExitCode::from(2);
    }

    if let Some(a) = &accuracy {
        let path = dir.join("error_estimate.json");
        let written = File::create(&path)
            .map_err(|e| e.to_string())
            .and_then(|f| {
                serde_json::to_writer_pretty(BufWriter::new(f), a).map_err(|e| e.to_string())
            });
        if let Err(e) = written {
            eprintln!("error: cannot write `{}`: {e}", path.display());
            return ExitCode::from(2);
        }
        for line in accuracy_lines(a) {
            eprintln!("{line}");
        }
    }
    let t_end = res.times.last().copied().unwrap_or(0.0);
    let balance = balance.map_or("n/a".to_string(), |e| format!("{e:.2e}"));
    eprintln!(
        "wrote {} files to {} ({} steps to t = {} s in {wall:.2} s; energy balance error {balance})",
        out.files.len(),
        dir.display(),
        res.stats.steps,
        secs(t_end),
    );
    for line in peak_stress_lines(&res, &mech) {
        eprintln!("{line}");
    }

    if let Some(gain) =
        cmech::output::energy_balance_gain(&res).filter(|g| *g > ENERGY_GAIN_WARNING)
    {
        eprintln!(
            "warning: the energy balance rose by {gain:.2e} of the energy scale: \
             energy was created numerically, so the motion is not trustworthy; \
             try more nodes, a smaller step, or generalized_alpha(rho_inf = 0.8) \
             (docs/energy-growth.md)"
        );
    }
    if let Some(f) = &res.failure {
        report(failure_report(f, &mech, &src, failure_span, t_end, &dir));
        return ExitCode::from(3);
    }
    if res.interrupted || stop.load(Ordering::Relaxed) {
        eprintln!(
            "interrupted at t = {} s; partial results were written to {}",
            secs(t_end),
            dir.display()
        );
        return ExitCode::from(130);
    }
    if args.estimate_error {
        return estimate_error(&mech, &res, &dir, stop);
    }
    ExitCode::SUCCESS
}

/// `--estimate-error`: one extra run at Δt/2, `error_estimate.json`, and a
/// line per probe column on stderr.
fn estimate_error(
    mech: &Mechanism,
    res: &SimResult,
    dir: &Path,
    stop: Arc<AtomicBool>,
) -> ExitCode {
    let mut progress = Progress::new(stop);
    let outcome = cmech::analysis::study::estimate_error_with(mech, res, &mut progress);
    progress.finish();
    let est = match outcome {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: the half-step run for the error estimate could not start: {e}");
            return ExitCode::from(3);
        }
    };
    let path = dir.join("error_estimate.json");
    let written = std::fs::File::create(&path)
        .map_err(|e| e.to_string())
        .and_then(|f| {
            serde_json::to_writer_pretty(std::io::BufWriter::new(f), &est)
                .map_err(|e| e.to_string())
        });
    if let Err(e) = written {
        eprintln!("error: cannot write `{}`: {e}", path.display());
        return ExitCode::from(2);
    }
    let page = dir.join("report.html");
    let filled = std::fs::read_to_string(&page)
        .ok()
        .and_then(|h| cmech::output::run_report::with_error_estimate(&h, &est));
    if let Some(Err(e)) = filled.map(|h| std::fs::write(&page, h)) {
        eprintln!("error: cannot write `{}`: {e}", page.display());
        return ExitCode::from(2);
    }
    eprintln!(
        "estimated time-discretisation error (order {}, from a run at Δt/2):",
        est.order
    );
    for c in &est.columns {
        eprintln!(
            "  {:<24} {:>10.3e} {:<4} ({:.2e} of its peak, largest at t = {} s)",
            c.column,
            c.abs,
            c.unit,
            c.rel,
            secs(c.at)
        );
    }
    if let Some(f) = &est.extra_failure {
        eprintln!("  note: the half-step run stopped early ({f}); the estimate covers the times it reached");
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    #[test]
    fn stresses_print_with_a_prefix_and_the_probed_links_only() {
        assert_eq!(super::pascals(360_437_208.2), "360.4 MPa");
        assert_eq!(super::pascals(1.2e9), "1.200 GPa");
        assert_eq!(super::pascals(45_600.0), "45.60 kPa");
        assert_eq!(super::pascals(12.0), "12.00 Pa");
        let mut m = mechanism();
        let mut res = result();
        let peak = |link: &str| cmech::analysis::transient::PeakStress {
            link: link.into(),
            pa: 2.5e8,
            t: 0.5,
            u: 0.0,
        };
        res.peak_stress = vec![peak("rod"), peak("other")];
        assert!(
            super::peak_stress_lines(&res, &m).is_empty(),
            "no stress probe"
        );
        m.probes.push(cmech::model::Probe {
            name: "s".into(),
            kind: cmech::model::ProbeKind::Stress(cmech::model::LinkId(0)),
        });
        assert_eq!(
            super::peak_stress_lines(&res, &m),
            ["peak stress in `rod`: 250.0 MPa at t = 0.5 s, u = 0.000"]
        );
    }

    use super::*;

    #[test]
    fn schemes_parse() {
        assert_eq!(
            parse_scheme("newmark:0.5,0.5"),
            Ok(Scheme::Newmark { a1: 0.5, a2: 0.5 })
        );
        assert_eq!(
            parse_scheme("newmark:1/2, 1/2"),
            Ok(Scheme::Newmark { a1: 0.5, a2: 0.5 })
        );
        assert_eq!(
            parse_scheme("newmark"),
            Ok(Scheme::Newmark { a1: 0.5, a2: 0.5 })
        );
        assert_eq!(
            parse_scheme("gen-alpha:0.8"),
            Ok(Scheme::GeneralizedAlpha { rho_inf: 0.8 })
        );
        assert!(parse_scheme("gen-alpha:1.5").is_err());
        assert_eq!(parse_scheme("energy-momentum"), Ok(Scheme::EnergyMomentum));
        assert!(parse_scheme("gen-alpha").is_err());
        assert!(parse_scheme("newmark:0.5").is_err());
        assert!(parse_scheme("euler").is_err());
        assert!(parse_scheme("newmark:x,1").is_err());
    }

    #[test]
    fn seconds_parse() {
        assert_eq!(positive_seconds("0.01"), Ok(0.01));
        assert_eq!(positive_seconds("2 s"), Ok(2.0));
        assert_eq!(positive_seconds("5ms"), Ok(5e-3));
        assert_eq!(positive_seconds("250 us"), Ok(2.5e-4));
        assert!(positive_seconds("5 kg").is_err());
        assert!(positive_seconds("0").is_err());
        assert!(positive_seconds("-1").is_err());
        assert!(positive_seconds("inf").is_err());
    }

    #[test]
    fn line_and_column() {
        let t = "ab\ncd\nef";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 4), (2, 2));
        assert_eq!(line_col(t, 100), (3, 3));
    }

    #[test]
    fn about_200_frames() {
        let mut s = cmech::model::SimSettings {
            duration: 2.0,
            step: 0.001,
            scheme: Scheme::Newmark { a1: 0.5, a2: 0.5 },
            nodes: 40,
            newton_tol: 1e-10,
            max_iterations: 30,
            integrator: Default::default(),
            accuracy: None,
            defect: cmech::model::defect_default(),
        };
        assert_eq!(auto_shapes_every(&s), 10);
        s.step = 0.05;
        assert_eq!(auto_shapes_every(&s), 1);
    }

    fn mechanism() -> Mechanism {
        let json = r#"{
            "name": "rod", "title": "Test rod",
            "links": [{
                "name": "rod", "length": 1.0, "youngs_modulus": 2e11,
                "shear_modulus": 8e10, "density": 7850.0, "area": 1e-4,
                "second_moment": 1e-9, "shear_factor": 0.8333,
                "fidelity": {"theory": "Timoshenko", "extensible": true, "rotary_inertia": true},
                "damping": 0.0, "placement": {"start": [0.0, 0.0], "angle": 0.0},
                "nodes": null, "segments": null
            }],
            "joints": [], "loads": [], "gravity": [0.0, 0.0],
            "initial": "Straight",
            "sim": {
                "duration": 0.02, "step": 0.01, "scheme": {"Newmark": {"a1": 0.5, "a2": 0.5}},
                "nodes": 4, "newton_tol": 1e-10, "max_iterations": 30
            },
            "probes": []
        }"#;
        serde_json::from_str(json).unwrap()
    }

    fn result() -> SimResult {
        use cmech::analysis::failure::SimFailure;
        use cmech::analysis::transient::{Column, ShapeFrame, SimStats};
        let cols = [
            "tip.x",
            "tip.y",
            "energy.kinetic",
            "energy.strain",
            "energy.work",
            "energy.dissipated",
        ];
        let frame = |t: f64, y: f64| ShapeFrame {
            t,
            links: vec![vec![[0.0, 0.0], [0.5, y / 2.0], [1.0, y]]],
            resultants: Vec::new(),
            rates: Vec::new(),
        };
        SimResult {
            columns: cols
                .iter()
                .map(|n| Column {
                    name: (*n).into(),
                    unit: if n.starts_with("energy") { "J" } else { "m" },
                })
                .collect(),
            times: vec![0.0, 0.01],
            rows: vec![
                vec![1.0, 0.1, 0.0, 1.0, 0.0, 0.0],
                vec![0.99, 0.05, 0.5, 0.5, 0.0, 0.0],
            ],
            rates: Vec::new(),
            shapes: vec![frame(0.0, 0.1), frame(0.01, 0.05)],
            found_load: None,
            stats: SimStats {
                steps: 1,
                newton_iterations: 3,
                max_newton_per_step: 3,
                residual_evaluations: 9,
            },
            failure: Some(SimFailure {
                t: 0.02,
                step: 2,
                reason: "Newton did not converge within the iteration limit".into(),
                iterations: 30,
                residual_norm: 0.5,
                worst_residual: Some("link rod: moment balance".into()),
                origin: None,
                hint: "try a smaller step".into(),
            }),
            interrupted: false,
            peak_stress: Vec::new(),
        }
    }

    #[test]
    fn writes_every_file_of_a_partial_run() {
        let dir = tempfile::tempdir().unwrap();
        let mech = mechanism();
        let res = result();
        let summary = Summary::new(&res, &mech, "rod.mech", Overrides::default(), 0.1, None);
        let mut out = OutDir {
            dir: dir.path().to_path_buf(),
            files: Vec::new(),
        };
        assert!(write_all(&mut out, &res, &mech, true, SummaryFormat::Yaml, summary).is_ok());
        let want = [
            "timeseries.csv",
            "shapes.csv",
            "probe_tip.svg",
            "probe_tip.png",
            "energy.svg",
            "energy.png",
            "snapshots.svg",
            "snapshots.png",
            "motion.svg",
            "report.html",
            "summary.yaml",
        ];
        assert_eq!(out.files, want);
        for f in want {
            assert!(dir.path().join(f).is_file(), "{f}");
        }
        let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
        assert_eq!(csv.lines().count(), 3);
        let yaml = std::fs::read_to_string(dir.path().join("summary.yaml")).unwrap();
        let v: serde_json::Value = serde_saphyr::from_str(&yaml).unwrap();
        assert_eq!(v["status"], "failed");
        assert_eq!(v["failure"]["step"], 2);
        assert_eq!(v["files"].as_array().unwrap().len(), want.len());
    }

    #[test]
    fn overrides_reach_the_model() {
        let mut m = mechanism();
        // a rigid link keeps its own count under --nodes
        let mut rigid = m.links[0].clone();
        rigid.name = "rigid".into();
        rigid.fidelity.theory = Theory::Rigid;
        m.links.push(rigid);
        let args = RunArgs {
            file: "x.mech".into(),
            out: None,
            duration: Some(0.5),
            dt: Some(1e-3),
            nodes: Some(12),
            scheme: Some(Scheme::GeneralizedAlpha { rho_inf: 0.8 }),
            integrator: Some(IntegratorArg::Collocation),
            max_iterations: Some(5),
            shapes_every: None,
            png: false,
            set: Vec::new(),
            estimate_error: false,
            accuracy: None,
            output_every: None,
            summary_format: SummaryFormat::Json,
        };
        let o = apply_overrides(&mut m, &args);
        assert_eq!(m.sim.duration.to_bits(), 0.5f64.to_bits());
        assert_eq!(m.sim.step.to_bits(), 1e-3f64.to_bits());
        assert_eq!(m.sim.nodes, 12);
        assert_eq!(m.links[0].nodes, Some(12));
        assert_eq!(m.links[1].nodes, None);
        assert_eq!(m.sim.scheme, Scheme::GeneralizedAlpha { rho_inf: 0.8 });
        assert_eq!(m.sim.max_iterations, 5);
        assert_eq!(m.sim.integrator, cmech::model::Integrator::Collocation);
        assert_eq!(o.nodes, Some(12));
        assert_eq!(o.duration_s, Some(0.5));
        assert_eq!(o.integrator, Some(cmech::model::Integrator::Collocation));
    }

    #[test]
    fn failure_report_names_time_step_residual_span_and_hint() {
        let text = "mechanism rod\nlink rod { length = 1 m }\n";
        let src = SourceFile::new("rod.mech", text);
        let mech = mechanism();
        let f = result().failure.unwrap();
        let span: SourceSpan = (14..39).into();
        let d = failure_report(&f, &mech, &src, Some(span), 0.01, Path::new("out/rod"));
        let mut out = String::new();
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(200)
            .render_report(&mut out, &d)
            .unwrap();
        for want in [
            "t = 0.02 s",
            "step 2",
            "link rod: moment balance",
            "link rod { length = 1 m }",
            "rod.mech:2:1",
            "try a smaller step",
            "results up to t = 0.01 s were written to out/rod",
        ] {
            assert!(out.contains(want), "missing `{want}` in\n{out}");
        }
    }

    #[test]
    fn setup_report_labels_every_origin() {
        let text = "mechanism rod\nlink rod { length = 1 m }\nsimulate { step = 0 s }\n";
        let src = SourceFile::new("rod.mech", text);
        let spans = cmech::check::SpanTable {
            links: vec![(14..39).into()],
            simulate: Some((40..63).into()),
            ..Default::default()
        };
        let e = cmech::analysis::failure::SetupError {
            message: "the time step must be positive".into(),
            origins: vec![Origin::Simulate, Origin::Link(cmech::model::LinkId(0))],
            hint: "set `step`".into(),
        };
        let d = setup_report(&e, &mechanism(), &src, &spans);
        let mut out = String::new();
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(200)
            .render_report(&mut out, &d)
            .unwrap();
        for want in [
            "cannot set up `rod` for solving: the time step must be positive",
            "the `simulate` block",
            "link `rod`",
            "simulate { step = 0 s }",
            "set `step`",
        ] {
            assert!(out.contains(want), "missing `{want}` in\n{out}");
        }
    }
}
