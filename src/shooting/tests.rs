//! Unit tests of the shooting problem: Jacobian against central
//! differences, names and counts, setup errors.

use super::*;
use crate::analysis::testing;
use crate::model::{End, Scheme, Theory};
use crate::numerics::beam;
use crate::numerics::newton::System;

/// The Timoshenko four-bar (8 coupler intervals, generalized-α 0.8 at
/// 1 ms) the Jacobian and layout tests start from.
fn four_bar() -> crate::model::Mechanism {
    testing::four_bar(
        1e-3,
        0.0,
        Scheme::GeneralizedAlpha { rho_inf: 0.8 },
        8,
        Theory::Timoshenko,
        Theory::Timoshenko,
    )
}

/// The assembled Jacobian (sensitivities through every segment, joint
/// and load term) against central differences of the residuals.
#[test]
fn jacobian_matches_central_differences() {
    let mut m = four_bar();
    m.links[1].fidelity.extensible = true;
    m.links[1].segments = Some(2);
    let lay = Layout::new(&m, 1e4, false).unwrap();
    // the standard right-hand side (RK4), then the energy–momentum one
    // with previous fields at every stage, mean loads and Hermite–
    // Simpson collocation
    for em in [false, true] {
        jacobian_check(&m, &lay, em);
    }
}

/// The same in the defect form (every collocation interval a segment,
/// each flexible link's end state a terminal segment's unknowns that the
/// joint rows read): its staircase Jacobian against central differences,
/// with the standard and the energy–momentum relations.
#[test]
fn defect_jacobian_matches_central_differences() {
    let mut m = four_bar();
    m.links[1].fidelity.extensible = true;
    m.sim.defect = true;
    let lay = Layout::new(&m, 1e4, false).unwrap();
    let defect: Vec<_> = lay.links.iter().filter(|p| p.defect).collect();
    assert!(!defect.is_empty());
    for p in defect {
        assert_eq!(p.segments, p.intervals() + 1, "{}", p.name);
    }
    for em in [false, true] {
        jacobian_check(&m, &lay, em);
    }
}

fn jacobian_check(m: &Mechanism, lay: &Layout, em: bool) {
    let mut ws = Workspace::new(lay);
    for (lp, f) in ws.forcing.iter_mut().enumerate() {
        f.collocation = em;
        if em {
            f.prev = (0..f.b.len())
                .map(|i| {
                    let u = i as f64 / f.b.len() as f64;
                    beam::Prev::new(0.2 * u, 0.0, 1.0 * u, 0.0)
                })
                .collect();
        }
        f.k = [50.0 * (lp as f64 + 1.0), 0.01];
        for (i, b) in f.b.iter_mut().enumerate() {
            let u = i as f64 * 0.01;
            *b = [10.0 * u, -5.0 + u, 0.3 * u, 0.05, -0.02 * u];
        }
        for (i, r) in f.r.iter_mut().enumerate() {
            *r = [0.01 * i as f64, -0.002 * i as f64];
        }
    }
    let n = lay.dim();
    let mut z = lay.straight(m);
    for (i, x) in z.iter_mut().enumerate() {
        *x += 0.01 * ((i * 7919 % 13) as f64 - 6.0) / 6.0;
    }
    let pattern = lay.pattern();
    let mut prob = Problem {
        lay,
        ws: &mut ws,
        ctx: Context {
            t: 0.3,
            lambda: None,
            mean: em.then_some(LoadMean {
                t0: 0.29,
                release: 0.0,
                found: 0.0,
            }),
        },
        evaluations: 0,
    };
    let mut r0 = vec![0.0; n];
    let mut jac = vec![0.0; pattern.len()];
    prob.eval(&z, &mut r0, Some(&mut jac)).unwrap();
    let mut dense = vec![0.0; n * n];
    for (&(r, c), v) in pattern.iter().zip(&jac) {
        dense[r * n + c] += v;
    }
    let h = 1e-6;
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..n {
        let mut zp = z.clone();
        let mut zm = z.clone();
        zp[c] += h;
        zm[c] -= h;
        prob.eval(&zp, &mut rp, None).unwrap();
        prob.eval(&zm, &mut rm, None).unwrap();
        for r in 0..n {
            let fd = (rp[r] - rm[r]) / (2.0 * h);
            let an = dense[r * n + c];
            assert!(
                (fd - an).abs() < 1e-6 * (1.0 + fd.abs()),
                "∂{}/∂{}: fd {fd} vs {an}",
                lay.residuals[r].name,
                lay.unknowns[c].name
            );
        }
    }
}

/// The residuals and the Jacobian evaluated by runs (a boundary's six
/// continuity rows at once) are bit for bit those of each equation alone,
/// on the condensed four-bar with a two-segment link and on the defect
/// slider-crank (one boundary per interval); the runs cover every row
/// once, in order, and group every boundary.
#[test]
fn runs_evaluate_every_equation_as_alone() {
    let mut four = four_bar();
    four.links[1].segments = Some(2);
    let mut slider = testing::slider_crank(5e-3, 0.0, Scheme::Newmark { a1: 0.5, a2: 0.5 }, 20);
    slider.sim.defect = true;
    for (m, boundaries) in [(&four, 1), (&slider, 19)] {
        let lay = Layout::new(m, 1e4, false).unwrap();
        let mut rows = Vec::new();
        let mut grouped = 0;
        for run in &lay.runs {
            match *run {
                Run::Boundary { row, .. } => {
                    rows.extend(row..row + beam::NQ);
                    grouped += 1;
                }
                Run::One(i) => rows.push(i),
            }
        }
        assert_eq!(rows, (0..lay.dim()).collect::<Vec<_>>());
        assert!(grouped >= boundaries, "{grouped} boundaries grouped");
        let mut ws = Workspace::new(&lay);
        for (lp, f) in ws.forcing.iter_mut().enumerate() {
            f.collocation = true;
            f.k = [50.0 * (lp as f64 + 1.0), 0.01];
            for (i, b) in f.b.iter_mut().enumerate() {
                let u = i as f64 * 0.01;
                *b = [10.0 * u, -5.0 + u, 0.3 * u, 0.05, -0.02 * u];
            }
        }
        let mut z = lay.straight(m);
        for (i, x) in z.iter_mut().enumerate() {
            *x += 0.01 * ((i * 7919 % 13) as f64 - 6.0) / 6.0;
        }
        let pattern = lay.pattern();
        let mut prob = Problem {
            lay: &lay,
            ws: &mut ws,
            ctx: Context {
                t: 0.3,
                lambda: None,
                mean: None,
            },
            evaluations: 0,
        };
        let mut r = vec![0.0; lay.dim()];
        let mut jac = vec![0.0; pattern.len()];
        prob.eval(&z, &mut r, Some(&mut jac)).unwrap();
        let mut alone = vec![f64::NAN; pattern.len()];
        let mut k = 0;
        for (i, ri) in r.iter().enumerate() {
            assert_eq!(ri.to_bits(), prob.residual(i, &z).to_bits(), "row {i}");
            k = prob.jacobian_row(i, &mut alone, k);
        }
        assert_eq!(k, pattern.len());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&jac), bits(&alone));
    }
}

#[test]
fn layout_names_and_counts() {
    let mut m = testing::slider_crank(5e-3, 0.0, Scheme::Newmark { a1: 0.5, a2: 0.5 }, 20);
    // the defect form: one segment per interval of the flexible conrod
    m.sim.defect = true;
    let lay = Layout::new(&m, 1e3, false).unwrap();
    // the defect form: every flexible link one segment per interval and a
    // terminal segment (its end state), six unknowns and six defect rows
    // more per extra segment
    let extra: usize = lay
        .links
        .iter()
        .filter(|p| p.defect)
        .map(|p| {
            assert_eq!((p.per_seg, p.segments), (1, p.intervals() + 1));
            6 * (p.segments - 1)
        })
        .sum();
    assert!(extra >= 6 * 20, "{extra}");
    assert!(lay.unknowns.iter().any(|e| e.name == "conrod.end.h"));
    assert_eq!(lay.unknowns.len(), 12 + extra);
    assert_eq!(lay.residuals.len(), lay.unknowns.len());
    // the condensed form: the conrod's one segment
    m.sim.defect = false;
    let lay = Layout::new(&m, 1e3, false).unwrap();
    assert_eq!(lay.unknowns.len(), 12);
    assert_eq!(lay.residuals.len(), 12);
    let names: Vec<&str> = lay.residuals.iter().map(|e| e.name.as_str()).collect();
    assert!(names.contains(&"joint C: force balance x"), "{names:?}");
    assert!(
        names.contains(&"joint S: no force along the slider"),
        "{names:?}"
    );
    assert!(lay.unknowns.iter().any(|e| e.name == "crank.seg0.start.h"));
}

#[test]
fn end_held_twice_is_a_setup_error() {
    let mut m = testing::slider_crank(5e-3, 0.0, Scheme::Newmark { a1: 0.5, a2: 0.5 }, 20);
    // crank.end would be held by joint C twice
    m.joints[1].ends.push(crate::model::LinkEnd {
        link: crate::model::LinkId(0),
        end: End::End,
    });
    assert!(Layout::new(&m, 1e3, false).is_err());
}
