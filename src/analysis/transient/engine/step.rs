//! Stepping: the scheme's forcing from the history, one time step with
//! step control (halving after a failed Newton solve, sub-steps), the
//! Newton solve on the shooting problem and the history update.

use super::observe::{em_density, energy_density, energy_density_from_slope};
use super::*;

impl<'m> Engine<'m> {
    pub(in crate::analysis) fn coeffs(&self, lp: usize) -> StepCoefficients {
        let l = &self.m.links[self.lay.links[lp].link.index()];
        self.params.step(self.dt, l.damping)
    }

    pub(in crate::analysis) fn set_dynamic_forcing(&mut self) {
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
            // by iterators, the last slot's sources carried
            let slots = f.b.iter_mut().zip(&self.hist[lp]).zip(&self.twins[lp]);
            let mut last = [0.0; 5];
            for ((b, h), &twin) in slots {
                if !twin {
                    last = [
                        sc.x_term(&h[0]),
                        sc.x_term(&h[1]),
                        ri * sc.history(&h[2], 0.0) + sc.x_term(&h[2]),
                        sc.history(&h[3], 0.0) / c,
                        sc.history(&h[4], 0.0) / c,
                    ];
                }
                // a twin: the same history as slot p − 1 (`twin_slots`)
                *b = last;
            }
            for (r, h) in f.r.iter_mut().zip(&self.nhist[lp]) {
                *r = [sc.history(&h[0], g[0]) / c, sc.history(&h[1], g[1]) / c];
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

    /// From `t0` (the current time) to `t1`, halving on failure; the
    /// sub-step ends are `t0 + (t1 − t0)/2`, so the halves meet exactly.
    pub(in crate::analysis) fn advance(
        &mut self,
        t0: f64,
        t1: f64,
        depth: u32,
    ) -> Result<NewtonReport, NewtonReport> {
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
    pub(in crate::analysis) fn solve_step(
        &mut self,
        t1: f64,
    ) -> Result<NewtonReport, NewtonReport> {
        let dt = t1 - self.t;
        self.dt = dt;
        self.set_dynamic_forcing();
        let mut z = self.spare.pop().unwrap_or_default();
        z.clear();
        let same = (dt / self.last_dt - 1.0).abs() < 1e-12 && self.same_steps;
        // the extrapolated unknowns and the kinematic prediction
        let mut pair = None;
        match (&self.z_prev, &self.z_prev2) {
            (Some(zp), Some(zq)) if same => {
                // quadratic extrapolation from three equal steps; the
                // kinematic unknowns then by the scheme's own update
                let quadratic = self.z.iter().zip(zp).zip(zq);
                z.extend(quadratic.map(|((a, b), c)| 3.0 * (a - b) + c));
                // both predictions of the kinematic unknowns kept (three
                // per segment): the one closer on this step predicts the
                // next
                if !self.em() {
                    let mut quad = self.spare.pop().unwrap_or_default();
                    kinematic_values(&z, self.lay.segments(), &mut quad);
                    let mut kin = self.spare_copy(&quad);
                    if self.predict_kinematics(&mut kin, dt) {
                        if self.kin_better {
                            set_kinematic_values(&mut z, &kin);
                        }
                        pair = Some((quad, kin));
                    } else {
                        self.spare.extend([quad, kin]);
                    }
                }
            }
            (Some(zp), Some(zq)) if self.variable_predictor => {
                // quadratic through (−h₁ − h₂, zq), (−h₁, zp), (0, z) at dt
                let [c2, c1, c0] = quadratic_weights(dt, self.last_dt, self.prev_dt);
                z.extend_from_slice(&self.z);
                for i in 0..z.len() {
                    z[i] = c2 * self.z[i] + c1 * zp[i] + c0 * zq[i];
                }
            }
            (Some(zp), _) => {
                let w = dt / self.last_dt;
                z.extend_from_slice(&self.z);
                for i in 0..z.len() {
                    z[i] = self.z[i] + w * (self.z[i] - zp[i]);
                }
            }
            _ => z.extend_from_slice(&self.z),
        }
        let settings = self.settings();
        let mean = self.em().then(|| LoadMean {
            t0: self.t,
            release: if self.released.is_empty() { 0.0 } else { 1.0 },
            found: self.found_load.unwrap_or(0.0),
        });
        // the interval equations iterate with the step's Newton
        self.ws.loose = true;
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
        // the defect form: the last step's factors first (simplified
        // Newton), at an unchanged step only (the inertia `c` is in them)
        let carried = same && self.lay.links.iter().any(|p| p.defect);
        let solver = if carried {
            newton::solve_carried
        } else {
            newton::solve
        };
        let mut rep = solver(&mut prob, &mut self.lin, &self.pattern, &mut z, &settings);
        if rep.termination != Termination::Converged && self.z_prev.is_some() {
            // retry from the last state (the extrapolation may have overshot)
            let mut z2 = self.z.clone();
            let rep2 = newton::solve(&mut prob, &mut self.lin, &self.pattern, &mut z2, &settings);
            self.stats.newton_iterations += rep.iterations;
            self.stats.residual_evaluations += rep.evaluations;
            rep = rep2;
            z = z2;
        }
        self.ws.loose = false;
        self.count(&rep);
        self.stats.max_newton_per_step = self.stats.max_newton_per_step.max(rep.iterations);
        if rep.termination != Termination::Converged {
            return Err(rep);
        }
        // fields are in ws (the accepted point was the last evaluation)
        self.same_steps = (dt / self.last_dt - 1.0).abs() < 1e-12;
        if let Some(old) = std::mem::replace(&mut self.z_prev2, self.z_prev.take()) {
            self.spare.push(old);
        }
        self.z_prev = Some(std::mem::replace(&mut self.z, z));
        self.prev_dt = self.last_dt;
        self.last_dt = dt;
        if let Some((quad, kin)) = pair {
            let (eq, ek) = self.kinematic_errors(&quad, &kin, &self.z);
            self.kin_better = ek <= eq;
            self.spare.extend([quad, kin]);
        }
        // at most the three buffers a step takes
        self.spare.truncate(3);
        let acc = std::mem::take(&mut self.acc_prev);
        self.acc_prev = self.start_accelerations(acc);
        self.update_history(t1);
        self.t = t1;
        Ok(rep)
    }

    /// A copy of `src` in a spare buffer (a new one if none is left).
    fn spare_copy(&mut self, src: &[f64]) -> Vec<f64> {
        let mut v = self.spare.pop().unwrap_or_default();
        v.clear();
        v.extend_from_slice(src);
        v
    }

    /// The scheme's accelerations `a` of `x, y, ψ` at every global
    /// segment's start node (its stage slot 0), from the history now; a
    /// segment without stage slots (a rigid link) gets zeros. Written into
    /// `acc` (its old contents dropped, its buffer kept).
    fn start_accelerations(&self, mut acc: Vec<[f64; 3]>) -> Vec<[f64; 3]> {
        acc.clear();
        acc.resize(self.lay.segments(), [0.0; 3]);
        for (lp, plan) in self.lay.links.iter().enumerate() {
            for s in 0..plan.segments {
                if let Some(h) = self.hist[lp].get(beam::STAGES * s * plan.per_seg) {
                    acc[plan.first_seg + s] = [h[0].a, h[1].a, h[2].a];
                }
            }
        }
        acc
    }

    /// Predict the kinematic unknowns `x, y, ψ` of every segment start
    /// from its Newmark history (`z_n, ż_n, a_n` at the start node) with
    /// the acceleration extrapolated linearly, `a_{n+1} = 2a_n − a_{n−1}`:
    /// `z_{n+1} = z_n + Δt ż_n + Δt² ((½ − β) a_n + β a_{n+1})`, the
    /// scheme's own update, so that the predicted inertia `ρA c ξ` (the
    /// shooting residuals' dominant term, `c ∝ 1/Δt²`) is off only by the
    /// acceleration's extrapolation error. Only for three equal steps of
    /// size `dt` \[s\] (`acc_prev` holds `a_{n−1}`). Measured on the rod at
    /// 1 ms (the predictor's residual against the converged step,
    /// linearised, median over 0.2–0.4 s): 0.60 for the quadratic
    /// extrapolation of the unknowns, 0.28 with `a_{n+1} = a_n`, 0.16 with
    /// this; the residual is in the shear-force rows, from the transverse
    /// positions' error times `ρA c`. Written into `kin` (three values
    /// per segment, [`kinematic_values`]; a segment without history keeps
    /// its value).
    fn predict_kinematics(&self, kin: &mut [f64], dt: f64) -> bool {
        if self.acc_prev.len() != self.lay.segments() {
            return false;
        }
        let beta = self.params.beta;
        for (lp, plan) in self.lay.links.iter().enumerate() {
            for s in 0..plan.segments {
                let Some(h) = self.hist[lp].get(beam::STAGES * s * plan.per_seg) else {
                    continue;
                };
                let g = plan.first_seg + s;
                let ap = self.acc_prev[g];
                for (kk, comp) in [(0, X), (1, Y), (2, PSI)] {
                    let zn = newmark_prediction(&h[kk], ap[kk], dt, beta);
                    kin[3 * g + kk] = zn / plan.scale[comp];
                }
            }
        }
        true
    }

    /// The largest distance over the kinematic unknowns (`x, y, ψ` of every
    /// segment start, scaled) of two predictions `a`, `b` (three values per
    /// segment, [`kinematic_values`]) from the converged `z`.
    fn kinematic_errors(&self, a: &[f64], b: &[f64], z: &[f64]) -> (f64, f64) {
        let (mut ea, mut eb) = (0.0f64, 0.0f64);
        for g in 0..self.lay.segments() {
            for (kk, comp) in [X, Y, PSI].into_iter().enumerate() {
                let (i, zi) = (3 * g + kk, z[beam::NQ * g + comp]);
                ea = ea.max((a[i] - zi).abs());
                eb = eb.max((b[i] - zi).abs());
            }
        }
        (ea, eb)
    }

    /// Whether link plan `lp`'s history is updated interval by interval:
    /// the standard relations (no energy–momentum fields) with stage
    /// records, unless [`Engine::by_interval`] is cleared.
    pub(in crate::analysis) fn history_by_interval(&self, lp: usize) -> bool {
        self.by_interval
            && self.recovery[lp] == Recovery::Stages
            && self.ws.forcing[lp].prev.is_empty()
    }

    pub(in crate::analysis) fn update_history(&mut self, t1: f64) {
        let old_load_pos = std::mem::take(&mut self.load_pos);
        let old_clamp = std::mem::take(&mut self.clamp_state);
        let g = self.m.gravity;
        // (strain, gravity's work, kinetic, damping rate, damping loss)
        let mut sums = [0.0f64; 5];
        for lp in 0..self.lay.links.len() {
            let sc = self.coeffs(lp);
            let plan = &self.lay.links[lp];
            let l = &self.m.links[plan.link.index()];
            let k = self.ws.forcing[lp].k;
            let w = self.interval_weights(lp);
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
            // stage records: the node of the slot's interval, fetched once
            // per interval (what `Engine::slot` reads)
            let stages = self.recovery[lp] == Recovery::Stages;
            let mut cur = (0, self.ws.node(&self.lay, lp, 0));
            let hermite_recovery = self.recovery[lp] == Recovery::Hermite;
            let (rho_a, rho_i, damping) = (l.rho_a(), l.rho_i(), l.damping);
            // the slots' records, out of `self` while they are rewritten
            let mut hist = std::mem::take(&mut self.hist[lp]);
            let f = &self.ws.forcing[lp];
            let twins = &self.twins[lp];
            // the last computed slot's new record and its terms of
            // (strain, gravity's work, kinetic, damping rate, damping loss)
            let mut last_terms = [0.0; 5];
            let mut last_nh = [PointHistory::default(); 5];
            let mut last_prev = None;
            let lc = LinkConsts {
                g,
                rho_a,
                rho_i,
                damping,
                rot,
            };
            // the standard relations with stage records (the defect and
            // collocation default): by interval, its node fetched once and
            // its four slots by position; the same operations as below
            let fast = self.history_by_interval(lp);
            let chunks = hist
                .chunks_exact_mut(beam::STAGES)
                .zip(f.b.chunks_exact(beam::STAGES))
                .zip(twins.chunks_exact(beam::STAGES));
            for (j, ((slots, bs), tw)) in chunks.enumerate().filter(|_| fast) {
                let nd = self.ws.node(&self.lay, lp, j);
                for st in 0..beam::STAGES {
                    let slot = &mut slots[st];
                    if tw[st] {
                        add_terms(&mut sums, &last_terms);
                        *slot = last_nh;
                        continue;
                    }
                    let h = *slot;
                    let r = [sc.history(&h[0], g[0]) / c, sc.history(&h[1], g[1]) / c];
                    let mut q = nd.sq[st];
                    q[X] += r[0];
                    q[Y] += r[1];
                    let sl = nd.ss[st];
                    let dens = energy_density_from_slope(&plan.section, &q, sl);
                    last_terms[0] = w[st] * 0.5 * dens;
                    let (nh, t) = slot_record(&sc, &h, &q, sl, r, k, &bs[st], &lc, w[st]);
                    last_terms[1..].copy_from_slice(&t);
                    add_terms(&mut sums, &last_terms);
                    last_nh = nh;
                    *slot = nh;
                }
            }
            let general = hist.iter_mut().zip(&f.b).enumerate().filter(|_| !fast);
            for (p, (slot, b)) in general {
                if twins[p] {
                    // the same state and history as slot p − 1
                    // (`twin_slots`): the same record and terms, summed
                    // in the same order as when computed
                    add_terms(&mut sums, &last_terms);
                    if let Some(np) = last_prev {
                        new_prev.push(np);
                    }
                    *slot = last_nh;
                    continue;
                }
                let wp = w[p % beam::STAGES];
                let h = *slot;
                let r = [sc.history(&h[0], g[0]) / c, sc.history(&h[1], g[1]) / c];
                let j = p / beam::STAGES;
                let (q, sl) = if !hermite {
                    let (q, mut sl) = if stages {
                        if cur.0 != j {
                            cur = (j, self.ws.node(&self.lay, lp, j));
                        }
                        let mut q = cur.1.sq[p % beam::STAGES];
                        q[X] += r[0];
                        q[Y] += r[1];
                        (q, cur.1.ss[p % beam::STAGES])
                    } else {
                        self.slot(lp, p, r)
                    };
                    let dens = match f.prev.get(p) {
                        Some(pv) => {
                            // energy–momentum (either recovery): the new
                            // fields of the recorded state with this slot's
                            // previous ones; at a Hermite midpoint the slope
                            // is that of the scheme's relations
                            let (d, np) = em_density(&plan.section, &q, pv);
                            if hermite_recovery && matches!(p % beam::STAGES, 1 | 2) {
                                let l = plan.section.length * (1.0 + np.eps);
                                sl = [l * np.theta.cos(), l * np.theta.sin()];
                            }
                            new_prev.push(np);
                            last_prev = Some(np);
                            d
                        }
                        // the standard relations: the slot's slope is the
                        // last evaluation's at its state, and gives θ
                        None => energy_density_from_slope(&plan.section, &q, sl),
                    };
                    last_terms[0] = wp * 0.5 * dens;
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
                    last_terms[0] = wp * 0.5 * dens;
                    match p % beam::STAGES {
                        1 | 2 => (mid.0, mid.1),
                        _ => self.slot(lp, p, r),
                    }
                };
                let (nh, t) = slot_record(&sc, &h, &q, sl, r, k, b, &lc, wp);
                last_terms[1..].copy_from_slice(&t);
                add_terms(&mut sums, &last_terms);
                last_nh = nh;
                *slot = nh;
            }
            self.hist[lp] = hist;
            if !new_prev.is_empty() {
                self.ws.forcing[lp].prev = new_prev;
            }
            for (i, nh) in self.nhist[lp].iter_mut().enumerate() {
                let q = self.ws.node(&self.lay, lp, i).q;
                for kk in 0..2 {
                    let (v, a) = sc.update(&nh[kk], q[X + kk]);
                    nh[kk] = PointHistory {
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
        let [strain, grav_work, kin, rate, em_loss] = sums;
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
}

/// A link's constants in [`slot_record`]: gravity \[m/s²\], inertias
/// `ρA` \[kg/m\], `ρI` \[kg·m\], mass-proportional damping `σ` \[1/s\],
/// whether rotary inertia is modelled.
struct LinkConsts {
    g: [f64; 2],
    rho_a: f64,
    rho_i: f64,
    damping: f64,
    rot: bool,
}

/// One slot's terms (strain, gravity's work, kinetic, damping rate,
/// damping loss) added to the step's sums, each sum in slot order.
#[inline(always)]
fn add_terms(sums: &mut [f64; 5], t: &[f64; 5]) {
    for (s, t) in sums.iter_mut().zip(t) {
        *s += t;
    }
}

/// One stage slot's new record from its old one `h` and the accepted state
/// `q` (absolute `x, y`), slope `sl`, reference `r`, inertia `k` and
/// sources `b`, with its terms of gravity's work, the kinetic energy, the
/// damping rate and the damping loss \[J, W\] at quadrature weight `wp`
/// \[m\] (the strain term is the caller's).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn slot_record(
    sc: &StepCoefficients,
    h: &StageHist,
    q: &State,
    sl: [f64; 2],
    r: [f64; 2],
    k: [f64; 2],
    b: &[f64; 5],
    lc: &LinkConsts,
    wp: f64,
) -> (StageHist, [f64; 4]) {
    let LinkConsts {
        g,
        rho_a,
        rho_i,
        damping,
        rot,
    } = *lc;
    let mut nh = *h;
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
    let grav = wp * rho_a * (g[0] * (nh[0].z - h[0].z) + g[1] * (nh[1].z - h[1].z));
    let vv = nh[0].v * nh[0].v + nh[1].v * nh[1].v;
    let rv = if rot { nh[2].v * nh[2].v } else { 0.0 };
    let ke = rho_a * vv + rho_i * rv;
    // the damping force ρσ v_{n+1} times Δr = Δt (v_n + v_{n+1})/2
    let dv = |a: &PointHistory, b: &PointHistory| b.v * 0.5 * (a.v + b.v);
    let rdv = if rot { dv(&h[2], &nh[2]) } else { 0.0 };
    let loss = wp * damping * (rho_a * (dv(&h[0], &nh[0]) + dv(&h[1], &nh[1])) + rho_i * rdv);
    (nh, [grav, wp * 0.5 * ke, wp * damping * ke, loss])
}

/// The kinematic unknowns `x, y, ψ` (scaled) of the first `segments`
/// segment starts of `z`, three per segment, into `out`.
fn kinematic_values(z: &[f64], segments: usize, out: &mut Vec<f64>) {
    out.clear();
    for q in z.chunks_exact(beam::NQ).take(segments) {
        out.extend([q[X], q[Y], q[PSI]]);
    }
}

/// [`kinematic_values`]' inverse: `vals` written into `z`'s kinematic
/// unknowns.
fn set_kinematic_values(z: &mut [f64], vals: &[f64]) {
    for (q, v) in z.chunks_exact_mut(beam::NQ).zip(vals.chunks_exact(3)) {
        q[X] = v[0];
        q[Y] = v[1];
        q[PSI] = v[2];
    }
}

/// The value at `t_n + dt` of a point with Newmark history `h` (`z_n, ż_n,
/// a_n`) and the acceleration one step before, `a_prev` (`a_{n−1}`), by the
/// scheme's update with the acceleration extrapolated linearly:
/// `z_n + Δt ż_n + Δt² ((½ − β) a_n + β (2a_n − a_{n−1}))` (units of `z`).
pub(in crate::analysis) fn newmark_prediction(
    h: &PointHistory,
    a_prev: f64,
    dt: f64,
    beta: f64,
) -> f64 {
    let a1 = 2.0 * h.a - a_prev;
    h.z + dt * h.v + dt * dt * ((0.5 - beta) * h.a + beta * a1)
}

/// Weights `[c₂, c₁, c₀]` of the quadratic through the states at `0`,
/// `−h₁` and `−h₁ − h₂` \[s\], evaluated at `dt`: the prediction is
/// `c₂ z + c₁ z_prev + c₀ z_prev2` (`[3, −3, 1]` for equal steps).
pub(in crate::analysis) fn quadratic_weights(dt: f64, h1: f64, h2: f64) -> [f64; 3] {
    [
        (dt + h1 + h2) * (dt + h1) / ((h1 + h2) * h1),
        -(dt + h1 + h2) * dt / (h2 * h1),
        (dt + h1) * dt / (h2 * (h1 + h2)),
    ]
}

#[cfg(test)]
mod predictor_tests {
    use super::{newmark_prediction, quadratic_weights};
    use crate::model::Scheme;
    use crate::numerics::scheme::{PointHistory, SchemeParams};

    #[test]
    fn newmark_prediction_is_the_schemes_update_at_the_extrapolated_acceleration() {
        // the scheme's own update of the predicted value returns the
        // extrapolated acceleration 2a_n − a_{n−1}
        for scheme in [
            Scheme::GeneralizedAlpha { rho_inf: 0.8 },
            Scheme::GeneralizedAlpha { rho_inf: 0.5 },
            Scheme::Newmark { a1: 0.5, a2: 0.5 },
        ] {
            let p = SchemeParams::from_scheme(&scheme);
            let sc = p.step(2e-3, 0.0);
            let h = PointHistory {
                z: 0.31,
                v: -1.7,
                a: 42.0,
                x: 0.0,
            };
            let z = newmark_prediction(&h, 37.5, 2e-3, p.beta);
            let (_, a) = sc.update(&h, z);
            assert!((a - 46.5).abs() < 1e-9, "{scheme:?}: a {a}");
        }
        // the linear-acceleration method (β = 1/6) predicts a cubic exactly
        let f = |t: f64| 0.2 - 0.7 * t + 1.3 * t * t + 5.0 * t * t * t;
        let v = |t: f64| -0.7 + 2.6 * t + 15.0 * t * t;
        let a = |t: f64| 2.6 + 30.0 * t;
        let (t, dt) = (0.4, 0.05);
        let h = PointHistory {
            z: f(t),
            v: v(t),
            a: a(t),
            x: 0.0,
        };
        let z = newmark_prediction(&h, a(t - dt), dt, 1.0 / 6.0);
        assert!((z - f(t + dt)).abs() < 1e-12, "{z} against {}", f(t + dt));
    }

    #[test]
    fn quadratic_weights_are_exact_on_quadratics() {
        let w = quadratic_weights(1.0, 1.0, 1.0);
        assert!(w
            .iter()
            .zip([3.0, -3.0, 1.0])
            .all(|(a, b)| (a - b).abs() < 1e-14));
        // f(t) = 2 − t + 3t² at t = 0, −h₁, −h₁ − h₂, predicted at dt
        let f = |t: f64| 2.0 - t + 3.0 * t * t;
        let (dt, h1, h2) = (0.7, 0.3, 1.1);
        let [c2, c1, c0] = quadratic_weights(dt, h1, h2);
        let p = c2 * f(0.0) + c1 * f(-h1) + c0 * f(-h1 - h2);
        assert!((p - f(dt)).abs() < 1e-12, "{p} against {}", f(dt));
    }
}

#[cfg(test)]
mod twin_tests {
    use crate::analysis::testing::{slider_crank, steel_rod};
    use crate::analysis::transient::engine::Engine;
    use crate::model::{Integrator, Mechanism, Scheme};

    const GEN_ALPHA: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };

    /// Every bit of the state after `steps` steps: unknowns, energies and
    /// the history (`{:?}` prints each `f64` so that it reads back exactly).
    fn run(m: &Mechanism, steps: usize, copy_twins: bool) -> (String, usize) {
        let mut eng = Engine::new(m).expect("setup");
        if !copy_twins {
            eng.twins.iter_mut().for_each(|t| t.fill(false));
        }
        let twins = eng.twins.iter().flatten().filter(|&&t| t).count();
        eng.initialize().expect("initial state");
        for _ in 0..steps {
            eng.step().expect("step");
        }
        let bits = format!(
            "{:?} {:?} {:?} {:?}",
            eng.z, eng.energy, eng.hist, eng.ws.forcing
        );
        (bits, twins)
    }

    /// The history updated interval by interval
    /// (`Engine::history_by_interval`) leaves every bit of the unknowns,
    /// the energies, the history and the forcing as the per-slot update
    /// does, after 6 steps: the rod in the defect and the condensed form
    /// and the slider-crank, each with at least one link on the
    /// by-interval path (the energy–momentum rod, on the per-slot path
    /// either way, is the control: no link takes it).
    #[test]
    fn history_by_interval_changes_no_bit() {
        let rod = |defect, scheme| {
            let mut m = steel_rod(1e-3, 0.1, scheme, 24);
            m.sim.integrator = Integrator::Collocation;
            m.sim.defect = defect;
            m
        };
        let cases = [
            ("rod, defect", rod(true, GEN_ALPHA), true),
            ("rod, condensed", rod(false, GEN_ALPHA), true),
            ("slider-crank", slider_crank(5e-3, 0.1, GEN_ALPHA, 20), true),
            (
                "rod, energy–momentum",
                rod(true, Scheme::EnergyMomentum),
                false,
            ),
        ];
        for (name, m, expected) in cases {
            let run = |by_interval: bool| {
                let mut eng = Engine::new(&m).expect("setup");
                eng.by_interval = by_interval;
                eng.initialize().expect("initial state");
                for _ in 0..6 {
                    eng.step().expect("step");
                }
                let taken = (0..eng.lay.links.len()).any(|lp| eng.history_by_interval(lp));
                let bits = format!(
                    "{:?} {:?} {:?} {:?} {:?}",
                    eng.z, eng.energy, eng.hist, eng.nhist, eng.ws.forcing
                );
                (bits, taken)
            };
            let (fast, taken) = run(true);
            let (slow, none) = run(false);
            assert_eq!(taken, expected, "{name}: by-interval path taken {taken}");
            assert!(!none, "{name}: by-interval path taken while cleared");
            assert!(
                fast == slow,
                "{name}: the by-interval update changed the state"
            );
        }
    }

    /// Copying the twin slots (`twin_slots`) instead of updating them leaves
    /// every bit of the unknowns, the energies, the history and the forcing
    /// as the full per-slot update does, after 6 steps (the released rod at
    /// 1 ms: defect form, the condensed form in several segments, RK4 with
    /// the Hermite record, the energy–momentum scheme; the slider-crank's
    /// two links), and the table marks the expected twins: `2n − 1` of the
    /// `4n` slots of `n` intervals in the defect form and with the Hermite
    /// record, `2n − segments` in the condensed form.
    #[test]
    fn twin_slots_copy_changes_no_bit() {
        let rod = |integrator, defect, scheme| {
            let mut m = steel_rod(1e-3, 0.1, scheme, 24);
            m.sim.integrator = integrator;
            m.sim.defect = defect;
            m
        };
        let cases = [
            ("rod, defect", rod(Integrator::Collocation, true, GEN_ALPHA)),
            (
                "rod, condensed",
                rod(Integrator::Collocation, false, GEN_ALPHA),
            ),
            ("rod, RK4", rod(Integrator::Rk4, false, GEN_ALPHA)),
            (
                "rod, energy–momentum",
                rod(Integrator::Collocation, true, Scheme::EnergyMomentum),
            ),
            ("slider-crank", slider_crank(5e-3, 0.1, GEN_ALPHA, 20)),
        ];
        for (name, m) in cases {
            let eng = Engine::new(&m).expect("setup");
            for (plan, twins) in eng.lay.links.iter().zip(&eng.twins) {
                let n = plan.intervals();
                let expected = if plan.defect || !plan.collocation {
                    2 * n - 1
                } else {
                    2 * n - plan.segments
                };
                let count = twins.iter().filter(|&&t| t).count();
                assert_eq!(count, expected, "{name}: {} twins of {}", count, 4 * n);
            }
            let (copied, twins) = run(&m, 6, true);
            let (full, none) = run(&m, 6, false);
            assert!(twins > 0 && none == 0, "{name}: {twins} twins");
            assert!(copied == full, "{name}: the copied twins changed the state");
        }
    }
}
