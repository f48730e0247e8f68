//! `cmech check`.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cmech check`.
#[derive(Debug, Args)]
pub(crate) struct CheckArgs {
    /// The `.mech` file(s).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
}

/// Run the subcommand.
pub(crate) fn execute(_args: &CheckArgs) -> ExitCode {
    eprintln!("cmech check: not implemented yet");
    ExitCode::from(2)
}
