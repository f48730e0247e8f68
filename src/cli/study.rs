//! `cmech study`: run a mechanism over a ladder of settings, print the
//! table of error against wall time, write `study.csv`,
//! `study_pareto.svg` and `report.html`.
//!
//! The numbers come from [`cmech::analysis::study`]; this module only reads the file,
//! reads the clock, prints and writes.

use clap::Args;
use cmech::analysis::study::{self, Ladder, RunRecord};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `cmech study`.
#[derive(Debug, Args)]
pub(crate) struct StudyArgs {
    /// The `.mech` file(s).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
    /// A short ladder: one factor at a time around the file's settings
    /// (steps Δt, Δt/2, Δt/4; nodes n/2, n, 2n) instead of the full grid.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Output folder [default: out/<file stem>/].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Simulated duration, overriding the file's (a shorter study).
    #[arg(long, value_name = "SECONDS")]
    pub(crate) duration: Option<f64>,
    /// Relative error the recommendation aims at.
    #[arg(long, value_name = "REL", default_value_t = 1e-3)]
    pub(crate) tol: f64,
}

/// Run the subcommand.
pub(crate) fn execute(args: &StudyArgs) -> ExitCode {
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            eprintln!("error: --duration must be a positive number of seconds");
            return ExitCode::from(2);
        }
    }
    if !(args.tol.is_finite() && args.tol > 0.0) {
        eprintln!("error: --tol must be a positive number");
        return ExitCode::from(2);
    }
    let mut code = 0u8;
    for file in &args.files {
        let c = study_file(args, file);
        code = code.max(c);
    }
    ExitCode::from(code)
}

fn study_file(args: &StudyArgs, file: &Path) -> u8 {
    // the front end's reader: prints diagnostics (and warnings) itself
    let checked = match crate::cli::check::load_checked(file) {
        Ok(c) => c,
        Err(e) => return e.exit_code(),
    };
    let mut m = checked.model;
    if let Some(d) = args.duration {
        m.sim.duration = d;
    }
    let ladder = Ladder::default_for(&m, args.quick);
    let total = ladder.settings.len();
    eprintln!(
        "cmech study: {} ({} runs of {} s simulated)",
        file.display(),
        total,
        m.sim.duration
    );
    let start = Instant::now();
    let mut clock = move || start.elapsed().as_secs_f64();
    let mut progress = |i: usize, r: &RunRecord| {
        eprintln!(
            "  [{}/{total}] {}: {:.3} s{}",
            i + 1,
            r.setting.label(),
            r.wall,
            if r.failure.is_some() { " (failed)" } else { "" }
        );
    };
    let s = match study::study(&m, &ladder, &mut clock, &mut progress) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return 3;
        }
    };
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", study::to_table(&s));
    match s.cheapest(args.tol) {
        Some(r) => {
            let _ = writeln!(
                out,
                "cheapest run within {:.0e} relative error: {} ({:.4} s wall)",
                args.tol,
                r.setting.label(),
                r.wall
            );
        }
        None => {
            let _ = writeln!(
                out,
                "no run reached {:.0e} relative error against the reference",
                args.tol
            );
        }
    }
    let dir = args.out.clone().unwrap_or_else(|| {
        Path::new("out").join(
            file.file_stem()
                .map_or("study".into(), |s| s.to_os_string()),
        )
    });
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create `{}`: {e}", dir.display());
        return 2;
    }
    let title = format!("{}: error against wall time", m.name);
    let pareto = match cmech::output::pareto::svg(&s, &title) {
        Ok(svg) => svg,
        Err(e) => {
            eprintln!("error: cannot draw study_pareto.svg: {e}");
            return 2;
        }
    };
    let page = match study_report(args, file, &m, &s, &title, pareto.clone()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: cannot lay out report.html: {e}");
            return 2;
        }
    };
    for (name, body) in [
        ("study.csv", study::to_csv(&s)),
        ("study_pareto.svg", pareto),
        ("report.html", page),
    ] {
        let path = dir.join(name);
        if let Err(e) = std::fs::write(&path, body) {
            eprintln!("error: cannot write `{}`: {e}", path.display());
            return 2;
        }
    }
    let _ = writeln!(
        out,
        "wrote {}/study.csv, study_pareto.svg and report.html",
        dir.display()
    );
    0
}

/// The study's `report.html`: settings, the printed table, the
/// recommendation and the Pareto plot.
fn study_report(
    args: &StudyArgs,
    file: &Path,
    m: &cmech::model::Mechanism,
    s: &study::Study,
    title: &str,
    pareto: String,
) -> std::io::Result<String> {
    use cmech::output::report::{Body, Report};
    let cheapest = s.cheapest(args.tol).map_or_else(
        || {
            format!(
                "no run reached {:.0e} relative error against the reference",
                args.tol
            )
        },
        |r| format!("{} ({:.4} s wall)", r.setting.label(), r.wall),
    );
    let facts = vec![
        ("runs".to_string(), s.runs.len().to_string()),
        ("simulated duration".into(), format!("{} s", m.sim.duration)),
        ("target relative error".into(), format!("{:.0e}", args.tol)),
        ("cheapest run within it".into(), cheapest),
    ];
    let page = Report::new(title, &file.display().to_string(), "study")
        .section("settings", "Study", Body::Facts(facts))
        .section("runs", "Runs", Body::Pre(study::to_table(s)))
        .plot("study_pareto.svg", pareto);
    page.html()
}
