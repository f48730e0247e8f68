//! `cmech static FILE [-o DIR]`: the file's equilibrium path (`path { ...
//! }`), traced by pseudo-arclength continuation from its initial state.
//!
//! Files (names are a contract): `path.csv` (the path parameter, every
//! probe component, the drive's reaction, `energy.strain`, `arc`,
//! `point` = `limit`/`bifurcation`/empty), `path_shapes.csv`,
//! `force_deflection.svg`, `path_snapshots.svg`, `summary.json` and
//! `report.html`.
//!
//! Exit codes: 0 written; 1 the model has errors (or declares no path);
//! 2 usage or I/O; 3 the path stopped early (what it reached is written).

use super::check::{load_checked, LoadError};
use super::write_file;
use clap::Args;
use cmech::analysis::path::trace;
use cmech::output::figure;
use cmech::output::mechanism::Snapshots;
use cmech::output::path as writers;
use cmech::output::report::{Body, Report};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `cmech static`.
#[derive(Debug, Args)]
pub(crate) struct StaticArgs {
    /// The `.mech` file (with a `path { ... }` block).
    pub(crate) file: PathBuf,
    /// Output folder [default: out/<file stem>/].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
}

/// Run the subcommand.
pub(crate) fn execute(args: &StaticArgs) -> ExitCode {
    let c = match load_checked(&args.file) {
        Ok(c) => c,
        Err(LoadError::Io) => return ExitCode::from(2),
        Err(LoadError::Invalid) => return ExitCode::from(1),
    };
    if c.model.path.is_none() {
        eprintln!(
            "error: `{}` declares no equilibrium path\n  help: add e.g. `path {{ drive LINK.end.y from 0 mm to 5 mm }}` (see README: What `cmech static` writes)",
            args.file.display()
        );
        return ExitCode::from(1);
    }
    let dir = match super::out_dir(args.out.as_deref(), &args.file) {
        Ok(d) => d,
        Err(code) => return code,
    };
    let clock = std::time::Instant::now();
    let r = match trace(&c.model) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: `{}`: {} ({})", c.model.name, e.message, e.hint);
            return ExitCode::from(3);
        }
    };
    let wall = clock.elapsed().as_secs_f64();
    let m = &c.model;
    let links: Vec<String> = m.links.iter().map(|l| l.name.clone()).collect();
    let title = m.title.clone().unwrap_or_else(|| m.name.clone());
    let summary = writers::PathSummary::of(&r, &m.name, args.file.display().to_string(), wall);
    println!(
        "equilibrium path of `{}`: {} points{}",
        m.name,
        r.points.len(),
        if r.switched {
            ", switched to the secondary branch"
        } else {
            ""
        }
    );
    for s in &summary.special {
        match s.reaction {
            Some(f) => println!(
                "  {:<12} {} = {:.6e} {}, {} = {:.6e} {}",
                s.kind,
                r.parameter.name,
                s.parameter,
                r.parameter.unit,
                r.reaction.as_ref().map_or("reaction", |c| c.name.as_str()),
                f,
                r.reaction.as_ref().map_or("", |c| c.unit)
            ),
            None => println!(
                "  {:<12} {} = {:.6e} {}",
                s.kind, r.parameter.name, s.parameter, r.parameter.unit
            ),
        }
    }
    let chart = writers::force_deflection(&r, &format!("{title}: equilibrium path"));
    let ground = cmech::output::ground_marks(m);
    let (frames, labels) = writers::snapshot_frames(&r, 8);
    let snap_title = format!("{title}: shapes along the path ({})", r.parameter.name);
    let snaps = Snapshots {
        frames: &frames,
        ground: &ground,
        max_frames: frames.len(),
        title: &snap_title,
        labels: Some(&labels),
    };
    let written = write_file(&dir, "path.csv", |w| writers::write_path_csv(w, &r))
        .and_then(|_| {
            write_file(&dir, "path_shapes.csv", |w| {
                writers::write_shapes_csv(w, &r, &links)
            })
        })
        .and_then(|_| {
            write_file(&dir, "summary.json", |w| {
                serde_json::to_writer_pretty(&mut *w, &summary).map_err(std::io::Error::other)?;
                writeln!(w)
            })
        })
        .and_then(|_| {
            let fd =
                figure::svg_string(&chart).map_err(|e| format!("force_deflection.svg: {e}"))?;
            let sn = figure::svg_string(&snaps).map_err(|e| format!("path_snapshots.svg: {e}"))?;
            write_file(&dir, "force_deflection.svg", |w| w.write_all(fd.as_bytes()))?;
            write_file(&dir, "path_snapshots.svg", |w| w.write_all(sn.as_bytes()))?;
            let rows = summary
                .special
                .iter()
                .map(|s| {
                    vec![
                        s.point.to_string(),
                        s.kind.to_string(),
                        format!("{:.9e}", s.parameter),
                        s.reaction.map_or(String::new(), |f| format!("{f:.9e}")),
                    ]
                })
                .collect();
            let header = vec![
                "row".into(),
                "point".into(),
                format!("{} [{}]", r.parameter.name, r.parameter.unit),
                r.reaction
                    .as_ref()
                    .map_or(String::new(), |c| format!("{} [{}]", c.name, c.unit)),
            ];
            let mut facts = vec![
                ("points".to_string(), r.points.len().to_string()),
                ("reached the end".to_string(), r.complete.to_string()),
                ("secondary branch".to_string(), r.switched.to_string()),
                (
                    "steps accepted / rejected".to_string(),
                    format!("{} / {}", r.stats.accepted, r.stats.rejected),
                ),
                (
                    "Newton iterations".to_string(),
                    r.stats.newton_iterations.to_string(),
                ),
                ("wall time".to_string(), format!("{wall:.3} s")),
            ];
            if let Some(f) = &r.failure {
                facts.push(("stopped".into(), format!("{} ({})", f.reason, f.hint)));
            }
            let html = Report::new(&title, &args.file.display().to_string(), "static")
                .section("path", "Equilibrium path", Body::Facts(facts))
                .section(
                    "special",
                    "Limit points and bifurcations",
                    Body::Table { header, rows },
                )
                .plot("force_deflection.svg", fd)
                .plot("path_snapshots.svg", sn)
                .html()
                .map_err(|e| format!("report.html: {e}"))?;
            write_file(&dir, "report.html", |w| w.write_all(html.as_bytes()))
        });
    if let Err(e) = written {
        eprintln!("error: cannot write {e}");
        return ExitCode::from(2);
    }
    println!("wrote {}", dir.display());
    match &r.failure {
        None if !r.complete => {
            eprintln!(
                "warning: the path stopped at its `points` limit ({} points) before reaching its `to` value\n  help: raise `points = N` in the `path` block",
                r.points.len()
            );
            ExitCode::SUCCESS
        }
        None => ExitCode::SUCCESS,
        Some(f) => {
            eprintln!(
                "error: the path stopped after {} points: {}{}\n  help: {}",
                r.points.len(),
                f.reason,
                f.worst_residual
                    .as_ref()
                    .map_or(String::new(), |w| format!(" (largest residual: {w})")),
                f.hint
            );
            ExitCode::from(3)
        }
    }
}
