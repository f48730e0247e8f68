//! The `simulate` block: duration \[s\], step \[s\], accuracy \[-\], time-stepping scheme
//! and its parameters, nodes, Newton tolerance and iteration limit, and
//! the default integrator (also read per link).
//!
//! Raises: `DurationShorterThanStep`, `NewmarkUnstable`, `UnknownName`
//! (scheme, integrator), `Invalid` (RK4 with energy–momentum) and through
//! the sink `MissingProperty`, `UnknownProperty`, `WrongValue`,
//! `WrongDimension`, `OutOfRange`.

use super::context::Ck;
use crate::check::suggest;
use crate::check::units::Dim;
use crate::check::values::{as_ident, num};
use crate::diag::MechError;
use crate::model::*;
use crate::numerics::scheme::SchemeParams;
use crate::source::Span;
use crate::syntax::ast::{self, Value, ValueKind};

const SIM_KEYS: &crate::check::values::Keys = &[
    ("duration", &["t_end"]),
    ("step", &["dt"]),
    ("scheme", &[]),
    ("nodes", &[]),
    ("tolerance", &["newton_tol", "tol"]),
    ("max_iterations", &[]),
    ("integrator", &[]),
    ("accuracy", &[]),
];

impl Ck<'_> {
    pub(super) fn simulate(
        &mut self,
        props: &[ast::Property],
        keyword: Span,
    ) -> Option<SimSettings> {
        let m = self.s.props(props, SIM_KEYS, "`simulate`");
        let duration = match m.get("duration") {
            Some(v) => self.s.positive(v, Dim::TIME, "the duration"),
            None => {
                self.s.missing(
                    "`simulate`",
                    "duration",
                    keyword,
                    Some("add e.g. `duration = 2 s`".into()),
                );
                None
            }
        };
        let accuracy = match m.get("accuracy") {
            None => Some(None),
            Some(v) => self.accuracy(v).map(Some),
        };
        let step = match m.get("step") {
            Some(v) => self.s.positive(v, Dim::TIME, "the time step"),
            // adaptive steps: the first and largest step, a hundredth of the run
            None if matches!(accuracy, Some(Some(_))) => duration.map(|d| d / 100.0),
            None => {
                self.s.missing(
                    "`simulate`",
                    "step",
                    keyword,
                    Some("add e.g. `step = 5 ms`, or `accuracy = 1e-3` for adaptive steps".into()),
                );
                None
            }
        };
        if let (Some(d), Some(s), Some(dv), Some(sv)) =
            (duration, step, m.get("duration"), m.get("step"))
        {
            if d < s {
                self.s.err(MechError::DurationShorterThanStep {
                    duration: format!("{} s", num(d)),
                    step: format!("{} s", num(s)),
                    at: dv.span,
                    step_at: sv.span,
                });
            }
        }
        let scheme = match m.get("scheme") {
            None => Some(Scheme::GeneralizedAlpha { rho_inf: 0.8 }),
            Some(v) => self.scheme(v),
        };
        if scheme == Some(Scheme::EnergyMomentum) {
            let rk4: Vec<Span> = self
                .links
                .iter()
                .filter(|l| {
                    l.link
                        .as_ref()
                        .is_some_and(|k| k.integrator == Some(Integrator::Rk4))
                })
                .filter_map(|l| l.integrator_at)
                .collect();
            for at in rk4 {
                self.rk4_with_em(at);
            }
        }
        let nodes = m
            .get("nodes")
            .map_or(Some(20), |v| self.s.int(v, 2, "`nodes`"));
        let tol = match m.get("tolerance") {
            None => Some(1e-10),
            Some(v) => self.s.positive(v, Dim::DIMENSIONLESS, "the tolerance"),
        };
        let max_it = m
            .get("max_iterations")
            .map_or(Some(30), |v| self.s.int(v, 1, "`max_iterations`"));
        let integrator = match m.get("integrator") {
            None => Some(Integrator::Collocation),
            Some(v) => self.integrator(v, scheme),
        };
        Some(SimSettings {
            duration: duration?,
            step: step?,
            scheme: scheme?,
            nodes: nodes?,
            newton_tol: tol?,
            max_iterations: max_it?,
            integrator: integrator?,
            accuracy: accuracy?,
            defect: crate::model::defect_default(),
        })
    }

    /// `accuracy = REL`: a number in [`crate::model::ACCURACY_RANGE`].
    fn accuracy(&mut self, v: &Value) -> Option<f64> {
        let a = self.s.positive(v, Dim::DIMENSIONLESS, "the accuracy")?;
        let (lo, hi) = crate::model::ACCURACY_RANGE;
        if !(lo..=hi).contains(&a) {
            self.s.err(MechError::OutOfRange {
                message: format!("accuracy {} is outside {lo:e} … {hi}", num(a)),
                at: v.span,
                label: "relative error of every probe".into(),
                help: Some(format!(
                    "the accuracy is the largest error of each probe relative to its peak: \
                     between {lo:e} and {hi} (e.g. `accuracy = 1e-3`); for a looser run \
                     give fixed steps with `step`"
                )),
            });
            return None;
        }
        Some(a)
    }

    /// `integrator = rk4 | collocation`; the energy–momentum scheme needs
    /// collocation (its discrete gradient is exact only on its own stage
    /// states).
    fn integrator(&mut self, v: &Value, scheme: Option<Scheme>) -> Option<Integrator> {
        let it = self.integrator_name(v)?;
        if scheme == Some(Scheme::EnergyMomentum) {
            if it == Integrator::Rk4 {
                self.rk4_with_em(v.span);
                return None;
            }
            return Some(Integrator::Collocation);
        }
        Some(it)
    }

    /// `rk4 | collocation` (in `simulate` or on a link).
    pub(super) fn integrator_name(&mut self, v: &Value) -> Option<Integrator> {
        let hint = "write `integrator = collocation` (the default) or `integrator = rk4` (cheaper per interval, far less accurate per interval, raised to 4λ intervals)";
        match as_ident(v).map(|i| i.name.as_str()) {
            Some("rk4") => Some(Integrator::Rk4),
            Some("collocation") => Some(Integrator::Collocation),
            _ => {
                self.s.wrong_value(v, "an integrator", Some(hint.into()));
                None
            }
        }
    }

    /// `integrator = rk4` (at `at`) under the energy–momentum scheme.
    fn rk4_with_em(&mut self, at: Span) {
        self.s.invalid(
            at,
            "`integrator = rk4` cannot be used with `scheme = energy_momentum`".into(),
            "needs `collocation`",
            Some("the energy–momentum scheme always integrates by collocation: remove the `integrator` line".into()),
        );
    }

    fn scheme(&mut self, v: &Value) -> Option<Scheme> {
        let ValueKind::Call(c) = &v.kind else {
            if let Some(i) = as_ident(v) {
                if i.name == "energy_momentum" {
                    return Some(Scheme::EnergyMomentum);
                }
                if i.name == "newmark" || i.name == "generalized_alpha" {
                    self.s.wrong_value(v, "a scheme with its parameters", Some(format!("write `{}(...)` with its parameters, e.g. `newmark(a1 = 1/2, a2 = 1/2)` or `generalized_alpha(rho_inf = 0.8)`", i.name)));
                    return None;
                }
            }
            self.s.wrong_value(
                v,
                "a scheme",
                Some(
                    "write `newmark(a1 = 1/2, a2 = 1/2)`, `generalized_alpha(rho_inf = 0.8)` or `energy_momentum`"
                        .into(),
                ),
            );
            return None;
        };
        match c.name.name.as_str() {
            "newmark" => {
                let a = self
                    .s
                    .args(c, &[("a1", &["gamma"]), ("a2", &[])], "`newmark`");
                let a1 = a
                    .get("a1")
                    .map_or(Some(0.5), |x| self.s.val_qty(x, Dim::DIMENSIONLESS));
                let a2 = a
                    .get("a2")
                    .map_or(Some(0.5), |x| self.s.val_qty(x, Dim::DIMENSIONLESS));
                let (a1, a2) = (a1?, a2?);
                if a2 <= 0.0 {
                    if let Some(x) = a.get("a2") {
                        self.s.out_of_range(
                            x.span,
                            "a2 = 2β must be positive".into(),
                            "a2 ≤ 0",
                            None,
                        );
                    }
                    return None;
                }
                let s = Scheme::Newmark { a1, a2 };
                if !SchemeParams::from_scheme(&s).unconditionally_stable() {
                    self.s.warns.push(MechError::NewmarkUnstable {
                        a1: num(a1),
                        a2: num(a2),
                        at: c.span,
                    });
                }
                Some(s)
            }
            "energy_momentum" => {
                self.s.args(c, &[], "`energy_momentum`");
                Some(Scheme::EnergyMomentum)
            }
            "generalized_alpha" => {
                let a = self
                    .s
                    .args(c, &[("rho_inf", &["rho", "ρ∞"])], "`generalized_alpha`");
                let r = a
                    .get("rho_inf")
                    .map_or(Some(0.8), |x| self.s.val_qty(x, Dim::DIMENSIONLESS))?;
                if !(0.0..=1.0).contains(&r) {
                    if let Some(x) = a.get("rho_inf") {
                        self.s.out_of_range(
                            x.span,
                            format!("ρ∞ must lie in [0, 1], found {}", num(r)),
                            "outside [0, 1]",
                            Some(
                                "1 keeps every frequency (no dissipation); 0.8 is a common choice",
                            ),
                        );
                    }
                    return None;
                }
                Some(Scheme::GeneralizedAlpha { rho_inf: r })
            }
            other => {
                self.s.err(MechError::UnknownName {
                    kind: "scheme".into(),
                    name: other.to_string(),
                    at: c.name.span,
                    help: suggest::help(
                        other,
                        &["newmark", "generalized_alpha", "energy_momentum"],
                        "scheme",
                    ),
                });
                None
            }
        }
    }
}
