//! `cmech run`.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cmech run`.
#[derive(Debug, Args)]
pub(crate) struct RunArgs {
    /// The `.mech` file(s).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
}

/// Run the subcommand.
pub(crate) fn execute(_args: &RunArgs) -> ExitCode {
    eprintln!("cmech run: not implemented yet");
    ExitCode::from(2)
}
