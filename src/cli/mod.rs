//! Argument parsing and dispatch (clap derive); one file per subcommand.
//!
//! Exit codes: 0 success (warnings allowed); 1 the model has errors;
//! 2 usage, I/O or internal error; 3 the solver failed; 130 interrupted.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

// Hook (issue 18): shadows std's print macros in every subcommand below.
#[macro_use]
pub(crate) mod pipe;
pub(crate) mod advise;
pub(crate) mod check;
pub(crate) mod compile;
pub(crate) mod modes;
pub(crate) mod run;
pub(crate) mod static_path;
pub(crate) mod study;
pub(crate) mod sweep;

/// Loads material libraries relative to the `.mech` file (shared by the
/// subcommands).
pub(crate) use check::FsLoader;

/// Install the Ctrl-C handler of a long-running subcommand: the first
/// Ctrl-C sets the returned flag (the caller stops and writes what exists),
/// a second quits at once with 130. `unsaved` says, in a warning, what is
/// lost if the handler cannot be installed.
pub(crate) fn stop_on_ctrl_c(unsaved: &str) -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let installed = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    if let Err(e) = installed {
        eprintln!("warning: {unsaved} ({e})");
    }
    stop
}

/// Compiler and simulator for planar mechanisms with highly compliant links.
#[derive(Debug, Parser)]
#[command(name = "cmech", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Check `.mech` files and report every problem.
    Check(check::CheckArgs),
    /// Show the shooting problem: unknowns and residuals.
    Compile(compile::CompileArgs),
    /// Simulate a mechanism and write results.
    Run(run::RunArgs),
    /// Natural frequencies and mode shapes about the initial state, or
    /// (`--buckling`) the critical load factors of its preload.
    Modes(modes::ModesArgs),
    /// Trace the file's equilibrium path (`path { ... }`): force–deflection,
    /// limit points, bifurcations.
    Static(static_path::StaticArgs),
    /// Measure error against cost over a ladder of settings.
    Study(study::StudyArgs),
    /// Which effects does the scene need? Toggle each, compare, recommend.
    Advise(advise::AdviseArgs),
    /// Run a grid of parameter values (or one shard of it) concurrently.
    Sweep(sweep::SweepArgs),
    /// Join the `sweep.csv` of shards into one table.
    Merge(sweep::MergeArgs),
}

/// Parse arguments and run the subcommand.
pub(crate) fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Check(a) => check::execute(&a),
        Command::Compile(a) => compile::execute(&a),
        Command::Run(a) => run::execute(&a),
        Command::Modes(a) => modes::execute(&a),
        Command::Static(a) => static_path::execute(&a),
        Command::Study(a) => study::execute(&a),
        Command::Advise(a) => advise::execute(&a),
        Command::Sweep(a) => sweep::execute(&a),
        Command::Merge(a) => sweep::merge(&a),
    }
}

/// Write `dir/name` through `f`, buffered; an error names the file.
pub(crate) fn write_file(
    dir: &std::path::Path,
    name: &str,
    f: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), String> {
    use std::io::Write;
    let p = dir.join(name);
    let file = std::fs::File::create(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let mut w = std::io::BufWriter::new(file);
    f(&mut w)
        .and_then(|_| w.flush())
        .map_err(|e| format!("{}: {e}", p.display()))
}

/// The output folder `out`, or `out/<file stem>/`, created; exit code 2
/// (said on stderr) if it cannot be.
pub(crate) fn out_dir(
    out: Option<&std::path::Path>,
    file: &std::path::Path,
) -> Result<std::path::PathBuf, ExitCode> {
    let dir = out.map_or_else(
        || {
            let stem = file
                .file_stem()
                .map_or("out".into(), |s| s.to_string_lossy().into_owned());
            std::path::PathBuf::from("out").join(stem)
        },
        std::path::Path::to_path_buf,
    );
    match std::fs::create_dir_all(&dir) {
        Ok(()) => Ok(dir),
        Err(e) => {
            eprintln!("error: cannot create `{}`: {e}", dir.display());
            Err(ExitCode::from(2))
        }
    }
}
