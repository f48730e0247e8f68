//! The stepper: the compiled problem and its state (this file: layout,
//! workspace, unknowns, the history on the grid, the initial state), with
//! start-up (`startup`: history at `t = 0`, the first step after a
//! released preload), stepping (`step`: Newmark/generalized-α and
//! energy–momentum steps, step control) and observation (`observe`:
//! energies, probes, shapes, stresses, columns). The static initial state
//! is solved by [`crate::analysis::statics`].
//!
//! Stage: transient analysis. Fixed pipeline per step: forcing from history
//! → predictor → Newton on the shooting problem → field recovery → history
//! update → energies → probes.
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

mod observe;
mod startup;
mod step;

pub use observe::{columns, resultants, LinkStress};

use super::{Column, ShapeFrame, SimStats};
use crate::model::{End, Initial, JointKind, LinkEnd, Load, Mechanism, Origin, ProbeKind, Scheme};
use crate::numerics::beam::{self, State, H, MOM, PSI, V, X, Y};
use crate::numerics::newton::{self, Linear, NewtonReport, NewtonSettings, Termination};
use crate::numerics::scheme::{PointHistory, SchemeParams, StepCoefficients};
use crate::shooting::{Context, Layout, LinkPlan, LoadMean, Problem, Workspace};

/// The mechanism cannot be turned into a solvable shooting problem (found
/// before any solve).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct SetupError {
    /// Plain-words description.
    pub message: String,
    /// Declarations involved.
    pub origins: Vec<Origin>,
    /// What to try.
    pub hint: String,
}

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
pub(in crate::analysis) type StageHist = [PointHistory; 5];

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
    pub(in crate::analysis) m: &'m Mechanism,
    /// The dynamic layout.
    pub lay: Layout,
    pub(in crate::analysis) ws: Workspace,
    pub(in crate::analysis) pattern: Vec<(usize, usize)>,
    pub(in crate::analysis) lin: Linear,
    pub(in crate::analysis) params: SchemeParams,
    pub(in crate::analysis) dt: f64,
    /// Size of the last accepted (sub)step \[s\].
    pub(in crate::analysis) last_dt: f64,
    /// Size of the accepted step before the last \[s\].
    pub(in crate::analysis) prev_dt: f64,
    /// Predict a step of a new size by the quadratic through the last three
    /// states at their own times (adaptive runs; fixed-step runs keep the
    /// linear predictor after a change of size, so their output is as before).
    pub(in crate::analysis) variable_predictor: bool,
    /// How the grid was sized ([`Engine::sized`]).
    pub(in crate::analysis) sizing: Sizing,
    /// What the history records at each link's stage slots.
    pub(in crate::analysis) recovery: Vec<Recovery>,
    /// How a released preload starts (read by [`Engine::initialize`]).
    pub start: Start,
    /// The next step is the first after a released preload.
    pub(in crate::analysis) start_pending: bool,
    /// Per link, the history of every RK4 stage (`STAGES` per interval).
    pub(in crate::analysis) hist: Vec<Vec<StageHist>>,
    /// Per link and slot, whether the slot records the same state as the
    /// slot before it, bit for bit ([`twin_slots`]): its forcing and
    /// history are copied from that slot instead of computed again.
    pub(in crate::analysis) twins: Vec<Vec<bool>>,
    /// Per link, the history of `x, y` at the nodes (reference positions).
    pub(in crate::analysis) nhist: Vec<Vec<[PointHistory; 2]>>,
    /// Unknowns of the last converged step and the one before.
    pub(in crate::analysis) z: Vec<f64>,
    pub(in crate::analysis) z_prev: Option<Vec<f64>>,
    pub(in crate::analysis) z_prev2: Option<Vec<f64>>,
    /// Spent unknown vectors, reused by the next step's iterate and
    /// predictions (`step.rs`) so that a step allocates none; no state.
    pub(in crate::analysis) spare: Vec<Vec<f64>>,
    /// Update the history of links with the standard relations and stage
    /// records interval by interval (`Engine::history_by_interval`; a test
    /// clears it to compare with the per-slot update, bit for bit).
    pub(in crate::analysis) by_interval: bool,
    /// The last two accepted steps had the same size.
    pub(in crate::analysis) same_steps: bool,
    /// Per global segment, the scheme's accelerations `a` of `x, y, ψ` at
    /// its start node one step before the last (`a_{n−1}`; empty until
    /// a step was taken): the predictor's second point (`step.rs`).
    pub(in crate::analysis) acc_prev: Vec<[f64; 3]>,
    /// Whether the scheme's update predicted the kinematic unknowns of the
    /// last step closer than the extrapolation of the unknowns (`step.rs`).
    pub(in crate::analysis) kin_better: bool,
    /// Time of the last converged state \[s\].
    pub t: f64,
    /// Output steps completed (`t = k·Δt` between sub-steps).
    pub(in crate::analysis) k: usize,
    /// Energies now.
    pub energy: Energies,
    /// Counters.
    pub stats: SimStats,
    /// Found load of the initial target search.
    pub found_load: Option<f64>,
    /// Load-end positions/angles at the last step (for work).
    pub(in crate::analysis) load_pos: Vec<[f64; 3]>,
    /// Ground-clamp end moments and angles at the last step.
    pub(in crate::analysis) clamp_state: Vec<(usize, LinkEnd, f64, f64)>,
    pub(in crate::analysis) dissipation_rate: f64,
    /// Released preload: per load, (force or torque values, positions at 0).
    pub(in crate::analysis) released: Vec<(Load, [f64; 3], [f64; 3])>,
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
        Engine::sized(m, Sizing::fixed(m.sim.step))
    }

    /// As [`Engine::new`], with the grid sized as `sizing` says (adaptive
    /// runs: the node floor and the segments for the largest and the
    /// smallest step expected to stay well conditioned).
    pub fn sized(m: &'m Mechanism, sizing: Sizing) -> Result<Self, SetupError> {
        let Sizing {
            dt_nodes,
            dt_segments,
            ..
        } = sizing;
        let s = &m.sim;
        if !(s.step.is_finite() && s.step > 0.0 && s.duration.is_finite() && s.duration >= 0.0) {
            return Err(SetupError {
                message: "the time step and duration must be positive and finite".into(),
                origins: vec![Origin::Simulate],
                hint: "set `step` and `duration` in the `simulate` block".into(),
            });
        }
        let params = SchemeParams::from_scheme(&s.scheme);
        let c = params.step(dt_nodes, 0.0).c();
        let c_r = sizing.requested_c(&params);
        let lay =
            Layout::sized(m, c, segment_c(&params, dt_segments), c_r, false).map_err(|e| {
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
            .collect::<Vec<_>>();
        let twins = twin_table(&lay, &recovery);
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
            prev_dt: s.step,
            variable_predictor: false,
            sizing,
            recovery,
            start: Start::Release,
            start_pending: false,
            hist,
            twins,
            z,
            z_prev: None,
            z_prev2: None,
            spare: Vec::new(),
            by_interval: true,
            same_steps: false,
            acc_prev: Vec::new(),
            kin_better: true,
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
        self.twins = twin_table(&self.lay, &self.recovery);
    }

    pub(in crate::analysis) fn settings(&self) -> NewtonSettings {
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

    pub(in crate::analysis) fn count(&mut self, rep: &NewtonReport) {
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
}

impl<'m> Engine<'m> {
    /// Stage `(state in displacement form, absolute slope)` at slot `p`
    /// (`STAGES·j + s`) of link plan `lp`.
    pub(in crate::analysis) fn stage(&self, lp: usize, p: usize) -> (State, [f64; 2]) {
        let nd = self.ws.node(&self.lay, lp, p / beam::STAGES);
        (nd.sq[p % beam::STAGES], nd.ss[p % beam::STAGES])
    }

    /// Absolute state and slope at slot `p` as the history records it: the
    /// stage itself ([`Recovery::Stages`]) or the node / Hermite midpoint
    /// at the slot's `u` ([`Recovery::Hermite`]). With `r` the slot's
    /// reference (stage form only).
    pub(in crate::analysis) fn slot(&self, lp: usize, p: usize, r: [f64; 2]) -> (State, [f64; 2]) {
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
    pub(in crate::analysis) fn stage_weights(&self, lp: usize) -> Vec<f64> {
        let w = self.interval_weights(lp);
        (0..beam::STAGES * self.lay.links[lp].intervals())
            .map(|i| w[i % beam::STAGES])
            .collect()
    }

    /// The weights [`Engine::stage_weights`] repeats on every interval
    /// \[m\]: `Δs (1, 2, 2, 1)/6`.
    pub(in crate::analysis) fn interval_weights(&self, lp: usize) -> [f64; beam::STAGES] {
        let p = &self.lay.links[lp];
        let ds = p.section.length * p.du();
        [1.0, 2.0, 2.0, 1.0].map(|c| ds * c / 6.0)
    }
}

/// [`twin_slots`] of every link plan of `lay` with its recovery.
fn twin_table(lay: &Layout, recovery: &[Recovery]) -> Vec<Vec<bool>> {
    lay.links
        .iter()
        .zip(recovery)
        .map(|(p, &r)| twin_slots(p, r))
        .collect()
}

/// Per stage slot (`STAGES·j + s`) of link plan `p` recorded as `r`,
/// whether it is a twin of slot `STAGES·j + s − 1`: the same state and
/// slope bit for bit at every evaluation, so (by induction from
/// [`Engine::init_history`], which records both from the same state) the
/// same history and forcing. Twins are
/// - the midpoint pair (`s = 2`): collocation stores the one Hermite
///   midpoint in stages 1 and 2, and the Hermite record computes it once;
///   RK4's own stages (an RK4 link recorded as [`Recovery::Stages`]) differ;
/// - an interior node (`s = 0`, `j > 0`) as the end of interval `j − 1`
///   and the start of interval `j`: the Hermite record reads the same node;
///   collocation starts interval `j` from the end it solved for `j − 1`
///   within a segment, and a defect-form link starts it from the same
///   unknowns less the same reference. A shooting segment's start (its
///   own unknowns, continuous with the last end only to Newton's
///   tolerance) is no twin.
///
/// On the rod (24 defect-form intervals) 47 of the 96 slots are twins.
pub(in crate::analysis) fn twin_slots(p: &LinkPlan, r: Recovery) -> Vec<bool> {
    let hermite = r == Recovery::Hermite;
    (0..beam::STAGES * p.intervals())
        .map(|i| {
            let (j, s) = (i / beam::STAGES, i % beam::STAGES);
            match s {
                2 => hermite || p.collocation,
                0 if j > 0 => hermite || (p.collocation && (p.defect || j % p.per_seg != 0)),
                _ => false,
            }
        })
        .collect()
}

/// How a run sizes its grid: the steps the node floor and the shooting
/// segments are sized for, and whether defect-form links take their
/// requested intervals instead ([`Layout::sized`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizing {
    /// Step the node floor is sized for \[s\].
    pub dt_nodes: f64,
    /// Step the shooting segments are sized for \[s\] ([`segment_c`]).
    pub dt_segments: f64,
    /// `Some(dt)`: defect-form links on their requested intervals, raised
    /// only to the λ-floor of the step `dt` ≥ `dt_nodes` \[s\] and not
    /// rounded to the segments (accuracy runs, whose spatial stage measures
    /// the grid's error and raises it where needed); `None`: as every link.
    pub requested: Option<f64>,
}

impl Sizing {
    /// The grid of a fixed-step run of step `dt` \[s\] (`cmech run --dt`,
    /// `cmech study`): floors and segments sized for `dt`.
    pub fn fixed(dt: f64) -> Self {
        Sizing {
            dt_nodes: dt,
            dt_segments: dt,
            requested: None,
        }
    }

    /// Inertia coefficient of [`Sizing::requested`]'s floor \[1/s²\].
    pub fn requested_c(&self, params: &SchemeParams) -> Option<f64> {
        self.requested.map(|dt| params.step(dt, 0.0).c())
    }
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
