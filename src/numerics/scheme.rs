//! Time integration: Newmark and Chung–Hulbert generalized-α, written for a
//! field `z(u)` known on a fixed grid.
//!
//! Stage: numerics (no I/O, no spans). Used by the time loop to turn the
//! previous step's fields into the affine inertia terms of the next step's
//! boundary value problem.
//!
//! For a field `z` (x, y or ψ) with inertia `ρ` (ρA or ρI) and mass-
//! proportional damping `σ`, the balance law at step `n+1` is written in the
//! generalized-α form
//!
//! ```text
//! (1−α_f) X_{n+1} + α_f X_n = ρ [(1−α_m) a_{n+1} + α_m a_n + σ((1−α_f) v_{n+1} + α_f v_n)] − ρ g
//! ```
//!
//! where `X` is the internal force density (e.g. `∂h/∂s`) and `a`, `v` follow
//! Newmark's update
//!
//! ```text
//! a_{n+1} = (z_{n+1} − z_n)/(β Δt²) − v_n/(β Δt) − (1/(2β) − 1) a_n
//! v_{n+1} = v_n + Δt ((1−γ) a_n + γ a_{n+1})
//! ```
//!
//! Solving for `X_{n+1}` gives `X_{n+1} = ρ (c z_{n+1} − d)`, affine in
//! `z_{n+1}`: [`StepCoefficients::c`] and [`StepCoefficients::history`].
//! With `α_m = α_f = 0` this is plain Newmark; the paper's `(a1, a2)` are
//! `(γ, 2β)`.
//!
//! ## Reference
//! Newmark, N. M. (1959), ASCE J. Eng. Mech. Div. 85, 67–94.
//! Chung, J., Hulbert, G. M. (1993), J. Appl. Mech. 60, 371–375.

use crate::model::Scheme;

/// Parameters of the generalized-α family (Newmark when `α_m = α_f = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SchemeParams {
    /// `α_m` \[-\].
    pub alpha_m: f64,
    /// `α_f` \[-\].
    pub alpha_f: f64,
    /// Newmark `β` \[-\].
    pub beta: f64,
    /// Newmark `γ` \[-\].
    pub gamma: f64,
}

impl SchemeParams {
    /// Parameters of a model scheme.
    pub fn from_scheme(s: &Scheme) -> Self {
        match *s {
            Scheme::Newmark { a1, a2 } => SchemeParams {
                alpha_m: 0.0,
                alpha_f: 0.0,
                beta: a2 / 2.0,
                gamma: a1,
            },
            // mean acceleration ā = (v₁ − v₀)/Δt against the algorithmic
            // internal forces: (α_m, α_f, β, γ) = (½, 0, ¼, ½) gives
            // X_{n+1} = ρ (a_n + a_{n+1})/2 = ρ (v_{n+1} − v_n)/Δt with
            // v_{n+1} = 2(z_{n+1} − z_n)/Δt − v_n (the a_n terms cancel)
            Scheme::EnergyMomentum => SchemeParams {
                alpha_m: 0.5,
                alpha_f: 0.0,
                beta: 0.25,
                gamma: 0.5,
            },
            Scheme::GeneralizedAlpha { rho_inf } => {
                let r = rho_inf.clamp(0.0, 1.0);
                let alpha_m = (2.0 * r - 1.0) / (r + 1.0);
                let alpha_f = r / (r + 1.0);
                let gamma = 0.5 - alpha_m + alpha_f;
                let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
                SchemeParams {
                    alpha_m,
                    alpha_f,
                    beta,
                    gamma,
                }
            }
        }
    }

    /// True when the scheme is unconditionally stable for linear problems:
    /// `α_m ≤ α_f ≤ ½`, `γ ≥ ½ + α_f − α_m` and `β ≥ ¼ + (α_f − α_m)/2`
    /// (for Newmark, `α = 0`: `2β ≥ γ ≥ ½`).
    pub fn unconditionally_stable(&self) -> bool {
        let eps = 1e-12;
        let d = self.alpha_f - self.alpha_m;
        self.alpha_m <= self.alpha_f + eps
            && self.alpha_f <= 0.5 + eps
            && self.gamma >= 0.5 + d - eps
            && self.beta >= 0.25 + 0.5 * d - eps
            && 2.0 * self.beta >= self.gamma - eps
    }

    /// Coefficients for one step of size `dt` \[s\] with damping `σ` \[1/s\].
    pub fn step(&self, dt: f64, sigma: f64) -> StepCoefficients {
        StepCoefficients {
            p: *self,
            dt,
            sigma,
        }
    }
}

/// The scheme specialised to one step size and damping coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCoefficients {
    p: SchemeParams,
    dt: f64,
    sigma: f64,
}

/// Newmark history of a field at one grid point: value, rate, acceleration,
/// and internal force density of the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointHistory {
    /// `z_n`.
    pub z: f64,
    /// `ż_n`.
    pub v: f64,
    /// `z̈_n`.
    pub a: f64,
    /// `X_n`, the internal force density the balance law equated at step `n`.
    pub x: f64,
}

impl StepCoefficients {
    /// `c` \[1/s²\]: `X_{n+1} = ρ (c z_{n+1} − d)`.
    pub fn c(&self) -> f64 {
        let SchemeParams {
            alpha_m,
            alpha_f,
            beta,
            gamma,
        } = self.p;
        let dt = self.dt;
        ((1.0 - alpha_m) / (beta * dt * dt) + self.sigma * (1.0 - alpha_f) * gamma / (beta * dt))
            / (1.0 - alpha_f)
    }

    /// `d` \[m/s² or rad/s²\] of one point, including gravity `g` along the
    /// field (0 for ψ), for a field of inertia `rho`: `X_{n+1} = ρ(c z − d)`.
    /// The `α_f X_n` part is not in `d`: see [`Self::x_term`].
    pub fn history(&self, h: &PointHistory, g: f64) -> f64 {
        let SchemeParams {
            alpha_m,
            alpha_f,
            beta,
            gamma,
        } = self.p;
        let dt = self.dt;
        let sigma = self.sigma;
        // ρ[(1−αm) a_{n+1} + αm a_n + σ((1−αf) v_{n+1} + αf v_n)] with
        // a_{n+1} = c0 z − a_hist, v_{n+1} = v_hist + γΔt a_{n+1}.
        let c0 = 1.0 / (beta * dt * dt);
        let a_hist = c0 * h.z + h.v / (beta * dt) + (0.5 / beta - 1.0) * h.a;
        let v_hist = h.v + dt * (1.0 - gamma) * h.a;
        // constant part (z-independent) of the mixed inertia, per ρ:
        let k = -(1.0 - alpha_m) * a_hist
            + alpha_m * h.a
            + sigma * ((1.0 - alpha_f) * (v_hist - gamma * dt * a_hist) + alpha_f * h.v);
        // X_{n+1} = [ρ(c' z + k) − ρ g − αf X_n] / (1−αf); return d with X = ρ(c z − d)
        -(k - g) / (1.0 - alpha_f)
    }

    /// The `α_f X_n / (1 − α_f)` part of `ρ d`, kept apart so fields without
    /// inertia (`ρ = 0`) can still carry it: `X_{n+1} = ρ(c z − d) − x_term`.
    pub fn x_term(&self, h: &PointHistory) -> f64 {
        self.p.alpha_f * h.x / (1.0 - self.p.alpha_f)
    }

    /// Rate and acceleration at `n+1` from the new value `z` (Newmark update).
    pub fn update(&self, h: &PointHistory, z: f64) -> (f64, f64) {
        let SchemeParams { beta, gamma, .. } = self.p;
        let dt = self.dt;
        let a = (z - h.z) / (beta * dt * dt) - h.v / (beta * dt) - (0.5 / beta - 1.0) * h.a;
        let v = h.v + dt * ((1.0 - gamma) * h.a + gamma * a);
        (v, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Single-DOF oscillator `z̈ + ω² z = 0` stepped with the same formulas
    /// the continuum uses: internal force density `X = −ω² z`, `ρ = 1`.
    fn oscillate(s: &Scheme, omega: f64, dt: f64, n: usize) -> (f64, f64, f64) {
        let p = SchemeParams::from_scheme(s);
        let c = p.step(dt, 0.0);
        let mut h = PointHistory {
            z: 1.0,
            v: 0.0,
            a: -omega * omega,
            x: -omega * omega,
        };
        let mut max_drift: f64 = 0.0;
        for _ in 0..n {
            // X_{n+1} = -ω² z = c z − d − x_term  →  z = (d + x_term)/(c + ω²)
            let z = (c.history(&h, 0.0) + c.x_term(&h)) / (c.c() + omega * omega);
            let (v, a) = c.update(&h, z);
            h = PointHistory {
                z,
                v,
                a,
                x: -omega * omega * z,
            };
            let e = 0.5 * (h.v * h.v + omega * omega * h.z * h.z);
            max_drift = max_drift.max((e - 0.5 * omega * omega).abs() / (0.5 * omega * omega));
        }
        (h.z, h.v, max_drift)
    }

    /// The energy–momentum parameters: `X_{n+1} = ρ ā` with the mean
    /// acceleration `ā = (v_{n+1} − v_n)/Δt`, independent of `a_n`, and
    /// `z_{n+1} − z_n = Δt (v_n + v_{n+1})/2`; a linear oscillator with the
    /// mean force `−ω² (z_n + z_{n+1})/2` keeps its energy to roundoff.
    #[test]
    fn energy_momentum_is_the_mean_acceleration_rule() {
        let p = SchemeParams::from_scheme(&Scheme::EnergyMomentum);
        let dt = 0.01;
        let c = p.step(dt, 0.0);
        assert!((c.c() - 2.0 / (dt * dt)).abs() < 1e-9 * c.c());
        let z1 = 0.37;
        let mut first = None;
        for a in [0.0, 5.0, -40.0] {
            let h = PointHistory {
                z: 0.3,
                v: 1.2,
                a,
                x: 7.0,
            };
            // X = ρ(c z − d) − x_term with ρ = 1
            let x = c.c() * z1 - c.history(&h, 0.0) - c.x_term(&h);
            let (v1, _) = c.update(&h, z1);
            assert!((x - (v1 - h.v) / dt).abs() < 1e-9 * x.abs(), "a₀ = {a}");
            assert!((z1 - h.z - 0.5 * dt * (h.v + v1)).abs() < 1e-15);
            match first {
                None => first = Some(x),
                Some(x0) => assert!((x - x0).abs() < 1e-9 * x0.abs(), "a₀ = {a}"),
            }
        }
        let omega = 2.0;
        let mut h = PointHistory {
            z: 1.0,
            v: 0.0,
            a: 0.0,
            x: 0.0,
        };
        let c = p.step(0.05, 0.0);
        let mut drift: f64 = 0.0;
        for _ in 0..10_000 {
            // c z − d = −ω² (z + z_n)/2
            let z =
                (c.history(&h, 0.0) - 0.5 * omega * omega * h.z) / (c.c() + 0.5 * omega * omega);
            let (v, a) = c.update(&h, z);
            h = PointHistory { z, v, a, x: 0.0 };
            let e = 0.5 * (v * v + omega * omega * z * z);
            drift = drift.max((e / (0.5 * omega * omega) - 1.0).abs());
        }
        assert!(drift < 1e-10, "drift {drift}");
    }

    #[test]
    fn stability_ranges() {
        let st = |s: Scheme| SchemeParams::from_scheme(&s).unconditionally_stable();
        assert!(st(Scheme::Newmark { a1: 0.5, a2: 0.5 }));
        assert!(st(Scheme::Newmark {
            a1: 0.6,
            a2: 2.0 * 0.3025
        }));
        assert!(!st(Scheme::Newmark { a1: 0.5, a2: 0.0 }));
        assert!(!st(Scheme::Newmark { a1: 0.4, a2: 0.5 }));
        for r in [0.0, 0.3, 0.9, 1.0] {
            assert!(st(Scheme::GeneralizedAlpha { rho_inf: r }), "rho_inf {r}");
        }
    }

    #[test]
    fn trapezoidal_conserves_energy() {
        let (_, _, drift) = oscillate(&Scheme::Newmark { a1: 0.5, a2: 0.5 }, 2.0, 0.05, 10_000);
        assert!(drift < 1e-10, "drift {drift}");
    }

    #[test]
    fn trapezoidal_is_second_order() {
        let omega = 2.0;
        let t_end = 3.0;
        let err = |n: usize| {
            let (z, _, _) = oscillate(
                &Scheme::Newmark { a1: 0.5, a2: 0.5 },
                omega,
                t_end / n as f64,
                n,
            );
            (z - (omega * t_end).cos()).abs()
        };
        let ratio = err(200) / err(400);
        assert!((ratio - 4.0).abs() < 0.1, "ratio {ratio}");
    }

    #[test]
    fn generalized_alpha_is_second_order_and_dissipative() {
        let omega = 2.0;
        let t_end = 3.0;
        let s = Scheme::GeneralizedAlpha { rho_inf: 0.8 };
        let err = |n: usize| {
            let (z, _, _) = oscillate(&s, omega, t_end / n as f64, n);
            (z - (omega * t_end).cos()).abs()
        };
        let ratio = err(400) / err(800);
        assert!((ratio - 4.0).abs() < 0.2, "ratio {ratio}");
        // At ω Δt = 1e4 the amplification matrix has the triple eigenvalue
        // −ρ∞ (Chung & Hulbert 1993), so the amplitude decays like n² ρ∞ⁿ:
        // the mean factor per step over steps 200..400 is ρ∞ · 4^(1/200).
        let amp = |n| {
            let (z, _, _) = oscillate(&s, 1e4, 1.0, n);
            z.abs()
        };
        let ratio = (amp(400) / amp(200)).powf(1.0 / 200.0);
        let expected = 0.8 * 4f64.powf(1.0 / 200.0);
        assert!(
            (ratio / expected - 1.0).abs() < 1e-3,
            "ratio {ratio} vs {expected}"
        );
    }
}
