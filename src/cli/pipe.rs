//! Printing where a closed pipe is the end of output, not a panic.
//!
//! `cmech run FILE 2>&1 | head -2` closes the pipe while cmech still has a
//! diagnostic to write; std's `println!`/`eprintln!` panic on that write
//! (exit 101) instead of letting the command finish with its own exit code.
//! This module's `println!`, `print!`, `eprintln!` and `eprint!` shadow
//! std's for every subcommand (it is declared with `#[macro_use]` before
//! them in `cli/mod.rs`): a write that fails — a broken pipe, or any other
//! error on a stream there is nowhere left to report to — is dropped, so
//! output simply ends and the exit code stays the command's own.
//! Writers that hold a locked `stdout()` already ignore their errors.

use std::io::Write;

/// Write `args` to stdout; a failed write ends the output silently.
pub(crate) fn out(args: std::fmt::Arguments<'_>) {
    let _ = std::io::stdout().lock().write_fmt(args);
}

/// Write `args` to stderr; a failed write ends the output silently.
pub(crate) fn err(args: std::fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// `println!` that treats a closed stdout as the end of output.
macro_rules! println {
    () => {
        $crate::cli::pipe::out(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::cli::pipe::out(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` that treats a closed stdout as the end of output.
#[allow(unused_macros)]
macro_rules! print {
    ($($arg:tt)*) => {
        $crate::cli::pipe::out(format_args!($($arg)*))
    };
}

/// `eprintln!` that treats a closed stderr as the end of output.
macro_rules! eprintln {
    () => {
        $crate::cli::pipe::err(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::cli::pipe::err(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprint!` that treats a closed stderr as the end of output.
#[allow(unused_macros)]
macro_rules! eprint {
    ($($arg:tt)*) => {
        $crate::cli::pipe::err(format_args!($($arg)*))
    };
}
