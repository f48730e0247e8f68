//! Unit tests of the dimension algebra, unit parsing and printing.

use super::dimension::dim;
use super::quantity::{integer_reciprocal, sig4};
use super::table::{levenshtein, segment};
use super::*;
use proptest::prelude::*;
use std::f64::consts::PI;

fn small_dim() -> impl Strategy<Value = Dim> {
    (-4i8..=4, -4i8..=4, -4i8..=4, -4i8..=4).prop_map(|(l, m, t, a)| dim(l, m, t, a))
}

#[test]
fn named_dimensions_follow_from_base_ones() {
    assert_eq!(Dim::AREA, Dim::LENGTH * Dim::LENGTH);
    assert_eq!(Dim::VOLUME, Dim::LENGTH.powi(3));
    assert_eq!(Dim::SECOND_MOMENT, Dim::LENGTH.powi(4));
    assert_eq!(Dim::FORCE, Dim::MASS * Dim::ACCELERATION);
    assert_eq!(Dim::ACCELERATION, Dim::LENGTH / Dim::TIME.powi(2));
    assert_eq!(Dim::VELOCITY, Dim::LENGTH / Dim::TIME);
    assert_eq!(Dim::PRESSURE, Dim::FORCE / Dim::AREA);
    assert_eq!(Dim::DENSITY, Dim::MASS / Dim::VOLUME);
    assert_eq!(Dim::MOMENT, Dim::FORCE * Dim::LENGTH);
    assert_eq!(Dim::POWER, Dim::MOMENT / Dim::TIME);
    assert_eq!(Dim::FREQUENCY, Dim::DIMENSIONLESS / Dim::TIME);
    assert_eq!(Dim::ANGULAR_VELOCITY, Dim::ANGLE / Dim::TIME);
    assert_eq!(Dim::ANGULAR_ACCELERATION, Dim::ANGULAR_VELOCITY / Dim::TIME);
    assert_eq!(Dim::MASS_PER_LENGTH, Dim::MASS / Dim::LENGTH);
    assert_eq!(Dim::MASS_MOMENT_OF_INERTIA, Dim::MASS * Dim::AREA);
    assert_eq!(Dim::STIFFNESS, Dim::FORCE / Dim::LENGTH);
    assert_eq!(Dim::ROTATIONAL_STIFFNESS, Dim::MOMENT / Dim::ANGLE);
    assert_eq!(Dim::BENDING_STIFFNESS, Dim::PRESSURE * Dim::SECOND_MOMENT);
    // A frequency and an angular velocity are different dimensions.
    assert_ne!(Dim::FREQUENCY, Dim::ANGULAR_VELOCITY);
}

#[test]
fn named_dimensions_are_distinct_and_described() {
    for (i, (a, name, _)) in Dim::NAMED.iter().enumerate() {
        assert_eq!(&a.describe(), name);
        assert!(name.starts_with("a ") || name.starts_with("an "), "{name}");
        for (b, other, _) in &Dim::NAMED[i + 1..] {
            assert_ne!(a, b, "{name} and {other} share a dimension");
        }
    }
    assert_eq!(Dim::PRESSURE.describe(), "a pressure");
    assert_eq!(Dim::ANGLE.to_string(), "an angle");
    assert_eq!(Dim::DIMENSIONLESS.describe(), "a dimensionless number");
}

#[test]
fn unnamed_dimensions_are_spelled_in_base_units() {
    assert_eq!(dim(1, 1, -3, 0).describe(), "a quantity in kg*m/s^3");
    assert_eq!(dim(0, 0, -3, 0).describe(), "a quantity in 1/s^3");
    assert_eq!(dim(-2, 1, -1, 1).describe(), "a quantity in kg*rad/(m^2*s)");
    assert_eq!(Dim::DIMENSIONLESS.si_unit(), "1");
    assert_eq!(Dim::PRESSURE.si_unit(), "kg/(m*s^2)");
}

#[test]
fn example_units_have_their_dimension() {
    for (d, name, example) in Dim::NAMED {
        if example.is_empty() {
            continue;
        }
        let u = parse_unit(example).unwrap();
        assert_eq!(u.dim, *d, "example unit of {name}");
    }
}

#[test]
fn checked_arithmetic_reports_overflow() {
    let big = dim(100, 0, 0, 0);
    assert_eq!(big.checked_mul(big), None);
    assert_eq!(dim(-100, 0, 0, 0).checked_div(big), None);
    assert_eq!(big.checked_powi(2), None);
    assert_eq!(big.checked_mul(Dim::LENGTH), Some(dim(101, 0, 0, 0)));
    // The operators saturate instead of wrapping.
    assert_eq!((big * big).length, 127);
}

#[test]
fn integer_reciprocal_only_for_exact_submultiples() {
    assert_eq!(integer_reciprocal(1e-3), Some(1000.0));
    assert_eq!(integer_reciprocal(1e-12), Some(1e12));
    assert_eq!(integer_reciprocal(1.0 / 60.0), Some(60.0));
    assert_eq!(integer_reciprocal(PI / 180.0), None);
    assert_eq!(integer_reciprocal(1.0), None);
    assert_eq!(integer_reciprocal(1e9), None);
}

#[test]
fn segmentation_finds_run_together_symbols() {
    assert_eq!(
        segment("kgm"),
        Some(vec!["kg".to_string(), "m".to_string()])
    );
    assert_eq!(
        segment("Nmm"),
        Some(vec!["N".to_string(), "mm".to_string()])
    );
    assert_eq!(segment("kg"), None); // one symbol is not a split
    assert_eq!(segment("xyz"), None);
}

#[test]
fn levenshtein_basics() {
    assert_eq!(levenshtein("GPa", "GPa"), 0);
    assert_eq!(levenshtein("Gpa", "GPa"), 1);
    assert_eq!(levenshtein("", "abc"), 3);
    assert_eq!(levenshtein("kitten", "sitting"), 3);
}

#[test]
fn pretty_picks_a_readable_unit() {
    assert_eq!(pretty(0.0032, Dim::LENGTH), "3.2 mm");
    assert_eq!(pretty(0.3, Dim::LENGTH), "300 mm");
    assert_eq!(pretty(1.25, Dim::LENGTH), "1.25 m");
    assert_eq!(pretty(-0.0032, Dim::LENGTH), "-3.2 mm");
    assert_eq!(pretty(200e9, Dim::PRESSURE), "200 GPa");
    assert_eq!(pretty(PI / 6.0, Dim::ANGLE), "30 deg");
    assert_eq!(pretty(1e-3, Dim::TIME), "1 ms");
    assert_eq!(pretty(7850.0, Dim::DENSITY), "7850 kg/m^3");
    assert_eq!(pretty(0.0, Dim::FORCE), "0 N");
    assert_eq!(pretty(0.3, Dim::DIMENSIONLESS), "0.3");
    assert_eq!(pretty(2.0, dim(1, 1, -3, 0)), "2 kg*m/s^3");
    assert_eq!(pretty(1.0 / 3.0, Dim::LENGTH), "333.3 mm");
    assert_eq!(sig4(123456789.0), "1.235e8");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn dim_arithmetic_is_an_abelian_group(a in small_dim(), b in small_dim(), c in small_dim()) {
        prop_assert_eq!((a * b) * c, a * (b * c));
        prop_assert_eq!(a * b, b * a);
        prop_assert_eq!(a * Dim::DIMENSIONLESS, a);
        prop_assert_eq!(a * b / b, a);
        prop_assert_eq!((a / b) / c, a / (b * c));
        prop_assert_eq!(a.powi(3), a * a * a);
        prop_assert_eq!(a.powi(-1), Dim::DIMENSIONLESS / a);
        prop_assert_eq!((a * b).powi(2), a.powi(2) * b.powi(2));
    }

    #[test]
    fn si_unit_text_parses_back(d in small_dim()) {
        let u = parse_unit(&d.si_unit()).unwrap();
        prop_assert_eq!(u.dim, d);
        prop_assert!((u.scale - 1.0).abs() < 1e-15);
    }
}
