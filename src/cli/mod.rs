//! Argument parsing and dispatch (clap derive); one file per subcommand.
//!
//! Exit codes: 0 success (warnings allowed); 1 the model has errors;
//! 2 usage, I/O or internal error; 3 the solver failed; 130 interrupted.

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub(crate) mod check;
pub(crate) mod compile;
pub(crate) mod run;
pub(crate) mod study;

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
    /// Measure error against cost over a ladder of settings.
    Study(study::StudyArgs),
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
        Command::Study(a) => study::execute(&a),
    }
}

/// Loads material libraries named in a `.mech` file from the file system,
/// relative to the folder of that file.
#[derive(Debug, Clone)]
pub(crate) struct FsLoader {
    /// Folder of the `.mech` file.
    pub(crate) base: PathBuf,
}

impl FsLoader {
    /// A loader for libraries named in the `.mech` file at `mech_file`.
    pub(crate) fn for_file(mech_file: &Path) -> Self {
        let base = mech_file
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        FsLoader { base }
    }
}

impl cmech::check::LibraryLoader for FsLoader {
    fn load(&self, name: &str) -> Result<String, String> {
        let path = self.base.join(name);
        std::fs::read_to_string(&path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))
    }
}
