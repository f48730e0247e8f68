//! `modes` and `buckling`: the two eigenproblems about a mechanism's
//! initial state.

use super::eigen;
use super::linearize::{self, Pencil};
use crate::analysis::failure::{SetupError, SimFailure};
use crate::analysis::transient::engine::Engine;
use crate::analysis::transient::RunOptions;
use crate::model::{Initial, Mechanism};
use crate::numerics::beam::{PSI, X, Y};
use crate::shooting::Layout;
use serde::Serialize;
use std::f64::consts::TAU;

/// A mode shape: per link (model order), per grid node start → end,
/// `[x, y, δx, δy, δψ]`: the expanded state's centre line (m) and the
/// perturbation, scaled so the largest `|(δx, δy)|` is 1 (m per unit
/// amplitude; `δψ` in rad per the same unit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Shape(pub Vec<Vec<[f64; 5]>>);

/// One natural mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// `ω²` \[rad²/s²\]; negative for an unstable state (the motion grows
    /// like `e^{√(−ω²) t}`).
    pub omega2: f64,
    /// `ω = sign(ω²) √|ω²|` \[rad/s\]; exactly 0 for a free motion of
    /// the mechanism (`|ω²| < 1e-10 EI/(ρA L⁴)` of its softest link).
    pub omega: f64,
    /// `ω/2π` \[Hz\] (signed as `ω`).
    pub frequency: f64,
    /// `2π/|ω|` \[s\].
    pub period: f64,
    /// Estimated error of `ω²` on the halved grid (`|Δ|/15` of the
    /// extrapolation) \[rad²/s²\].
    pub omega2_error: f64,
    /// The shape.
    pub shape: Shape,
}

/// The natural modes about the initial state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Modes {
    /// Link names, in model order.
    pub links: Vec<String>,
    /// The lowest modes, ascending in `ω²`.
    pub modes: Vec<Mode>,
    /// Finite eigenvalues of the discrete problem that were complex (a
    /// symmetric problem has none; counted, not silently dropped).
    pub complex: usize,
    /// Unknowns of the discrete problem.
    pub unknowns: usize,
    /// The independent counts of the eigenvalues near the shift, on the
    /// engine's grid and on the halved grid.
    pub counts: Vec<ModeCount>,
    /// Plain-words warnings (a count that disagrees with the modes found).
    pub warnings: Vec<String>,
}

/// An eigenvalue count by the argument principle
/// ([`eigen::count_in_disk`]) against the eigenvalues the iteration found
/// in the same disk of the `ω²` plane.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeCount {
    /// Intervals of the grid counted on (all links).
    pub intervals: usize,
    /// The disk's real span, `σ ± r` \[rad²/s²\] (the lower end below
    /// every mode of a stable state; the upper half-way between the last
    /// mode reported and the next).
    pub span: [f64; 2],
    /// Eigenvalues counted inside.
    pub counted: usize,
    /// Eigenvalues the iteration found inside (real and complex).
    pub found: usize,
    /// Vectors of the search space the iteration used.
    pub krylov: usize,
    /// Start vectors (more than one when the count showed an eigenvalue
    /// a single Krylov sequence missed: a double one).
    pub seeds: usize,
}

/// Critical load factors of the initial preload.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Buckling {
    /// Link names, in model order.
    pub links: Vec<String>,
    /// Positive factors `λ`, ascending: the tangent stiffness
    /// `K(λ) = K₀ + λ (K₁ − K₀)`, linear between the unloaded (`K₀`) and
    /// the preloaded state (`K₁`), is singular at `λ × preload`.
    pub factors: Vec<f64>,
    /// Estimated error of each factor on the halved grid.
    pub errors: Vec<f64>,
    /// The buckling shape of each factor.
    pub shapes: Vec<Shape>,
    /// Complex finite eigenvalues (counted).
    pub complex: usize,
    /// The independent counts (see [`Modes::counts`]).
    pub counts: Vec<ModeCount>,
    /// Plain-words warnings.
    pub warnings: Vec<String>,
}

/// Why an analysis could not run.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalysisError {
    /// The mechanism did not compile.
    Setup(SetupError),
    /// The initial state was not found (as `cmech run` reports it).
    Initial(Box<SimFailure>),
    /// The linear algebra failed, or the analysis does not apply.
    Analysis {
        /// Plain words.
        message: String,
        /// What to try.
        hint: String,
    },
}

impl std::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnalysisError::Setup(e) => write!(f, "{}", e.message),
            AnalysisError::Initial(e) => write!(f, "{}", e.reason),
            AnalysisError::Analysis { message, .. } => write!(f, "{message}"),
        }
    }
}

fn analysis(message: impl Into<String>, hint: &str) -> AnalysisError {
    AnalysisError::Analysis {
        message: message.into(),
        hint: hint.into(),
    }
}

/// The engine after its initial solve.
fn initial(m: &Mechanism) -> Result<Engine<'_>, AnalysisError> {
    let mut eng = Engine::new(m).map_err(AnalysisError::Setup)?;
    if eng.initialize().is_err() {
        // the transient run's own report of the same failure
        let mut once = m.clone();
        once.sim.duration = 0.0;
        let r = crate::analysis::transient::run(&once, &RunOptions::default(), &mut ());
        return Err(match r {
            Ok(res) => match res.failure {
                Some(f) => AnalysisError::Initial(Box::new(f)),
                None => analysis("the initial state was not found", "check the preload"),
            },
            Err(e) => AnalysisError::Setup(e),
        });
    }
    Ok(eng)
}

fn states_pencil(
    lay: &Layout,
    m: &Mechanism,
    st: &linearize::NodeStates,
) -> Result<Pencil, AnalysisError> {
    linearize::pencil(lay, m, st).map_err(|e| analysis(e.0, "check the joints"))
}

fn shape(lay: &Layout, p: &Pencil, st: &linearize::NodeStates, v: &[f64]) -> Shape {
    let mut links = Vec::new();
    let mut big: f64 = 0.0;
    for (lp, plan) in lay.links.iter().enumerate() {
        let mut nodes = Vec::new();
        for (j, (q, _)) in st[lp].iter().enumerate().take(plan.intervals() + 1) {
            let at = |c: usize| {
                let k = p.offset[lp] + 12 * j + c;
                v[k] * p.scale[k]
            };
            let (dx, dy) = (at(X), at(Y));
            big = big.max(dx.hypot(dy));
            nodes.push([q[X], q[Y], dx, dy, at(PSI)]);
        }
        links.push(nodes);
    }
    if big > 0.0 {
        for n in links.iter_mut().flatten() {
            for x in &mut n[2..] {
                *x /= big;
            }
        }
    }
    Shape(links)
}

/// `EI/(ρA L⁴)` of the softest link \[1/s²\]: the shift scale of the
/// frequency problem.
fn omega_scale(m: &Mechanism) -> f64 {
    m.links
        .iter()
        .map(|l| l.ei() / (l.rho_a() * l.length.powi(4)))
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold(f64::INFINITY, f64::min)
}

/// The grid the engine chose for `m`, every interval halved: each link's
/// `nodes` set to twice its intervals (the segments stay, so the interval
/// count is exactly doubled).
fn refined(m: &Mechanism, lay: &Layout) -> Mechanism {
    let mut fine = m.clone();
    for p in &lay.links {
        fine.links[p.link.index()].nodes = Some(2 * p.intervals() as u32);
        fine.links[p.link.index()].segments = Some(p.grid_segments() as u32);
    }
    fine
}

/// Eigenvalues on one grid and the shapes on it.
struct Spectrum {
    values: Vec<f64>,
    shapes: Vec<Shape>,
    complex: usize,
    unknowns: usize,
    links: Vec<String>,
    layout: Layout,
    count: ModeCount,
}

/// The eigenvalues of `(a, c)` nearest `sigma` and their independent
/// count (see [`ModeCount`]).
fn solve_counted(
    lay: &Layout,
    a: &linearize::Sparse,
    c: &linearize::Sparse,
    sigma: f64,
    count: usize,
    keep: impl Fn(f64) -> bool,
    hint: &str,
) -> Result<(eigen::Found, ModeCount), AnalysisError> {
    let found = eigen::smallest(a, c, sigma, count, keep).map_err(|e| analysis(e.0, hint))?;
    let mc = ModeCount {
        intervals: lay.links.iter().map(|p| p.intervals()).sum(),
        span: [sigma - found.radius, sigma + found.radius],
        counted: found.counted,
        found: found.in_disk,
        krylov: found.krylov,
        seeds: found.seeds,
    };
    Ok((found, mc))
}

/// The warning of a count that disagrees, if it does.
fn count_warning(what: &str, c: &ModeCount) -> Option<String> {
    (c.counted != c.found).then(|| {
        format!(
            "on the grid of {} intervals, {} eigenvalues lie in {what} ∈ ({:.6e}, {:.6e}) \
             but {} were found: a mode may be missing or doubled",
            c.intervals, c.counted, c.span[0], c.span[1], c.found
        )
    })
}

/// One grid's natural modes.
fn mode_spectrum(m: &Mechanism, count: usize) -> Result<Spectrum, AnalysisError> {
    let eng = initial(m)?;
    let lay = &eng.lay;
    let st = linearize::node_states(lay, &eng.ws);
    let p = states_pencil(lay, m, &st)?;
    let w0 = omega_scale(m);
    if !w0.is_finite() {
        return Err(analysis(
            "no link has a finite stiffness and mass",
            "check the materials",
        ));
    }
    // the pencil's s = −ω² enters as (A + s C) δ = 0: A δ = ω² C δ
    let (found, count) = solve_counted(
        lay,
        &p.a,
        &p.c,
        -0.37 * w0,
        count,
        |_| true,
        "the mechanism may be singular at its initial state",
    )?;
    let (pairs, complex) = (found.pairs, found.complex);
    Ok(Spectrum {
        values: pairs.iter().map(|e| e.value).collect(),
        shapes: pairs
            .iter()
            .map(|e| shape(lay, &p, &st, &e.vector))
            .collect(),
        complex,
        unknowns: p.a.n,
        links: lay.links.iter().map(|p| p.name.clone()).collect(),
        layout: lay.clone(),
        count,
    })
}

/// Richardson's extrapolation of a fourth-order eigenvalue from the grid
/// (`coarse`) and the halved grid (`fine`): `fine + (fine − coarse)/15`,
/// and `|fine − coarse|/15` as the estimate of the fine grid's error.
fn richardson(coarse: f64, fine: f64) -> (f64, f64) {
    let d = (fine - coarse) / 15.0;
    (fine + d, d.abs())
}

/// Pair the two grids' values by rank; fails when they disagree in count
/// or by more than 5 % (a mode the coarse grid does not resolve).
fn pair(coarse: &Spectrum, fine: &Spectrum) -> Result<Vec<(f64, f64)>, AnalysisError> {
    let n = coarse.values.len().min(fine.values.len());
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (coarse.values[i], fine.values[i]);
        let scale = a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        if (a - b).abs() > 0.05 * scale && scale > 1e-9 * fine.values[n - 1].abs() {
            return Err(analysis(
                format!(
                    "mode {}: the grid and the halved grid disagree ({a:.6e} vs {b:.6e})",
                    i + 1
                ),
                "ask for fewer modes or set more `nodes`",
            ));
        }
        out.push(richardson(a, b));
    }
    Ok(out)
}

/// The `count` lowest natural modes of `m` about its initial state (its
/// preload and gravity held; damping left out). Each `ω²` is extrapolated
/// from the engine's grid and the grid with every interval halved
/// (Richardson, fourth order); shapes are the halved grid's.
pub fn modes(m: &Mechanism, count: usize) -> Result<Modes, AnalysisError> {
    let coarse = mode_spectrum(m, count)?;
    let fine = mode_spectrum(&refined(m, &coarse.layout), count)?;
    let w0 = omega_scale(m);
    let pairs = pair(&coarse, &fine)?;
    let modes = pairs
        .iter()
        .zip(&fine.shapes)
        .map(|(&(value, err), shape)| {
            // a mechanism's free motion (a crank on its pivot): ω² = 0 to
            // roundoff, written as 0
            let value = if value.abs() < 1e-10 * w0 { 0.0 } else { value };
            let omega = value.signum() * value.abs().sqrt();
            Mode {
                omega2: value,
                omega,
                frequency: omega / TAU,
                period: TAU / omega.abs(),
                omega2_error: err,
                shape: shape.clone(),
            }
        })
        .collect();
    let counts = vec![coarse.count, fine.count];
    Ok(Modes {
        links: fine.links,
        modes,
        complex: fine.complex.max(coarse.complex),
        unknowns: fine.unknowns,
        warnings: counts
            .iter()
            .filter_map(|c| count_warning("ω²", c))
            .collect(),
        counts,
    })
}

/// One grid's critical load factors.
fn buckling_spectrum(m: &Mechanism, count: usize) -> Result<Spectrum, AnalysisError> {
    let eng = initial(m)?;
    let lay = &eng.lay;
    let st1 = linearize::node_states(lay, &eng.ws);
    let st0 = linearize::straight_states(lay, m)
        .map_err(|e| analysis(format!("the unloaded state: {e}"), "check the links"))?;
    let k0 = states_pencil(lay, m, &st0)?;
    let k1 = states_pencil(lay, m, &st1)?;
    // K(λ) = K₀ + λ (K₁ − K₀) singular: K₀ v = λ (K₀ − K₁) v
    let d = k0.a.minus(&k1.a);
    let (found, count) = solve_counted(
        lay,
        &k0.a,
        &d,
        -0.37,
        count,
        |l| l > 0.0,
        "the unloaded mechanism has a zero-stiffness motion: hold it",
    )?;
    let (pairs, complex) = (found.pairs, found.complex);
    Ok(Spectrum {
        values: pairs.iter().map(|e| e.value).collect(),
        shapes: pairs
            .iter()
            .map(|e| shape(lay, &k1, &st1, &e.vector))
            .collect(),
        complex,
        unknowns: k0.a.n,
        links: lay.links.iter().map(|p| p.name.clone()).collect(),
        layout: lay.clone(),
        count,
    })
}

/// The `count` lowest positive critical load factors of `m`'s preload
/// (extrapolated as the frequencies of [`modes`] are).
pub fn buckling(m: &Mechanism, count: usize) -> Result<Buckling, AnalysisError> {
    if matches!(m.initial, Initial::Straight) && m.gravity == [0.0, 0.0] {
        return Err(analysis(
            "buckling needs a preload: the initial state is straight and unloaded",
            "write `initial static { load P = force on LINK.END = (...) }`",
        ));
    }
    let coarse = buckling_spectrum(m, count)?;
    let fine = buckling_spectrum(&refined(m, &coarse.layout), count)?;
    let pairs = pair(&coarse, &fine)?;
    let counts = vec![coarse.count, fine.count];
    Ok(Buckling {
        links: fine.links,
        factors: pairs.iter().map(|p| p.0).collect(),
        errors: pairs.iter().map(|p| p.1).collect(),
        shapes: fine.shapes,
        complex: fine.complex.max(coarse.complex),
        warnings: counts
            .iter()
            .filter_map(|c| count_warning("the load factor", c))
            .collect(),
        counts,
    })
}

/// The first critical state of a preload on the engine's grid: the factor
/// `λ`, the straight state under `λ ×` the preload (`K₀`'s state plus `λ`
/// times the preload's change of it: exact for a prebuckling state linear
/// in the load) and the buckling mode, per link and node, in SI.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CriticalMode {
    /// Critical load factor.
    pub(crate) factor: f64,
    /// The state at the bifurcation.
    pub(crate) base: linearize::NodeStates,
    /// The mode `δq` (largest `|(δx, δy)|` not normalised).
    pub(crate) mode: Vec<Vec<crate::numerics::beam::State>>,
    /// The grid it was computed on.
    pub(crate) layout: Layout,
}

/// The lowest positive critical load factor of `m`'s preload with its
/// mode (one grid, no extrapolation).
pub(crate) fn critical_mode(m: &Mechanism) -> Result<CriticalMode, AnalysisError> {
    let eng = initial(m)?;
    let lay = &eng.lay;
    let st1 = linearize::node_states(lay, &eng.ws);
    let st0 = linearize::straight_states(lay, m)
        .map_err(|e| analysis(format!("the unloaded state: {e}"), "check the links"))?;
    let k0 = states_pencil(lay, m, &st0)?;
    let k1 = states_pencil(lay, m, &st1)?;
    let d = k0.a.minus(&k1.a);
    let pairs = eigen::smallest(&k0.a, &d, -0.37, 1, |l| l > 0.0)
        .map_err(|e| analysis(e.0, "the unloaded mechanism has a zero-stiffness motion"))?
        .pairs;
    let Some(first) = pairs.first() else {
        return Err(analysis(
            "the preload has no critical factor",
            "check the preload",
        ));
    };
    let lam = first.value;
    let base = st0
        .iter()
        .zip(&st1)
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|((q0, f0), (q1, f1))| {
                    (
                        std::array::from_fn(|i| q0[i] + lam * (q1[i] - q0[i])),
                        std::array::from_fn(|i| f0[i] + lam * (f1[i] - f0[i])),
                    )
                })
                .collect()
        })
        .collect();
    let mode = lay
        .links
        .iter()
        .enumerate()
        .map(|(lp, p)| {
            (0..=p.intervals())
                .map(|j| {
                    std::array::from_fn(|c| {
                        let k = k1.offset[lp] + 12 * j + c;
                        first.vector[k] * k1.scale[k]
                    })
                })
                .collect()
        })
        .collect();
    Ok(CriticalMode {
        factor: lam,
        base,
        mode,
        layout: lay.clone(),
    })
}

/// The number of eigenvalues `ω²` of `m`'s linearized problem about its
/// initial state, on the engine's grid, inside the disk of the `ω²` plane
/// whose diameter is `[lo, hi]` \[rad²/s²\] (the argument principle,
/// [`eigen::count_in_disk`]; independent of the iteration [`modes`] uses).
/// Neither end may be an eigenvalue.
pub fn count_modes(m: &Mechanism, lo: f64, hi: f64) -> Result<usize, AnalysisError> {
    if lo >= hi || lo.is_nan() || hi.is_nan() {
        return Err(analysis(
            format!("the span ({lo:e}, {hi:e}) is empty"),
            "give the lower end first",
        ));
    }
    let eng = initial(m)?;
    let lay = &eng.lay;
    let st = linearize::node_states(lay, &eng.ws);
    let p = states_pencil(lay, m, &st)?;
    eigen::count_in_disk(&p.a, &p.c, 0.5 * (lo + hi), 0.5 * (hi - lo))
        .map_err(|e| analysis(e.0, "move the ends away from the eigenvalues"))
}
