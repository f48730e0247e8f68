//! `cmech run`: check a `.mech` file, apply command-line overrides, simulate,
//! and write the results into a folder.
//!
//! Files (names are a contract): `timeseries.csv`, `shapes.csv`,
//! `summary.json` (or `summary.yaml`), `probe_<name>.svg` per probe,
//! `energy.svg`, `snapshots.svg`, `motion.svg` (SMIL animation), and with
//! `--png` also a `.png` of every static plot. Results computed before a
//! solver failure or Ctrl-C are always written.
//!
//! This is the only module of `cmech run` that touches the file system.

use crate::cli::FsLoader;
use clap::{Args, ValueEnum};
use cmech::model::{Mechanism, Origin, Scheme, Theory};
use cmech::output::summary::{self, Overrides, Summary};
use cmech::output::{energy_chart, plot, probe_charts, raster, table};
use cmech::sim::{self, Observer, RunOptions, SimResult};
use cmech::{Checked, SourceFile};
use indicatif::{ProgressBar, ProgressStyle};
use miette::{Diagnostic, LabeledSpan, NamedSource, SourceSpan};
use std::fs::File;
use std::io::{self, BufWriter, IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Format of the run summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum SummaryFormat {
    /// `summary.json`.
    Json,
    /// `summary.yaml`.
    Yaml,
}

/// Arguments of `cmech run`.
#[derive(Debug, Args)]
pub(crate) struct RunArgs {
    /// The `.mech` file.
    pub(crate) file: PathBuf,
    /// Output folder [default: out/<file stem>/].
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Simulated duration, overriding the file's `duration` (`2`, `2s`,
    /// `500ms`).
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub(crate) duration: Option<f64>,
    /// Time step, overriding the file's `step` (`0.005`, `5ms`).
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub(crate) dt: Option<f64>,
    /// Spatial intervals of every flexible link (overrides the file's
    /// `nodes`, including per-link settings; rigid links keep theirs).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) nodes: Option<u32>,
    /// Time integration scheme: `newmark:A1,A2` (paper's a1 = γ, a2 = 2β;
    /// `newmark` alone is 1/2,1/2), `gen-alpha:RHO` (ρ∞ in [0, 1]) or
    /// `energy-momentum` (energy conserving).
    #[arg(long, value_name = "SCHEME", value_parser = parse_scheme)]
    pub(crate) scheme: Option<Scheme>,
    /// Spatial integrator of the time steps, overriding the file's:
    /// `collocation` (the default: Hermite–Simpson, converges as Δt → 0) or
    /// `rk4` (half the cost per interval, 10–100× the spatial error on the
    /// same grid, raised to 4λ intervals). `energy-momentum` always
    /// collocates.
    #[arg(long, value_enum)]
    pub(crate) integrator: Option<IntegratorArg>,
    /// Newton iteration limit per step, overriding the file's.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) max_iterations: Option<u32>,
    /// Record link shapes every K steps [default: about 200 frames in all].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) shapes_every: Option<u64>,
    /// Also write every static plot as PNG.
    #[arg(long)]
    pub(crate) png: bool,

    /// Estimate each probe's time-discretisation error with one extra run at
    /// half the step (Richardson with the scheme's order); writes
    /// `error_estimate.json` and prints the estimates
    #[arg(long)]
    pub(crate) estimate_error: bool,
    /// Run to this accuracy: every probe's largest error, relative to its
    /// peak, within REL (adaptive steps, the error estimated by a second
    /// run and stated in `summary.json` and `error_estimate.json`). With
    /// `--dt` (or the file's `step`): the first and largest step. Overrides
    /// the file's `accuracy`
    #[arg(long, value_name = "REL", value_parser = accuracy_value)]
    pub(crate) accuracy: Option<f64>,
    /// Write `timeseries.csv` and `shapes.csv` at uniform times this far
    /// apart (`1ms`), by cubic Hermite interpolation between the steps
    /// [default: the rows of the steps taken]
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub(crate) output_every: Option<f64>,
    /// Format of the run summary.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Json)]
    pub(crate) summary_format: SummaryFormat,
}

/// A positive, finite time: a number of seconds, optionally with a unit
/// `s`, `ms` or `us`/`µs` (`0.005`, `5ms`, `5 ms`).
fn positive_seconds(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = [("ms", 1e-3), ("us", 1e-6), ("µs", 1e-6), ("s", 1.0)]
        .iter()
        .find_map(|(u, k)| t.strip_suffix(u).map(|n| (n.trim(), *k)))
        .unwrap_or((t, 1.0));
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not a time (write e.g. `0.01`, `10ms` or `2 s`)"))?;
    let v = v * scale;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("`{s}` must be a positive, finite time"))
    }
}

/// An accuracy within [`cmech::model::ACCURACY_RANGE`].
fn accuracy_value(s: &str) -> Result<f64, String> {
    let (lo, hi) = cmech::model::ACCURACY_RANGE;
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number (write e.g. `1e-3`)"))?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "an accuracy of `{s}` is outside {lo:e} … {hi}: it is the largest error of each \
             probe relative to its peak (e.g. `1e-3`); for a looser run give fixed steps with `--dt`"
        ))
    }
}

/// `--integrator` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum IntegratorArg {
    /// Classical RK4.
    Rk4,
    /// Hermite–Simpson collocation.
    Collocation,
}

impl From<IntegratorArg> for cmech::model::Integrator {
    fn from(a: IntegratorArg) -> Self {
        match a {
            IntegratorArg::Rk4 => cmech::model::Integrator::Rk4,
            IntegratorArg::Collocation => cmech::model::Integrator::Collocation,
        }
    }
}

/// Parse `newmark[:A1,A2]` or `gen-alpha:RHO` (also `generalized-alpha`).
pub(crate) fn parse_scheme(s: &str) -> Result<Scheme, String> {
    let (name, params) = match s.split_once(':') {
        Some((n, p)) => (n.trim(), Some(p)),
        None => (s.trim(), None),
    };
    let nums = |p: &str| -> Result<Vec<f64>, String> {
        p.split(',')
            .map(|x| {
                let x = x.trim();
                let v = match x.split_once('/') {
                    Some((a, b)) => a
                        .trim()
                        .parse::<f64>()
                        .ok()
                        .zip(b.trim().parse::<f64>().ok())
                        .map(|(a, b)| a / b),
                    None => x.parse().ok(),
                };
                v.filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| format!("`{x}` is not a number"))
            })
            .collect()
    };
    match (name.to_ascii_lowercase().as_str(), params) {
        ("newmark", None) => Ok(Scheme::Newmark { a1: 0.5, a2: 0.5 }),
        ("energy-momentum" | "energy_momentum" | "em", None) => Ok(Scheme::EnergyMomentum),
        ("newmark", Some(p)) => match *nums(p)?.as_slice() {
            [a1, a2] if a1 > 0.0 && a2 > 0.0 => Ok(Scheme::Newmark { a1, a2 }),
            [_, _] => Err("Newmark's a1 and a2 must be positive".into()),
            _ => Err("write `newmark:A1,A2`, e.g. `newmark:0.5,0.5`".into()),
        },
        ("gen-alpha" | "generalized-alpha" | "genalpha", Some(p)) => match *nums(p)?.as_slice() {
            [rho] if (0.0..=1.0).contains(&rho) => Ok(Scheme::GeneralizedAlpha { rho_inf: rho }),
            [_] => Err("ρ∞ of gen-alpha must lie in [0, 1]".into()),
            _ => Err("write `gen-alpha:RHO`, e.g. `gen-alpha:0.8`".into()),
        },
        ("gen-alpha" | "generalized-alpha" | "genalpha", None) => {
            Err("give ρ∞: `gen-alpha:RHO`, e.g. `gen-alpha:0.8`".into())
        }
        _ => Err(format!(
            "unknown scheme `{name}`; use `newmark:A1,A2`, `gen-alpha:RHO` or `energy-momentum`"
        )),
    }
}

/// Apply the command-line overrides to the checked model; returns what was
/// overridden, for the summary.
pub(crate) fn apply_overrides(m: &mut Mechanism, a: &RunArgs) -> Overrides {
    if let Some(d) = a.duration {
        m.sim.duration = d;
    }
    if let Some(dt) = a.dt {
        m.sim.step = dt;
        // `--dt` alone: today's fixed steps, whatever the file asks
        if a.accuracy.is_none() {
            m.sim.accuracy = None;
        }
    }
    if let Some(rel) = a.accuracy {
        m.sim.accuracy = Some(rel);
    }
    if let Some(n) = a.nodes {
        m.sim.nodes = n;
        // a rigid link's count only samples its (exact) line
        for l in m
            .links
            .iter_mut()
            .filter(|l| l.fidelity.theory != Theory::Rigid)
        {
            l.nodes = Some(n);
        }
    }
    if let Some(s) = a.scheme {
        m.sim.scheme = s;
    }
    if let Some(k) = a.max_iterations {
        m.sim.max_iterations = k;
    }
    if let Some(i) = a.integrator {
        m.sim.integrator = i.into();
    }
    if m.sim.scheme == Scheme::EnergyMomentum {
        // the energy–momentum step is exact only on its own stage states
        m.sim.integrator = cmech::model::Integrator::Collocation;
    }
    Overrides {
        duration_s: a.duration,
        step_s: a.dt,
        nodes: a.nodes,
        scheme: a.scheme.map(Into::into),
        integrator: a.integrator.map(Into::into),
        max_iterations: a.max_iterations,
        shapes_every: a.shapes_every.map(|k| k as usize),
        accuracy: a.accuracy,
        output_every_s: a.output_every,
    }
}

/// Steps between recorded shapes: about 200 frames over the run.
fn auto_shapes_every(sim: &cmech::model::SimSettings) -> usize {
    let steps = (sim.duration / sim.step).ceil();
    if steps.is_finite() && steps > 0.0 {
        ((steps / 200.0).ceil() as usize).max(1)
    } else {
        1
    }
}

/// Progress on a terminal, and the Ctrl-C flag.
struct Progress {
    bar: Option<ProgressBar>,
    stop: Arc<AtomicBool>,
}

impl Progress {
    fn new(stop: Arc<AtomicBool>) -> Self {
        let bar = io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(0);
            let style = ProgressStyle::with_template(
                "{spinner} {msg} [{bar:30}] {pos}/{len} steps, {rate} steps/s, ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .with_key(
                "rate",
                |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.0}", s.per_sec());
                },
            )
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        });
        Progress { bar, stop }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn on_step(&mut self, step: usize, total: usize, t: f64) -> ControlFlow<()> {
        if let Some(bar) = &self.bar {
            if bar.length() != Some(total as u64) {
                bar.set_length(total as u64);
            }
            bar.set_position(step as u64);
            bar.set_message(format!("t = {t:.4} s"));
        }
        if self.stop.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// The solver stopped at a step it could not solve.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{message}")]
#[diagnostic(code(cmech::run::solver_failed))]
struct SolverFailed {
    message: String,
    #[source_code]
    src: NamedSource<Arc<str>>,
    #[label("{label}")]
    at: Option<SourceSpan>,
    label: String,
    #[help]
    help: Option<String>,
}

/// The mechanism could not be set up for solving.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{message}")]
#[diagnostic(code(cmech::run::setup))]
struct SetupFailed {
    message: String,
    #[source_code]
    src: NamedSource<Arc<str>>,
    #[label(collection)]
    spans: Vec<LabeledSpan>,
    #[help]
    help: Option<String>,
}

fn report(d: impl Diagnostic + Send + Sync + 'static) {
    eprintln!("{:?}", miette::Report::new(d));
}

fn named(src: &SourceFile) -> NamedSource<Arc<str>> {
    NamedSource::new(src.name.clone(), src.text.clone())
}

/// A time for messages: rounded to 1 ns, shortest form (`2`, `0.91`).
fn secs(t: f64) -> String {
    let r = (t * 1e9).round() / 1e9;
    if r.is_finite() {
        format!("{r}")
    } else {
        format!("{t}")
    }
}

/// A stress with an SI prefix and four significant digits: `360.4 MPa`.
fn pascals(pa: f64) -> String {
    let (scale, unit) = match pa.abs() {
        x if x >= 1e9 => (1e9, "GPa"),
        x if x >= 1e6 => (1e6, "MPa"),
        x if x >= 1e3 => (1e3, "kPa"),
        _ => (1.0, "Pa"),
    };
    let v = pa / scale;
    let decimals = if v.abs() >= 100.0 {
        1
    } else if v.abs() >= 10.0 {
        2
    } else {
        3
    };
    format!("{v:.decimals$} {unit}")
}

/// One line per link a `stress` probe watches: its peak over the run,
/// when and where (the full list, every link with a fibre distance, is in
/// the summary).
fn peak_stress_lines(res: &cmech::sim::SimResult, mech: &Mechanism) -> Vec<String> {
    let probed: Vec<&str> = mech
        .probes
        .iter()
        .filter_map(|p| match p.kind {
            cmech::model::ProbeKind::Stress(l) => {
                mech.links.get(l.index()).map(|l| l.name.as_str())
            }
            _ => None,
        })
        .collect();
    res.peak_stress
        .iter()
        .filter(|p| probed.contains(&p.link.as_str()))
        .map(|p| {
            format!(
                "peak stress in `{}`: {} at t = {} s, u = {:.3}",
                p.link,
                pascals(p.pa),
                secs(p.t),
                p.u
            )
        })
        .collect()
}

/// 1-based line and column of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn origin_words(m: &Mechanism, o: Origin) -> String {
    match o {
        Origin::Link(id) => m
            .links
            .get(id.index())
            .map_or("a link".into(), |l| format!("link `{}`", l.name)),
        Origin::Joint(id) => m
            .joints
            .get(id.index())
            .map_or("a joint".into(), |j| format!("joint `{}`", j.name)),
        Origin::Load(i) => format!("load #{}", i + 1),
        Origin::Probe(i) => m
            .probes
            .get(i)
            .map_or("a probe".into(), |p| format!("probe `{}`", p.name)),
        Origin::Initial => "the `initial` block".into(),
        Origin::Simulate => "the `simulate` block".into(),
    }
}

/// The miette report of a [`sim::SetupError`], labelling every declaration
/// involved.
fn setup_report(
    e: &sim::SetupError,
    mech: &Mechanism,
    src: &SourceFile,
    spans: &cmech::check::SpanTable,
) -> SetupFailed {
    let labels = e
        .origins
        .iter()
        .filter_map(|&o| {
            spans
                .span(o)
                .map(|s| LabeledSpan::new_with_span(Some(origin_words(mech, o)), s))
        })
        .collect();
    SetupFailed {
        message: format!("cannot set up `{}` for solving: {}", mech.name, e.message),
        src: named(src),
        spans: labels,
        help: (!e.hint.is_empty()).then(|| e.hint.clone()),
    }
}

/// The miette report of a solver failure: time, step, reason, the largest
/// residual labelled at its declaration, and what to try.
fn failure_report(
    f: &sim::SimFailure,
    mech: &Mechanism,
    src: &SourceFile,
    span: Option<SourceSpan>,
    t_end: f64,
    dir: &Path,
) -> SolverFailed {
    let worst = f.worst_residual.as_deref();
    let mut message = format!(
        "the solver failed at t = {} s (step {}): {}",
        secs(f.t),
        f.step,
        f.reason
    );
    if let Some(w) = worst {
        message.push_str(&format!("; largest residual: {w}"));
    }
    let label = match (worst, f.origin) {
        (Some(w), _) => format!(
            "largest residual `{w}` (scaled |r| = {:.3e})",
            f.residual_norm
        ),
        (None, Some(o)) => format!(
            "{} (scaled |r| = {:.3e})",
            origin_words(mech, o),
            f.residual_norm
        ),
        (None, None) => String::new(),
    };
    let mut help = f.hint.clone();
    if help.is_empty() {
        help = "try a smaller --dt, more --nodes, or a dissipative scheme (--scheme gen-alpha:0.8)"
            .into();
    }
    help.push_str(&format!(
        "\nresults up to t = {} s were written to {}",
        secs(t_end),
        dir.display()
    ));
    SolverFailed {
        message,
        src: named(src),
        at: span,
        label,
        help: Some(help),
    }
}

/// An output file could not be written.
struct WriteError {
    path: PathBuf,
    err: io::Error,
}

/// Writes the result files into one folder, remembering their names.
struct OutDir {
    dir: PathBuf,
    files: Vec<String>,
}

impl OutDir {
    fn write(
        &mut self,
        name: &str,
        f: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
    ) -> Result<(), WriteError> {
        let path = self.dir.join(name);
        let result = File::create(&path).and_then(|file| {
            let mut w = BufWriter::new(file);
            f(&mut w)?;
            w.flush()
        });
        result.map_err(|err| WriteError { path, err })?;
        self.files.push(name.to_string());
        Ok(())
    }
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

/// PNG pixels per SVG pixel (the bitmap font reads best at 2).
const PNG_SCALE: f32 = 2.0;
/// Snapshots drawn in `snapshots.svg`.
const SNAPSHOTS: usize = 8;
/// Frames of `motion.svg`.
const MOTION_FRAMES: usize = 240;

fn write_all(
    out: &mut OutDir,
    res: &SimResult,
    mech: &Mechanism,
    png: bool,
    format: SummaryFormat,
    mut summary: Summary,
) -> Result<(), WriteError> {
    out.write("timeseries.csv", |w| table::write_timeseries(w, res))?;
    let names: Vec<String> = mech.links.iter().map(|l| l.name.clone()).collect();
    out.write("shapes.csv", |w| table::write_shapes(w, res, &names))?;
    let title = mech.title.clone().unwrap_or_else(|| mech.name.clone());
    let ground = cmech::output::ground_marks(mech);
    let mut scenes = Vec::new();
    for (probe, chart) in probe_charts(res) {
        let mut chart = chart;
        chart.title = format!("{title}: {}", chart.title);
        scenes.push((
            format!("probe_{}", file_safe(&probe)),
            plot::line_chart(&chart),
        ));
    }
    if let Some(chart) = energy_chart(res, &title) {
        scenes.push(("energy".to_string(), plot::line_chart(&chart)));
    }
    if !res.shapes.is_empty() {
        let scene = plot::snapshots(
            &res.shapes,
            &ground,
            SNAPSHOTS,
            &format!("{title}: snapshots"),
        );
        scenes.push(("snapshots".to_string(), scene));
    }
    for (stem, scene) in &scenes {
        out.write(&format!("{stem}.svg"), |w| plot::write_svg(w, scene))?;
        if png {
            out.write(&format!("{stem}.png"), |w| {
                raster::write_png(w, scene, PNG_SCALE)
            })?;
        }
    }
    if !res.shapes.is_empty() {
        out.write("motion.svg", |w| {
            plot::write_motion_svg(w, &res.shapes, &ground, &title, MOTION_FRAMES)
        })?;
    }
    let name = match format {
        SummaryFormat::Json => "summary.json",
        SummaryFormat::Yaml => "summary.yaml",
    };
    summary.files = out.files.clone();
    summary.files.push(name.to_string());
    out.write(name, |w| match format {
        SummaryFormat::Json => summary::write_json(w, &summary),
        SummaryFormat::Yaml => summary::write_yaml(w, &summary),
    })
}

/// Run the subcommand.
/// An energy gain above this fraction of the energy scale (see
/// `cmech::output::Energies::balance_gain`) is reported as a warning.
const ENERGY_GAIN_WARNING: f64 = 1e-2;

pub(crate) fn execute(args: &RunArgs) -> ExitCode {
    // Installed first, so that Ctrl-C at any point is ours to handle.
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C quits at once.
        let installed = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
        if let Err(e) = installed {
            eprintln!("warning: Ctrl-C will not save partial results ({e})");
        }
    }
    let path = &args.file;
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", path.display());
            return ExitCode::from(2);
        }
    };
    let src = SourceFile::new(path.display().to_string(), text);
    let Checked {
        model: mut mech,
        spans,
        warnings,
    } = match cmech::check(&src, &FsLoader::for_file(path)) {
        Ok(c) => c,
        Err(diags) => {
            if diags.items.is_empty() {
                eprintln!("error: `{}` could not be checked", src.name);
            } else {
                crate::cli::check::render(diags);
            }
            return ExitCode::from(1);
        }
    };
    if let Some(w) = warnings {
        if !w.items.is_empty() {
            crate::cli::check::render(w);
        }
    }
    let overrides = apply_overrides(&mut mech, args);

    let dir = match &args.out {
        Some(d) => d.clone(),
        None => {
            let stem = path
                .file_stem()
                .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
            Path::new("out").join(stem)
        }
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create `{}`: {e}", dir.display());
        return ExitCode::from(2);
    }

    if stop.load(Ordering::Relaxed) {
        eprintln!("interrupted before the run started; nothing was written");
        return ExitCode::from(130);
    }
    let opts = RunOptions {
        // resampled shapes need a frame at every step
        shapes_every: Some(args.output_every.map_or_else(
            || {
                args.shapes_every
                    .map_or_else(|| auto_shapes_every(&mech.sim), |k| k as usize)
            },
            |_| 1,
        )),
    };
    let mut progress = Progress::new(stop.clone());
    let started = Instant::now();
    let outcome = match mech.sim.accuracy {
        None => sim::run(&mech, &opts, &mut progress).map(|r| (r, None)),
        Some(rel) => cmech::accuracy::run(&mech, rel, &opts, &mut progress)
            .map(|a| (a.result, Some(a.report))),
    };
    let wall = started.elapsed().as_secs_f64();
    progress.finish();

    let (mut res, accuracy) = match outcome {
        Ok(res) => res,
        Err(e) => {
            report(setup_report(&e, &mech, &src, &spans));
            return ExitCode::from(1);
        }
    };
    if let Some(every) = args.output_every {
        res = sim::resample::resample(&res, every);
    }

    // Column names must be unique in the CSV header.
    cmech::output::drop_duplicate_columns(&mut res);
    let failure_span = res
        .failure
        .as_ref()
        .and_then(|f| f.origin)
        .and_then(|o| spans.span(o));
    let location = failure_span.map(|s| {
        let (l, c) = line_col(&src.text, s.offset());
        format!("{}:{l}:{c}", src.name)
    });
    let mut summary = Summary::new(&res, &mech, &src.name, overrides, wall, location);
    if let Some(a) = &accuracy {
        summary.step_statistics = Some(a.steps);
        summary.accuracy = Some(a.clone());
    }
    let balance = summary.energy_balance_error;
    let mut out = OutDir {
        dir: dir.clone(),
        files: Vec::new(),
    };
    if let Err(WriteError { path, err }) = write_all(
        &mut out,
        &res,
        &mech,
        args.png,
        args.summary_format,
        summary,
    ) {
        eprintln!("error: cannot write `{}`: {err}", path.display());
        return ExitCode::from(2);
    }

    if let Some(a) = &accuracy {
        let path = dir.join("error_estimate.json");
        let written = File::create(&path)
            .map_err(|e| e.to_string())
            .and_then(|f| {
                serde_json::to_writer_pretty(BufWriter::new(f), a).map_err(|e| e.to_string())
            });
        if let Err(e) = written {
            eprintln!("error: cannot write `{}`: {e}", path.display());
            return ExitCode::from(2);
        }
        for line in accuracy_lines(a) {
            eprintln!("{line}");
        }
    }
    let t_end = res.times.last().copied().unwrap_or(0.0);
    let balance = balance.map_or("n/a".to_string(), |e| format!("{e:.2e}"));
    eprintln!(
        "wrote {} files to {} ({} steps to t = {} s in {wall:.2} s; energy balance error {balance})",
        out.files.len(),
        dir.display(),
        res.stats.steps,
        secs(t_end),
    );
    for line in peak_stress_lines(&res, &mech) {
        eprintln!("{line}");
    }

    if let Some(gain) =
        cmech::output::energy_balance_gain(&res).filter(|g| *g > ENERGY_GAIN_WARNING)
    {
        eprintln!(
            "warning: the energy balance rose by {gain:.2e} of the energy scale: \
             energy was created numerically, so the motion is not trustworthy; \
             try more nodes, a smaller step, or generalized_alpha(rho_inf = 0.8) \
             (docs/energy-growth.md)"
        );
    }
    if let Some(f) = &res.failure {
        report(failure_report(f, &mech, &src, failure_span, t_end, &dir));
        return ExitCode::from(3);
    }
    if res.interrupted || stop.load(Ordering::Relaxed) {
        eprintln!(
            "interrupted at t = {} s; partial results were written to {}",
            secs(t_end),
            dir.display()
        );
        return ExitCode::from(130);
    }
    if args.estimate_error {
        return estimate_error(&mech, &res, &dir, stop);
    }
    ExitCode::SUCCESS
}

/// What an accuracy run achieved, for stderr.
fn accuracy_lines(a: &cmech::accuracy::AccuracyReport) -> Vec<String> {
    let st = &a.steps;
    let mut out = vec![format!(
        "accuracy: requested {:.1e}, achieved {:.2e} (estimated from {} adaptive runs); \
             {} steps accepted, {} rejected, from {} to {} s",
        a.requested,
        a.achieved,
        a.runs,
        st.accepted,
        st.rejected,
        secs(st.smallest),
        secs(st.largest),
    )];
    for c in &a.columns {
        out.push(format!(
            "  {:<24} {:>10.3e} {:<4} ({:.2e} of its peak, largest at t = {} s)",
            c.column,
            c.abs,
            c.unit,
            c.rel,
            secs(c.at)
        ));
    }
    if let Some(n) = &a.note {
        out.push(format!("warning: the accuracy was not reached: {n}"));
    }
    out
}

/// `--estimate-error`: one extra run at Δt/2, `error_estimate.json`, and a
/// line per probe column on stderr.
fn estimate_error(
    mech: &Mechanism,
    res: &SimResult,
    dir: &Path,
    stop: Arc<AtomicBool>,
) -> ExitCode {
    let mut progress = Progress::new(stop);
    let outcome = cmech::study::estimate_error_with(mech, res, &mut progress);
    progress.finish();
    let est = match outcome {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: the half-step run for the error estimate could not start: {e}");
            return ExitCode::from(3);
        }
    };
    let path = dir.join("error_estimate.json");
    let written = std::fs::File::create(&path)
        .map_err(|e| e.to_string())
        .and_then(|f| {
            serde_json::to_writer_pretty(std::io::BufWriter::new(f), &est)
                .map_err(|e| e.to_string())
        });
    if let Err(e) = written {
        eprintln!("error: cannot write `{}`: {e}", path.display());
        return ExitCode::from(2);
    }
    eprintln!(
        "estimated time-discretisation error (order {}, from a run at Δt/2):",
        est.order
    );
    for c in &est.columns {
        eprintln!(
            "  {:<24} {:>10.3e} {:<4} ({:.2e} of its peak, largest at t = {} s)",
            c.column,
            c.abs,
            c.unit,
            c.rel,
            secs(c.at)
        );
    }
    if let Some(f) = &est.extra_failure {
        eprintln!("  note: the half-step run stopped early ({f}); the estimate covers the times it reached");
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    #[test]
    fn stresses_print_with_a_prefix_and_the_probed_links_only() {
        assert_eq!(super::pascals(360_437_208.2), "360.4 MPa");
        assert_eq!(super::pascals(1.2e9), "1.200 GPa");
        assert_eq!(super::pascals(45_600.0), "45.60 kPa");
        assert_eq!(super::pascals(12.0), "12.00 Pa");
        let mut m = mechanism();
        let mut res = result();
        let peak = |link: &str| cmech::sim::PeakStress {
            link: link.into(),
            pa: 2.5e8,
            t: 0.5,
            u: 0.0,
        };
        res.peak_stress = vec![peak("rod"), peak("other")];
        assert!(
            super::peak_stress_lines(&res, &m).is_empty(),
            "no stress probe"
        );
        m.probes.push(cmech::model::Probe {
            name: "s".into(),
            kind: cmech::model::ProbeKind::Stress(cmech::model::LinkId(0)),
        });
        assert_eq!(
            super::peak_stress_lines(&res, &m),
            ["peak stress in `rod`: 250.0 MPa at t = 0.5 s, u = 0.000"]
        );
    }

    use super::*;

    #[test]
    fn schemes_parse() {
        assert_eq!(
            parse_scheme("newmark:0.5,0.5"),
            Ok(Scheme::Newmark { a1: 0.5, a2: 0.5 })
        );
        assert_eq!(
            parse_scheme("newmark:1/2, 1/2"),
            Ok(Scheme::Newmark { a1: 0.5, a2: 0.5 })
        );
        assert_eq!(
            parse_scheme("newmark"),
            Ok(Scheme::Newmark { a1: 0.5, a2: 0.5 })
        );
        assert_eq!(
            parse_scheme("gen-alpha:0.8"),
            Ok(Scheme::GeneralizedAlpha { rho_inf: 0.8 })
        );
        assert!(parse_scheme("gen-alpha:1.5").is_err());
        assert_eq!(parse_scheme("energy-momentum"), Ok(Scheme::EnergyMomentum));
        assert!(parse_scheme("gen-alpha").is_err());
        assert!(parse_scheme("newmark:0.5").is_err());
        assert!(parse_scheme("euler").is_err());
        assert!(parse_scheme("newmark:x,1").is_err());
    }

    #[test]
    fn seconds_parse() {
        assert_eq!(positive_seconds("0.01"), Ok(0.01));
        assert_eq!(positive_seconds("2 s"), Ok(2.0));
        assert_eq!(positive_seconds("5ms"), Ok(5e-3));
        assert_eq!(positive_seconds("250 us"), Ok(2.5e-4));
        assert!(positive_seconds("5 kg").is_err());
        assert!(positive_seconds("0").is_err());
        assert!(positive_seconds("-1").is_err());
        assert!(positive_seconds("inf").is_err());
    }

    #[test]
    fn line_and_column() {
        let t = "ab\ncd\nef";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 4), (2, 2));
        assert_eq!(line_col(t, 100), (3, 3));
    }

    #[test]
    fn about_200_frames() {
        let mut s = cmech::model::SimSettings {
            duration: 2.0,
            step: 0.001,
            scheme: Scheme::Newmark { a1: 0.5, a2: 0.5 },
            nodes: 40,
            newton_tol: 1e-10,
            max_iterations: 30,
            integrator: Default::default(),
            accuracy: None,
        };
        assert_eq!(auto_shapes_every(&s), 10);
        s.step = 0.05;
        assert_eq!(auto_shapes_every(&s), 1);
    }

    fn mechanism() -> Mechanism {
        let json = r#"{
            "name": "rod", "title": "Test rod",
            "links": [{
                "name": "rod", "length": 1.0, "youngs_modulus": 2e11,
                "shear_modulus": 8e10, "density": 7850.0, "area": 1e-4,
                "second_moment": 1e-9, "shear_factor": 0.8333,
                "fidelity": {"theory": "Timoshenko", "extensible": true, "rotary_inertia": true},
                "damping": 0.0, "placement": {"start": [0.0, 0.0], "angle": 0.0},
                "nodes": null, "segments": null
            }],
            "joints": [], "loads": [], "gravity": [0.0, 0.0],
            "initial": "Straight",
            "sim": {
                "duration": 0.02, "step": 0.01, "scheme": {"Newmark": {"a1": 0.5, "a2": 0.5}},
                "nodes": 4, "newton_tol": 1e-10, "max_iterations": 30
            },
            "probes": []
        }"#;
        serde_json::from_str(json).unwrap()
    }

    fn result() -> SimResult {
        use cmech::sim::{Column, ShapeFrame, SimFailure, SimStats};
        let cols = [
            "tip.x",
            "tip.y",
            "energy.kinetic",
            "energy.strain",
            "energy.work",
            "energy.dissipated",
        ];
        let frame = |t: f64, y: f64| ShapeFrame {
            t,
            links: vec![vec![[0.0, 0.0], [0.5, y / 2.0], [1.0, y]]],
            resultants: Vec::new(),
        };
        SimResult {
            columns: cols
                .iter()
                .map(|n| Column {
                    name: (*n).into(),
                    unit: if n.starts_with("energy") { "J" } else { "m" },
                })
                .collect(),
            times: vec![0.0, 0.01],
            rows: vec![
                vec![1.0, 0.1, 0.0, 1.0, 0.0, 0.0],
                vec![0.99, 0.05, 0.5, 0.5, 0.0, 0.0],
            ],
            shapes: vec![frame(0.0, 0.1), frame(0.01, 0.05)],
            found_load: None,
            stats: SimStats {
                steps: 1,
                newton_iterations: 3,
                max_newton_per_step: 3,
                residual_evaluations: 9,
            },
            failure: Some(SimFailure {
                t: 0.02,
                step: 2,
                reason: "Newton did not converge within the iteration limit".into(),
                iterations: 30,
                residual_norm: 0.5,
                worst_residual: Some("link rod: moment balance".into()),
                origin: None,
                hint: "try a smaller step".into(),
            }),
            interrupted: false,
            peak_stress: Vec::new(),
        }
    }

    #[test]
    fn writes_every_file_of_a_partial_run() {
        let dir = tempfile::tempdir().unwrap();
        let mech = mechanism();
        let res = result();
        let summary = Summary::new(&res, &mech, "rod.mech", Overrides::default(), 0.1, None);
        let mut out = OutDir {
            dir: dir.path().to_path_buf(),
            files: Vec::new(),
        };
        assert!(write_all(&mut out, &res, &mech, true, SummaryFormat::Yaml, summary).is_ok());
        let want = [
            "timeseries.csv",
            "shapes.csv",
            "probe_tip.svg",
            "probe_tip.png",
            "energy.svg",
            "energy.png",
            "snapshots.svg",
            "snapshots.png",
            "motion.svg",
            "summary.yaml",
        ];
        assert_eq!(out.files, want);
        for f in want {
            assert!(dir.path().join(f).is_file(), "{f}");
        }
        let csv = std::fs::read_to_string(dir.path().join("timeseries.csv")).unwrap();
        assert_eq!(csv.lines().count(), 3);
        let yaml = std::fs::read_to_string(dir.path().join("summary.yaml")).unwrap();
        let v: serde_json::Value = serde_saphyr::from_str(&yaml).unwrap();
        assert_eq!(v["status"], "failed");
        assert_eq!(v["failure"]["step"], 2);
        assert_eq!(v["files"].as_array().unwrap().len(), want.len());
    }

    #[test]
    fn overrides_reach_the_model() {
        let mut m = mechanism();
        // a rigid link keeps its own count under --nodes
        let mut rigid = m.links[0].clone();
        rigid.name = "rigid".into();
        rigid.fidelity.theory = Theory::Rigid;
        m.links.push(rigid);
        let args = RunArgs {
            file: "x.mech".into(),
            out: None,
            duration: Some(0.5),
            dt: Some(1e-3),
            nodes: Some(12),
            scheme: Some(Scheme::GeneralizedAlpha { rho_inf: 0.8 }),
            integrator: Some(IntegratorArg::Collocation),
            max_iterations: Some(5),
            shapes_every: None,
            png: false,
            estimate_error: false,
            accuracy: None,
            output_every: None,
            summary_format: SummaryFormat::Json,
        };
        let o = apply_overrides(&mut m, &args);
        assert_eq!(m.sim.duration.to_bits(), 0.5f64.to_bits());
        assert_eq!(m.sim.step.to_bits(), 1e-3f64.to_bits());
        assert_eq!(m.sim.nodes, 12);
        assert_eq!(m.links[0].nodes, Some(12));
        assert_eq!(m.links[1].nodes, None);
        assert_eq!(m.sim.scheme, Scheme::GeneralizedAlpha { rho_inf: 0.8 });
        assert_eq!(m.sim.max_iterations, 5);
        assert_eq!(m.sim.integrator, cmech::model::Integrator::Collocation);
        assert_eq!(o.nodes, Some(12));
        assert_eq!(o.duration_s, Some(0.5));
        assert_eq!(o.integrator, Some(cmech::model::Integrator::Collocation));
    }

    #[test]
    fn failure_report_names_time_step_residual_span_and_hint() {
        let text = "mechanism rod\nlink rod { length = 1 m }\n";
        let src = SourceFile::new("rod.mech", text);
        let mech = mechanism();
        let f = result().failure.unwrap();
        let span: SourceSpan = (14..39).into();
        let d = failure_report(&f, &mech, &src, Some(span), 0.01, Path::new("out/rod"));
        let mut out = String::new();
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(200)
            .render_report(&mut out, &d)
            .unwrap();
        for want in [
            "t = 0.02 s",
            "step 2",
            "link rod: moment balance",
            "link rod { length = 1 m }",
            "rod.mech:2:1",
            "try a smaller step",
            "results up to t = 0.01 s were written to out/rod",
        ] {
            assert!(out.contains(want), "missing `{want}` in\n{out}");
        }
    }

    #[test]
    fn setup_report_labels_every_origin() {
        let text = "mechanism rod\nlink rod { length = 1 m }\nsimulate { step = 0 s }\n";
        let src = SourceFile::new("rod.mech", text);
        let spans = cmech::check::SpanTable {
            links: vec![(14..39).into()],
            simulate: Some((40..63).into()),
            ..Default::default()
        };
        let e = sim::SetupError {
            message: "the time step must be positive".into(),
            origins: vec![Origin::Simulate, Origin::Link(cmech::model::LinkId(0))],
            hint: "set `step`".into(),
        };
        let d = setup_report(&e, &mechanism(), &src, &spans);
        let mut out = String::new();
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(200)
            .render_report(&mut out, &d)
            .unwrap();
        for want in [
            "cannot set up `rod` for solving: the time step must be positive",
            "the `simulate` block",
            "link `rod`",
            "simulate { step = 0 s }",
            "set `step`",
        ] {
            assert!(out.contains(want), "missing `{want}` in\n{out}");
        }
    }
}
