//! `cmech check`: parse and check `.mech` files, render every diagnostic.
//!
//! Exit codes: 0 clean (warnings allowed), 1 a file has errors, 2 usage or
//! I/O error (an unreadable file wins over model errors).

use clap::Args;
use cmech::check::{check, Checked, LibraryLoader};
use cmech::diag::Diagnostics;
use cmech::SourceFile;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `cmech check`.
#[derive(Debug, Args)]
pub(crate) struct CheckArgs {
    /// The `.mech` file(s).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
}

/// Loads YAML material libraries relative to the `.mech` file's folder.
#[derive(Debug, Clone)]
pub(crate) struct FsLoader {
    /// Folder of the `.mech` file.
    pub(crate) dir: PathBuf,
}

impl FsLoader {
    /// A loader for libraries named by the file at `mech_path`.
    pub(crate) fn for_file(mech_path: &Path) -> Self {
        FsLoader {
            dir: mech_path
                .parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        }
    }
}

impl LibraryLoader for FsLoader {
    fn load(&self, name: &str) -> Result<String, String> {
        let path = self.dir.join(name);
        std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Why a file could not be turned into a checked model.
#[derive(Debug)]
pub(crate) enum LoadError {
    /// The file could not be read (message already printed). Exit 2.
    Io,
    /// The model has errors (diagnostics already printed). Exit 1.
    Invalid,
}

impl LoadError {
    /// The exit code for this failure.
    pub(crate) fn exit_code(&self) -> u8 {
        match self {
            LoadError::Io => 2,
            LoadError::Invalid => 1,
        }
    }
}

/// Print diagnostics (errors and warnings) to stderr.
pub(crate) fn render(d: Diagnostics) {
    eprintln!("{:?}", miette::Report::new(d));
}

/// Read, parse and check one file, printing its diagnostics to stderr.
pub(crate) fn load_checked(path: &Path) -> Result<Checked, LoadError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("cmech: cannot read {}: {e}", path.display());
            return Err(LoadError::Io);
        }
    };
    let src = SourceFile::new(path.display().to_string(), text);
    match check(&src, &FsLoader::for_file(path)) {
        Ok(mut c) => {
            if let Some(w) = c.warnings.take() {
                render(w.clone());
                c.warnings = Some(w);
            }
            Ok(c)
        }
        Err(d) => {
            render(d);
            Err(LoadError::Invalid)
        }
    }
}

/// Run the subcommand.
pub(crate) fn execute(args: &CheckArgs) -> ExitCode {
    let mut worst = 0u8;
    for f in &args.files {
        match load_checked(f) {
            Ok(c) => {
                let n = c.warnings.as_ref().map_or(0, |w| w.items.len());
                let m = &c.model;
                let warn = if n > 0 {
                    format!(", {n} warning(s)")
                } else {
                    String::new()
                };
                println!(
                    "{}: ok — mechanism `{}`: {} link(s), {} joint(s), {} load(s), {} probe(s){warn}",
                    f.display(),
                    m.name,
                    m.links.len(),
                    m.joints.len(),
                    m.loads.len(),
                    m.probes.len()
                );
            }
            Err(e) => worst = worst.max(e.exit_code()),
        }
    }
    ExitCode::from(worst)
}
