//! Unit tests of the link equations and integrators.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

use super::collocation::*;
use super::em::*;
use super::rk4::*;
use super::strain::*;
use super::*;

fn timo() -> Section {
    Section {
        length: 1.3,
        ei: 2.0,
        ea: Some(500.0),
        kga: Some(80.0),
        rigid: false,
    }
}

#[test]
fn closed_form_shear_root_matches_the_bracketed_iteration() {
    // small shear (γ ≈ 1e-7 … 1e-3: the closed form plus one correction)
    // and large (γ ≈ 0.1: the bracketed fallback); both must satisfy
    // g(γ) = 0 to roundoff and return sin/cos/N/Q at θ = ψ + γ
    let (kga, inv_ea) = (8.0e4, 1.0 / 2.0e5);
    for (psi, h, v) in [
        (0.3, 1e-3, 8e-3),
        (-2.1, 0.5, -3.0),
        (1.2, -60.0, 45.0),
        (2.9, 4.0e3, 7.0e3),
    ] {
        let (s0, c0) = f64::sin_cos(psi);
        let f = f64::hypot(h, v);
        let (g, s, c, n, q) = shear_root::<true>(s0, c0, h, v, kga, inv_ea, f);
        let gb = solve_shear(s0, c0, h, v, kga, inv_ea, f);
        assert!((g - gb).abs() <= 1e-15 * (1.0 + gb.abs()), "{g} vs {gb}");
        let th = psi + g;
        assert!((s - th.sin()).abs() < 1e-15 && (c - th.cos()).abs() < 1e-15);
        let (ne, qe) = (h * c + v * s, v * c - h * s);
        assert!((n - ne).abs() <= 1e-15 * f && (q - qe).abs() <= 1e-15 * f);
        let r = kga * g - (1.0 + n * inv_ea) * q;
        assert!(r.abs() <= 1e-14 * f, "residual {r}");
    }
}

#[test]
fn shear_root_satisfies_equation_and_derivatives_match_fd() {
    let sec = timo();
    let (psi, h, v) = (0.7, -6.0, 9.0);
    let st = sec.strain(psi, h, v).unwrap();
    let th = psi + st.gamma;
    let n = h * th.cos() + v * th.sin();
    let q = v * th.cos() - h * th.sin();
    let eps = n / 500.0;
    assert!((80.0 * st.gamma - (1.0 + eps) * q).abs() < 1e-12);
    assert!((st.eps - eps).abs() < 1e-15);
    let d = 1e-6;
    let p = [psi, h, v];
    for j in 0..3 {
        let mut a = p;
        let mut b = p;
        a[j] += d;
        b[j] -= d;
        let sa = sec.strain(a[0], a[1], a[2]).unwrap();
        let sb = sec.strain(b[0], b[1], b[2]).unwrap();
        let fd_g = (sa.gamma - sb.gamma) / (2.0 * d);
        let fd_e = (sa.eps - sb.eps) / (2.0 * d);
        assert!((fd_g - st.dgamma[j]).abs() < 1e-8, "dγ {j}");
        assert!((fd_e - st.deps[j]).abs() < 1e-8, "dε {j}");
    }
}

#[test]
fn overload_is_reported() {
    let sec = timo();
    assert!(matches!(
        sec.strain(0.0, 0.0, 77.0),
        Err(BeamError::Overload { .. })
    ));
}

/// The inextensible specialisation (`EXT = false`, its `1/EA` terms folded
/// away) is the general shear relation at `1/EA = 0`: the same strains,
/// angle and derivatives (`==`, the sign of zero aside), the same overload
/// edge (`|F| > 0.95 κGA`), and a root of `κGA γ = Q(ψ + γ)` to roundoff,
/// over angles of every quadrant and loads from 0 to that edge (the small
/// shear of the closed form, the large of the bracketed fallback).
#[test]
fn inextensible_shear_strain_is_the_general_one_without_compliance() {
    let kga = 80.0;
    let sec = Section { ea: None, ..timo() };
    let mut ok = 0;
    for psi in [-3.1, -1.9, -0.6, 0.0, 0.4, 0.78, 1.3, 2.6, 7.5] {
        for dir in [0.0, 0.7, 2.5, -1.9] {
            for frac in [
                0.0, 1e-9, 1e-6, 1e-4, 1e-3, 0.01, 0.05, 0.3, 0.7, 0.9499, 0.9501, 1.2,
            ] {
                let f = frac * kga;
                let (h, v) = (f * f64::cos(dir), f * f64::sin(dir));
                let fh = f64::hypot(h, v);
                let a = shear_strain::<false>(psi, h, v, fh, kga, 0.0);
                let b = shear_strain::<true>(psi, h, v, fh, kga, 0.0);
                assert_eq!(a, b, "ψ {psi}, direction {dir}, |F|/κGA {frac}");
                assert_eq!(a, sec.strain(psi, h, v));
                if frac > 0.95 {
                    assert!(matches!(a, Err(BeamError::Overload { .. })), "{frac}");
                    continue;
                }
                let st = a.unwrap();
                let th = psi + st.gamma;
                assert!(st.eps == 0.0 && st.deps.iter().all(|d| *d == 0.0));
                assert!((st.sin_t - th.sin()).abs() < 1e-15 && (st.cos_t - th.cos()).abs() < 1e-15);
                let q = v * th.cos() - h * th.sin();
                let r = kga * st.gamma - q;
                assert!(r.abs() <= 1e-14 * fh, "residual {r} at |F| {fh}");
                ok += 1;
            }
        }
    }
    assert_eq!(ok, 9 * 4 * 10);
}

/// The sensitivities are the exact derivative of the discrete RK4 (and
/// Hermite–Simpson) map: they agree with central differences of the
/// same map to FD accuracy.
#[test]
fn rk4_sensitivities_match_central_differences() {
    for (sec, em) in [
        timo(),
        Section { ea: None, ..timo() },
        Section {
            kga: None,
            ea: None,
            ..timo()
        },
        Section {
            rigid: true,
            ..timo()
        },
    ]
    .into_iter()
    .flat_map(|s| [(s, false), (s, true)])
    {
        for colloc in [false, true] {
            // RK4, or the exact mode of `collocate` (the loose one is the
            // outer Newton's)
            let method = |sec: &Section,
                          q: &State,
                          du: f64,
                          k: [f64; 2],
                          b: &[Pt],
                          r: &[[f64; 2]],
                          prev: &[Prev],
                          sens: bool,
                          nodes: &mut [Node]|
             -> Result<(), BeamError> {
                if colloc {
                    collocate(sec, q, du, k, b, r, prev, sens, false, nodes).map(|_| ())
                } else {
                    integrate(sec, q, du, k, b, r, prev, sens, nodes)
                }
            };
            let n = 8;
            // with `em`, the energy–momentum right-hand side with varied
            // previous fields at every stage
            let prev: Vec<Prev> = if em {
                (0..STAGES * n)
                    .map(|i| {
                        let u = i as f64 / (STAGES * n) as f64;
                        Prev::new(
                            0.4 - 0.2 * u,
                            if sec.ea.is_some() { 2e-3 * u } else { 0.0 },
                            0.25 + 0.1 * u,
                            if sec.kga.is_some() { 0.01 } else { 0.0 },
                        )
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let b: Vec<Pt> = (0..STAGES * n)
                .map(|i| {
                    let u = i as f64 / (STAGES * n) as f64;
                    [3.0 * u, -2.0 + u * u, 0.5 * u, 0.9, 0.1 * u]
                })
                .collect();
            let r: Vec<[f64; 2]> = (0..=n)
                .map(|i| {
                    let u = i as f64 / n as f64;
                    [0.9 * u, 0.05 * u * u]
                })
                .collect();
            let k = [4.0, 0.3];
            let q0 = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
            let du = 1.0 / n as f64;
            let mut nodes = vec![Node::default(); n + 1];
            method(&sec, &q0, du, k, &b, &r, &prev, true, &mut nodes).unwrap();
            let phi = nodes[n].phi;
            let dphi = nodes[n].dphi;
            let d = 1e-6;
            for c in 0..NQ {
                let mut a = q0;
                let mut m = q0;
                a[c] += d;
                m[c] -= d;
                let mut na = vec![Node::default(); n + 1];
                let mut nm = vec![Node::default(); n + 1];
                method(&sec, &a, du, k, &b, &r, &prev, false, &mut na).unwrap();
                method(&sec, &m, du, k, &b, &r, &prev, false, &mut nm).unwrap();
                for i in 0..NQ {
                    let fd = (na[n].q[i] - nm[n].q[i]) / (2.0 * d);
                    assert!(
                        (fd - phi[c][i]).abs() < 1e-7 * (1.0 + fd.abs()),
                        "∂q{i}/∂q0_{c}: fd {fd} vs {}",
                        phi[c][i]
                    );
                    let fdf = (na[n].f[i] - nm[n].f[i]) / (2.0 * d);
                    assert!((fdf - dphi[c][i]).abs() < 1e-7 * (1.0 + fdf.abs()));
                }
            }
        }
    }
}

/// `jac_vec` relies on the pattern of the ODE Jacobian: every entry
/// outside it is exactly zero, for both right-hand sides and every
/// fidelity.
#[test]
fn ode_jacobian_has_the_pattern_jac_vec_assumes() {
    let q = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
    let b = [3.0, -2.0, 0.5, 0.9, 0.1];
    let p = Prev::new(0.4, 2e-3, 0.25, 0.01);
    let x = [0.7, -1.1, 0.4, 2.0, -0.6, 1.3];
    for sec in [
        timo(),
        Section { ea: None, ..timo() },
        Section {
            kga: None,
            ea: None,
            ..timo()
        },
        Section {
            rigid: true,
            ..timo()
        },
    ] {
        for em in [false, true] {
            let mut j = [[0.0; NQ]; NQ];
            let pv = em.then_some(&p);
            sec.eval_tangent(&q, [4.0, 0.3], b, pv, &IDENTITY, &mut j)
                .unwrap();
            let dense: State = std::array::from_fn(|i| (0..NQ).map(|c| j[c][i] * x[c]).sum());
            let sparse = jac_vec(&j, &x);
            for i in 0..NQ {
                assert!(
                    (dense[i] - sparse[i]).abs() <= 1e-14 * (1.0 + dense[i].abs()),
                    "{sec:?} em {em}: row {i}"
                );
            }
        }
    }
}

/// A warm start (the nodes of an evaluation at a nearby start, carried
/// by their interval sensitivities) converges to the same discrete
/// solution as the cold (Heun) start, with the same sensitivities, and
/// they still match central differences of the map.
#[test]
fn warm_started_collocation_matches_the_cold_start() {
    let sec = timo();
    let n = 8;
    let prev: Vec<Prev> = (0..STAGES * n)
        .map(|i| {
            let u = i as f64 / (STAGES * n) as f64;
            Prev::new(0.4 - 0.2 * u, 2e-3 * u, 0.25 + 0.1 * u, 0.01)
        })
        .collect();
    let b: Vec<Pt> = (0..STAGES * n)
        .map(|i| {
            let u = i as f64 / (STAGES * n) as f64;
            [3.0 * u, -2.0 + u * u, 0.5 * u, 0.9, 0.1 * u]
        })
        .collect();
    let r: Vec<[f64; 2]> = (0..=n).map(|i| [0.9 * i as f64 / n as f64, 0.0]).collect();
    let k = [4.0, 0.3];
    let du = 1.0 / n as f64;
    let q0 = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
    let run = |q: &State, sens: bool, nodes: &mut Vec<Node>| {
        collocate(&sec, q, du, k, &b, &r, &prev, sens, false, nodes).unwrap();
    };
    // starts moved by 1e-2 … 1e-9, as between outer Newton iterates
    for delta in [1e-2, 1e-5, 1e-9] {
        let mut warm = vec![Node::default(); n + 1];
        run(&q0, true, &mut warm);
        assert!(warm[..n].iter().all(|nd| nd.warm));
        let q1 = q0.map(|x| x + delta * (1.0 + x));
        run(&q1, true, &mut warm);
        let mut cold = vec![Node::default(); n + 1];
        run(&q1, true, &mut cold);
        for (w, c) in warm.iter().zip(&cold) {
            for i in 0..NQ {
                assert!((w.q[i] - c.q[i]).abs() < 1e-13 * (1.0 + c.q[i].abs()));
                assert!((w.f[i] - c.f[i]).abs() < 1e-12 * (1.0 + c.f[i].abs()));
                for col in 0..NQ {
                    let (a, e) = (w.phi[col][i], c.phi[col][i]);
                    // Jacobians of the last evaluation: O(1e-9) off at most
                    assert!((a - e).abs() < 1e-8 * (1.0 + e.abs()), "{a} vs {e}");
                }
            }
        }
    }
    // sensitivities of a warm evaluation against central differences
    let mut nodes = vec![Node::default(); n + 1];
    run(&q0.map(|x| x + 1e-4), true, &mut nodes);
    run(&q0, true, &mut nodes);
    let phi = nodes[n].phi;
    let d = 1e-6;
    for c in 0..NQ {
        let (mut a, mut m) = (q0, q0);
        a[c] += d;
        m[c] -= d;
        let (mut na, mut nm) = (nodes.clone(), nodes.clone());
        run(&a, false, &mut na);
        run(&m, false, &mut nm);
        for i in 0..NQ {
            let fd = (na[n].q[i] - nm[n].q[i]) / (2.0 * d);
            assert!((fd - phi[c][i]).abs() < 1e-7 * (1.0 + fd.abs()));
        }
    }
}

/// The loose mode (one Newton round per interval from the warm start)
/// leaves a start moved by 1e-3 unconverged after one call (a correction
/// is reported open), and repeated calls at that start settle (nothing
/// open) on the exact mode's solution, to roundoff.
#[test]
fn loose_collocation_settles_on_the_exact_solution() {
    let sec = timo();
    let n = 8;
    let b: Vec<Pt> = (0..STAGES * n)
        .map(|i| {
            let u = i as f64 / (STAGES * n) as f64;
            [3.0 * u, -2.0 + u * u, 0.5 * u, 0.9, 0.1 * u]
        })
        .collect();
    let r: Vec<[f64; 2]> = (0..=n).map(|i| [0.9 * i as f64 / n as f64, 0.0]).collect();
    let (k, du) = ([4.0, 0.3], 1.0 / n as f64);
    let q0 = [0.3, 1.5, -2.0, 3.0, 0.1, -0.2];
    let run = |q: &State, loose: bool, nodes: &mut Vec<Node>| {
        collocate(&sec, q, du, k, &b, &r, &[], true, loose, nodes).unwrap()
    };
    let mut nodes = vec![Node::default(); n + 1];
    assert!(run(&q0, true, &mut nodes) <= 0.0, "a cold start converges");
    let q1 = q0.map(|x| x + 1e-3 * (1.0 + x));
    let mut exact = vec![Node::default(); n + 1];
    run(&q1, false, &mut exact);
    let mut calls = 0;
    let mut open = run(&q1, true, &mut nodes);
    assert!(open > 1e-9, "one round leaves {open}");
    while open > 0.0 {
        calls += 1;
        assert!(calls < 5, "not settled after {calls} more calls: {open}");
        open = run(&q1, true, &mut nodes);
    }
    for (a, e) in nodes.iter().zip(&exact) {
        for i in 0..NQ {
            assert!((a.q[i] - e.q[i]).abs() < 1e-13 * (1.0 + e.q[i].abs()));
            assert!((a.f[i] - e.f[i]).abs() < 1e-12 * (1.0 + e.f[i].abs()));
        }
    }
}

/// The discrete-gradient identity of the energy–momentum step at one
/// point: `W₁ − W₀ = M Δκ + F·Δr_s − T Δψ` exactly (to roundoff), with
/// `W = ½EIκ² + ½EAε² + ½κGAγ²`, `M = EI κ̄`, `r_s = (1+ε)(cos θ, sin θ)`,
/// for large rotations over the step and every fidelity.
#[test]
fn energy_momentum_strains_satisfy_the_discrete_gradient_identity() {
    for sec in [
        timo(),
        Section { ea: None, ..timo() },
        Section {
            kga: None,
            ..timo()
        },
        Section {
            kga: None,
            ea: None,
            ..timo()
        },
    ] {
        let ea = sec.ea.unwrap_or(0.0);
        let kga = sec.kga.unwrap_or(0.0);
        for (psi1, m, h, v) in [
            (0.9, 0.7, -6.0, 9.0),
            (-0.4, -1.1, 3.0, 2.0),
            (0.3, 0.0, 1e-3, 0.0),
        ] {
            // previous fields from the standard relation at ψ₀ = 0.2
            let psi0 = 0.2;
            let s0 = sec.strain(psi0, 4.0, -5.0).unwrap();
            let p = Prev::new(0.3, s0.eps, psi0 + s0.gamma, s0.gamma);
            let st = sec.em_strain(psi1, h, v, &p).unwrap();
            let k1 = 2.0 * m / sec.ei - p.kappa;
            let g1 = st.theta - psi1;
            let w = |k: f64, e: f64, g: f64| 0.5 * (sec.ei * k * k + ea * e * e + kga * g * g);
            let dw = w(k1, st.eps, g1) - w(p.kappa, p.eps, p.gamma);
            let rs = |e: f64, t: f64| [(1.0 + e) * t.cos(), (1.0 + e) * t.sin()];
            let (a, b) = (rs(p.eps, p.theta), rs(st.eps, st.theta));
            let work = m * (k1 - p.kappa) + h * (b[0] - a[0]) + v * (b[1] - a[1])
                - st.couple * (psi1 - psi0);
            assert!(
                (dw - work).abs() < 1e-13 * (1.0 + dw.abs()),
                "{sec:?}: ΔW {dw} vs {work}"
            );
            // the couple is the algorithmic κGA γ̄ when shearable
            if sec.kga.is_some() {
                let gb = 0.5 * (p.gamma + g1);
                assert!((kga * gb - st.couple).abs() < 1e-12 * (1.0 + st.couple.abs()));
            }
        }
    }
}

#[test]
fn hermite_reproduces_cubics() {
    let p = |u: f64| 1.0 + 2.0 * u - u * u + 0.5 * u * u * u;
    let dp = |u: f64| 2.0 - 2.0 * u + 1.5 * u * u;
    let w = hermite_weights(0.3);
    let (u0, du) = (0.2, 0.5);
    let val = w[0] * p(u0) + w[1] * p(u0 + du) + du * (w[2] * dp(u0) + w[3] * dp(u0 + du));
    assert!((val - p(u0 + 0.3 * du)).abs() < 1e-14);
}
