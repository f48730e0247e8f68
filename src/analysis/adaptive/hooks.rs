//! What the adaptive loop needs of the engine: one step of any size, the
//! undo of a rejected step, and the node history the error estimate reads.
//!
//! Stage: analysis (no I/O). The step itself is the transient engine's
//! ([`Engine::solve_step`]); nothing here steps.

use crate::analysis::transient::engine::{Energies, Engine, StageHist, Start};
use crate::model::{LinkEnd, Load};
use crate::numerics::newton::NewtonReport;
use crate::numerics::scheme::{PointHistory, SchemeParams};
use crate::shooting::Workspace;

/// Everything one step changes, kept to undo a rejected step. The linear
/// solver's cache and the work counters are not in it: a rejected step's
/// work stays counted.
#[derive(Debug, Clone)]
pub struct Snapshot {
    ws: Workspace,
    dt: f64,
    last_dt: f64,
    prev_dt: f64,
    start_pending: bool,
    hist: Vec<Vec<StageHist>>,
    nhist: Vec<Vec<[PointHistory; 2]>>,
    z: Vec<f64>,
    z_prev: Option<Vec<f64>>,
    z_prev2: Option<Vec<f64>>,
    same_steps: bool,
    acc_prev: Vec<[f64; 3]>,
    kin_better: bool,
    t: f64,
    k: usize,
    energy: Energies,
    load_pos: Vec<[f64; 3]>,
    clamp_state: Vec<(usize, LinkEnd, f64, f64)>,
    dissipation_rate: f64,
    released: Vec<(Load, [f64; 3], [f64; 3])>,
}

impl Snapshot {
    /// Newmark history of `x, y` at every node, per link plan.
    pub fn node_history(&self) -> &[Vec<[PointHistory; 2]>] {
        &self.nhist
    }

    /// The node history, the snapshot dropped (an accepted step's start,
    /// kept for the two-step estimate).
    pub fn into_node_history(self) -> Vec<Vec<[PointHistory; 2]>> {
        self.nhist
    }
}

impl<'m> Engine<'m> {
    /// The state a step changes (see [`Snapshot`]).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            ws: self.ws.clone(),
            dt: self.dt,
            last_dt: self.last_dt,
            prev_dt: self.prev_dt,
            start_pending: self.start_pending,
            hist: self.hist.clone(),
            nhist: self.nhist.clone(),
            z: self.z.clone(),
            z_prev: self.z_prev.clone(),
            z_prev2: self.z_prev2.clone(),
            same_steps: self.same_steps,
            acc_prev: self.acc_prev.clone(),
            kin_better: self.kin_better,
            t: self.t,
            k: self.k,
            energy: self.energy,
            load_pos: self.load_pos.clone(),
            clamp_state: self.clamp_state.clone(),
            dissipation_rate: self.dissipation_rate,
            released: self.released.clone(),
        }
    }

    /// Back to the state of `s` (a rejected step).
    pub fn restore(&mut self, s: Snapshot) {
        self.ws = s.ws;
        self.dt = s.dt;
        self.last_dt = s.last_dt;
        self.prev_dt = s.prev_dt;
        self.start_pending = s.start_pending;
        self.hist = s.hist;
        self.nhist = s.nhist;
        self.z = s.z;
        self.z_prev = s.z_prev;
        self.z_prev2 = s.z_prev2;
        self.same_steps = s.same_steps;
        self.acc_prev = s.acc_prev;
        self.kin_better = s.kin_better;
        self.t = s.t;
        self.k = s.k;
        self.energy = s.energy;
        self.load_pos = s.load_pos;
        self.clamp_state = s.clamp_state;
        self.dissipation_rate = s.dissipation_rate;
        self.released = s.released;
    }

    /// One step from [`Engine::t`] to `t1` with no halving (the caller
    /// controls the size); the first step after a released preload is the
    /// Newmark `(½, 1)` step of [`Start::Release`].
    pub fn step_to(&mut self, t1: f64) -> Result<NewtonReport, NewtonReport> {
        let r = if self.release_pending() {
            let params = self.params;
            self.params = SchemeParams {
                alpha_m: 0.0,
                alpha_f: 0.0,
                beta: 0.5,
                gamma: 1.0,
            };
            let r = self.solve_step(t1);
            self.params = params;
            r
        } else {
            self.solve_step(t1)
        };
        if r.is_ok() {
            self.start_pending = false;
            self.k += 1;
            self.stats.steps += 1;
        }
        r
    }

    /// The scheme's parameters.
    pub fn scheme_params(&self) -> SchemeParams {
        self.params
    }

    /// The next step is the first after a released preload.
    pub fn release_pending(&self) -> bool {
        self.start_pending && self.start == Start::Release
    }

    /// Newmark history of `x, y` at every node, per link plan.
    pub fn node_history(&self) -> &[Vec<[PointHistory; 2]>] {
        &self.nhist
    }
}
