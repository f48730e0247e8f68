//! The arguments of `cmech run` and how they override the model.

use super::*;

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
    /// Format of the run summary.
    #[arg(long, value_enum, default_value_t = SummaryFormat::Json)]
    pub(crate) summary_format: SummaryFormat,
}

/// A positive, finite time: a number of seconds, optionally with a unit
/// `s`, `ms` or `us`/`µs` (`0.005`, `5ms`, `5 ms`).
pub(super) fn positive_seconds(s: &str) -> Result<f64, String> {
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
    }
}

/// Steps between recorded shapes: about 200 frames over the run.
pub(super) fn auto_shapes_every(sim: &cmech::model::SimSettings) -> usize {
    let steps = (sim.duration / sim.step).ceil();
    if steps.is_finite() && steps > 0.0 {
        ((steps / 200.0).ceil() as usize).max(1)
    } else {
        1
    }
}
