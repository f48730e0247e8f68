//! The ladder of a study: the settings one run is made with (time step,
//! nodes, segments, scheme) and the default ladder of settings halving one
//! parameter at a time.

use super::*;

/// The paper's trapezoidal Newmark rule `(a1, a2) = (½, ½)`.
pub const TRAPEZOIDAL: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };

/// One point of the ladder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Setting {
    /// Time step `Δt` \[s\].
    pub step: f64,
    /// Spatial intervals per flexible link (per-link overrides in the model
    /// are scaled by the same factor).
    pub nodes: u32,
    /// Shooting segments per flexible link; `None` keeps the model's choice
    /// (the solver's growth rule unless the link sets it).
    pub segments: Option<u32>,
    /// Time integration scheme.
    pub scheme: Scheme,
}

impl Setting {
    /// The setting a mechanism already has.
    pub fn of(m: &Mechanism) -> Setting {
        Setting {
            step: m.sim.step,
            nodes: m.sim.nodes,
            segments: None,
            scheme: m.sim.scheme,
        }
    }

    /// `m` with this setting applied: `sim.nodes = nodes` (a link that
    /// overrides the global count is scaled by `nodes / m.sim.nodes`). The
    /// solver still raises a link's count to resolve its boundary layers at
    /// small steps (`shooting::NODES_PER_LAMBDA`); [`RunRecord::intervals_used`]
    /// says what was used.
    pub fn apply(&self, m: &Mechanism) -> Mechanism {
        let mut out = m.clone();
        let base = m.sim.nodes.max(1);
        let n = self.nodes.max(1);
        out.sim.step = self.step;
        out.sim.nodes = n;
        out.sim.scheme = self.scheme;
        for l in &mut out.links {
            if l.fidelity.theory == Theory::Rigid {
                continue;
            }
            if let Some(k) = l.nodes {
                let scaled = (u64::from(k) * u64::from(n)).div_ceil(u64::from(base));
                l.nodes = Some(u32::try_from(scaled.max(1)).unwrap_or(u32::MAX));
            }
            if let Some(s) = self.segments {
                l.segments = Some(s.max(1));
            }
        }
        out
    }

    /// Short label, e.g. `dt=0.005 n=40 seg=auto ga(0.90)`.
    pub fn label(&self) -> String {
        format!(
            "dt={} n={} seg={} {}",
            fmt_g(self.step),
            self.nodes,
            self.segments.map_or("auto".to_string(), |s| s.to_string()),
            scheme_label(&self.scheme)
        )
    }
}

/// Short name of a scheme: `trap`, `newmark(γ,2β)`, `ga(ρ∞)`.
pub fn scheme_label(s: &Scheme) -> String {
    match *s {
        Scheme::Newmark { a1, a2 } if (a1 - 0.5).abs() < 1e-12 && (a2 - 0.5).abs() < 1e-12 => {
            "trap".into()
        }
        Scheme::Newmark { a1, a2 } => format!("newmark({a1},{a2})"),
        Scheme::GeneralizedAlpha { rho_inf } => format!("ga({rho_inf:.2})"),
        Scheme::EnergyMomentum => "em".into(),
    }
}

pub(super) fn fmt_g(x: f64) -> String {
    let s = format!("{x}");
    if s.len() > 10 {
        format!("{x:.3e}")
    } else {
        s
    }
}

/// The settings to run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ladder {
    /// Runs, in the order they are made.
    pub settings: Vec<Setting>,
}

impl Ladder {
    /// Every combination of the given values (a full grid).
    pub fn grid(
        steps: &[f64],
        nodes: &[u32],
        segments: &[Option<u32>],
        schemes: &[Scheme],
    ) -> Ladder {
        let mut settings = Vec::new();
        for &scheme in schemes {
            for &seg in segments {
                for &n in nodes {
                    for &step in steps {
                        settings.push(Setting {
                            step,
                            nodes: n,
                            segments: seg,
                            scheme,
                        });
                    }
                }
            }
        }
        Ladder { settings }
    }

    /// The default ladder for `m`. Full: steps `2Δt … Δt/4`, nodes
    /// `n/2, n, 2n`, the model's scheme plus the trapezoidal rule,
    /// generalized-α with ρ∞ = 0.9 and 0.6 and the energy–momentum scheme
    /// (a grid). Quick: one factor at a
    /// time around the model's setting (steps `Δt, Δt/2, Δt/4`; nodes
    /// `n/2, n, 2n`), enough for one Richardson order per factor.
    pub fn default_for(m: &Mechanism, quick: bool) -> Ladder {
        let base = Setting::of(m);
        let n = base.nodes.max(2);
        let nodes = [n.div_ceil(2), n, 2 * n];
        if quick {
            let mut settings = Vec::new();
            for k in 0..3 {
                settings.push(Setting {
                    step: base.step / f64::from(1u32 << k),
                    ..base
                });
            }
            for &nn in &[nodes[0], nodes[2]] {
                settings.push(Setting { nodes: nn, ..base });
            }
            return Ladder { settings };
        }
        let steps: Vec<f64> = [2.0, 1.0, 0.5, 0.25]
            .iter()
            .map(|f| base.step * f)
            .collect();
        let mut schemes = vec![base.scheme];
        for s in [
            TRAPEZOIDAL,
            Scheme::GeneralizedAlpha { rho_inf: 0.9 },
            Scheme::GeneralizedAlpha { rho_inf: 0.6 },
            Scheme::EnergyMomentum,
        ] {
            if !schemes.contains(&s) {
                schemes.push(s);
            }
        }
        Ladder::grid(&steps, &nodes, &[None], &schemes)
    }
}

/// Shooting segments and RK4 intervals the solver uses for `m` at its
/// step, summed over links (as the engine chooses them; `(0, 0)` if the
/// layout cannot be built).
pub fn discretisation(m: &Mechanism) -> (usize, usize) {
    let g = crate::analysis::transient::grid(m);
    (
        g.iter().map(|l| l.segments).sum(),
        g.iter().map(|l| l.intervals).sum(),
    )
}
