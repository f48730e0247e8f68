//! The stepper: history on the grid, statics with load continuation and
//! target finding, Newmark/generalized-α steps, energies and probes.
//!
//! Stage: sim. Fixed pipeline per step: forcing from history → predictor →
//! Newton on the shooting problem → field recovery → history update →
//! energies → probes.
//!
//! ## Where the history lives
//! Every stage of every interval (four per interval: RK4's stages, or
//! collocation's node, midpoint, midpoint, node) is an evaluation slot with
//! a Newmark history of `x, y, ψ` and of the slopes `x', y'`. What a slot
//! records is a [`Recovery`] choice, per link. A collocated link (the
//! default integrator) records its own stage states — the nodes and
//! midpoints of the collocation polynomial — so the history is exactly the
//! one the balance law used. An RK4 link records the node values and the
//! cubic Hermite midpoint (4th order) shared by stages 2 and 3: stable,
//! with an energy error from the interpolation error times the inertia
//! `ρA c ∝ 1/Δt²` that its 4λ node floor keeps small. Recording each RK4
//! stage's own state reproduces an unchanged state exactly (energy kept to
//! 8e-8 where Hermite gives 6.5e-5), but makes the twin slots at one `u`
//! independent degrees of freedom whose difference was measured to grow
//! at small steps. The stages integrate the displacement from the scheme's
//! reference position (see [`crate::numerics::beam`]). Energies use the
//! weights `Δs (1, 2, 2, 1)/6` on the slots (Simpson's rule for collocation).
//!
//! ## Initial accelerations (physics.md trap 1)
//! The history at `t = 0` pairs each field with the internal force density
//! `X₀` of the `t = 0` fields and `z̈₀ = X₀/ρ + g`. For a shape in static
//! equilibrium `X₀ = −ρg`, so `z̈₀ = 0` in the interior (and `ψ̈₀ = 0`: the
//! paper's eq. 14 keeps `EI ψ''/ρI` but drops the balancing shear term).
//! Ends held at a fixed ground point get `z̈₀ = 0`. For an inextensible or
//! rigid link the axial force is a multiplier: its jump at the release is not
//! in `z̈₀`; the scheme absorbs it in the first step (the pair `(X₀, z̈₀)`
//! stays consistent).
//!
//! ## Releasing a preload (issues 3, 6)
//! An `initial static` start whose loads vanish at `t = 0⁺` has no smooth
//! post-release acceleration: the end load's jump makes it a delta at the
//! loaded end, which the stage-point history cannot hold. The history above
//! is the *pre*-release pair (consistent with the load `P₀` at `t = 0`), so
//! the scheme's own first step sees a load going from `P₀` to 0 over Δt
//! ([`Start::Jump`]): its force averaging (`α_f X₀`, or `a₀ = 0` in
//! Newmark's kinematics) adds an impulse ≈ `α_f P₀ Δt` (`½ P₀ Δt` for the
//! trapezoidal rule), an O(Δt) error in every mode. The default
//! ([`Start::Release`]) takes the first step by Newmark `(β, γ) = (½, 1)`,
//! whose update uses neither `a₀` nor `X₀`, with the load at `t₁` (zero);
//! its accelerations `a₁` balance `X₁`, a consistent pair from which the
//! scheme continues. Its local error is `O(ω⁴Δt³)` in the velocity of a
//! resolved mode (the exact `ȧ₀` of each mode is 0), so the released rod
//! converges at the scheme's order. Measured, the rod (generalized-α 0.8,
//! 160 intervals): the mean of `tip.y` under the window `sin⁴(πt/1 s)`
//! converges at order 2.01–2.03 over Δt = 20 … 1.25 ms (2.5 on to
//! 0.625 ms, differences of 5e-6 m; the old start: 1.33 falling to
//! 1.12). At a fixed time, against `tip.y(1 s)` = 0.29295 ± 3e-4 m
//! (Δt = 0.4 … 0.156 ms, ~480 intervals), the error is 3.2e-3 (10 ms),
//! 1.8e-3 (2.5 ms), 9e-4 (1 ms), 2e-4 (0.8 ms), against 1.5e-2, 6.7e-3,
//! 1.1e-3 (0.625 ms), 1e-3 (0.3125 ms) with the old start (40 nodes and
//! the node floor). A fixed time shows no clean order with any start: the
//! release puts a tip amplitude ∝ ω⁻² in every mode and the phase error
//! grows like ω³Δt²t, so the error is led by the highest marginally
//! resolved mode (a 40-mode linear model shows the same with the exact
//! start below; `examples/release_start.rs`). For 1e-3 m in `tip.y(1 s)`
//! modes 2 (ω = 83 rad/s, 2.5 % of the amplitude) and 3 (233 rad/s,
//! 0.3 %) must be in phase: Δt ≲ 1 ms.
//!
//! Alternatives measured (`examples/release_start.rs`): (a) graded start-up
//! sub-steps `Δt/2^k, Δt/2^k, …, Δt/2` ([`Start::Graded`]) only shrink the
//! impulse by `2^k`: still first order (windowed-mean orders 1.8 falling
//! to 1.25 at k = 2), and `k > SEGMENT_HALVINGS` leaves the layout's
//! segment sizing (k = 4 measured erratic).
//! (b) The exact start carries the delta as an end term: with the delta
//! weight `A = −P₀` of `ρ z̈₀`, zero displacement and the scheme's
//! recursion `Aₙ₊₁ = −Vₙ/(βΔt) − (1/(2β) − 1)Aₙ`,
//! `Vₙ₊₁ = Vₙ + Δt((1−γ)Aₙ + γAₙ₊₁)` and
//! `(1−α_f)Xₙ₊₁ + α_f Xₙ = (1−α_m)Aₙ₊₁ + α_m Aₙ` (`X₀ = −P₀`), the
//! smooth fields see the extra end load `−Xₙ`. It is the ω → ∞ limit of the scheme (eigenvalues −ρ∞): for the
//! trapezoidal rule an end load ±P₀ alternating forever; it leaves a
//! velocity delta `V₁ = Δt A (1 − γ/(2β))`, zero only for `γ = 2β`
//! (Newmark's trapezoidal rule; generalized-α: `(γ−½)²/(γ+½)²`, 1 % at
//! ρ∞ = 0.8). On the linear modal model it gives the same errors as the
//! `(½, 1)` step to within 2 % (windowed mean: 6.39e-4 vs 6.49e-4 at 10 ms),
//! and it needs an end-load input in the shooting residuals: not taken.
//!
//! Energy: the release is instantaneous and does no work (`energy.work`
//! gains nothing from it). The `(½, 1)` step keeps no energy in the modes
//! it cannot resolve (`ωΔt ≳ 1`; their share of `E₀` ∝ Δt^1.5 for a tip
//! load): measured `K + V` after the first step `E₀ (1 − 4.1e-3)` at
//! 10 ms, `(1 − 1.5e-4)` at 1 ms (the 400-mode linear model: 4.7e-3,
//! 1.5e-4) — the scheme's numerical loss, like generalized-α's. The old
//! start booked the same energy as the negative work `½ P₀ Δr` of a load
//! ramped down over the first step (the modes it cannot resolve unload
//! quasi-statically there too); over 2 s at 10 ms the rod's loss is now
//! 0.83 % of `E₀` (generalized-α 0.8; was 0.49 %).
//!
//! ## The trapezoidal rule on the paper's rod (physics.md trap 2)
//! Measured: with `(½, ½)` at Δt = 10 ms the rod runs its first cycle (what
//! the paper's Fig. 3 shows) with `K + V` within 1.1 % and then a growing
//! step-to-step oscillation makes Newton fail near t ≈ 0.9 s. The same
//! happens from a smooth start (tip force ramped as `(1 − cos 4πt)²`) at
//! large amplitude, with or without shear, rotary inertia or extensibility,
//! and for any Δt from 1 to 10 ms, while at small amplitude energy is kept
//! to 1e-7: it is the rule's lack of energy conservation for the
//! geometrically nonlinear internal forces with stiff (axial, shear)
//! components it does not damp (Simo & Tarnow 1992; Kuhl & Crisfield 1999),
//! not the release. The paper's single cycle does not reach it. A little
//! high-frequency dissipation cures it: generalized-α with ρ∞ ≤ 0.9 runs the
//! 2 s at 10 ms (loss 0.44–0.49 % of E₀); ρ∞ = 0.95 still fails at 1.2 s.
//! The trapezoidal rule also shows a weak instability of the space–time
//! discretisation at small steps (Δt ≤ 2.5 ms for the rod, after ~1000
//! steps); generalized-α is the robust choice.
//!
//! ## The energy–momentum scheme (`scheme = energy_momentum`)
//! Opt-in. The step is the mean-acceleration rule (generalized-α with
//! `(α_m, α_f, β, γ) = (½, 0, ¼, ½)`: `X_{n+1} = ρ (v_{n+1} − v_n)/Δt`, no
//! `z̈_n`) against discrete-gradient resultants
//! ([`beam::Section::rhs_em`]: `M = EI κ̄`, the axial and shear forces of
//! the mean direction `θ_m`), with every applied load at the mean of its
//! values at `t_n` and `t_{n+1}` (a released preload at ½P₀ on the first
//! step, matching its work ½P₀·Δr) and the damping force `ρσ v_{n+1}`
//! counted as `ρσ v_{n+1}·Δr`. Each stage slot keeps its previous fields
//! `(κ, ε, θ, γ)` (`Forcing::prev`), updated from the new ones after every
//! accepted step. The link ODE is then integrated by Hermite–Simpson
//! collocation ([`beam::collocate`]) and the slots record their own
//! stage states ([`Recovery::Stages`]): the collocation's stage states are
//! the nodes and the Hermite midpoints, so the recorded history is exactly
//! the one the balance law used and no two slots at one `u` differ (with
//! RK4 the stage twins grow — see [`Recovery`] — and the Hermite record
//! leaves an `O(Δu⁴)·c` mismatch that dominates at small steps: 4 % of
//! the input on the four-bar at 1 ms). Measured `|K + V + D − W − E₀|` over
//! the scale: four-bar (rigid crank/rocker) 1.6e-5 at 10 ms, 5.3e-6 at
//! 5 ms, 1.4e-7 at 1 ms; the rod released at 10 ms 4.3e-8; slider-crank
//! 8.8e-10 — where the trapezoidal rule fails (rod 0.9 s, four-bar
//! 0.76–1.4 s) and generalized-α 0.8 loses 0.5–11 %. Cost (solver wall,
//! shipped files and steps, against the file's scheme): four-bar 0.107 vs
//! 0.065 s, rod 0.060 vs 0.022 s, slider-crank 0.091 vs 0.050 s (1.6–2.7×;
//! the paper's four-bar with rigid crank and rocker, 40 nodes, 5 ms:
//! 166 vs 80 ms, 2.1×), with about as many outer Newton iterations once
//! the segments are sized for the halved stiffnesses ([`segment_c`]). The
//! extra is the collocation: each interval's Newton takes 1.7–1.9 rounds
//! of two tangent evaluations (warm-started from the last evaluation, see
//! [`beam::collocate`]) where RK4 takes four explicit stages.
//!
//! ## Reference
//! Simo, J. C., Tarnow, N. (1992), ZAMP 43, 757–792.
//! Kuhl, D., Crisfield, M. A. (1999), IJNME 45, 569–599.
//! Chung, J., Hulbert, G. M. (1993), J. Appl. Mech. 60, 371–375.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::{Column, SetupError, ShapeFrame, SimStats};
use crate::model::{End, Initial, JointKind, LinkEnd, Load, Mechanism, Origin, ProbeKind, Scheme};
use crate::numerics::beam::{self, State, H, MOM, PSI, V, X, Y};
use crate::numerics::newton::{self, Linear, NewtonReport, NewtonSettings, Termination};
use crate::numerics::scheme::{PointHistory, SchemeParams, StepCoefficients};
use crate::shooting::{Context, Layout, LoadMean, Problem, Workspace};

/// What the time history records at the RK4 evaluation points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recovery {
    /// Each stage's own state: exact reproduction of an unchanged state
    /// (the trapezoidal rule then keeps a small-amplitude rod's energy to
    /// 8e-8 at Δt = 5 ms), but stages 2/3 and 4/1 at the same `u` become
    /// twin degrees of freedom whose difference grows: measured unstable at
    /// Δt ≤ 2.5 ms (rod, trapezoidal) and ≤ 1 ms (generalized-α 0.9).
    /// Not used with RK4; the record of collocated links (the default),
    /// whose Hermite–Simpson stages have no twin states.
    Stages,
    /// The node values and the cubic Hermite midpoint (4th order) shared by
    /// the stages at the same `u` (RK4 links): stable; the interpolation
    /// error, multiplied by the inertia `ρA c ∝ 1/Δt²`, shows as an energy
    /// error that RK4's node floor (`λ·Δu ≤ ¼`) keeps near 1e-4 (rod,
    /// 0.5–5 ms).
    Hermite,
}

/// How the time loop leaves a released preload (an `initial static` start
/// whose static loads drop to zero at `t = 0⁺`). Starts that release
/// nothing (straight, or static under gravity or the dynamic loads alone)
/// always take the scheme's own steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// The scheme's own first step, the load going from `P₀` at 0 to 0 at
    /// Δt: the force averaging (`α_f X₀`, or `a₀ = 0` in Newmark's
    /// kinematics) applies an extra impulse ≈ `α_f P₀ Δt` (`½ P₀ Δt` for
    /// the trapezoidal rule): first order. Kept for study.
    Jump,
    /// [`Start::Jump`] over a first step cut into `Δt/2^k, Δt/2^k,
    /// Δt/2^(k−1), …, Δt/2`: the impulse error shrinks by `2^k`, the order
    /// stays one. Kept for study; `k ≤` [`SEGMENT_HALVINGS`] keeps the
    /// sub-steps within the layout's segment sizing.
    Graded(u32),
    /// The first step by Newmark `(β, γ) = (½, 1)` (default): its update
    /// `z₁ = z₀ + Δt v₀ + ½Δt² a₁`, `v₁ = v₀ + Δt a₁` uses neither `a₀` nor
    /// `X₀`, so the post-release acceleration (a delta at the loaded end)
    /// is never needed; the load is zero at `t₁`. See the module doc.
    Release,
}

/// Largest number of step halvings tried after a failed Newton solve.
pub const MAX_HALVINGS: u32 = 3;

/// Halvings of Δt the automatic segment counts are sized for: the layout's
/// segments keep `λ ≤ LAMBDA_MAX` per segment at `Δt / 2^SEGMENT_HALVINGS`
/// (λ ∝ Δt^{-1/2} for bending), because the segment count is fixed for the
/// run while a halved step raises λ. Measured on the paper's four-bar at
/// 5 ms (generalized-α 0.8): sized for Δt itself (λ ≈ 5 per coupler
/// segment) Newton stalls at the coupler's snap-through (t ≈ 0.345 s,
/// 30 iterations at ‖r‖ ≈ 2e-3) and the half steps fail at their first
/// evaluation (the predictor's error, amplified by e^λ along a segment,
/// gives coupler forces beyond κGA); sized for Δt/2 or Δt/4 the full
/// 1.5 s runs, with at most 13 and 5 Newton iterations per step. Δt/4 costs
/// no time (rod, slider-crank, four-bar at 2 ms: within ±3 %); Δt/8 cost
/// the four-bar at 2 ms ×1.8 (measured with the earlier dense/banded-QR
/// switch at n = 80).
pub const SEGMENT_HALVINGS: u32 = 2;

/// History at one RK4 stage of one link: `x, y, ψ, x', y'`.
type StageHist = [PointHistory; 5];

/// Energies at one time \[J\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energies {
    /// Kinetic (translational + rotational).
    pub kinetic: f64,
    /// Strain (bending + shear + axial).
    pub strain: f64,
    /// Work of the applied loads and gravity since t = 0.
    pub work: f64,
    /// Loss to mass-proportional damping since t = 0.
    pub dissipated: f64,
}

/// The stepper state.
#[derive(Debug)]
pub struct Engine<'m> {
    m: &'m Mechanism,
    /// The dynamic layout.
    pub lay: Layout,
    ws: Workspace,
    pattern: Vec<(usize, usize)>,
    lin: Linear,
    params: SchemeParams,
    dt: f64,
    /// Size of the last accepted (sub)step \[s\].
    last_dt: f64,
    /// What the history records at each link's stage slots.
    recovery: Vec<Recovery>,
    /// How a released preload starts (read by [`Engine::initialize`]).
    pub start: Start,
    /// The next step is the first after a released preload.
    start_pending: bool,
    /// Per link, the history of every RK4 stage (`STAGES` per interval).
    hist: Vec<Vec<StageHist>>,
    /// Per link, the history of `x, y` at the nodes (reference positions).
    nhist: Vec<Vec<[PointHistory; 2]>>,
    /// Unknowns of the last converged step and the one before.
    z: Vec<f64>,
    z_prev: Option<Vec<f64>>,
    z_prev2: Option<Vec<f64>>,
    /// The last two accepted steps had the same size.
    same_steps: bool,
    /// Time of the last converged state \[s\].
    pub t: f64,
    /// Output steps completed (`t = k·Δt` between sub-steps).
    k: usize,
    /// Energies now.
    pub energy: Energies,
    /// Counters.
    pub stats: SimStats,
    /// Found load of the initial target search.
    pub found_load: Option<f64>,
    /// Load-end positions/angles at the last step (for work).
    load_pos: Vec<[f64; 3]>,
    /// Ground-clamp end moments and angles at the last step.
    clamp_state: Vec<(usize, LinkEnd, f64, f64)>,
    dissipation_rate: f64,
    /// Released preload: per load, (force or torque values, positions at 0).
    released: Vec<(Load, [f64; 3], [f64; 3])>,
}

/// A failed solve (static or dynamic).
#[derive(Debug, Clone, PartialEq)]
pub struct SolveFailure {
    /// Newton's report.
    pub report: NewtonReport,
    /// Load factor reached (statics).
    pub lambda: Option<f64>,
}

impl<'m> Engine<'m> {
    /// Compile `m` and set up the grid.
    pub fn new(m: &'m Mechanism) -> Result<Self, SetupError> {
        let s = &m.sim;
        if !(s.step.is_finite() && s.step > 0.0 && s.duration.is_finite() && s.duration >= 0.0) {
            return Err(SetupError {
                message: "the time step and duration must be positive and finite".into(),
                origins: vec![Origin::Simulate],
                hint: "set `step` and `duration` in the `simulate` block".into(),
            });
        }
        let params = SchemeParams::from_scheme(&s.scheme);
        let c = params.step(s.step, 0.0).c();
        let lay = Layout::with_segment_c(m, c, segment_c(&params, s.step), false).map_err(|e| {
            SetupError {
                message: e.message,
                origins: e.origins,
                hint: "check that every link end is held or free as intended".into(),
            }
        })?;
        let ws = Workspace::new(&lay);
        // collocation's stage states are the nodes and midpoints (see
        // beam::collocate): it records them
        let recovery = lay
            .links
            .iter()
            .map(|p| {
                if p.collocation {
                    Recovery::Stages
                } else {
                    Recovery::Hermite
                }
            })
            .collect();
        let pattern = lay.pattern();
        let lin = Linear::new(lay.dim(), &pattern);
        let hist = lay
            .links
            .iter()
            .map(|p| vec![[PointHistory::default(); 5]; beam::STAGES * p.intervals()])
            .collect();
        let z = lay.straight(m);
        let nhist = lay
            .links
            .iter()
            .map(|p| vec![[PointHistory::default(); 2]; p.intervals() + 1])
            .collect();
        Ok(Engine {
            nhist,
            m,
            lay,
            ws,
            pattern,
            lin,
            params,
            dt: s.step,
            last_dt: s.step,
            recovery,
            start: Start::Release,
            start_pending: false,
            hist,
            z,
            z_prev: None,
            z_prev2: None,
            same_steps: false,
            t: 0.0,
            k: 0,
            energy: Energies::default(),
            stats: SimStats::default(),
            found_load: None,
            load_pos: Vec::new(),
            clamp_state: Vec::new(),
            dissipation_rate: 0.0,
            released: Vec::new(),
        })
    }

    /// Record `r` at every link's stage slots (an experiment's choice; the
    /// default is [`Recovery::Stages`] for collocated links, else
    /// [`Recovery::Hermite`]). Call before [`Engine::initialize`].
    pub fn set_recovery(&mut self, r: Recovery) {
        self.recovery.iter_mut().for_each(|x| *x = r);
    }

    fn settings(&self) -> NewtonSettings {
        // Roundoff floor of the scaled residual: the inertia terms k·ξ
        // (k = ρA c ∝ λ⁴) amplify the last bits of the states.
        let c = self.params.step(self.dt, 0.0).c();
        let lam = self
            .m
            .links
            .iter()
            .map(|l| crate::shooting::growth(l, c))
            .fold(1.0f64, f64::max);
        NewtonSettings {
            tol: self.m.sim.newton_tol,
            max_iterations: self.m.sim.max_iterations as usize,
            floor: (64.0 * f64::EPSILON * lam.powi(4)).max(self.m.sim.newton_tol),
        }
    }

    fn count(&mut self, rep: &NewtonReport) {
        self.stats.newton_iterations += rep.iterations;
        self.stats.residual_evaluations += rep.evaluations;
    }

    /// Name and origin of residual `i` of the dynamic layout.
    pub fn residual_entry(&self, i: usize) -> Option<(String, Origin)> {
        self.lay
            .residuals
            .get(i)
            .map(|e| (e.name.clone(), e.origin))
    }

    /// Name and origin of unknown `i` (the static layout's extra unknown
    /// is the found load).
    pub fn unknown_entry(&self, i: usize) -> Option<(String, Origin)> {
        match self.lay.unknowns.get(i) {
            Some(e) => Some((e.name.clone(), e.origin)),
            None => Some(("initial: found load".into(), Origin::Initial)),
        }
    }

    /// Name and origin of residual `i` of the static layout (the dynamic
    /// one plus the target).
    pub fn static_residual_entry(&self, i: usize) -> Option<(String, Origin)> {
        self.residual_entry(i)
            .or_else(|| Some(("initial: target".into(), Origin::Initial)))
    }

    /// Solve the initial state (straight, or static equilibrium), set the
    /// history and the energies.
    pub fn initialize(&mut self) -> Result<(), (SolveFailure, Option<(String, Origin)>)> {
        if let Initial::Static { .. } = self.m.initial {
            self.statics()?;
        } else {
            // the assembled configuration; check it satisfies the joints
            let ctx = Context {
                t: 0.0,
                lambda: Some(0.0),
                mean: None,
            };
            let (lay, mut ws) = (self.lay.clone(), Workspace::new(&self.lay));
            self.set_static_forcing(&lay, &mut ws, 0.0);
            let mut prob = Problem {
                lay: &lay,
                ws: &mut ws,
                ctx,
                evaluations: 0,
            };
            let mut z = self.z.clone();
            let settings = self.settings();
            let rep = newton::solve(&mut prob, &mut self.lin, &self.pattern, &mut z, &settings);
            self.count(&rep);
            if rep.termination != Termination::Converged {
                let e = lay
                    .residuals
                    .get(rep.worst)
                    .map(|e| (e.name.clone(), e.origin));
                return Err((
                    SolveFailure {
                        report: rep,
                        lambda: None,
                    },
                    e,
                ));
            }
            self.z = z;
            self.ws = ws;
        }
        self.init_history();
        Ok(())
    }

    fn set_static_forcing(&self, lay: &Layout, ws: &mut Workspace, lambda: f64) {
        static_forcing(self.m, lay, ws, lambda);
    }
}

/// Strain-energy density ×2 at state `q` (`M²/EI + κGA γ² + EA ε²`,
/// \[J/m\]; 0 for a rigid link) and the centre-line slope `(x', y')` in `u`
/// (zero where the strains cannot be evaluated).
fn energy_density(sec: &beam::Section, q: &State) -> (f64, [f64; 2]) {
    if sec.rigid {
        return (0.0, sec.slope(q).unwrap_or([0.0, 0.0]));
    }
    let mut d = q[MOM] * q[MOM] / sec.ei;
    let mut sl = [0.0, 0.0];
    if let Ok(st) = sec.strain(q[PSI], q[H], q[V]) {
        if let Some(kga) = sec.kga {
            d += kga * st.gamma * st.gamma;
        }
        if let Some(ea) = sec.ea {
            d += ea * st.eps * st.eps;
        }
        let l = sec.length * (1.0 + st.eps);
        sl = [l * st.cos_t, l * st.sin_t];
    }
    (d, sl)
}

/// Previous-step fields of the energy–momentum scheme from a state that
/// satisfies the standard relations (`M = EI ψ_s`, the shear/axial root).
fn standard_prev(sec: &beam::Section, q: &State) -> beam::Prev {
    if sec.rigid {
        return beam::Prev::new(0.0, 0.0, q[PSI], 0.0);
    }
    let st = sec.strain(q[PSI], q[H], q[V]);
    let (eps, gamma) = st.map_or((0.0, 0.0), |st| (st.eps, st.gamma));
    beam::Prev::new(q[MOM] / sec.ei, eps, q[PSI] + gamma, gamma)
}

/// Energy–momentum scheme: strain-energy density ×2 \[J/m\] of the new
/// fields at a slot with state `q` (algorithmic `M = EI κ̄`) and previous
/// fields `p`, and the new fields (`κ₁ = 2M/EI − κ₀`, `ε₁`, `θ₁`,
/// `γ₁ = θ₁ − ψ₁`).
fn em_density(sec: &beam::Section, q: &State, p: &beam::Prev) -> (f64, beam::Prev) {
    let Ok(st) = sec.em_strain(q[PSI], q[H], q[V], p) else {
        // not reached after a converged step (the same evaluation succeeded)
        return (energy_density(sec, q).0, standard_prev(sec, q));
    };
    let kappa = if sec.rigid {
        0.0
    } else {
        2.0 * q[MOM] / sec.ei - p.kappa
    };
    let gamma = st.theta - q[PSI];
    let mut d = 0.0;
    if !sec.rigid {
        d += sec.ei * kappa * kappa;
        if let Some(kga) = sec.kga {
            d += kga * gamma * gamma;
        }
        if let Some(ea) = sec.ea {
            d += ea * st.eps * st.eps;
        }
    }
    (d, beam::Prev::new(kappa, st.eps, st.theta, gamma))
}

/// Inertia coefficient the automatic segment counts are chosen for: that
/// of the finest sub-step [`SEGMENT_HALVINGS`] halvings reach.
///
/// Energy–momentum: twice that. Its resultants are means of the old and
/// new strains (`ψ' = L(2M/EI − κ₀)`, `γ₁ = 2T/κGA − γ₀`, `ε₁ = 2 cos(δ/2)
/// N/EA − ε₀`), so the spatial ODE sees half of every stiffness and grows
/// at `c` like the standard one at `2c`. Measured (5 ms): the paper's
/// four-bar (rigid crank and rocker, 40 nodes) 5.6 → 4.7 Newton iterations
/// per step (evaluations 7.7 → 5.9), `four_bar.mech` 3.4 → 3.1 (coupler 5 →
/// 6 segments, 55 → 54 intervals), `slider_crank.mech` 2.2 → 2.0 (conrod 3
/// → 4 segments); `steel_rod.mech` unchanged.
pub fn segment_c(params: &SchemeParams, dt: f64) -> f64 {
    let em = *params == SchemeParams::from_scheme(&Scheme::EnergyMomentum);
    let c = params
        .step(dt * 0.5f64.powi(SEGMENT_HALVINGS as i32), 0.0)
        .c();
    if em {
        2.0 * c
    } else {
        c
    }
}

fn static_forcing(m: &Mechanism, lay: &Layout, ws: &mut Workspace, lambda: f64) {
    {
        let g = m.gravity;
        for (lp, p) in lay.links.iter().enumerate() {
            let l = &m.links[p.link.index()];
            let f = &mut ws.forcing[lp];
            f.collocation = p.collocation;
            f.k = [0.0, 0.0];
            for b in f.b.iter_mut() {
                *b = [
                    l.rho_a() * g[0] * lambda,
                    l.rho_a() * g[1] * lambda,
                    0.0,
                    0.0,
                    0.0,
                ];
            }
            for r in f.r.iter_mut() {
                *r = [0.0, 0.0];
            }
        }
    }
}

/// Largest change of any scaled unknown (lengths by `L`, forces by
/// `EI/L²`, moments by `EI/L`, angles in rad) accepted in one load increment
/// of the static continuation. Larger jumps are retried with half the
/// increment, so the continuation follows one equilibrium branch (without it
/// a tip load of PL²/EI = 15 applied at once converges to a folded-back
/// branch).
const MAX_STATIC_CHANGE: f64 = 1.0;

/// Smallest load increment below which a large change is accepted anyway
/// (a genuine snap under load).
const MIN_STATIC_INCREMENT: f64 = 1e-3;

impl<'m> Engine<'m> {
    fn statics(&mut self) -> Result<(), (SolveFailure, Option<(String, Origin)>)> {
        let c = self.params.step(self.dt, 0.0).c();
        let slay = match Layout::with_segment_c(self.m, c, segment_c(&self.params, self.dt), true) {
            Ok(l) => l,
            Err(e) => {
                return Err((
                    SolveFailure {
                        report: NewtonReport {
                            iterations: 0,
                            residual_norm: f64::NAN,
                            worst: 0,
                            evaluations: 0,
                            termination: Termination::EvalFailed(e.message),
                        },
                        lambda: Some(0.0),
                    },
                    None,
                ))
            }
        };
        let mut ws = Workspace::new(&slay);
        let pattern = slay.pattern();
        let mut lin = Linear::new(slay.dim(), &pattern);
        let mut z0 = slay.straight(self.m);
        let mut found_first = None;
        if slay.has_found {
            if let Initial::Static {
                loads,
                find: Some(f),
            } = &self.m.initial
            {
                let v = match (loads.get(f.load), f.component) {
                    (Some(Load::Force { fx, .. }), crate::model::LoadComponent::Fx) => fx.eval(0.0),
                    (Some(Load::Force { fy, .. }), crate::model::LoadComponent::Fy) => fy.eval(0.0),
                    (Some(Load::Torque { value, .. }), _) => value.eval(0.0),
                    _ => 0.0,
                };
                let n = slay.dim();
                found_first = Some(v / slay.unknowns[n - 1].scale);
                z0[n - 1] = 0.0;
            }
        }
        let settings = self.settings();
        // λ = 0 must hold for the assembled shape
        let mut lam = 0.0;
        let mut z = z0.clone();
        let mut hist: Vec<(f64, Vec<f64>)> = Vec::new();
        let mut dl: f64 = 1.0;
        let mut first = true;
        loop {
            let target = if first { 0.0 } else { (lam + dl).min(1.0) };
            let mut guess = z.clone();
            if hist.len() >= 2 {
                let (l1, z1) = &hist[hist.len() - 1];
                let (l0, z0) = &hist[hist.len() - 2];
                let w = (target - l1) / (l1 - l0);
                for i in 0..guess.len() {
                    guess[i] = z1[i] + w * (z1[i] - z0[i]);
                }
            } else if !first {
                if let (Some(v), true) = (found_first, hist.len() == 1) {
                    let n = guess.len();
                    guess[n - 1] = v * target;
                }
            }
            self.set_static_forcing(&slay, &mut ws, target);
            let mut prob = Problem {
                lay: &slay,
                ws: &mut ws,
                ctx: Context {
                    t: 0.0,
                    lambda: Some(target),
                    mean: None,
                },
                evaluations: 0,
            };
            let rep = newton::solve(&mut prob, &mut lin, &pattern, &mut guess, &settings);
            self.count(&rep);
            // A converged increment that moves the (scaled) unknowns by
            // more than MAX_STATIC_CHANGE may have jumped to another
            // equilibrium branch: take a smaller increment instead.
            let change = guess
                .iter()
                .zip(&z)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let jumped = !first && change > MAX_STATIC_CHANGE && dl > MIN_STATIC_INCREMENT;
            if rep.termination == Termination::Converged && jumped {
                dl *= 0.5;
            } else if rep.termination == Termination::Converged {
                lam = target;
                z = guess;
                hist.push((lam, z.clone()));
                if first {
                    first = false;
                    continue;
                }
                if lam >= 1.0 {
                    break;
                }
                dl = (dl * 2.0).min(1.0);
            } else {
                if first
                    || dl < 1e-4
                    || matches!(rep.termination, Termination::Singular { .. }) && dl < 1e-2
                {
                    let e = slay
                        .residuals
                        .get(rep.worst)
                        .map(|e| (e.name.clone(), e.origin));
                    return Err((
                        SolveFailure {
                            report: rep,
                            lambda: Some(lam),
                        },
                        e,
                    ));
                }
                dl *= 0.25;
            }
        }
        // integrate once more at λ = 1 to fill the dynamic workspace
        if slay.has_found {
            let n = slay.dim();
            self.found_load = Some(z[n - 1] * slay.unknowns[n - 1].scale);
        }
        let nd = self.lay.dim();
        self.z = z[..nd].to_vec();
        static_forcing(self.m, &self.lay, &mut self.ws, 1.0);
        let mut prob = Problem {
            lay: &self.lay,
            ws: &mut self.ws,
            ctx: Context {
                t: 0.0,
                lambda: Some(1.0),
                mean: None,
            },
            evaluations: 0,
        };
        prob.integrate(&self.z, false).map_err(|e| {
            (
                SolveFailure {
                    report: NewtonReport {
                        iterations: 0,
                        residual_norm: f64::NAN,
                        worst: 0,
                        evaluations: 0,
                        termination: Termination::EvalFailed(e.error.to_string()),
                    },
                    lambda: Some(1.0),
                },
                None,
            )
        })?;
        Ok(())
    }

    /// Stage `(state in displacement form, absolute slope)` at slot `p`
    /// (`STAGES·j + s`) of link plan `lp`.
    fn stage(&self, lp: usize, p: usize) -> (State, [f64; 2]) {
        let nd = self.ws.node(&self.lay, lp, p / beam::STAGES);
        (nd.sq[p % beam::STAGES], nd.ss[p % beam::STAGES])
    }

    /// Absolute state and slope at slot `p` as the history records it: the
    /// stage itself ([`Recovery::Stages`]) or the node / Hermite midpoint
    /// at the slot's `u` ([`Recovery::Hermite`]). With `r` the slot's
    /// reference (stage form only).
    fn slot(&self, lp: usize, p: usize, r: [f64; 2]) -> (State, [f64; 2]) {
        match self.recovery[lp] {
            Recovery::Stages => {
                let (mut q, sl) = self.stage(lp, p);
                q[X] += r[0];
                q[Y] += r[1];
                (q, sl)
            }
            Recovery::Hermite => {
                let j = p / beam::STAGES;
                let nd = |i| self.ws.node(&self.lay, lp, i);
                match p % beam::STAGES {
                    0 => (nd(j).q, [nd(j).f[X], nd(j).f[Y]]),
                    3 => (nd(j + 1).q, [nd(j + 1).f[X], nd(j + 1).f[Y]]),
                    _ => {
                        let plan = &self.lay.links[lp];
                        let q = beam::hermite(nd(j), nd(j + 1), plan.du(), 0.5);
                        let sl = plan.section.slope(&q).unwrap_or([0.0, 0.0]);
                        (q, sl)
                    }
                }
            }
        }
    }

    /// RK4 quadrature weights of the stage slots over a link of length
    /// `len`: `Δs (1, 2, 2, 1)/6` per interval.
    fn stage_weights(&self, lp: usize) -> Vec<f64> {
        let p = &self.lay.links[lp];
        let ds = p.section.length * p.du();
        (0..beam::STAGES * p.intervals())
            .map(|i| ds * [1.0, 2.0, 2.0, 1.0][i % beam::STAGES] / 6.0)
            .collect()
    }

    fn init_history(&mut self) {
        let g = self.m.gravity;
        let released = matches!(self.m.initial, Initial::Static { .. });
        for lp in 0..self.lay.links.len() {
            let l = &self.m.links[self.lay.links[lp].link.index()];
            // X₀ of the t = 0 fields: −ρg in equilibrium, 0 straight;
            // z̈₀ = X₀/ρ + g.
            let xa = |k: usize| if released { -l.rho_a() * g[k] } else { 0.0 };
            let at = |z: f64, a: f64, x: f64| PointHistory { z, v: 0.0, a, x };
            for p in 0..self.hist[lp].len() {
                // the initial integration had r = 0: stage states are absolute
                let (q, sl) = self.slot(lp, p, [0.0, 0.0]);
                let aa = |k: usize| xa(k) / l.rho_a() + g[k];
                self.hist[lp][p] = [
                    at(q[X], aa(0), xa(0)),
                    at(q[Y], aa(1), xa(1)),
                    at(q[PSI], 0.0, 0.0),
                    at(sl[0], 0.0, 0.0),
                    at(sl[1], 0.0, 0.0),
                ];
            }
            for i in 0..self.nhist[lp].len() {
                let q = self.ws.node(&self.lay, lp, i).q;
                let aa = |k: usize| xa(k) / l.rho_a() + g[k];
                self.nhist[lp][i] = [at(q[X], aa(0), xa(0)), at(q[Y], aa(1), xa(1))];
            }
        }
        // Ends held at a fixed ground point cannot accelerate: z̈₀ = 0 there
        // (X₀ = −ρg), else a start under gravity carries an inconsistent
        // boundary acceleration that the trapezoidal rule never damps.
        for j in &self.m.joints {
            if !matches!(
                j.kind,
                JointKind::GroundRevolute { .. } | JointKind::GroundClamp { .. }
            ) {
                continue;
            }
            for e in &j.ends {
                let lp = e.link.index();
                let l = &self.m.links[lp];
                let (node, slot) = if e.end == End::Start {
                    (0, 0)
                } else {
                    (self.nhist[lp].len() - 1, self.hist[lp].len() - 1)
                };
                for k in 0..2 {
                    let x0 = -l.rho_a() * g[k];
                    self.nhist[lp][node][k].a = 0.0;
                    self.nhist[lp][node][k].x = x0;
                    self.hist[lp][slot][k].a = 0.0;
                    self.hist[lp][slot][k].x = x0;
                }
            }
        }
        self.init_em();
        self.energy = Energies {
            kinetic: 0.0,
            strain: self.strain_energy(),
            work: 0.0,
            dissipated: 0.0,
        };
        self.load_pos = self.load_positions();
        self.clamp_state = self.clamp_states();
        self.dissipation_rate = 0.0;
        self.released.clear();
        if let Initial::Static { loads, find } = &self.m.initial {
            for (i, l) in loads.iter().enumerate() {
                let mut v = match l {
                    Load::Force { fx, fy, .. } => [fx.eval(0.0), fy.eval(0.0), 0.0],
                    Load::Torque { value, .. } => [0.0, 0.0, value.eval(0.0)],
                };
                if let (Some(f), Some(found)) = (find, self.found_load) {
                    if f.load == i {
                        match f.component {
                            crate::model::LoadComponent::Fx => v[0] = found,
                            crate::model::LoadComponent::Fy => v[1] = found,
                            crate::model::LoadComponent::Torque => v[2] = found,
                        }
                    }
                }
                let pos = self.load_position(l);
                self.released.push((l.clone(), v, pos));
            }
        }
        // A preload is released when any of its values is nonzero.
        self.start_pending = self
            .released
            .iter()
            .any(|(_, v, _)| v.iter().any(|x| *x != 0.0));
        if self.start_pending && self.start == Start::Release {
            // the (½, 1) step sees the load at t₁ only: the instantaneous
            // release does no work (module doc)
            self.released.clear();
        }
        if self.start == Start::Jump {
            self.start_pending = false;
        }
    }

    /// The energy–momentum scheme is in use.
    fn em(&self) -> bool {
        self.m.sim.scheme == Scheme::EnergyMomentum
    }

    /// Energy–momentum scheme: the previous fields of every stage slot
    /// from the `t = 0` solution (standard constitutive relations).
    fn init_em(&mut self) {
        let em = self.em();
        for lp in 0..self.lay.links.len() {
            let prev = if em {
                let sec = self.lay.links[lp].section;
                (0..self.hist[lp].len())
                    .map(|p| standard_prev(&sec, &self.slot(lp, p, [0.0, 0.0]).0))
                    .collect()
            } else {
                Vec::new()
            };
            self.ws.forcing[lp].prev = prev;
        }
    }

    fn coeffs(&self, lp: usize) -> StepCoefficients {
        let l = &self.m.links[self.lay.links[lp].link.index()];
        self.params.step(self.dt, l.damping)
    }

    fn set_dynamic_forcing(&mut self) {
        let g = self.m.gravity;
        for lp in 0..self.lay.links.len() {
            let l = &self.m.links[self.lay.links[lp].link.index()];
            let sc = self.coeffs(lp);
            let c = sc.c();
            let (ra, ri) = (
                l.rho_a(),
                if l.fidelity.rotary_inertia {
                    l.rho_i()
                } else {
                    0.0
                },
            );
            let f = &mut self.ws.forcing[lp];
            f.collocation = self.lay.links[lp].collocation;
            f.k = [ra * c, ri * c];
            // X = ρA(c z − d) − x_term = k (z − r) − x_term with the
            // reference r = d/c; the stages integrate ξ = x − r with the
            // reference slope r' from the slope history (linear in u).
            for (p, h) in self.hist[lp].iter().enumerate() {
                f.b[p] = [
                    sc.x_term(&h[0]),
                    sc.x_term(&h[1]),
                    ri * sc.history(&h[2], 0.0) + sc.x_term(&h[2]),
                    sc.history(&h[3], 0.0) / c,
                    sc.history(&h[4], 0.0) / c,
                ];
            }
            for (i, h) in self.nhist[lp].iter().enumerate() {
                f.r[i] = [sc.history(&h[0], g[0]) / c, sc.history(&h[1], g[1]) / c];
            }
        }
    }

    /// Time of output step `k` \[s\]: `k·Δt`, and exactly the duration for
    /// the last step (shortened when the duration is not a multiple of Δt).
    /// Never an accumulated sum.
    pub fn step_time(&self, k: usize) -> f64 {
        let s = &self.m.sim;
        let t = k as f64 * s.step;
        if k >= self.total_steps() {
            s.duration
        } else {
            t.min(s.duration)
        }
    }

    /// Number of output steps to the duration (a remainder below 1e-9 Δt
    /// is absorbed into the last step).
    pub fn total_steps(&self) -> usize {
        let s = &self.m.sim;
        (s.duration / s.step - 1e-9).ceil().max(0.0) as usize
    }

    /// Advance one output step, from step `k` to `k + 1` (see
    /// [`Engine::step_time`]). A step whose Newton solve fails is retried as
    /// two half steps, recursively up to [`MAX_HALVINGS`] times (the Newmark
    /// history allows any step sequence), so output stays on the requested
    /// grid.
    pub fn step(&mut self) -> Result<NewtonReport, NewtonReport> {
        let t_end = self.step_time(self.k + 1);
        let t0 = self.t;
        let nominal = self.dt;
        let r = if self.start_pending {
            self.start_up(t0, t_end)
        } else {
            self.advance(t0, t_end, 0)
        };
        self.dt = nominal;
        if r.is_ok() {
            self.t = t_end;
            self.k += 1;
            self.stats.steps += 1;
        }
        r
    }

    /// Time the next output step aims at \[s\].
    pub fn next_time(&self) -> f64 {
        self.step_time(self.k + 1)
    }

    /// The first output step after a released preload (see [`Start`]).
    fn start_up(&mut self, t0: f64, t1: f64) -> Result<NewtonReport, NewtonReport> {
        match self.start {
            Start::Jump => self.advance(t0, t1, 0),
            Start::Graded(k) => self.graded(t0, t1, k),
            Start::Release => self.release_step(t0, t1, 0),
        }
    }

    /// From `t0` to `t1` in sub-steps `h/2^k, h/2^k, h/2^(k−1), …, h/2`
    /// (`h = t1 − t0`).
    fn graded(&mut self, t0: f64, t1: f64, k: u32) -> Result<NewtonReport, NewtonReport> {
        let h = t1 - t0;
        self.start_pending = false;
        let mut r = self.advance(t0, t0 + h * 0.5f64.powi(k as i32), 0)?;
        for j in (1..=k).rev() {
            let t = if j == 1 {
                t1
            } else {
                t0 + h * (1.0 - 0.5f64.powi(j as i32 - 1))
            };
            r = self.advance(self.t, t, 0)?;
        }
        Ok(r)
    }

    /// The first (sub)step after a released preload by Newmark `(½, 1)`,
    /// halving on failure (the halves after the first take the scheme's own
    /// steps).
    fn release_step(&mut self, t0: f64, t1: f64, depth: u32) -> Result<NewtonReport, NewtonReport> {
        let params = self.params;
        self.params = SchemeParams {
            alpha_m: 0.0,
            alpha_f: 0.0,
            beta: 0.5,
            gamma: 1.0,
        };
        let r = self.solve_step(t1);
        self.params = params;
        match r {
            Ok(r) => {
                self.start_pending = false;
                Ok(r)
            }
            Err(e) if depth >= MAX_HALVINGS => Err(e),
            Err(_) => {
                let mid = t0 + 0.5 * (t1 - t0);
                self.release_step(t0, mid, depth + 1)?;
                self.advance(mid, t1, depth + 1)
            }
        }
    }

    /// From `t0` (the current time) to `t1`, halving on failure; the
    /// sub-step ends are `t0 + (t1 − t0)/2`, so the halves meet exactly.
    fn advance(&mut self, t0: f64, t1: f64, depth: u32) -> Result<NewtonReport, NewtonReport> {
        match self.solve_step(t1) {
            Ok(r) => Ok(r),
            Err(e) if depth >= MAX_HALVINGS => Err(e),
            Err(_) => {
                let mid = t0 + 0.5 * (t1 - t0);
                self.advance(t0, mid, depth + 1)?;
                self.advance(mid, t1, depth + 1)
            }
        }
    }

    /// One Newton-solved step from `self.t` to `t1`.
    fn solve_step(&mut self, t1: f64) -> Result<NewtonReport, NewtonReport> {
        let dt = t1 - self.t;
        self.dt = dt;
        self.set_dynamic_forcing();
        let mut z = self.z.clone();
        let same = (dt / self.last_dt - 1.0).abs() < 1e-12 && self.same_steps;
        match (&self.z_prev, &self.z_prev2) {
            (Some(zp), Some(zq)) if same => {
                // quadratic extrapolation from three equal steps
                for i in 0..z.len() {
                    z[i] = 3.0 * (self.z[i] - zp[i]) + zq[i];
                }
            }
            (Some(zp), _) => {
                let w = dt / self.last_dt;
                for i in 0..z.len() {
                    z[i] = self.z[i] + w * (self.z[i] - zp[i]);
                }
            }
            _ => {}
        }
        let settings = self.settings();
        let mean = self.em().then(|| LoadMean {
            t0: self.t,
            release: if self.released.is_empty() { 0.0 } else { 1.0 },
            found: self.found_load.unwrap_or(0.0),
        });
        let mut prob = Problem {
            lay: &self.lay,
            ws: &mut self.ws,
            ctx: Context {
                t: t1,
                lambda: None,
                mean,
            },
            evaluations: 0,
        };
        let mut rep = newton::solve(&mut prob, &mut self.lin, &self.pattern, &mut z, &settings);
        if rep.termination != Termination::Converged && self.z_prev.is_some() {
            // retry from the last state (the extrapolation may have overshot)
            let mut z2 = self.z.clone();
            let rep2 = newton::solve(&mut prob, &mut self.lin, &self.pattern, &mut z2, &settings);
            self.stats.newton_iterations += rep.iterations;
            self.stats.residual_evaluations += rep.evaluations;
            rep = rep2;
            z = z2;
        }
        self.count(&rep);
        self.stats.max_newton_per_step = self.stats.max_newton_per_step.max(rep.iterations);
        if rep.termination != Termination::Converged {
            return Err(rep);
        }
        // fields are in ws (the accepted point was the last evaluation)
        self.same_steps = (dt / self.last_dt - 1.0).abs() < 1e-12;
        self.z_prev2 = self.z_prev.take();
        self.z_prev = Some(std::mem::replace(&mut self.z, z));
        self.last_dt = dt;
        self.update_history(t1);
        self.t = t1;
        Ok(rep)
    }

    fn update_history(&mut self, t1: f64) {
        let old_load_pos = std::mem::take(&mut self.load_pos);
        let old_clamp = std::mem::take(&mut self.clamp_state);
        let g = self.m.gravity;
        let mut grav_work = 0.0;
        let mut rate = 0.0;
        let mut kin = 0.0;
        let mut strain = 0.0;
        let mut em_loss = 0.0;
        for lp in 0..self.lay.links.len() {
            let sc = self.coeffs(lp);
            let plan = &self.lay.links[lp];
            let l = &self.m.links[plan.link.index()];
            let k = self.ws.forcing[lp].k;
            let w = self.stage_weights(lp);
            let rot = l.fidelity.rotary_inertia;
            let c = sc.c();
            let em = !self.ws.forcing[lp].prev.is_empty();
            let hermite = self.recovery[lp] == Recovery::Hermite && !em;
            // strain-energy densities at the nodes (Hermite slots 0 and 3)
            let node_dens: Vec<f64> = if hermite {
                (0..=plan.intervals())
                    .map(|i| energy_density(&plan.section, &self.ws.node(&self.lay, lp, i).q).0)
                    .collect()
            } else {
                Vec::new()
            };
            // the Hermite midpoint shared by slots 1 and 2 of an interval
            let mut mid = ([0.0; beam::NQ], [0.0; 2], 0.0);
            // energy–momentum: the new fields become the previous ones
            let mut new_prev = Vec::new();
            for p in 0..self.hist[lp].len() {
                let b = self.ws.forcing[lp].b[p];
                let h = self.hist[lp][p];
                let r = [sc.history(&h[0], g[0]) / c, sc.history(&h[1], g[1]) / c];
                let j = p / beam::STAGES;
                let (q, sl) = if !hermite {
                    let (q, mut sl) = self.slot(lp, p, r);
                    let dens = match self.ws.forcing[lp].prev.get(p) {
                        Some(pv) => {
                            // energy–momentum (either recovery): the new
                            // fields of the recorded state with this slot's
                            // previous ones; at a Hermite midpoint the slope
                            // is that of the scheme's relations
                            let (d, np) = em_density(&plan.section, &q, pv);
                            if self.recovery[lp] == Recovery::Hermite
                                && matches!(p % beam::STAGES, 1 | 2)
                            {
                                let l = plan.section.length * (1.0 + np.eps);
                                sl = [l * np.theta.cos(), l * np.theta.sin()];
                            }
                            new_prev.push(np);
                            d
                        }
                        None => energy_density(&plan.section, &q).0,
                    };
                    strain += w[p] * 0.5 * dens;
                    (q, sl)
                } else {
                    let dens = match p % beam::STAGES {
                        0 => node_dens[j],
                        3 => node_dens[j + 1],
                        s => {
                            if s == 1 {
                                let nd = |i| self.ws.node(&self.lay, lp, i);
                                let q = beam::hermite(nd(j), nd(j + 1), plan.du(), 0.5);
                                let (d, sl) = energy_density(&plan.section, &q);
                                mid = (q, sl, d);
                            }
                            mid.2
                        }
                    };
                    strain += w[p] * 0.5 * dens;
                    match p % beam::STAGES {
                        1 | 2 => (mid.0, mid.1),
                        _ => self.slot(lp, p, r),
                    }
                };
                let mut nh = h;
                for kk in 0..2 {
                    // absolute position; displacement from the reference
                    let z = q[X + kk];
                    let xi = z - r[kk];
                    let (v, a) = sc.update(&h[kk], z);
                    nh[kk] = PointHistory {
                        z,
                        v,
                        a,
                        x: k[0] * xi - b[kk],
                    };
                }
                let (v, a) = sc.update(&h[2], q[PSI]);
                nh[2] = PointHistory {
                    z: q[PSI],
                    v,
                    a,
                    x: k[1] * q[PSI] - b[2],
                };
                for kk in 0..2 {
                    let (v, a) = sc.update(&h[3 + kk], sl[kk]);
                    nh[3 + kk] = PointHistory {
                        z: sl[kk],
                        v,
                        a,
                        x: 0.0,
                    };
                }
                grav_work +=
                    w[p] * l.rho_a() * (g[0] * (nh[0].z - h[0].z) + g[1] * (nh[1].z - h[1].z));
                let vv = nh[0].v * nh[0].v + nh[1].v * nh[1].v;
                let rv = if rot { nh[2].v * nh[2].v } else { 0.0 };
                let ke = l.rho_a() * vv + l.rho_i() * rv;
                kin += w[p] * 0.5 * ke;
                rate += w[p] * l.damping * ke;
                // the damping force ρσ v_{n+1} times Δr = Δt (v_n + v_{n+1})/2
                let dv = |a: &PointHistory, b: &PointHistory| b.v * 0.5 * (a.v + b.v);
                let rdv = if rot { dv(&h[2], &nh[2]) } else { 0.0 };
                em_loss += w[p]
                    * l.damping
                    * (l.rho_a() * (dv(&h[0], &nh[0]) + dv(&h[1], &nh[1])) + l.rho_i() * rdv);
                self.hist[lp][p] = nh;
            }
            if !new_prev.is_empty() {
                self.ws.forcing[lp].prev = new_prev;
            }
            for i in 0..self.nhist[lp].len() {
                let q = self.ws.node(&self.lay, lp, i).q;
                let h = self.nhist[lp][i];
                for kk in 0..2 {
                    let (v, a) = sc.update(&h[kk], q[X + kk]);
                    self.nhist[lp][i][kk] = PointHistory {
                        z: q[X + kk],
                        v,
                        a,
                        x: 0.0,
                    };
                }
            }
        }
        // work of loads (trapezoidal in time of load · displacement)
        let t0 = self.t;
        let new_pos = self.load_positions();
        let mut work = 0.0;
        for (i, load) in self.m.loads.iter().enumerate() {
            let (a, b) = (old_load_pos[i], new_pos[i]);
            match load {
                Load::Force { fx, fy, .. } => {
                    work += 0.5 * (fx.eval(t0) + fx.eval(t1)) * (b[0] - a[0])
                        + 0.5 * (fy.eval(t0) + fy.eval(t1)) * (b[1] - a[1]);
                }
                Load::Torque { value, .. } => {
                    work += 0.5 * (value.eval(t0) + value.eval(t1)) * (b[2] - a[2]);
                }
            }
        }
        // A released preload goes from its static value at t = 0 to zero at
        // t = Δt: its work over the first step is ½ P₀ · Δr (the discrete
        // counterpart of the release; without it the trapezoidal rule shows
        // an O((ωΔt)²) energy jump at the release).
        for (l, v, a) in std::mem::take(&mut self.released) {
            let b = self.load_position(&l);
            work += 0.5 * (v[0] * (b[0] - a[0]) + v[1] * (b[1] - a[1]) + v[2] * (b[2] - a[2]));
        }
        let new_clamp = self.clamp_states();
        let em = self.em();
        for (a, b) in old_clamp.iter().zip(&new_clamp) {
            // energy–momentum: the end moment is the algorithmic (mean) one
            let m = if em { b.2 } else { 0.5 * (a.2 + b.2) };
            work += m * (b.3 - a.3);
        }
        self.load_pos = new_pos;
        self.clamp_state = new_clamp;
        self.energy.work += work + grav_work;
        self.energy.dissipated += if em {
            self.dt * em_loss
        } else {
            0.5 * self.dt * (self.dissipation_rate + rate)
        };
        self.dissipation_rate = rate;
        self.energy.kinetic = kin;
        self.energy.strain = strain;
    }

    /// Strain energy \[J\] from the slots (RK4 weights).
    fn strain_energy(&self) -> f64 {
        let mut e = 0.0;
        for lp in 0..self.lay.links.len() {
            let plan = &self.lay.links[lp];
            if plan.section.rigid {
                continue;
            }
            let w = self.stage_weights(lp);
            for (p, wp) in w.iter().enumerate() {
                let (q, _) = self.slot(lp, p, [0.0, 0.0]);
                let d = energy_density(&plan.section, &q).0;
                e += wp * 0.5 * d;
            }
        }
        e
    }

    /// The grid states of the current solution (after
    /// [`Engine::initialize`], the initial equilibrium): what the
    /// linearized analyses of [`crate::stability`] expand about.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// End state of a link end (current integration).
    pub fn end_state(&self, e: LinkEnd) -> State {
        let lp = e.link.index();
        let n = self.lay.links[lp].intervals();
        let i = if e.end == End::Start { 0 } else { n };
        self.ws.node(&self.lay, lp, i).q
    }

    /// `(x, y, angle difference)` per dynamic load, for the work.
    fn load_positions(&self) -> Vec<[f64; 3]> {
        self.m.loads.iter().map(|l| self.load_position(l)).collect()
    }

    fn load_position(&self, l: &Load) -> [f64; 3] {
        match l {
            Load::Force { on, .. } => {
                let q = self.end_state(*on);
                [q[X], q[Y], 0.0]
            }
            Load::Torque { on, reaction, .. } => {
                let a = self.end_state(*on)[PSI];
                let b = reaction.map_or(0.0, |r| self.end_state(r)[PSI]);
                [0.0, 0.0, a - b]
            }
        }
    }

    /// Ends of rotating ground clamps: (joint, end, moment on end, angle).
    fn clamp_states(&self) -> Vec<(usize, LinkEnd, f64, f64)> {
        let mut v = Vec::new();
        for (ji, j) in self.m.joints.iter().enumerate() {
            if let JointKind::GroundClamp { rotation, .. } = &j.kind {
                if matches!(rotation, crate::model::Profile::Constant(_)) {
                    continue;
                }
                for e in &j.ends {
                    let (f, m) = self.end_action(*e);
                    let _ = f;
                    v.push((ji, *e, m, self.end_state(*e)[PSI]));
                }
            }
        }
        v
    }

    /// Force and moment the outside exerts on a link end.
    pub fn end_action(&self, e: LinkEnd) -> ([f64; 2], f64) {
        let q = self.end_state(e);
        let s = if e.end == End::End { 1.0 } else { -1.0 };
        ([s * q[H], s * q[V]], s * q[MOM])
    }

    /// Probe values, in component order.
    pub fn probe(&self, k: &ProbeKind, out: &mut Vec<f64>) {
        match k {
            ProbeKind::Point { link, u } => {
                let q = self.ws.state_at(&self.lay, link.index(), *u);
                out.push(q[X]);
                out.push(q[Y]);
            }
            ProbeKind::Angle { link, u } => {
                out.push(self.ws.state_at(&self.lay, link.index(), *u)[PSI]);
            }
            ProbeKind::EndForce(e) => {
                let (f, _) = self.end_action(*e);
                out.extend(f);
            }
            ProbeKind::EndMoment(e) => out.push(self.end_action(*e).1),
            ProbeKind::JointReaction(j) => {
                let (mut fx, mut fy, mut mm) = (0.0, 0.0, 0.0);
                if let Some(j) = self.m.joints.get(j.index()) {
                    for e in &j.ends {
                        let (f, m) = self.end_action(*e);
                        fx += f[0];
                        fy += f[1];
                        mm += m;
                    }
                }
                out.extend([fx, fy, mm]);
            }
            ProbeKind::MidDeflection(l) => {
                let lp = l.index();
                let a = self.ws.state_at(&self.lay, lp, 0.0);
                let b = self.ws.state_at(&self.lay, lp, 1.0);
                let c = self.ws.state_at(&self.lay, lp, 0.5);
                let (dx, dy) = (b[X] - a[X], b[Y] - a[Y]);
                let len = dx.hypot(dy);
                let d = if len > 0.0 {
                    (dx * (c[Y] - a[Y]) - dy * (c[X] - a[X])) / len
                } else {
                    0.0
                };
                out.push(d);
            }
            ProbeKind::Energy => out.extend([
                self.energy.kinetic,
                self.energy.strain,
                self.energy.work,
                self.energy.dissipated,
            ]),
            ProbeKind::Stress(l) => self.stress_probe(l.index(), out),
        }
    }

    /// One output row: probes then energies.
    pub fn row(&self) -> Vec<f64> {
        let mut r = Vec::new();
        for p in &self.m.probes {
            if is_energy_dup(p) {
                continue;
            }
            self.probe(&p.kind, &mut r);
        }
        r.extend([
            self.energy.kinetic,
            self.energy.strain,
            self.energy.work,
            self.energy.dissipated,
        ]);
        r
    }

    /// Centre lines at the nodes, with the internal resultants
    /// `[ψ, M, N, Q]` there (see [`ShapeFrame::resultants`]).
    pub fn shape(&self) -> ShapeFrame {
        let nodes = |lp: usize| 0..=self.lay.links[lp].intervals();
        ShapeFrame {
            t: self.t,
            links: (0..self.lay.links.len())
                .map(|lp| {
                    nodes(lp)
                        .map(|i| {
                            let q = self.ws.node(&self.lay, lp, i).q;
                            [q[X], q[Y]]
                        })
                        .collect()
                })
                .collect(),
            resultants: (0..self.lay.links.len())
                .map(|lp| {
                    let sec = &self.lay.links[lp].section;
                    nodes(lp)
                        .map(|i| resultants(sec, &self.ws.node(&self.lay, lp, i).q))
                        .collect()
                })
                .collect(),
        }
    }

    /// The largest stresses along link `lp` now (see
    /// [`ProbeKind::Stress`]), on the cubic Hermite interpolant between the
    /// grid nodes (the one the history and [`Engine::probe`] use): sought
    /// at the nodes, at every interval's midpoint and where the
    /// interpolated `M` has an extremum inside an interval (the roots of
    /// its quadratic derivative), so an interior peak of `|M|` is found to
    /// the interpolant's accuracy, not to the sampling. `None` when the
    /// link has no fibre distance or does not exist.
    pub fn link_stress(&self, lp: usize) -> Option<LinkStress> {
        let l = self.m.links.get(lp)?;
        let plan = self.lay.links.get(lp)?;
        let c = l.fibre_distance?;
        let (a, i2) = (l.area, l.second_moment);
        let tau = l.shear_peak.unwrap_or(f64::NAN);
        let n = plan.intervals();
        let du = plan.du();
        let mut best = LinkStress {
            max: f64::NEG_INFINITY,
            at: 0.0,
            shear: 0.0,
        };
        let mut visit = |q: &State, u: f64| {
            let [_, m, nn, qq] = resultants(&plan.section, q);
            let sigma = nn.abs() / a + m.abs() * c / i2;
            if sigma > best.max {
                best.max = sigma;
                best.at = u;
            }
            best.shear = best.shear.max(tau * qq.abs() / a);
        };
        for j in 0..=n {
            let nd = self.ws.node(&self.lay, lp, j);
            visit(&nd.q, j as f64 * du);
            if j < n {
                let nb = self.ws.node(&self.lay, lp, j + 1);
                let [r0, r1] = moment_extrema(nd.q[MOM], nb.q[MOM], du * nd.f[MOM], du * nb.f[MOM]);
                let mut ts = [0.5, r0, r1];
                ts.sort_by(f64::total_cmp);
                for t in ts.into_iter().filter(|t| !t.is_nan()) {
                    visit(&beam::hermite(nd, nb, du, t), (j as f64 + t) * du);
                }
            }
        }
        if tau.is_nan() {
            best.shear = f64::NAN;
        }
        Some(best)
    }

    /// Components `max, at, shear` of a stress probe on link `lp` (NaN if
    /// the link has no fibre distance: the checker rejects that).
    fn stress_probe(&self, lp: usize, out: &mut Vec<f64>) {
        match self.link_stress(lp) {
            Some(s) => out.extend([s.max, s.at, s.shear]),
            None => out.extend([f64::NAN; 3]),
        }
    }

    /// Current unknowns (SI start states) — for tests.
    pub fn start_states(&self) -> Vec<State> {
        (0..self.lay.segments())
            .map(|g| self.lay.start_state(&self.z, g))
            .collect()
    }

    /// Hint for a failure.
    pub fn hint(&self) -> String {
        "try a smaller step, more nodes or segments, or a dissipative scheme (generalized_alpha with rho_inf = 0.8)".into()
    }
}

/// Columns of a mechanism's output.
pub fn columns(m: &Mechanism) -> Vec<Column> {
    let mut c = Vec::new();
    for p in &m.probes {
        if is_energy_dup(p) {
            continue;
        }
        let units: &[&'static str] = match p.kind {
            ProbeKind::Point { .. } => &["m", "m"],
            ProbeKind::Angle { .. } => &["rad"],
            ProbeKind::EndForce(_) => &["N", "N"],
            ProbeKind::EndMoment(_) => &["N*m"],
            ProbeKind::JointReaction(_) => &["N", "N", "N*m"],
            ProbeKind::MidDeflection(_) => &["m"],
            ProbeKind::Energy => &["J", "J", "J", "J"],
            ProbeKind::Stress(_) => &["Pa", "-", "Pa"],
        };
        for (comp, unit) in p.kind.components().iter().zip(units) {
            c.push(Column {
                name: format!("{}.{comp}", p.name),
                unit,
            });
        }
    }
    for k in ["kinetic", "strain", "work", "dissipated"] {
        c.push(Column {
            name: format!("energy.{k}"),
            unit: "J",
        });
    }
    c
}

/// An energy probe named `energy` would repeat the trailing `energy.*`
/// columns exactly: it adds none.
fn is_energy_dup(p: &crate::model::Probe) -> bool {
    p.kind == ProbeKind::Energy && p.name == "energy"
}

/// The largest stresses along a link at one time (see
/// [`ProbeKind::Stress`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkStress {
    /// Outer-fibre normal stress `|N|/A + |M| c/I` \[Pa\], maximised over `u`.
    pub max: f64,
    /// Where the maximum is, `u ∈ [0, 1]` (the smallest `u` on ties).
    pub at: f64,
    /// Largest `shear_peak · |Q|/A` \[Pa\] (NaN without a shear factor).
    pub shear: f64,
}

/// Internal resultants `[ψ, M, N, Q]` (rad, N·m, N, N) at state `q`:
/// `N = h cos θ + v sin θ`, `Q = v cos θ − h sin θ` with the tangent angle
/// `θ = ψ + γ` of the link's shear relation (`θ = ψ` for shear-rigid and
/// rigid links, and wherever that relation cannot be evaluated).
pub fn resultants(sec: &beam::Section, q: &State) -> [f64; 4] {
    let (s, c) = match sec.strain(q[PSI], q[H], q[V]) {
        Ok(st) => (st.sin_t, st.cos_t),
        Err(_) => q[PSI].sin_cos(),
    };
    [q[PSI], q[MOM], q[H] * c + q[V] * s, q[V] * c - q[H] * s]
}

/// Where the cubic Hermite interpolant with end values `ma, mb` and end
/// slopes `da, db` (per unit of `t ∈ [0, 1]`) has its extrema inside the
/// interval: the roots in `(0, 1)` of its derivative
/// `6(ma − mb)(t² − t) + da(3t² − 4t + 1) + db(3t² − 2t)`, NaN where
/// there is none (no allocation: this runs on every interval every step).
fn moment_extrema(ma: f64, mb: f64, da: f64, db: f64) -> [f64; 2] {
    let qa = 6.0 * (ma - mb) + 3.0 * (da + db);
    let qb = -6.0 * (ma - mb) - 4.0 * da - 2.0 * db;
    let qc = da;
    let scale = qa.abs().max(qb.abs()).max(qc.abs());
    let mut roots = [f64::NAN; 2];
    if !(scale > 0.0 && scale.is_finite()) {
        return roots;
    }
    if qa.abs() <= 1e-12 * scale {
        if qb != 0.0 {
            roots[0] = -qc / qb;
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            // the stable pair: no cancellation in either root
            let h = -0.5 * (qb + qb.signum() * disc.sqrt());
            if h != 0.0 {
                roots[0] = qc / h;
            }
            roots[1] = h / qa;
        }
    }
    roots.map(|t| if t > 0.0 && t < 1.0 { t } else { f64::NAN })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moment_extrema_are_the_roots_of_the_cubic_derivative() {
        let found = |r: [f64; 2]| -> Vec<f64> {
            let mut v: Vec<f64> = r.into_iter().filter(|t| !t.is_nan()).collect();
            v.sort_by(f64::total_cmp);
            v
        };
        // M(t) = t³ − 1.35t² + 0.42t: M' = 3(t − 0.2)(t − 0.7)
        let r = found(moment_extrema(0.0, 0.07, 0.42, 0.72));
        assert_eq!(r.len(), 2);
        assert!(
            (r[0] - 0.2).abs() < 1e-14 && (r[1] - 0.7).abs() < 1e-14,
            "{r:?}"
        );
        // a parabola t(1 − t): one extremum, at ½ (the cubic term vanishes)
        let r = found(moment_extrema(0.0, 0.0, 1.0, -1.0));
        assert_eq!(r.len(), 1);
        assert!((r[0] - 0.5).abs() < 1e-15);
        // one root inside, one outside: M' = 3(t − 0.4)(t − 1.5)
        let r = found(moment_extrema(0.0, 1.0 - 2.85 + 1.8, 1.8, 3.0 - 5.7 + 1.8));
        assert_eq!(r.len(), 1);
        assert!((r[0] - 0.4).abs() < 1e-14, "{r:?}");
        // monotone and constant: none inside
        assert!(found(moment_extrema(0.0, 1.0, 1.0, 1.0)).is_empty());
        assert!(found(moment_extrema(2.0, 2.0, 0.0, 0.0)).is_empty());
    }
}
