//! `cmech compile FILE [--format table|json|yaml]`: the shooting problem a
//! mechanism compiles to — every unknown and residual with its kind, its
//! scale and the declaration it came from.
//!
//! Exit codes: 0 printed; 1 the model has errors or cannot be compiled;
//! 2 usage or I/O error.

use super::check::load_checked;
use clap::{Args, ValueEnum};
use cmech::check::Checked;
use cmech::model::{Initial, Mechanism, Origin};
use cmech::numerics::scheme::SchemeParams;
use cmech::shooting::{Entry, Layout};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Format {
    /// Aligned text table.
    Table,
    /// JSON object with `unknowns` and `residuals` arrays.
    Json,
    /// The same object as YAML.
    Yaml,
}

/// Arguments of `cmech compile`.
#[derive(Debug, Args)]
pub(crate) struct CompileArgs {
    /// The `.mech` file(s).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub(crate) format: Format,
}

/// Where an entry came from, for the output.
#[derive(Debug, Serialize)]
struct Source {
    /// `link rod`, `joint C`, `load M`, `initial`, …
    declaration: String,
    /// 1-based line and column of the declaration, when known.
    line: Option<usize>,
    column: Option<usize>,
    /// Byte offset and length of the declaration.
    offset: Option<usize>,
    len: Option<usize>,
}

#[derive(Debug, Serialize)]
struct Row {
    index: usize,
    name: String,
    kind: &'static str,
    /// SI value of one scaled unit.
    scale: f64,
    source: Source,
}

#[derive(Debug, Serialize)]
struct LinkRow {
    name: String,
    segments: usize,
    intervals: usize,
    /// `rk4` or `collocation`.
    integrator: &'static str,
}

#[derive(Debug, Serialize)]
struct Compiled {
    file: String,
    mechanism: String,
    links: Vec<LinkRow>,
    unknowns: Vec<Row>,
    residuals: Vec<Row>,
}

fn declaration(m: &Mechanism, o: Origin) -> String {
    match o {
        Origin::Link(id) => format!("link {}", m.links.get(id.index()).map_or("?", |l| &l.name)),
        Origin::Joint(id) => format!(
            "joint {}",
            m.joints.get(id.index()).map_or("?", |j| &j.name)
        ),
        Origin::Load(i) => format!("load #{i}"),
        Origin::Probe(i) => format!("probe {}", m.probes.get(i).map_or("?", |p| &p.name)),
        Origin::Initial => "initial".into(),
        Origin::Simulate => "simulate".into(),
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |p| before.len() - p - 1)
        + 1;
    (line, col)
}

fn rows(entries: &[Entry], checked: &Checked, text: &str) -> Vec<Row> {
    entries
        .iter()
        .enumerate()
        .map(|(index, e)| {
            let span = checked.spans.span(e.origin);
            let (line, column) = match span {
                Some(s) => {
                    let (l, c) = line_col(text, s.offset());
                    (Some(l), Some(c))
                }
                None => (None, None),
            };
            Row {
                index,
                name: e.name.clone(),
                kind: e.kind,
                scale: e.scale,
                source: Source {
                    declaration: declaration(&checked.model, e.origin),
                    line,
                    column,
                    offset: span.map(|s| s.offset()),
                    len: span.map(|s| s.len()),
                },
            }
        })
        .collect()
}

fn compile_one(path: &Path, format: Format) -> Result<String, u8> {
    let checked = load_checked(path).map_err(|e| e.exit_code())?;
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let m = &checked.model;
    let params = SchemeParams::from_scheme(&m.sim.scheme);
    let c = params.step(m.sim.step, 0.0).c();
    // segments sized as the run sizes them (for the finest halved sub-step)
    let c_seg = cmech::analysis::transient::engine::segment_c(&params, m.sim.step);
    // the static layout when a target is searched: the dynamic one plus the
    // found load and the target residual
    let with_find = matches!(m.initial, Initial::Static { find: Some(_), .. });
    let lay = match Layout::with_segment_c(m, c, c_seg, with_find) {
        Ok(l) => l,
        Err(e) => {
            let names: Vec<String> = e.origins.iter().map(|o| declaration(m, *o)).collect();
            eprintln!(
                "cmech compile: {}: {} ({})",
                path.display(),
                e.message,
                names.join(", ")
            );
            return Err(1);
        }
    };
    let out = Compiled {
        file: path.display().to_string(),
        mechanism: m.name.clone(),
        links: lay
            .links
            .iter()
            .map(|p| LinkRow {
                name: p.name.clone(),
                segments: p.segments,
                intervals: p.intervals(),
                integrator: if p.collocation { "collocation" } else { "rk4" },
            })
            .collect(),
        unknowns: rows(&lay.unknowns, &checked, &text),
        residuals: rows(&lay.residuals, &checked, &text),
    };
    match format {
        Format::Json => serde_json::to_string_pretty(&out).map_err(|e| {
            eprintln!("cmech compile: {e}");
            2
        }),
        Format::Yaml => serde_saphyr::to_string(&out).map_err(|e| {
            eprintln!("cmech compile: {e}");
            2
        }),
        Format::Table => Ok(table(&out)),
    }
}

fn table(c: &Compiled) -> String {
    let mut s = format!(
        "{}: mechanism `{}`: {} unknowns, {} residuals\n",
        c.file,
        c.mechanism,
        c.unknowns.len(),
        c.residuals.len()
    );
    for l in &c.links {
        s.push_str(&format!(
            "  link {}: {} segment(s), {} {} intervals\n",
            l.name, l.segments, l.intervals, l.integrator
        ));
    }
    for (title, rows) in [("unknowns", &c.unknowns), ("residuals", &c.residuals)] {
        s.push_str(&format!("\n{title}:\n"));
        let w = rows
            .iter()
            .map(|r| r.name.chars().count())
            .max()
            .unwrap_or(4);
        for r in rows.iter() {
            let at = match (r.source.line, r.source.column) {
                (Some(l), Some(col)) => format!(" ({l}:{col})"),
                _ => String::new(),
            };
            s.push_str(&format!(
                "  {:>4}  {:<w$}  {:<16} scale {:>10.3e}  from {}{}\n",
                r.index,
                r.name,
                r.kind,
                r.scale,
                r.source.declaration,
                at,
                w = w
            ));
        }
    }
    s
}

/// Run the subcommand.
pub(crate) fn execute(args: &CompileArgs) -> ExitCode {
    use std::io::Write;
    let mut code = 0u8;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for f in &args.files {
        match compile_one(f, args.format) {
            Ok(text) => {
                if let Err(e) = writeln!(out, "{text}") {
                    // a closed pipe (`| head`) is not an error
                    if e.kind() == std::io::ErrorKind::BrokenPipe {
                        return ExitCode::from(code);
                    }
                    eprintln!("cmech compile: {e}");
                    return ExitCode::from(2);
                }
            }
            Err(c) => code = code.max(c),
        }
    }
    ExitCode::from(code)
}
