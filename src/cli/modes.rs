//! `cmech modes FILE [-n N] [-o DIR] [--buckling]`: natural frequencies
//! and mode shapes about the file's initial state (preloads held), or the
//! critical load factors of its preload.
//!
//! Files (names are a contract): `modes.csv` (`mode,omega,frequency,
//! period`), `mode_shapes.csv`, `mode_<k>.svg`; with `--buckling`
//! `buckling.csv` (`mode,load_factor,error`), `buckling_shapes.csv`,
//! `buckling_<k>.svg`; and `report.html`, the table and every drawing on
//! one self-contained page.
//!
//! Exit codes: 0 written; 1 the model has errors; 2 usage or I/O; 3 the
//! analysis failed (the initial state or the eigenproblem).

use super::check::{load_checked, LoadError};
use super::write_file;
use clap::Args;
use cmech::analysis::modes::{self as stability, AnalysisError, ModeCount, Shape};
use cmech::check::Checked;
use cmech::output::figure;
use cmech::output::mechanism::Snapshots;
use cmech::output::report::{Body, Report};
use cmech::output::{ground_marks, modes as writers};
use miette::{Diagnostic, LabeledSpan};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `cmech modes`.
#[derive(Debug, Args)]
pub(crate) struct ModesArgs {
    /// The `.mech` file.
    pub(crate) file: PathBuf,
    /// Number of modes (or load factors).
    #[arg(short = 'n', long = "count", default_value_t = 6, value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) count: u32,
    /// Output folder [default: out/<file stem>/].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Critical load factors of the initial preload instead of frequencies.
    #[arg(long)]
    pub(crate) buckling: bool,
}

/// An analysis that could not run, at its declaration.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{message}")]
#[diagnostic(code(cmech::modes::failed))]
struct Failed {
    message: String,
    #[source_code]
    src: miette::NamedSource<std::sync::Arc<str>>,
    #[label(collection)]
    spans: Vec<LabeledSpan>,
    #[help]
    help: Option<String>,
}

fn failed(e: &AnalysisError, c: &Checked, path: &Path) -> Failed {
    let (origins, hint) = match e {
        AnalysisError::Setup(s) => (s.origins.clone(), s.hint.clone()),
        AnalysisError::Initial(f) => (f.origin.into_iter().collect(), f.hint.clone()),
        AnalysisError::Analysis { hint, .. } => (Vec::new(), hint.clone()),
    };
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let spans = origins
        .iter()
        .filter_map(|&o| c.spans.span(o))
        .map(|s| LabeledSpan::new_with_span(Some("here".into()), s))
        .collect();
    Failed {
        message: format!("`{}`: {e}", c.model.name),
        src: miette::NamedSource::new(path.display().to_string(), text.into()),
        spans,
        help: (!hint.is_empty()).then_some(hint),
    }
}

/// Fraction of the mechanism's size the largest displacement of a drawn
/// shape is scaled to.
const DRAWN_AMPLITUDE: f64 = 0.1;

/// The legend of a drawn shape's frames: the mode named (`name`, e.g.
/// `mode 2, 310.13 Hz`) and each frame's amplitude.
fn frame_labels(name: &str, frames: &[cmech::analysis::transient::ShapeFrame]) -> Vec<String> {
    frames
        .iter()
        .map(|f| {
            let pct = f.t * DRAWN_AMPLITUDE * 100.0;
            if pct == 0.0 {
                format!("{name}: at rest")
            } else {
                format!("{name}: {pct:+.0} %")
            }
        })
        .collect()
}

/// Draw each shape to `<prefix>_<k>.svg`; returns `(file name, svg)` of
/// each, for the page. `names` name each mode (and its frequency or
/// factor) in the title and the legend.
fn drawings(
    dir: &Path,
    prefix: &str,
    c: &Checked,
    shapes: &[&Shape],
    names: &[String],
) -> Result<Vec<(String, String)>, String> {
    let ground = ground_marks(&c.model);
    let mut svgs = Vec::new();
    for (k, (s, name)) in shapes.iter().zip(names).enumerate() {
        let frames = writers::shape_frames(s, DRAWN_AMPLITUDE);
        let labels = frame_labels(name, &frames);
        let title = format!(
            "{name} (shape at ±{:.0} % of the size)",
            DRAWN_AMPLITUDE * 100.0
        );
        let fig = Snapshots {
            frames: &frames,
            ground: &ground,
            max_frames: frames.len(),
            title: &title,
            labels: Some(&labels),
        };
        let name = format!("{prefix}_{}.svg", k + 1);
        let svg = figure::svg_string(&fig).map_err(|e| format!("{name}: {e}"))?;
        write_file(dir, &name, |w| w.write_all(svg.as_bytes()))?;
        svgs.push((name, svg));
    }
    Ok(svgs)
}

/// `report.html`: the table and every shape drawing on one page.
fn page(
    dir: &Path,
    c: &Checked,
    file: &Path,
    what: &str,
    table: Body,
    svgs: Vec<(String, String)>,
) -> Result<(), String> {
    let title = c
        .model
        .title
        .clone()
        .unwrap_or_else(|| c.model.name.clone());
    let mut r = Report::new(&title, &file.display().to_string(), what).section(
        "results",
        if what == "buckling" {
            "Critical load factors of the preload"
        } else {
            "Natural modes about the initial state (preloads held)"
        },
        table,
    );
    for (name, svg) in svgs {
        r = r.plot(&name, svg);
    }
    let html = r.html().map_err(|e| format!("report.html: {e}"))?;
    write_file(dir, "report.html", |w| w.write_all(html.as_bytes()))
}

/// The eigenvalue counts, one line per grid, then any warning.
fn print_counts(counts: &[ModeCount], what: &str, warnings: &[String]) {
    for c in counts {
        println!(
            "  count on {} intervals: {} eigenvalue(s) with {what} in ({:.3e}, {:.3e}), {} found ({} Krylov vectors, {} start vector(s))",
            c.intervals, c.counted, c.span[0], c.span[1], c.found, c.krylov, c.seeds
        );
    }
    for w in warnings {
        println!("  warning: {w}");
    }
}

/// Run the subcommand.
pub(crate) fn execute(args: &ModesArgs) -> ExitCode {
    let c = match load_checked(&args.file) {
        Ok(c) => c,
        Err(LoadError::Io) => return ExitCode::from(2),
        Err(LoadError::Invalid) => return ExitCode::from(1),
    };
    let dir = match super::out_dir(args.out.as_deref(), &args.file) {
        Ok(d) => d,
        Err(code) => return code,
    };
    let n = args.count as usize;
    let written = if args.buckling {
        match stability::buckling(&c.model, n) {
            Ok(b) => {
                println!(
                    "critical load factors of the preload of `{}`:",
                    c.model.name
                );
                for (i, (f, e)) in b.factors.iter().zip(&b.errors).enumerate() {
                    println!("  {:>2}: {f:.9e}  (± {e:.1e})", i + 1);
                }
                print_counts(&b.counts, "load factor", &b.warnings);
                let shapes: Vec<&Shape> = b.shapes.iter().collect();
                let titles: Vec<String> = b
                    .factors
                    .iter()
                    .enumerate()
                    .map(|(i, f)| format!("buckling mode {}, load factor {f:.6}", i + 1))
                    .collect();
                write_file(&dir, "buckling.csv", |w| writers::write_buckling_csv(w, &b))
                    .and_then(|_| {
                        write_file(&dir, "buckling_shapes.csv", |w| {
                            writers::write_shapes_csv(w, &b.links, &shapes)
                        })
                    })
                    .and_then(|_| drawings(&dir, "buckling", &c, &shapes, &titles))
                    .and_then(|svgs| {
                        let rows = b
                            .factors
                            .iter()
                            .zip(&b.errors)
                            .enumerate()
                            .map(|(i, (f, e))| {
                                vec![(i + 1).to_string(), format!("{f:.9e}"), format!("{e:.1e}")]
                            })
                            .collect();
                        let header = ["mode", "load factor", "error"].map(String::from).to_vec();
                        page(
                            &dir,
                            &c,
                            &args.file,
                            "buckling",
                            Body::Table { header, rows },
                            svgs,
                        )
                    })
            }
            Err(e) => {
                eprintln!("{:?}", miette::Report::new(failed(&e, &c, &args.file)));
                return ExitCode::from(3);
            }
        }
    } else {
        match stability::modes(&c.model, n) {
            Ok(r) => {
                println!(
                    "natural modes of `{}` about its initial state:",
                    c.model.name
                );
                println!("  mode      omega [rad/s]   frequency [Hz]     period [s]");
                for (i, m) in r.modes.iter().enumerate() {
                    println!(
                        "  {:>4}  {:>16.9e}  {:>15.9e}  {:>13.9e}",
                        i + 1,
                        m.omega,
                        m.frequency,
                        m.period
                    );
                }
                if r.complex > 0 {
                    println!(
                        "  warning: {} complex eigenvalue(s) among these (not listed)",
                        r.complex
                    );
                }
                print_counts(&r.counts, "ω²", &r.warnings);
                let shapes: Vec<&Shape> = r.modes.iter().map(|m| &m.shape).collect();
                let titles: Vec<String> = r
                    .modes
                    .iter()
                    .enumerate()
                    .map(|(i, m)| format!("mode {}, {:.6} Hz", i + 1, m.frequency))
                    .collect();
                write_file(&dir, "modes.csv", |w| writers::write_modes_csv(w, &r))
                    .and_then(|_| {
                        write_file(&dir, "mode_shapes.csv", |w| {
                            writers::write_shapes_csv(w, &r.links, &shapes)
                        })
                    })
                    .and_then(|_| drawings(&dir, "mode", &c, &shapes, &titles))
                    .and_then(|svgs| {
                        let rows = r
                            .modes
                            .iter()
                            .enumerate()
                            .map(|(i, m)| {
                                vec![
                                    (i + 1).to_string(),
                                    format!("{:.9e}", m.omega),
                                    format!("{:.9e}", m.frequency),
                                    format!("{:.9e}", m.period),
                                ]
                            })
                            .collect();
                        let header = ["mode", "omega [rad/s]", "frequency [Hz]", "period [s]"]
                            .map(String::from)
                            .to_vec();
                        page(
                            &dir,
                            &c,
                            &args.file,
                            "modes",
                            Body::Table { header, rows },
                            svgs,
                        )
                    })
            }
            Err(e) => {
                eprintln!("{:?}", miette::Report::new(failed(&e, &c, &args.file)));
                return ExitCode::from(3);
            }
        }
    };
    match written {
        Ok(()) => {
            println!("wrote {}", dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: cannot write {e}");
            ExitCode::from(2)
        }
    }
}
