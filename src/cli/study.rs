//! `cmech study`.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cmech study`.
#[derive(Debug, Args)]
pub(crate) struct StudyArgs {
    /// The `.mech` file(s).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
}

/// Run the subcommand.
pub(crate) fn execute(_args: &StudyArgs) -> ExitCode {
    eprintln!("cmech study: not implemented yet");
    ExitCode::from(2)
}
