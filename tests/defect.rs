//! The defect form of the collocation (every node a shooting unknown, the
//! Hermite–Simpson defect the residual, `SimSettings::defect`) against the
//! condensed form (each interval solved by its own Newton inside 8
//! segments): the same grid, so the same solution to the Newton tolerance.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use crate::common::*;
use cmech::analysis::testing::*;
use cmech::model::{Mechanism, Scheme};
use cmech::shooting::Layout;

fn both(m: &Mechanism) -> [cmech::analysis::transient::SimResult; 2] {
    [false, true].map(|defect| {
        let mut m = m.clone();
        m.sim.defect = defect;
        let r = go(&m);
        assert!(r.failure.is_none(), "defect {defect}: {:?}", r.failure);
        r
    })
}

/// The paper's rod (Timoshenko, inextensible, rotary inertia; 21
/// intervals): its static tip-loaded shape (the found load and the tip)
/// and the state after one step of 1 ms — generalized-α and
/// energy–momentum — agree between the two forms within 1e-9 m and 1e-9
/// of the load (the Newton tolerance is 1e-10 on residuals scaled by
/// `L = 1.11 m` and `EI/L² ≈ 5.6 N`; measured 3e-11 m). The layout is the
/// defect one: one interval per segment, 21 segments.
#[test]
fn defect_form_equals_the_condensed_form_static_and_one_step() {
    for scheme in [
        Scheme::GeneralizedAlpha { rho_inf: 0.8 },
        Scheme::EnergyMomentum,
    ] {
        let mut m = steel_rod(1e-3, 1e-3, scheme, 20);
        m.sim.defect = true;
        let lay = Layout::new(&m, 1e6, false).unwrap();
        let p = &lay.links[0];
        assert!(p.defect && p.per_seg == 1 && p.segments >= 20, "{p:?}");
        let [c, d] = both(&m);
        assert_eq!(c.rows.len(), 2);
        assert_eq!(d.rows.len(), 2);
        let (fc, fd) = (c.found_load.unwrap(), d.found_load.unwrap());
        assert!((fc - fd).abs() <= 1e-9 * fc.abs(), "{fc} vs {fd}");
        for name in ["tip.x", "tip.y"] {
            let (a, b) = (series(&c, name), series(&d, name));
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-9,
                    "{scheme:?} {name} row {k}: {x} vs {y}"
                );
            }
            // the step moved the tip: the comparison is not of the start only
            assert!((a[1] - a[0]).abs() > 1e-6, "{name}: {} → {}", a[0], a[1]);
        }
    }
}

/// Over 50 steps of the paper's rod at 2 ms (simplified Newton across the
/// steps), the defect form's tip stays within 1e-9 m of the condensed
/// form's (measured 3e-11 m over 400 steps at 1 ms), and it spends fewer
/// residual evaluations.
#[test]
fn defect_form_follows_the_condensed_form_over_many_steps() {
    let m = steel_rod(2e-3, 0.1, Scheme::GeneralizedAlpha { rho_inf: 0.8 }, 20);
    let [c, d] = both(&m);
    assert_eq!(c.rows.len(), d.rows.len());
    for name in ["tip.x", "tip.y"] {
        let (a, b) = (series(&c, name), series(&d, name));
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-9, "{name}: {worst}");
    }
    assert!(
        d.stats.residual_evaluations < c.stats.residual_evaluations,
        "{} vs {}",
        d.stats.residual_evaluations,
        c.stats.residual_evaluations
    );
}
