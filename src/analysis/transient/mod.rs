//! The time loop and what it returns.
//!
//! Stage: transient analysis. Takes a checked [`crate::model::Mechanism`], compiles it with
//! [`crate::shooting`], finds the initial state (straight, or static with
//! load continuation and target finding, [`crate::analysis::statics`]), then
//! steps in time. Returns data
//! only; writers live in `output`, progress in the binary.
//!
//! A run that fails part-way still returns every step computed so far, with
//! [`SimResult::failure`] saying where and why (the record of
//! [`crate::analysis::failure`]).

use crate::analysis::failure::{self, SetupError, Solve};
use serde::Serialize;
use std::ops::ControlFlow;

pub mod engine;
pub mod rates;

/// One output column (besides time `t`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Column {
    /// `<probe>.<component>` or `energy.<kind>`.
    pub name: String,
    /// SI unit symbol: `m`, `rad`, `N`, `N*m`, `J`, `Pa`, `-`.
    pub unit: &'static str,
}

/// Centre lines of every link at one time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapeFrame {
    /// Time \[s\].
    pub t: f64,
    /// Per link (in [`crate::model::Mechanism::links`] order), points `(x, y)` \[m\] from
    /// start to end.
    pub links: Vec<Vec<[f64; 2]>>,
    /// Per link, at the same points, the internal resultants
    /// `[ψ, M, N, Q]` (rad, N·m, N, N), in the conventions of
    /// `docs/physics.md`: `F = (h, v)` and `M` are what the part beyond the
    /// point exerts on the part before it (M counter-clockwise positive);
    /// `N = F·t` along the tangent `t = (cos θ, sin θ)`, `θ = ψ + γ`
    /// (positive in tension), `Q = F·n` along the left normal
    /// `n = (−sin θ, cos θ)`. May be empty (frames built without them).
    pub resultants: Vec<Vec<[f64; 4]>>,
    /// Per link, at the same points, the scheme's rates `[ẋ, ẏ, ψ̇]`
    /// (m/s, m/s, rad/s; [`rates`]): the slopes of the dense output. Empty
    /// when not recorded (the resampler then takes three-point slopes).
    #[serde(skip)]
    pub rates: Vec<Vec<[f64; 3]>>,
}

/// The largest outer-fibre normal stress `|N|/A + |M| c/I` of one link over
/// a run (see [`crate::model::ProbeKind::Stress`] for where along the link
/// it is sought).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakStress {
    /// Link name.
    pub link: String,
    /// The stress \[Pa\].
    pub pa: f64,
    /// When \[s\] (the first recorded time on ties).
    pub t: f64,
    /// Where, `u ∈ [0, 1]` \[-\].
    pub u: f64,
}

/// Counters of the work done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct SimStats {
    /// Time steps completed.
    pub steps: usize,
    /// Newton iterations, summed over all solves (static and dynamic).
    pub newton_iterations: usize,
    /// Largest Newton iteration count of one time step.
    pub max_newton_per_step: usize,
    /// Residual (shooting) evaluations.
    pub residual_evaluations: usize,
}

/// Everything a run produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimResult {
    /// Columns of [`SimResult::rows`] after `t`: probe components in probe
    /// order, then `energy.kinetic`, `energy.strain`, `energy.work`,
    /// `energy.dissipated` (an energy probe named `energy` adds no columns
    /// of its own: they would repeat these).
    pub columns: Vec<Column>,
    /// Recorded times \[s\] (t = 0 first).
    pub times: Vec<f64>,
    /// One row per time, values in [`SimResult::columns`] order (SI).
    pub rows: Vec<Vec<f64>>,
    /// Per row, the scheme's rate of every column (SI per second; `None`
    /// where the scheme carries none: forces, energies, stresses, an angle
    /// between nodes; [`rates`]). Empty when not recorded.
    #[serde(skip)]
    pub rates: Vec<Vec<Option<f64>>>,
    /// Shapes at the requested times.
    pub shapes: Vec<ShapeFrame>,
    /// Value of the load component found by the initial target search.
    pub found_load: Option<f64>,
    /// Work counters.
    pub stats: SimStats,
    /// Set when the run stopped early; rows hold everything before it.
    pub failure: Option<failure::SimFailure>,
    /// Set when an observer asked to stop (e.g. Ctrl-C).
    pub interrupted: bool,
    /// Per link with a known fibre distance (model order), its largest
    /// normal stress over the recorded times.
    pub peak_stress: Vec<PeakStress>,
}

/// Run-time options that are not part of the model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunOptions {
    /// Record link shapes every this many steps (`None`: never; t = 0 and the
    /// last step are always included when set).
    pub shapes_every: Option<usize>,
}

/// Called after every completed step; return `Break` to stop the run.
pub trait Observer {
    /// `step` of `total` done, at time `t` \[s\].
    fn on_step(&mut self, _step: usize, _total: usize, _t: f64) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    /// The row just recorded at time `t` \[s\] (values in
    /// [`SimResult::columns`] order; not called for the initial row).
    fn on_row(&mut self, _t: f64, _row: &[f64]) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl Observer for () {}

/// The spatial grid one link is solved on in the time steps.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LinkGrid {
    /// Link name.
    pub link: String,
    /// Intervals along the link: the requested count raised to the
    /// integrator's floor per unit of the step's growth rate λ (RK4: 4,
    /// [`crate::shooting::NODES_PER_LAMBDA`]; collocation: 1), except in
    /// an accuracy run's defect-form links (the requested count,
    /// [`crate::shooting::Layout::sized`]).
    pub intervals: usize,
    /// Shooting segments the link is split into.
    pub segments: usize,
    /// Spatial integrator of the link.
    pub integrator: crate::model::Integrator,
}

/// The grids the time steps of `mech` use, per link in model order (empty
/// when the mechanism cannot be compiled; [`run`] reports why).
pub fn grid(mech: &crate::model::Mechanism) -> Vec<LinkGrid> {
    grid_with(mech, engine::Sizing::fixed(mech.sim.step))
}

/// As [`grid`], for the node floor sized for `dt_nodes` and the segments
/// for `dt_segments` \[s\].
pub fn grid_sized(
    mech: &crate::model::Mechanism,
    dt_nodes: f64,
    dt_segments: f64,
) -> Vec<LinkGrid> {
    grid_with(
        mech,
        engine::Sizing {
            dt_nodes,
            dt_segments,
            requested: None,
        },
    )
}

/// As [`grid`], for the grid `sizing` gives ([`engine::Engine::sized`]).
pub fn grid_with(mech: &crate::model::Mechanism, sizing: engine::Sizing) -> Vec<LinkGrid> {
    let params = crate::numerics::scheme::SchemeParams::from_scheme(&mech.sim.scheme);
    let c = params.step(sizing.dt_nodes, 0.0).c();
    let c_seg = engine::segment_c(&params, sizing.dt_segments);
    let c_r = sizing.requested_c(&params);
    let Ok(lay) = crate::shooting::Layout::sized(mech, c, c_seg, c_r, false) else {
        return Vec::new();
    };
    let mut out: Vec<LinkGrid> = lay
        .links
        .iter()
        .map(|p| LinkGrid {
            link: p.name.clone(),
            intervals: p.intervals(),
            segments: p.grid_segments(),
            integrator: if p.collocation {
                crate::model::Integrator::Collocation
            } else {
                crate::model::Integrator::Rk4
            },
        })
        .collect();
    out.sort_by_key(|g| mech.links.iter().position(|l| l.name == g.link));
    out
}

/// Simulate `mech`: initial state, then every time step until the duration,
/// a failure, or an observer's `Break`.
///
/// CONTRACT: always returns the rows computed so far; a solver failure is in
/// [`SimResult::failure`], not in `Err`.
pub fn run(
    mech: &crate::model::Mechanism,
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<SimResult, SetupError> {
    run_tracked(mech, opts, observer, true)
}

/// As [`run`] without the stress peaks ([`SimResult::peak_stress`] empty):
/// the same rows, for callers that only compare runs (`cmech advise`; the
/// peak search along every link is 3–4 % of a run).
pub fn run_rows(
    mech: &crate::model::Mechanism,
    opts: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<SimResult, SetupError> {
    run_tracked(mech, opts, observer, false)
}

fn run_tracked(
    mech: &crate::model::Mechanism,
    opts: &RunOptions,
    observer: &mut dyn Observer,
    track_peaks: bool,
) -> Result<SimResult, SetupError> {
    let mut eng = engine::Engine::new(mech)?;
    let (mut res, mut peaks) = match begin(&mut eng, mech, opts) {
        Ok(started) => started,
        Err(failed) => return Ok(*failed),
    };
    if !track_peaks {
        peaks.links.clear();
    }
    let total = eng.total_steps();
    for step in 1..=total {
        match eng.step() {
            Ok(_) => {
                record(&mut res, &eng);
                peaks.record(&eng);
                if let Some(k) = opts.shapes_every {
                    if k > 0 && (step % k == 0 || step == total) {
                        record_shape(&mut res, &eng);
                    }
                }
                let stop = observer.on_step(step, total, eng.t).is_break()
                    | res
                        .rows
                        .last()
                        .is_some_and(|row| observer.on_row(eng.t, row).is_break());
                if stop {
                    res.interrupted = true;
                    break;
                }
            }
            Err(rep) => {
                let worst = eng.residual_entry(rep.worst);
                let at = Solve::Step {
                    t: eng.next_time(),
                    step,
                };
                res.failure = Some(failure::record(&eng, at, &rep, worst));
                break;
            }
        }
    }
    res.stats = eng.stats;
    res.peak_stress = peaks.finish();
    Ok(res)
}

/// The start every time-stepping run shares: an empty result, the initial
/// state solved and recorded as the first row (and shape), the stress
/// peaks begun. `Err` is the result with the initial state's failure
/// recorded (the run stops there).
pub(crate) fn begin(
    eng: &mut engine::Engine<'_>,
    mech: &crate::model::Mechanism,
    opts: &RunOptions,
) -> Result<(SimResult, PeakTracker), Box<SimResult>> {
    let mut res = SimResult {
        columns: engine::columns(mech),
        times: Vec::new(),
        rows: Vec::new(),
        rates: Vec::new(),
        shapes: Vec::new(),
        found_load: None,
        stats: SimStats::default(),
        failure: None,
        interrupted: false,
        peak_stress: Vec::new(),
    };
    let mut peaks = PeakTracker::new(mech);
    if let Err((f, worst)) = eng.initialize() {
        res.stats = eng.stats;
        res.failure = Some(failure::record(
            eng,
            Solve::Initial {
                load_factor: f.lambda,
            },
            &f.report,
            worst,
        ));
        return Err(Box::new(res));
    }
    res.found_load = eng.found_load;
    record(&mut res, eng);
    peaks.record(eng);
    if opts.shapes_every.is_some() {
        record_shape(&mut res, eng);
    }
    Ok((res, peaks))
}

/// Append the engine's state as a row: its time, values and the scheme's
/// rates of the values.
pub(crate) fn record(res: &mut SimResult, eng: &engine::Engine<'_>) {
    res.times.push(eng.t);
    res.rows.push(eng.row());
    res.rates.push(eng.row_rates());
}

/// Append the engine's link shapes, with the scheme's rates at the nodes.
pub(crate) fn record_shape(res: &mut SimResult, eng: &engine::Engine<'_>) {
    let mut f = eng.shape();
    f.rates = eng.shape_rates();
    res.shapes.push(f);
}

/// Running maximum of each link's normal stress over the recorded times.
pub(crate) struct PeakTracker {
    /// Per link with a fibre distance: its index and the peak so far
    /// (`pa = −∞` before the first record).
    links: Vec<(usize, PeakStress)>,
}

impl PeakTracker {
    pub(crate) fn new(mech: &crate::model::Mechanism) -> Self {
        PeakTracker {
            links: mech
                .links
                .iter()
                .enumerate()
                .filter(|(_, l)| l.fibre_distance.is_some())
                .map(|(i, l)| {
                    let none = PeakStress {
                        link: l.name.clone(),
                        pa: f64::NEG_INFINITY,
                        t: 0.0,
                        u: 0.0,
                    };
                    (i, none)
                })
                .collect(),
        }
    }

    pub(crate) fn record(&mut self, eng: &engine::Engine<'_>) {
        for (lp, best) in &mut self.links {
            if let Some(s) = eng.link_stress(*lp) {
                if s.max.is_finite() && s.max > best.pa {
                    best.pa = s.max;
                    best.t = eng.t;
                    best.u = s.at;
                }
            }
        }
    }

    pub(crate) fn finish(self) -> Vec<PeakStress> {
        self.links
            .into_iter()
            .map(|(_, p)| p)
            .filter(|p| p.pa.is_finite())
            .collect()
    }
}
