//! `cmech compile`.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cmech compile`.
#[derive(Debug, Args)]
pub(crate) struct CompileArgs {
    /// The `.mech` file(s).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
}

/// Run the subcommand.
pub(crate) fn execute(_args: &CompileArgs) -> ExitCode {
    eprintln!("cmech compile: not implemented yet");
    ExitCode::from(2)
}
