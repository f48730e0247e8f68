//! `cmech advise`: which effects does the scene need? Runs the file's model
//! with each link's effects toggled (and the numerics refined), prints the
//! table, writes `advice.json` and `report.html` and, with `--write`, the
//! recommended model as a `.mech` file (the original text with only the
//! changed settings edited).
//!
//! The numbers come from [`cmech::analysis::advise`]; this module reads the
//! file and the clock, prints and writes.

use clap::Args;
use cmech::analysis::advise::{self, AdviseError, Options};
use cmech::syntax::edit::{set_link_properties, LinkSetting};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `cmech advise`.
#[derive(Debug, Args)]
pub(crate) struct AdviseArgs {
    /// The `.mech` file.
    pub(crate) file: PathBuf,
    /// Relative change below which an effect is negligible.
    #[arg(long, value_name = "REL", default_value_t = 1e-2)]
    pub(crate) accuracy: f64,
    /// Output folder [default: out/<file stem>/].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Runs at a time [default: the number of cores].
    #[arg(long, value_name = "N")]
    pub(crate) jobs: Option<usize>,
    /// Simulated duration, overriding the file's (a quicker advice).
    #[arg(long, value_name = "SECONDS")]
    pub(crate) duration: Option<f64>,
    /// Run every variant to the end (exact changes, no lower bounds; more
    /// cost).
    #[arg(long)]
    pub(crate) full: bool,
    /// Write the recommended model as a `.mech` file.
    #[arg(long, value_name = "FILE")]
    pub(crate) write: Option<PathBuf>,
}

/// Run the subcommand.
pub(crate) fn execute(args: &AdviseArgs) -> ExitCode {
    ExitCode::from(advise_file(args))
}

fn advise_file(args: &AdviseArgs) -> u8 {
    if !(args.accuracy.is_finite() && args.accuracy > 0.0) {
        eprintln!("error: --accuracy must be a positive number (e.g. 1e-2)");
        return 2;
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            eprintln!("error: --duration must be a positive number of seconds");
            return 2;
        }
    }
    if args.jobs == Some(0) {
        eprintln!("error: --jobs must be at least 1");
        return 2;
    }
    let checked = match crate::cli::check::load_checked(&args.file) {
        Ok(c) => c,
        Err(e) => return e.exit_code(),
    };
    let mut m = checked.model;
    if let Some(d) = args.duration {
        m.sim.duration = d;
    }
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    eprintln!(
        "cmech advise: {} ({} s simulated, {jobs} at a time)",
        args.file.display(),
        m.sim.duration
    );
    let start = Instant::now();
    let clock = move || start.elapsed().as_secs_f64();
    let opts = Options {
        accuracy: args.accuracy,
        jobs,
        full: args.full,
    };
    let a = match advise::advise(&m, &opts, &clock) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            if let AdviseError::Failed(f) = &e {
                eprintln!("  hint: {}", f.hint);
            }
            return 3;
        }
    };
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", advise::to_table(&a));
    let dir = args.out.clone().unwrap_or_else(|| {
        Path::new("out").join(
            args.file
                .file_stem()
                .map_or("advise".into(), |s| s.to_os_string()),
        )
    });
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create `{}`: {e}", dir.display());
        return 2;
    }
    let path = dir.join("advice.json");
    let body = match serde_json::to_string_pretty(&a) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot encode the advice: {e}");
            return 2;
        }
    };
    if let Err(e) = std::fs::write(&path, body + "\n") {
        eprintln!("error: cannot write `{}`: {e}", path.display());
        return 2;
    }
    let title = format!("{}: model advice", m.name);
    let page = cmech::output::advise_report::advise_report(
        &a,
        &title,
        &args.file.display().to_string(),
        m.sim.duration,
    );
    let report = dir.join("report.html");
    let written = page.html().and_then(|h| std::fs::write(&report, h));
    if let Err(e) = written {
        eprintln!("error: cannot write `{}`: {e}", report.display());
        return 2;
    }
    let _ = writeln!(out, "wrote {} and report.html", path.display());
    if let Some(target) = &args.write {
        let text = match std::fs::read_to_string(&args.file) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: cannot read {}: {e}", args.file.display());
                return 2;
            }
        };
        let edits: Vec<LinkSetting> = a
            .recommended
            .edits
            .iter()
            .map(|e| LinkSetting {
                link: e.link.clone(),
                key: e.key.into(),
                value: e.to.into(),
            })
            .collect();
        let new = match set_link_properties(&text, &edits) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: cannot edit {}: {e}", args.file.display());
                return 2;
            }
        };
        if let Err(e) = std::fs::write(target, new) {
            eprintln!("error: cannot write `{}`: {e}", target.display());
            return 2;
        }
        let _ = writeln!(
            out,
            "wrote the recommended model to {} ({} setting(s) changed{})",
            target.display(),
            edits.len(),
            if a.recommended.verified {
                ""
            } else {
                "; NOT verified, see the note above"
            }
        );
    }
    0
}
