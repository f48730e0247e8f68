//! The `cmech` command line: reads files, renders diagnostics, writes
//! outputs, sets exit codes. Everything else lives in the library.
#![allow(clippy::print_stdout, clippy::print_stderr)]

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
