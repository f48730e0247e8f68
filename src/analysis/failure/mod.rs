//! The failure records an analysis returns: [`SetupError`] (the mechanism
//! cannot be compiled into a solvable problem, found before any solve;
//! raised by the engine's setup and defined beside it) and
//! [`SimFailure`] (a solve failed), with [`record`], the one place that turns
//! a Newton failure into the user's record (time, step, residual name, the
//! declaration it belongs to, hint). Shared by every analysis.

use crate::analysis::transient::engine::Engine;
mod singular;

pub use crate::analysis::transient::engine::SetupError;
use crate::model::Origin;
use crate::numerics::newton::{self, NewtonReport};
use serde::Serialize;

/// Why and where a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimFailure {
    /// Time the failing step was aiming at \[s\].
    pub t: f64,
    /// Index of the failing step (1-based; 0 = the initial state).
    pub step: usize,
    /// Plain-words reason, e.g. "Newton did not converge in 30 iterations".
    pub reason: String,
    /// Newton iterations spent on the failing solve.
    pub iterations: usize,
    /// Scaled residual ∞-norm when it stopped.
    pub residual_norm: f64,
    /// Name of the largest residual, e.g. `joint C: force balance x`.
    pub worst_residual: Option<String>,
    /// The declaration the largest residual belongs to.
    #[serde(skip)]
    pub origin: Option<Origin>,
    /// What to try.
    pub hint: String,
}

/// Which solve of an analysis failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solve {
    /// The initial state (straight check or statics), at `t = 0`, step 0;
    /// `load_factor` is the continuation's last converged `λ` (statics).
    Initial {
        /// Load factor reached \[-\].
        load_factor: Option<f64>,
    },
    /// Point `point` (1-based) of an equilibrium path, at arclength `arc`
    /// (scaled) from the start, the path parameter last converged at
    /// `parameter` (SI).
    Path {
        /// Point index.
        point: usize,
        /// Arclength reached.
        arc: f64,
        /// Path parameter reached (SI).
        parameter: f64,
    },
    /// Time step `step` (1-based), aiming at time `t` \[s\].
    Step {
        /// Target time \[s\].
        t: f64,
        /// Step index.
        step: usize,
    },
}

/// The user's failure record of the failed solve `at` on `eng`'s problem,
/// from Newton's `report`; `worst` is the name and origin of the largest
/// residual in the layout the solve ran on. A singular Jacobian names the
/// residual/unknown pair; an evaluation error names its link. The hints
/// (what to try) are chosen here and nowhere else.
pub fn record(
    eng: &Engine<'_>,
    at: Solve,
    report: &NewtonReport,
    worst: Option<(String, Origin)>,
) -> SimFailure {
    // A singular Jacobian: the pivot's unknown and residual, by name.
    let singular = match report.termination {
        newton::Termination::Singular { col, row } => Some((
            (col, row),
            eng.unknown_entry(col),
            match at {
                Solve::Initial { .. } | Solve::Path { .. } => eng.static_residual_entry(row),
                Solve::Step { .. } => eng.residual_entry(row),
            },
        )),
        _ => None,
    };
    let (worst_residual, origin) = match report.termination {
        newton::Termination::Singular { .. } => {
            let (_, u, r) = singular.clone().unwrap_or_default();
            (
                Some(format!(
                    "residual {} / unknown {}",
                    r.as_ref().map_or("?", |e| e.0.as_str()),
                    u.as_ref().map_or("?", |e| e.0.as_str())
                )),
                r.map(|e| e.1).or(u.map(|e| e.1)),
            )
        }
        newton::Termination::EvalFailed(ref msg) => (None, link_origin(eng.m, msg)),
        _ => worst.map_or((None, None), |(n, o)| (Some(n), Some(o))),
    };
    let (t, step, reason, hint) = match at {
        Solve::Initial { load_factor } => (
            0.0,
            0,
            format!(
                "the initial state was not found: {}{}",
                describe(&report.termination),
                load_factor.map_or(String::new(), |l| format!(" (load factor reached {l:.4})"))
            ),
            "check the preload and the target; try more nodes".to_string(),
        ),
        Solve::Path {
            point,
            arc,
            parameter,
        } => (
            0.0,
            point,
            format!(
                "the path stopped at arclength {arc:.6} (parameter {parameter:.6e}): {}",
                describe(&report.termination)
            ),
            "the path may end at a singular point: try `points`, more nodes, or a smaller range".to_string(),
        ),
        Solve::Step { t, step } => (
            t,
            step,
            describe(&report.termination),
            "try a smaller step, more nodes or segments, or a dissipative scheme (generalized_alpha with rho_inf = 0.8)".to_string(),
        ),
    };
    let mut failure = SimFailure {
        t,
        step,
        reason,
        iterations: report.iterations,
        residual_norm: report.residual_norm,
        worst_residual,
        origin,
        hint,
    };
    if let Some((pivot, u, r)) = singular {
        singular::annotate(&mut failure, eng.m, pivot, u, r);
    }
    failure
}

/// The link named in an evaluation error (``link `name`: …``).
fn link_origin(mech: &crate::model::Mechanism, msg: &str) -> Option<Origin> {
    let rest = msg.strip_prefix("link `")?;
    let name = &rest[..rest.find('`')?];
    mech.links
        .iter()
        .position(|l| l.name == name)
        .map(|i| Origin::Link(crate::model::LinkId(i as u32)))
}

/// Plain words for how Newton stopped.
fn describe(t: &newton::Termination) -> String {
    use newton::Termination::*;
    match t {
        Converged => "converged".into(),
        MaxIterations => "Newton did not converge within the iteration limit".into(),
        LineSearchFailed => "Newton's line search found no decrease of the residual".into(),
        Singular { row, col } => {
            format!("the Jacobian is singular (unknown {col}, residual {row})")
        }
        EvalFailed(e) => format!("the link equations could not be evaluated: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::study::TRAPEZOIDAL;
    use crate::analysis::testing::steel_rod;
    use newton::Termination;

    fn report(termination: Termination) -> NewtonReport {
        NewtonReport {
            iterations: 3,
            residual_norm: 0.25,
            worst: 1,
            evaluations: 4,
            termination,
        }
    }

    #[test]
    fn a_step_failure_names_time_step_residual_and_hint() {
        let m = steel_rod(0.01, 0.1, TRAPEZOIDAL, 10);
        let eng = Engine::new(&m).expect("setup");
        let (r, u) = (&eng.lay.residuals[2], &eng.lay.unknowns[1]);
        let at = Solve::Step { t: 0.02, step: 2 };
        let rep = report(Termination::Singular { row: 2, col: 1 });
        let f = record(&eng, at, &rep, None);
        assert_eq!(
            (f.t, f.step, f.iterations, f.residual_norm),
            (0.02, 2, 3, 0.25)
        );
        let pair = format!("residual {} / unknown {}", r.name, u.name);
        assert_eq!(f.worst_residual.as_deref(), Some(pair.as_str()));
        assert_eq!(f.origin, Some(r.origin));
        // by names, not pivot indices (the explainer in `singular`)
        assert!(
            f.reason
                .starts_with(&format!("the Jacobian is singular: unknown `{}`", u.name))
                && f.reason.contains(&format!("residual `{}`", r.name)),
            "{}",
            f.reason
        );
        assert!(
            !f.reason.contains("(unknown 1, residual 2)"),
            "{}",
            f.reason
        );
        assert!(
            f.hint.starts_with("a singular Jacobian usually means"),
            "{}",
            f.hint
        );
        // any other stop names the worst residual the caller found
        let worst = Some(("joint C: force balance x".to_string(), Origin::Simulate));
        let f = record(&eng, at, &report(Termination::MaxIterations), worst);
        assert_eq!(
            f.worst_residual.as_deref(),
            Some("joint C: force balance x")
        );
        assert_eq!(f.origin, Some(Origin::Simulate));
    }

    #[test]
    fn an_initial_failure_names_the_static_target_and_the_load_factor() {
        let m = steel_rod(0.01, 0.1, TRAPEZOIDAL, 10);
        let eng = Engine::new(&m).expect("setup");
        // one past the dynamic layout: the static layout's target and found load
        let (row, col) = (eng.lay.residuals.len(), eng.lay.unknowns.len());
        let rep = report(Termination::Singular { row, col });
        let f = record(
            &eng,
            Solve::Initial {
                load_factor: Some(0.5),
            },
            &rep,
            None,
        );
        assert_eq!((f.t, f.step), (0.0, 0));
        assert_eq!(
            f.worst_residual.as_deref(),
            Some("residual initial: target / unknown initial: found load")
        );
        assert_eq!(f.origin, Some(Origin::Initial));
        assert!(
            f.reason.starts_with(
                "the initial state was not found: the Jacobian is singular: \
                 unknown `initial: found load`"
            ),
            "{}",
            f.reason
        );
        assert!(
            f.reason.ends_with(" (load factor reached 0.5000)"),
            "{}",
            f.reason
        );
        // a `find` at a singular state: the explainer's bifurcation hint
        assert!(
            f.hint.starts_with("the `find` target does not change"),
            "{}",
            f.hint
        );
    }
}
