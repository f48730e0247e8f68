//! `summary.json` / `summary.yaml`: what was run, how it went, and how far
//! to trust it.

use crate::analysis::transient::SimResult;
use crate::model::Scheme;
use crate::output::{energy_balance_error, energy_balance_gain};
use serde::Serialize;
use std::io::{self, Write};

/// How the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Reached the end of the simulated duration.
    Completed,
    /// The solver stopped at a step it could not solve.
    Failed,
    /// Stopped by the user (Ctrl-C).
    Interrupted,
}

/// The time-integration scheme, flat for readers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SchemeSummary {
    /// Newmark, paper's parametrisation (`a1 = γ`, `a2 = 2β`).
    Newmark {
        /// `a1 = γ_N`.
        a1: f64,
        /// `a2 = 2β`.
        a2: f64,
    },
    /// Generalized-α with spectral radius `rho_inf` at infinite frequency.
    GenAlpha {
        /// `ρ∞`.
        rho_inf: f64,
    },
    /// The energy–momentum scheme.
    EnergyMomentum,
}

impl From<Scheme> for SchemeSummary {
    fn from(s: Scheme) -> Self {
        match s {
            Scheme::Newmark { a1, a2 } => SchemeSummary::Newmark { a1, a2 },
            Scheme::GeneralizedAlpha { rho_inf } => SchemeSummary::GenAlpha { rho_inf },
            Scheme::EnergyMomentum => SchemeSummary::EnergyMomentum,
        }
    }
}

/// Simulation settings actually used (after command-line overrides).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettingsSummary {
    /// Simulated duration \[s\].
    pub duration_s: f64,
    /// Time step \[s\].
    pub step_s: f64,
    /// Scheme.
    pub scheme: SchemeSummary,
    /// Spatial intervals per link (the default for links without their own).
    pub nodes: u32,
    /// Per link, the intervals asked for: `[name, nodes]`.
    pub link_nodes: Vec<(String, u32)>,
    /// Per link, the grid the steps were solved on: the intervals asked for
    /// raised to the solver's floor for this step, and the shooting
    /// segments.
    pub grid: Vec<crate::analysis::transient::LinkGrid>,
    /// Newton tolerance on the scaled residual (∞-norm).
    pub newton_tol: f64,
    /// Newton iteration limit per step.
    pub max_iterations: u32,
    /// Spatial integrator of the time steps.
    pub integrator: crate::model::Integrator,
}

impl SettingsSummary {
    /// From the model's settings and links.
    pub fn new(mechanism: &crate::model::Mechanism) -> Self {
        let (sim, links) = (&mechanism.sim, &mechanism.links);
        SettingsSummary {
            duration_s: sim.duration,
            step_s: sim.step,
            scheme: sim.scheme.into(),
            nodes: sim.nodes,
            link_nodes: links
                .iter()
                .map(|l| (l.name.clone(), l.nodes.unwrap_or(sim.nodes)))
                .collect(),
            grid: crate::analysis::transient::grid(mechanism),
            newton_tol: sim.newton_tol,
            max_iterations: sim.max_iterations,
            integrator: sim.integrator,
        }
    }
}

/// Settings given on the command line (absent: taken from the file).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Overrides {
    /// `--duration` \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// `--dt` \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_s: Option<f64>,
    /// `--nodes` (every link).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nodes: Option<u32>,
    /// `--scheme`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scheme: Option<SchemeSummary>,
    /// `--integrator`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub integrator: Option<crate::model::Integrator>,
    /// `--max-iterations`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<u32>,
    /// `--shapes-every` (steps between recorded shapes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shapes_every: Option<usize>,
}

/// Newton work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct NewtonSummary {
    /// Iterations summed over every solve.
    pub total: usize,
    /// Largest count in one time step.
    pub max_per_step: usize,
}

/// An output column and its SI unit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ColumnSummary {
    /// Column name as in `timeseries.csv`.
    pub name: String,
    /// SI unit symbol.
    pub unit: String,
}

/// Where and why the solver stopped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailureSummary {
    /// Time the failing step aimed at \[s\].
    pub t: f64,
    /// Failing step (1-based; 0 = the initial state).
    pub step: usize,
    /// Plain-words reason.
    pub reason: String,
    /// Newton iterations of the failing solve.
    pub iterations: usize,
    /// Scaled residual ∞-norm when it stopped (`null` if not finite).
    pub residual_norm: Option<f64>,
    /// Name of the largest residual.
    pub worst_residual: Option<String>,
    /// `file:line:column` of its declaration, when known.
    pub location: Option<String>,
    /// What to try.
    pub hint: String,
}

/// The whole summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Version of cmech that ran.
    pub cmech_version: String,
    /// Mechanism name.
    pub mechanism: String,
    /// The `.mech` file as given.
    pub source: String,
    /// How the run ended.
    pub status: Status,
    /// Settings used (after overrides).
    pub settings: SettingsSummary,
    /// Settings overridden on the command line.
    pub overrides: Overrides,
    /// Time steps completed.
    pub steps: usize,
    /// Last recorded time \[s\].
    pub t_end_s: Option<f64>,
    /// Newton iterations.
    pub newton_iterations: NewtonSummary,
    /// Residual (shooting) evaluations.
    pub residual_evaluations: usize,
    /// Wall-clock time of the solve \[s\].
    pub wall_time_s: f64,
    /// max over t of |K + V − K₀ − V₀ − W + D| / max(K₀ + V₀, max |W|);
    /// `null` when undefined (no energies, or nothing to compare against).
    pub energy_balance_error: Option<f64>,
    /// The largest energy *gain* on the same scale (0 when the balance only
    /// falls): energy created numerically, a sign of instability.
    pub energy_balance_gain: Option<f64>,
    /// Columns of `timeseries.csv`, `t` first.
    pub columns: Vec<ColumnSummary>,
    /// Load component found by the initial target search.
    pub found_load: Option<f64>,
    /// Per link with a known fibre distance, its largest outer-fibre normal
    /// stress `|N|/A + |M| c/I` over the recorded times: `{link, pa, t, u}`
    /// (Pa, s, position `u ∈ [0, 1]` along the link). Compare `pa` with the
    /// material's limit.
    pub peak_stress: Vec<crate::analysis::transient::PeakStress>,
    /// Set when the solver failed.
    pub failure: Option<FailureSummary>,
    /// Files written next to this summary.
    pub files: Vec<String>,
}

impl Summary {
    /// Assemble the summary of `res`; `failure_location` is the
    /// `file:line:column` of the failing declaration if the caller knows it.
    pub fn new(
        res: &SimResult,
        mechanism: &crate::model::Mechanism,
        source: &str,
        overrides: Overrides,
        wall_time_s: f64,
        failure_location: Option<String>,
    ) -> Self {
        let status = if res.failure.is_some() {
            Status::Failed
        } else if res.interrupted {
            Status::Interrupted
        } else {
            Status::Completed
        };
        let mut columns = vec![ColumnSummary {
            name: "t".into(),
            unit: "s".into(),
        }];
        columns.extend(res.columns.iter().map(|c| ColumnSummary {
            name: c.name.clone(),
            unit: c.unit.to_string(),
        }));
        Summary {
            cmech_version: env!("CARGO_PKG_VERSION").into(),
            mechanism: mechanism.name.clone(),
            source: source.into(),
            status,
            settings: SettingsSummary::new(mechanism),
            overrides,
            steps: res.stats.steps,
            t_end_s: res.times.last().copied(),
            newton_iterations: NewtonSummary {
                total: res.stats.newton_iterations,
                max_per_step: res.stats.max_newton_per_step,
            },
            residual_evaluations: res.stats.residual_evaluations,
            wall_time_s,
            energy_balance_error: energy_balance_error(res),
            energy_balance_gain: energy_balance_gain(res),
            columns,
            found_load: res.found_load,
            peak_stress: res.peak_stress.clone(),
            failure: res.failure.as_ref().map(|f| FailureSummary {
                t: f.t,
                step: f.step,
                reason: f.reason.clone(),
                iterations: f.iterations,
                residual_norm: f.residual_norm.is_finite().then_some(f.residual_norm),
                worst_residual: f.worst_residual.clone(),
                location: failure_location,
                hint: f.hint.clone(),
            }),
            files: Vec::new(),
        }
    }
}

/// Write `summary` as pretty JSON (non-finite numbers become `null`).
pub fn write_json(w: &mut impl Write, summary: &Summary) -> io::Result<()> {
    serde_json::to_writer_pretty(&mut *w, summary).map_err(io::Error::other)?;
    writeln!(w)
}

/// Write `summary` as YAML.
pub fn write_yaml(w: &mut impl Write, summary: &Summary) -> io::Result<()> {
    let text = serde_saphyr::to_string(summary).map_err(io::Error::other)?;
    w.write_all(text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::tests::{mechanism, synthetic};

    #[test]
    fn json_has_the_contract_fields() {
        let res = synthetic();
        let over = Overrides {
            step_s: Some(0.01),
            ..Overrides::default()
        };
        let s = Summary::new(&res, &mechanism(), "rod.mech", over, 0.5, None);
        let mut buf = Vec::new();
        write_json(&mut buf, &s).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(v["status"], "completed");
        assert_eq!(v["steps"], 4);
        assert_eq!(v["newton_iterations"]["total"], 12);
        assert_eq!(v["newton_iterations"]["max_per_step"], 4);
        assert_eq!(v["settings"]["scheme"]["kind"], "newmark");
        assert_eq!(v["overrides"]["step_s"], 0.01);
        assert!(v["overrides"].get("duration_s").is_none());
        assert_eq!(v["columns"][0]["name"], "t");
        assert_eq!(v["columns"][1]["unit"], "m");
        assert_eq!(v["cmech_version"], env!("CARGO_PKG_VERSION"));
        assert!(v["failure"].is_null());
        assert_eq!(v["peak_stress"], serde_json::json!([]));
        let e = v["energy_balance_error"].as_f64().unwrap();
        assert!(e > 0.0 && e < 1.0);
    }

    #[test]
    fn peak_stress_per_link() {
        let mut res = synthetic();
        res.peak_stress = vec![crate::analysis::transient::PeakStress {
            link: "rod".into(),
            pa: 2.5e8,
            t: 0.03,
            u: 0.0,
        }];
        let s = Summary::new(
            &res,
            &mechanism(),
            "rod.mech",
            Overrides::default(),
            0.1,
            None,
        );
        let mut buf = Vec::new();
        write_json(&mut buf, &s).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(
            v["peak_stress"],
            serde_json::json!([{"link": "rod", "pa": 2.5e8, "t": 0.03, "u": 0.0}])
        );
    }

    #[test]
    fn yaml_parses_back() {
        let mut res = synthetic();
        res.failure = Some(crate::analysis::failure::SimFailure {
            t: 0.04,
            step: 4,
            reason: "Newton did not converge".into(),
            iterations: 30,
            residual_norm: f64::INFINITY,
            worst_residual: Some("joint C: force balance x".into()),
            origin: None,
            hint: "try a smaller step".into(),
        });
        let s = Summary::new(
            &res,
            &mechanism(),
            "rod.mech",
            Overrides::default(),
            0.1,
            None,
        );
        let mut buf = Vec::new();
        write_yaml(&mut buf, &s).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let v: serde_json::Value = serde_saphyr::from_str(&text).unwrap();
        assert_eq!(v["status"], "failed");
        assert_eq!(v["failure"]["step"], 4);
        assert!(v["failure"]["residual_norm"].is_null());
    }
}
