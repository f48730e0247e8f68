//! Statics: the initial static state of a mechanism (load continuation and
//! target finding) over the same compiled problem and Newton solve as the
//! transient run. Equilibrium paths will live here.
//!
//! Stage: statics analysis. Starts from the assembled (straight) shape at
//! load factor `λ = 0` and raises `λ` to 1 in adaptive increments (doubled
//! after a success, quartered after a failure, halved after a jump to
//! another branch), extrapolating the guess from the last two converged
//! states.

use crate::analysis::transient::engine::{segment_c, Engine, SolveFailure};
use crate::model::{Initial, Load, Mechanism, Origin};
use crate::numerics::newton::{self, Linear, NewtonReport, Termination};
use crate::shooting::{Context, Layout, Problem, Workspace};

/// Static forcing at load factor `lambda`: gravity scaled by `lambda`, no
/// inertia (`k = 0`), no history terms.
pub(in crate::analysis) fn static_forcing(
    m: &Mechanism,
    lay: &Layout,
    ws: &mut Workspace,
    lambda: f64,
) {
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
    /// Set `ws`'s forcing for the static problem on `lay` at load factor
    /// `lambda` (see [`static_forcing`]).
    pub(in crate::analysis) fn set_static_forcing(
        &self,
        lay: &Layout,
        ws: &mut Workspace,
        lambda: f64,
    ) {
        static_forcing(self.m, lay, ws, lambda);
    }

    /// The static initial state: load continuation in `λ` from the
    /// assembled shape (`λ = 0`) to the full preload (`λ = 1`), with the
    /// target's found load as an extra unknown; leaves the converged state in
    /// the engine's dynamic workspace.
    pub(in crate::analysis) fn statics(
        &mut self,
    ) -> Result<(), (SolveFailure, Option<(String, Origin)>)> {
        let sz = self.sizing;
        let c = self.params.step(sz.dt_nodes, 0.0).c();
        let c_seg = segment_c(&self.params, sz.dt_segments);
        let slay = match Layout::sized(self.m, c, c_seg, sz.requested_c(&self.params), true) {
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
        // the search restarted on a buckled branch (crate::analysis::branch)
        let mut seeded = false;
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
            } else if !first && !seeded {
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
                let singular = matches!(rep.termination, Termination::Singular { .. });
                // no progress beyond the assembled shape: on a bifurcation?
                if lam == 0.0 && singular && slay.has_found && !seeded {
                    seeded = true;
                    let seed = match (&self.m.initial, found_first) {
                        (Initial::Static { find: Some(f), .. }, Some(v)) => {
                            let n = slay.dim();
                            crate::analysis::branch::seed(
                                self.m,
                                &slay,
                                f,
                                v * slay.unknowns[n - 1].scale,
                            )
                        }
                        _ => None,
                    };
                    if let Some(zs) = seed {
                        z = zs;
                        first = false;
                        hist.clear();
                        dl = crate::analysis::branch::SEED_FRACTION;
                        continue;
                    }
                }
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
        let mut prob = Problem::at_full_load(&self.lay, &mut self.ws);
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
}
