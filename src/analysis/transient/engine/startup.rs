//! Start-up: the history at `t = 0` (initial accelerations, physics.md
//! trap 1), the energy–momentum scheme's initial strains, and the first
//! step after a released preload ([`super::Start`]). See the module doc of
//! [`super`] for the physics.

use super::observe::standard_prev;
use super::*;

impl<'m> Engine<'m> {
    pub(in crate::analysis) fn init_history(&mut self) {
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
    pub(in crate::analysis) fn em(&self) -> bool {
        self.m.sim.scheme == Scheme::EnergyMomentum
    }

    /// Energy–momentum scheme: the previous fields of every stage slot
    /// from the `t = 0` solution (standard constitutive relations).
    pub(in crate::analysis) fn init_em(&mut self) {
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

    /// The first output step after a released preload (see [`Start`]).
    pub(in crate::analysis) fn start_up(
        &mut self,
        t0: f64,
        t1: f64,
    ) -> Result<NewtonReport, NewtonReport> {
        match self.start {
            Start::Jump => self.advance(t0, t1, 0),
            Start::Graded(k) => self.graded(t0, t1, k),
            Start::Release => self.release_step(t0, t1, 0),
        }
    }

    /// From `t0` to `t1` in sub-steps `h/2^k, h/2^k, h/2^(k−1), …, h/2`
    /// (`h = t1 − t0`).
    pub(in crate::analysis) fn graded(
        &mut self,
        t0: f64,
        t1: f64,
        k: u32,
    ) -> Result<NewtonReport, NewtonReport> {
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
    pub(in crate::analysis) fn release_step(
        &mut self,
        t0: f64,
        t1: f64,
        depth: u32,
    ) -> Result<NewtonReport, NewtonReport> {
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
}
