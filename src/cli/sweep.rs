//! `cmech sweep` and `cmech merge`: run a grid of parameter values (or one
//! shard of it) concurrently and write `sweep.csv`, each case's own output
//! under `cases/<case>/` and a chart of each probe's maximum against a
//! one-parameter sweep, and `report.html` (the parameters, the case table,
//! the charts); join the tables of shards (with their own `report.html`).
//!
//! Exit codes: 0 every case completed; 1 the model has errors (checked with
//! the first case's values before anything runs); 2 usage or I/O; 3 some
//! case failed (the others still ran and are in the table); 130
//! interrupted.

use crate::cli::run::{auto_shapes_every, positive_seconds, write_all, OutDir, SummaryFormat};
use crate::cli::FsLoader;
use clap::Args;
use cmech::analysis::sweep::{self, Axis, Case, CaseRow, CaseStatus, Shard};
use cmech::analysis::transient::{self, Observer, RunOptions};
use cmech::check::check_with;
use cmech::check::params::check_sets;
use cmech::output::figure::svg_string;
use cmech::output::report::{Body, Report};
use cmech::output::summary::{Overrides, Summary};
use cmech::output::sweep::SweepTable;
use cmech::output::sweep_report::sweep_report;
use cmech::SourceFile;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{self, BufWriter, IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `cmech sweep`.
#[derive(Debug, Args)]
pub(crate) struct SweepArgs {
    /// The `.mech` file (its swept values declared as `param NAME = VALUE`).
    pub(crate) file: PathBuf,
    /// A swept parameter: `NAME=FROM..TO:COUNT` (COUNT values, evenly
    /// spaced, ends included) or `NAME=v1,v2,...`, with units
    /// (`t=0.2mm..0.4mm:5`). Repeat for a grid (the first varies slowest).
    #[arg(long = "set", value_name = "SPEC", value_parser = Axis::parse)]
    pub(crate) set: Vec<Axis>,
    /// Cases run at once [default: the number of cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) jobs: Option<u32>,
    /// Run only cases K, K+N, K+2N, … (numbered from 1, e.g.
    /// `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`).
    #[arg(long, value_name = "K/N", value_parser = Shard::parse)]
    pub(crate) shard: Option<Shard>,
    /// Output folder [default: out/<file stem>_sweep/].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Simulated duration of every case, overriding the file's.
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub(crate) duration: Option<f64>,
    /// Time step of every case, overriding the file's.
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub(crate) dt: Option<f64>,
}

/// Arguments of `cmech merge`.
#[derive(Debug, Args)]
pub(crate) struct MergeArgs {
    /// Output folders of the shards (each with a `sweep.csv`).
    #[arg(required = true)]
    pub(crate) dirs: Vec<PathBuf>,
    /// Folder of the merged `sweep.csv`.
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub(crate) out: PathBuf,
}

/// Stops a case's run when Ctrl-C was pressed.
struct Stop(Arc<AtomicBool>);

impl Observer for Stop {
    fn on_step(&mut self, _: usize, _: usize, _: f64) -> ControlFlow<()> {
        if self.0.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// Everything a case needs, shared by the worker threads.
struct Job<'a> {
    src: &'a SourceFile,
    loader: &'a FsLoader,
    args: &'a SweepArgs,
    cases_dir: PathBuf,
    width: usize,
    stop: Arc<AtomicBool>,
}

/// What one case came to: its row, and a line for the terminal when it
/// did not complete.
struct Done {
    row: CaseRow,
    note: Option<String>,
}

/// Run the subcommand.
pub(crate) fn execute(args: &SweepArgs) -> ExitCode {
    let stop = crate::cli::stop_on_ctrl_c("Ctrl-C will not stop the sweep cleanly");
    let path = &args.file;
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", path.display());
            return ExitCode::from(2);
        }
    };
    for (i, a) in args.set.iter().enumerate() {
        if args.set[..i].iter().any(|b| b.name == a.name) {
            eprintln!("error: `--set {}` is given twice", a.name);
            return ExitCode::from(2);
        }
    }
    let src = SourceFile::new(path.display().to_string(), text);
    let loader = FsLoader::for_file(path);
    let all = sweep::grid(&args.set);
    // The file with its own values, and the swept names and dimensions,
    // are checked once, up front; a value that breaks the model only
    // fails its own case.
    let title = match check_with(&src, &loader, &[]) {
        Ok(c) => {
            if let Some(w) = c.warnings.filter(|w| !w.items.is_empty()) {
                crate::cli::check::render(w);
            }
            format!("{}: sweep", c.model.name)
        }
        Err(d) => {
            crate::cli::check::render(d);
            return ExitCode::from(1);
        }
    };
    if let Err(d) = check_sets(&src, &all[0].sets) {
        crate::cli::check::render(d);
        return ExitCode::from(1);
    }
    let cases: Vec<Case> = match args.shard {
        Some(s) => all.iter().filter(|c| s.holds(c.number)).cloned().collect(),
        None => all.clone(),
    };
    let dir = args.out.clone().unwrap_or_else(|| {
        let stem = path
            .file_stem()
            .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
        Path::new("out").join(format!("{stem}_sweep"))
    });
    let cases_dir = dir.join("cases");
    if let Err(e) = std::fs::create_dir_all(&cases_dir) {
        eprintln!("error: cannot create `{}`: {e}", cases_dir.display());
        return ExitCode::from(2);
    }
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let job = Job {
        src: &src,
        loader: &loader,
        args,
        cases_dir,
        width: all.len().to_string().len(),
        stop: stop.clone(),
    };
    eprintln!(
        "sweep of `{}`: {} case(s){} on {jobs} thread(s) → {}",
        src.name,
        cases.len(),
        args.shard.map_or(String::new(), |s| format!(
            " (shard {}/{} of {})",
            s.k,
            s.n,
            all.len()
        )),
        dir.display()
    );
    let bar = io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(cases.len() as u64);
        let style = ProgressStyle::with_template(
            "{spinner} [{bar:30}] {pos}/{len} cases, {msg} elapsed {elapsed}, ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        bar.set_style(style);
        bar
    });
    let mut failed = 0usize;
    let mut finished = 0usize;
    let results = sweep::run_concurrently(
        &cases,
        jobs,
        |case| run_case(&job, case),
        |i, done| {
            finished += 1;
            let line = match done {
                Some(d) if d.note.is_none() => None,
                Some(d) => {
                    failed += 1;
                    d.note.clone()
                }
                None => {
                    failed += 1;
                    Some(format!(
                        "case {}: crashed (a bug in cmech)",
                        cases[i].number
                    ))
                }
            };
            match &bar {
                Some(bar) => {
                    if let Some(l) = line {
                        bar.println(l);
                    }
                    bar.set_message(format!("{failed} failed,"));
                    bar.inc(1);
                }
                None => eprintln!(
                    "[{finished}/{}] {}",
                    cases.len(),
                    line.unwrap_or_else(|| format!("case {}: completed", cases[i].number))
                ),
            }
        },
    );
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let rows: Vec<CaseRow> = results
        .into_iter()
        .zip(&cases)
        .map(|(r, c)| r.map_or_else(|| sweep::refused_row(c, 0.0), |d| d.row))
        .collect();
    let names: Vec<String> = args.set.iter().map(|a| a.name.clone()).collect();
    let table = SweepTable::new(names, rows);
    let x_label = args.set.first().map_or(String::new(), |a| {
        format!("{} [{}]", a.name, a.dim.si_unit())
    });
    let page = Report::new(&title, &src.name, "sweep").section(
        "sweep",
        "Sweep",
        Body::Facts(sweep_facts(args, all.len(), jobs)),
    );
    if let Err(e) = write_table(&dir, &table, &x_label, page) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    eprintln!(
        "wrote {} and report.html with {} case(s): {} completed, {failed} failed",
        dir.join("sweep.csv").display(),
        table.rows.len(),
        table.rows.len() - failed
    );
    if stop.load(Ordering::Relaxed) {
        return ExitCode::from(130);
    }
    if failed > 0 {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    }
}

/// Check, run and write one case into `cases/<case>/`; never panics on
/// bad input, and a failure is the case's row, not an error.
fn run_case(job: &Job<'_>, case: &Case) -> Done {
    let started = Instant::now();
    let name = format!("{:0w$}", case.number, w = job.width);
    let dir = job.cases_dir.join(&name);
    let values = case
        .sets
        .iter()
        .map(|s| format!("{}={}", s.name, cmech::check::units::pretty(s.si, s.dim)))
        .collect::<Vec<_>>()
        .join(", ");
    let refused = |why: String, detail: String| {
        let _ = std::fs::create_dir_all(&dir)
            .and_then(|()| std::fs::write(dir.join("error.txt"), &detail));
        Done {
            row: sweep::refused_row(case, started.elapsed().as_secs_f64()),
            note: Some(format!(
                "case {} ({values}): {why} (see {})",
                case.number,
                dir.join("error.txt").display()
            )),
        }
    };
    let mut mech = match check_with(job.src, job.loader, &case.sets) {
        Ok(c) => c.model,
        Err(d) => {
            let mut out = String::new();
            let _ = miette::GraphicalReportHandler::new_themed(
                miette::GraphicalTheme::unicode_nocolor(),
            )
            .render_report(&mut out, &d);
            return refused("the model has errors with these values".into(), out);
        }
    };
    let mut overrides = Overrides::default();
    if let Some(d) = job.args.duration {
        mech.sim.duration = d;
        overrides.duration_s = Some(d);
    }
    if let Some(dt) = job.args.dt {
        mech.sim.step = dt;
        overrides.step_s = Some(dt);
    }
    let opts = RunOptions {
        shapes_every: Some(auto_shapes_every(&mech.sim)),
    };
    let mut res = match transient::run(&mech, &opts, &mut Stop(job.stop.clone())) {
        Ok(r) => r,
        Err(e) => {
            return refused(
                format!("cannot set up the run: {e}"),
                format!("{e}\nhint: {}\n", e.hint),
            )
        }
    };
    let wall = started.elapsed().as_secs_f64();
    cmech::output::drop_duplicate_columns(&mut res);
    let row = sweep::case_row(case, &res, wall);
    let summary = Summary::new(&res, &mech, &job.src.name, overrides, wall, None);
    let mut out = OutDir {
        dir: dir.clone(),
        files: Vec::new(),
    };
    let written = std::fs::create_dir_all(&dir)
        .map_err(|e| format!("cannot create `{}`: {e}", dir.display()))
        .and_then(|()| {
            write_all(&mut out, &res, &mech, false, SummaryFormat::Json, summary)
                .map_err(|e| format!("cannot write `{}`: {}", e.path.display(), e.err))
        });
    let note = match (&row.status, written) {
        (_, Err(e)) => Some(format!("case {} ({values}): {e}", case.number)),
        (CaseStatus::Completed, Ok(())) => None,
        (CaseStatus::Failed { t }, Ok(())) => Some(format!(
            "case {} ({values}): failed at t = {} s: {}",
            case.number,
            t.map_or("?".to_string(), |t| format!("{t:.4}")),
            res.failure
                .as_ref()
                .map_or("interrupted".to_string(), |f| f.reason.clone())
        )),
    };
    Done { row, note }
}

/// The swept parameters (values in their units), the grid and its shard,
/// the overridden settings.
fn sweep_facts(args: &SweepArgs, grid: usize, jobs: usize) -> Vec<(String, String)> {
    let mut facts: Vec<(String, String)> = args
        .set
        .iter()
        .map(|a| {
            let values: Vec<String> = a
                .values
                .iter()
                .map(|v| cmech::check::units::pretty(*v, a.dim))
                .collect();
            (
                format!("{} [{}]", a.name, a.dim.si_unit()),
                values.join(", "),
            )
        })
        .collect();
    facts.push(("cases in the grid".into(), grid.to_string()));
    if let Some(s) = args.shard {
        facts.push(("shard".into(), format!("{}/{}", s.k, s.n)));
    }
    facts.push(("cases at once".into(), jobs.to_string()));
    if let Some(d) = args.duration {
        facts.push(("simulated duration".into(), format!("{d} s")));
    }
    if let Some(dt) = args.dt {
        facts.push(("time step".into(), format!("{dt} s")));
    }
    facts
}

/// Write `sweep.csv`, for a one-parameter sweep `sweep_<probe>.svg`, and
/// `report.html` (`page` with the case table and the charts).
fn write_table(dir: &Path, table: &SweepTable, x_label: &str, page: Report) -> Result<(), String> {
    let path = dir.join("sweep.csv");
    std::fs::File::create(&path)
        .and_then(|f| {
            let mut w = BufWriter::new(f);
            table.write_csv(&mut w)?;
            w.flush()
        })
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    let mut charts = Vec::new();
    for (probe, chart) in table.max_charts(x_label) {
        let name = format!("sweep_{}.svg", file_safe(&probe));
        let path = dir.join(&name);
        let svg = svg_string(&chart)
            .and_then(|svg| std::fs::write(&path, &svg).map(|()| svg))
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
        charts.push((name, svg));
    }
    let path = dir.join("report.html");
    sweep_report(page, table, charts)
        .html()
        .and_then(|h| std::fs::write(&path, h))
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}

fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Run `cmech merge`.
pub(crate) fn merge(args: &MergeArgs) -> ExitCode {
    let mut tables = Vec::new();
    for d in &args.dirs {
        let path = d.join("sweep.csv");
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: cannot read `{}`: {e}", path.display());
                return ExitCode::from(2);
            }
        };
        match SweepTable::parse(&text) {
            Ok(t) => tables.push(t),
            Err(e) => {
                eprintln!("error: `{}`: {e}", path.display());
                return ExitCode::from(2);
            }
        }
    }
    let merged = match SweepTable::merge(tables) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot merge: {e}");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!("error: cannot create `{}`: {e}", args.out.display());
        return ExitCode::from(2);
    }
    let x_label = merged
        .params
        .first()
        .map_or(String::new(), |p| format!("{p} (SI)"));
    let sources: Vec<String> = args.dirs.iter().map(|d| d.display().to_string()).collect();
    let page = Report::new("merged sweep", &sources.join(", "), "merge").section(
        "sweep",
        "Sweep",
        Body::Facts(vec![
            ("parameters".into(), merged.params.join(", ")),
            ("shards merged".into(), args.dirs.len().to_string()),
        ]),
    );
    if let Err(e) = write_table(&args.out, &merged, &x_label, page) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let failed = merged
        .rows
        .iter()
        .filter(|r| r.status != CaseStatus::Completed)
        .count();
    eprintln!(
        "merged {} table(s) into {}: {} case(s), {failed} failed",
        args.dirs.len(),
        args.out.join("sweep.csv").display(),
        merged.rows.len()
    );
    ExitCode::SUCCESS
}
