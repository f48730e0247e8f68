//! Units and the built-in material library, through the public API of
//! `cmech::check::units` and `cmech::check::materials`.

use cmech::check::materials::{self, MaterialSpec};
use cmech::check::units::{self, from_si, parse_unit, quantity, to_si, Dim, Unit};
use proptest::prelude::*;
use std::f64::consts::PI;

/// Relative difference, for tolerances on converted values.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

fn unit(text: &str) -> Unit {
    parse_unit(text).unwrap_or_else(|e| panic!("`{text}` should parse: {e} ({:?})", e.help))
}

fn si(value: f64, text: &str) -> f64 {
    to_si(value, &unit(text))
}

fn err(text: &str) -> units::UnitError {
    match parse_unit(text) {
        Ok(u) => panic!("`{text}` should not parse, got {u:?}"),
        Err(e) => e,
    }
}

// ------------------------------------------------------------ conversions --

#[test]
fn known_conversions() {
    // Exact by the definition of the prefixes and symbols; 1 ulp slack.
    let cases: &[(f64, &str, f64, Dim)] = &[
        (1.0, "GPa", 1e9, Dim::PRESSURE),
        (200.0, "GPa", 200e9, Dim::PRESSURE),
        (1.0, "MPa", 1e6, Dim::PRESSURE),
        (1.0, "N/mm^2", 1e6, Dim::PRESSURE),
        (1.0, "deg", PI / 180.0, Dim::ANGLE),
        (1.0, "°", PI / 180.0, Dim::ANGLE),
        (180.0, "deg", PI, Dim::ANGLE),
        (1.0, "rev", 2.0 * PI, Dim::ANGLE),
        (2770.0, "kg/m^3", 2770.0, Dim::DENSITY),
        (2.77, "g/cm^3", 2770.0, Dim::DENSITY),
        (1.0, "N*mm", 1e-3, Dim::MOMENT),
        (1.0, "mN*m", 1e-3, Dim::MOMENT),
        (1.0, "J", 1.0, Dim::MOMENT),
        (1.0, "ms", 1e-3, Dim::TIME),
        (1.0, "min", 60.0, Dim::TIME),
        (1.0, "h", 3600.0, Dim::TIME),
        (1.0, "us", 1e-6, Dim::TIME),
        (1.0, "µs", 1e-6, Dim::TIME),
        (1.0, "μs", 1e-6, Dim::TIME),
        (60.0, "rpm", 2.0 * PI, Dim::ANGULAR_VELOCITY),
        (1.0, "rad/s", 1.0, Dim::ANGULAR_VELOCITY),
        (1.0, "deg/s", PI / 180.0, Dim::ANGULAR_VELOCITY),
        (1.0, "Hz", 1.0, Dim::FREQUENCY),
        (1.0, "1/s", 1.0, Dim::FREQUENCY),
        (1.0, "kHz", 1e3, Dim::FREQUENCY),
        (1.0, "s^-1", 1.0, Dim::FREQUENCY),
        (9.81, "m/s^2", 9.81, Dim::ACCELERATION),
        (1.0, "mm^4", 1e-12, Dim::SECOND_MOMENT),
        (1.0, "mm²", 1e-6, Dim::AREA),
        (1.0, "cm^2", 1e-4, Dim::AREA),
        (1.0, "g", 1e-3, Dim::MASS),
        (1.0, "kg", 1.0, Dim::MASS),
        (1.0, "Mg", 1e3, Dim::MASS),
        (1.0, "kg*m^2", 1.0, Dim::MASS_MOMENT_OF_INERTIA),
        (1.0, "g/mm", 1.0, Dim::MASS_PER_LENGTH),
        (1.0, "N*m/s", 1.0, Dim::POWER),
        (1.0, "kW", 1e3, Dim::POWER),
        (1.0, "N*m/rad", 1.0, Dim::ROTATIONAL_STIFFNESS),
        (1.0, "N*m/deg", 180.0 / PI, Dim::ROTATIONAL_STIFFNESS),
        (1.0, "N/mm", 1e3, Dim::STIFFNESS),
        (1.0, "(m/s)^2", 1.0, Dim::VELOCITY.powi(2)),
        (1.0, "kg/(m*s^2)", 1.0, Dim::PRESSURE),
        (1.0, "N·m", 1.0, Dim::MOMENT),
        (1.0, " N * m ", 1.0, Dim::MOMENT),
        (1.0, "mrad", 1e-3, Dim::ANGLE),
        (1.0, "1", 1.0, Dim::DIMENSIONLESS),
        (1.0, "km/h", 1.0 / 3.6, Dim::VELOCITY),
        (1.0, "mm/min", 1e-3 / 60.0, Dim::VELOCITY),
        (1.0, "m^(-2)", 1.0, Dim::AREA.powi(-1)),
        (1.0, "pm", 1e-12, Dim::LENGTH),
        (1.0, "nm", 1e-9, Dim::LENGTH),
        (1.0, "dm", 0.1, Dim::LENGTH),
        (1.0, "TPa", 1e12, Dim::PRESSURE),
    ];
    for &(v, text, expected, d) in cases {
        let u = unit(text);
        assert_eq!(u.dim, d, "dimension of `{text}`");
        let got = to_si(v, &u);
        assert!(
            rel(got, expected) <= 2.0 * f64::EPSILON,
            "{v} {text} = {got}, expected {expected}"
        );
    }
}

#[test]
fn decimal_submultiples_convert_exactly() {
    // 5 mm must be the double nearest to 0.005, not 5 * 0.001 rounded twice.
    assert_eq!(si(5.0, "mm").to_bits(), 0.005f64.to_bits());
    assert_eq!(si(0.3, "mm").to_bits(), 0.0003f64.to_bits());
    assert_eq!(si(7.0, "mm^2").to_bits(), 7e-6f64.to_bits());
    assert_eq!(si(200.0, "GPa").to_bits(), 200e9f64.to_bits());
    assert_eq!(si(1.5, "ms").to_bits(), 1.5e-3f64.to_bits());
}

#[test]
fn si_round_trip_for_every_symbol_and_prefix() {
    let prefixable = ["m", "g", "s", "N", "Pa", "J", "W", "Hz", "rad"];
    let plain = ["min", "h", "deg", "°", "rev", "rpm"];
    let prefixes = [
        "", "p", "n", "u", "µ", "μ", "m", "c", "d", "k", "M", "G", "T",
    ];
    let values = [1.0, 0.3, 7850.0, 1e-7, 123456.789, -2.5];
    let mut texts: Vec<String> = plain.iter().map(|s| s.to_string()).collect();
    for s in prefixable {
        for p in prefixes {
            texts.push(format!("{p}{s}"));
        }
    }
    for text in &texts {
        let u = unit(text);
        assert!(u.scale.is_finite() && u.scale > 0.0, "`{text}`");
        for v in values {
            let back = from_si(to_si(v, &u), &u);
            assert!(
                rel(back, v) <= 4.0 * f64::EPSILON,
                "`{text}`: {v} -> {back}"
            );
        }
        // And in a compound, squared and inverted.
        for compound in [
            format!("{text}^2"),
            format!("1/{text}"),
            format!("N*{text}"),
        ] {
            let c = unit(&compound);
            let back = from_si(to_si(3.25, &c), &c);
            assert!(rel(back, 3.25) <= 4.0 * f64::EPSILON, "`{compound}`");
        }
    }
}

#[test]
fn prefixes_scale_by_powers_of_ten() {
    let table = [
        ("p", -12),
        ("n", -9),
        ("u", -6),
        ("m", -3),
        ("c", -2),
        ("d", -1),
        ("k", 3),
        ("M", 6),
        ("G", 9),
        ("T", 12),
    ];
    for (p, e) in table {
        let expected: f64 = format!("1e{e}").parse().unwrap();
        let got = unit(&format!("{p}N")).scale;
        assert!(rel(got, expected) <= f64::EPSILON, "{p}N: {got}");
    }
}

#[test]
fn milli_metre_minute_and_millisecond_are_told_apart() {
    assert_eq!(unit("m").dim, Dim::LENGTH);
    assert_eq!(unit("mm").dim, Dim::LENGTH);
    assert_eq!(unit("ms").dim, Dim::TIME);
    assert_eq!(unit("min").dim, Dim::TIME);
    assert!(rel(unit("min").scale, 60.0) == 0.0);
    assert_eq!(unit("mN").dim, Dim::FORCE);
    assert_eq!(unit("mPa").dim, Dim::PRESSURE);
    assert!(rel(unit("mPa").scale, 1e-3) <= f64::EPSILON);
    assert!(rel(unit("Ms").scale, 1e6) <= f64::EPSILON);
}

// ------------------------------------------------------------ errors -------

#[test]
fn unknown_units_get_a_suggestion() {
    let cases = [
        ("Gpa", "`GPa`"),
        ("MPA", "`MPa`"),
        ("KN", "`kN`"),
        ("Kg", "`kg`"),
        ("kgm", "`kg*m`"),
        ("Nm", "`N*m`"),
        ("Nmm", "`N*mm`"),
        ("sec", "`s`"),
        ("degrees", "`deg`"),
        ("Hx", "`Hz`"),
    ];
    for (text, suggestion) in cases {
        let e = err(text);
        assert_eq!(e.message, format!("unknown unit `{text}`"));
        let help = e.help.unwrap_or_default();
        assert!(help.contains(suggestion), "`{text}`: help {help:?}");
    }
    // Imperial units are named with their SI conversion.
    assert!(err("psi").help.unwrap_or_default().contains("6.894757 kPa"));
    assert!(err("in").help.unwrap_or_default().contains("25.4 mm"));
    // Unknown with nothing close still lists what is known.
    assert!(err("xyzzy")
        .help
        .unwrap_or_default()
        .contains("known units"));
}

#[test]
fn malformed_unit_text_is_rejected_in_plain_words() {
    let cases = [
        ("", "empty unit"),
        ("   ", "empty unit"),
        ("kg/m/s", "ambiguous"),
        ("kg/m*s", "ambiguous"),
        ("m^", "exponent"),
        ("m^x", "exponent"),
        ("m^99", "too large"),
        ("2*m", "number"),
        ("(m", "unclosed `(`"),
        ("m)", "unexpected `)`"),
        ("N m", "unexpected `m`"),
        ("kN.m", "unexpected `.`"),
        ("N*", "ends where a unit symbol is expected"),
        ("*N", "unexpected `*`"),
        ("kkg", "unknown unit"),
        ("mdeg", "unknown unit"), // deg takes no prefix
        ("kmin", "unknown unit"),
    ];
    for (text, needle) in cases {
        let e = err(text);
        assert!(
            e.message.contains(needle),
            "`{text}`: {:?} should contain {needle:?}",
            e.message
        );
        assert!(
            e.help.is_some() || needle == "unknown unit",
            "`{text}` has help"
        );
    }
    // Deep nesting is refused, not a stack overflow.
    let deep = format!("{}m{}", "(".repeat(500), ")".repeat(500));
    assert!(err(&deep).message.contains("nested"));
    // Scale out of the f64 range.
    assert!(err("(Tm^12)^12").message.contains("out of range"));
}

#[test]
fn dimension_mismatch_says_expected_and_found() {
    let e = quantity(5.0, "mm", Dim::PRESSURE).unwrap_err();
    assert_eq!(e.message, "expected a pressure, found a length (`mm`)");
    assert!(e.help.unwrap_or_default().contains("`GPa`"));

    let e = quantity(30.0, "deg", Dim::LENGTH).unwrap_err();
    assert_eq!(e.message, "expected a length, found an angle (`deg`)");

    // Angle is its own dimension: a bare number is not an angle ...
    let e = quantity(0.5, "1", Dim::ANGLE).unwrap_err();
    assert!(e.help.unwrap_or_default().contains("30 deg"));
    // ... and an angle is not a pure number.
    assert!(quantity(0.3, "rad", Dim::DIMENSIONLESS).is_err());
    // rad/s is not a frequency, and 1/s is not an angular velocity.
    assert!(quantity(1.0, "rad/s", Dim::FREQUENCY).is_err());
    assert!(quantity(1.0, "Hz", Dim::ANGULAR_VELOCITY).is_err());
    // J and N*m share a dimension.
    assert_eq!(unit("J").dim, unit("N*m").dim);

    // A compound without a name is spelled in base units.
    let e = quantity(1.0, "kg*m/s^3", Dim::FORCE).unwrap_err();
    assert_eq!(
        e.message,
        "expected a force, found a quantity in kg*m/s^3 (`kg*m/s^3`)"
    );

    // A number without a unit: fine for a pure number, else "missing unit".
    assert_eq!(quantity(0.3, "", Dim::DIMENSIONLESS), Ok(0.3));
    let e = quantity(5.0, " ", Dim::LENGTH).unwrap_err();
    assert_eq!(e.message, "missing unit: expected a length");
    assert_eq!(
        e.help.as_deref(),
        Some("write the unit after the number, e.g. `5 mm`")
    );
    let e = quantity(30.0, "", Dim::ANGLE).unwrap_err();
    assert!(e.help.unwrap_or_default().contains("`30 deg`"));

    let ok = quantity(200.0, "GPa", Dim::PRESSURE).unwrap();
    assert!(rel(ok, 200e9) <= f64::EPSILON);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn parse_unit_never_panics_on_arbitrary_text(text in "\\PC{0,24}") {
        let _ = parse_unit(&text);
    }

    #[test]
    fn parse_unit_never_panics_on_unit_like_text(text in "[mkgsNPaJWHzradegµ°()*/^·1-9 -]{0,20}") {
        if let Ok(u) = parse_unit(&text) {
            prop_assert!(u.scale.is_finite() && u.scale > 0.0, "{text:?} -> {u:?}");
        }
    }

    #[test]
    fn conversion_round_trips(v in -1e12f64..1e12, idx in 0usize..8) {
        let texts = ["mm", "GPa", "kg/m^3", "deg", "N*mm", "rpm", "g/cm^3", "mm^4"];
        let u = parse_unit(texts[idx]).unwrap();
        let back = from_si(to_si(v, &u), &u);
        prop_assert!((back - v).abs() <= 4.0 * f64::EPSILON * v.abs());
    }
}

// ------------------------------------------------------- material library --

fn builtin() -> Vec<MaterialSpec> {
    materials::builtin().unwrap_or_else(|e| {
        let at = e.offset.map(|o| &materials::BUILTIN_YAML[o..]);
        panic!("built-in library: {e:?} at {at:?}")
    })
}

fn find<'a>(lib: &'a [MaterialSpec], name: &str) -> &'a MaterialSpec {
    lib.iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no `{name}` in the library"))
}

#[test]
fn builtin_library_parses_and_validates() {
    let lib = builtin();
    assert!(lib.len() >= 20, "{} materials", lib.len());
    for m in &lib {
        assert_eq!(m.validate(), Ok(()), "{}", m.name);
        assert!(!m.source.trim().is_empty(), "{} has a source", m.name);
        // Derived elastic constants are consistent: G = E / (2(1 + nu)).
        let g = m.shear();
        let nu = m.poisson();
        assert!(nu > -1.0 && nu < 0.5, "{}: nu = {nu}", m.name);
        assert!(
            rel(g, m.youngs_modulus / (2.0 * (1.0 + nu))) < 1e-12,
            "{}: G = {g}",
            m.name
        );
        // Broad sanity bounds for engineering solids (SI).
        assert!(
            m.youngs_modulus > 1e6 && m.youngs_modulus < 1e12,
            "{}",
            m.name
        );
        assert!(m.density > 500.0 && m.density < 25_000.0, "{}", m.name);
    }
    let mut names: Vec<&str> = lib.iter().map(|m| m.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), lib.len(), "names are unique");
}

#[test]
fn builtin_library_has_the_promised_materials() {
    let lib = builtin();
    for name in [
        "structural_steel",
        "spring_steel",
        "blue_tempered_steel",
        "stainless_304",
        "aluminium_6061_t6",
        "aluminium_7075_t6",
        "titanium_ti6al4v",
        "brass_c26000",
        "phosphor_bronze_c51000",
        "beryllium_copper_c17200",
        "nitinol_austenite",
        "pla",
        "abs",
        "petg",
        "nylon_pa12",
        "nylon_pa6",
        "tpu_95a",
        "polycarbonate",
        "acetal_pom",
        "polypropylene",
        "carbon_fibre_quasi_isotropic",
    ] {
        find(&lib, name);
    }
    assert!(find(&lib, "nitinol_austenite")
        .note
        .as_deref()
        .unwrap_or_default()
        .contains("superelastic"));
    assert!(find(&lib, "carbon_fibre_quasi_isotropic")
        .note
        .as_deref()
        .unwrap_or_default()
        .contains("anisotropic"));
}

#[test]
fn builtin_spot_values() {
    let lib = builtin();
    // As written in materials/library.yaml.
    let steel = find(&lib, "structural_steel");
    assert!(rel(steel.youngs_modulus, 200e9) < 1e-9);
    assert!(rel(steel.density, 7850.0) < 1e-9);
    assert_eq!(steel.poisson_ratio, Some(0.30));
    // G = 200 GPa / 2.6.
    assert!(rel(steel.shear(), 200e9 / 2.6) < 1e-12);
    let al = find(&lib, "aluminium_6061_t6");
    assert!(rel(al.youngs_modulus, 68.9e9) < 1e-9);
    assert!(rel(al.density, 2700.0) < 1e-9);
    let spring = find(&lib, "spring_steel");
    assert_eq!(spring.poisson_ratio, None);
    assert!(rel(spring.shear(), 81.5e9) < 1e-9);
    // nu = E/(2G) - 1 = 206/163 - 1.
    assert!(rel(spring.poisson(), 206.0 / 163.0 - 1.0) < 1e-12);
    let tpu = find(&lib, "tpu_95a");
    assert!(rel(tpu.youngs_modulus, 26e6) < 1e-9);
}

fn lib_err(yaml: &str) -> materials::LibraryError {
    match materials::parse_library(yaml) {
        Ok(v) => panic!("should fail, got {v:?}"),
        Err(e) => e,
    }
}

/// The text the error points at, from its offset to the end of the line.
fn pointed(yaml: &str, e: &materials::LibraryError) -> String {
    let o = e.offset.unwrap_or_else(|| panic!("no offset in {e:?}"));
    assert!(o + e.len <= yaml.len(), "span inside the text");
    yaml[o..].lines().next().unwrap_or_default().to_string()
}

const GOOD: &str = "\
# a user library
soft_aluminium:
  E: 50 GPa
  nu: 0.33
  rho: 2.7 g/cm^3
  source: \"made up for a test\"
flexure_steel:
  E: 2.1e5 N/mm^2
  G: 80 GPa
  rho: 7850 kg/m^3
  source: \"test\"
  note: \"G given instead of nu\"
";

#[test]
fn user_library_parses_in_file_order_with_units() {
    let lib = materials::parse_library(GOOD).unwrap();
    assert_eq!(lib.len(), 2);
    assert_eq!(lib[0].name, "soft_aluminium");
    assert_eq!(lib[1].name, "flexure_steel");
    assert!(rel(lib[0].youngs_modulus, 50e9) < 1e-12);
    assert!(rel(lib[0].density, 2700.0) < 1e-12);
    assert!(rel(lib[1].youngs_modulus, 210e9) < 1e-12);
    assert!(rel(lib[1].shear(), 80e9) < 1e-12);
    assert_eq!(lib[1].note.as_deref(), Some("G given instead of nu"));
    // Empty and comment-only libraries are empty, not errors.
    assert_eq!(materials::parse_library("").unwrap(), vec![]);
    assert_eq!(materials::parse_library("# nothing\n").unwrap(), vec![]);
}

#[test]
fn bad_yaml_reports_an_offset() {
    let yaml = "steel:\n  E: 200 GPa\n  nu: [0.3\n";
    let e = lib_err(yaml);
    assert!(e.message.contains("unclosed bracket"), "{e:?}");
    assert_eq!(pointed(yaml, &e), "[0.3");

    let yaml = "steel:\n  E: 200 GPa\n b: 3\n";
    let e = lib_err(yaml);
    assert!(e.offset.is_some(), "{e:?}");

    let yaml = "steel:\n\tE: 200 GPa\n";
    assert!(lib_err(yaml).offset.is_some());
}

#[test]
fn wrong_dimension_is_rejected_at_the_value() {
    let yaml = "steel:\n  E: 7850 kg/m^3\n  nu: 0.3\n  rho: 7850 kg/m^3\n  source: x\n";
    let e = lib_err(yaml);
    assert_eq!(
        e.message,
        "`E` of `steel`: expected a pressure, found a density (`kg/m^3`)"
    );
    assert_eq!(pointed(yaml, &e), "7850 kg/m^3");
    assert!(e.help.unwrap_or_default().contains("GPa"));

    let yaml = "steel:\n  E: 200 GPa\n  nu: 0.3 mm\n  rho: 7850 kg/m^3\n  source: x\n";
    let e = lib_err(yaml);
    assert!(e
        .message
        .contains("expected a dimensionless number, found a length"));
    assert_eq!(pointed(yaml, &e), "0.3 mm");
}

#[test]
fn library_value_problems_point_at_the_value_or_the_name() {
    let base = |e: &str, nu: &str, rho: &str| {
        format!("steel:\n  E: {e}\n  nu: {nu}\n  rho: {rho}\n  source: x\n")
    };
    // Missing unit.
    let y = base("200", "0.3", "7850 kg/m^3");
    let e = lib_err(&y);
    assert_eq!(
        e.message,
        "`E` of `steel` has no unit; it must be a pressure"
    );
    assert_eq!(pointed(&y, &e), "200");
    // Unknown unit, with the unit module's suggestion.
    let y = base("200 Gpa", "0.3", "7850 kg/m^3");
    let e = lib_err(&y);
    assert!(e.message.contains("unknown unit `Gpa`"));
    assert_eq!(e.help.as_deref(), Some("did you mean `GPa`?"));
    // Out of range.
    let y = base("-1 GPa", "0.3", "7850 kg/m^3");
    assert!(lib_err(&y).message.contains("must be positive"));
    let y = base("200 GPa", "0.5", "7850 kg/m^3");
    let e = lib_err(&y);
    assert!(e.message.contains("(-1, 0.5)"), "{e:?}");
    assert_eq!(pointed(&y, &e), "0.5");
    let y = base("200 GPa", "0.3", "0 kg/m^3");
    assert!(lib_err(&y).message.contains("density must be positive"));
    // Not a number at all.
    let y = base("stiff", "0.3", "7850 kg/m^3");
    assert!(lib_err(&y).message.contains("must be a number with a unit"));
    // Missing properties point at the material's name.
    let y = "steel:\n  nu: 0.3\n  rho: 7850 kg/m^3\n  source: x\n";
    let e = lib_err(y);
    assert_eq!(e.message, "material `steel` has no Young's modulus `E`");
    assert_eq!(pointed(y, &e), "steel:");
    let y = "steel:\n  E: 200 GPa\n  rho: 7850 kg/m^3\n  source: x\n";
    assert!(lib_err(y)
        .message
        .contains("give the shear modulus `G` or Poisson's ratio `nu`"));
    let y = "steel:\n  E: 200 GPa\n  nu: 0.3\n  rho: 7850 kg/m^3\n";
    assert!(lib_err(y).message.contains("no `source`"));
    // Inconsistent E, G, nu.
    let y = "steel:\n  E: 200 GPa\n  G: 50 GPa\n  nu: 0.3\n  rho: 7850 kg/m^3\n  source: x\n";
    assert!(lib_err(y).message.contains("disagrees"));
    // G too small for any isotropic material (implies nu > 0.5).
    let y = "steel:\n  E: 200 GPa\n  G: 60 GPa\n  rho: 7850 kg/m^3\n  source: x\n";
    assert!(lib_err(y).message.contains("imply Poisson's ratio"));
}

#[test]
fn library_structure_errors_are_plain() {
    let y = "steel:\n  E: 200 GPa\n  nu: 0.3\n  rho: 7850 kg/m^3\n  sorce: x\n";
    let e = lib_err(y);
    assert_eq!(e.message, "unknown property `sorce`");
    assert_eq!(e.help.as_deref(), Some("did you mean `source`?"));
    assert_eq!(pointed(y, &e), "sorce: x");

    let y = "steel:\n  E: 200 GPa\n  nu: 0.3\n  nu: 0.2\n";
    let e = lib_err(y);
    assert_eq!(e.message, "`nu` is given twice");
    assert_eq!(pointed(y, &e), "nu: 0.2");

    let y = "steel: 3\n";
    assert_eq!(lib_err(y).message, "expected a mapping here");

    let y = "steel:\n";
    let e = lib_err(y);
    assert_eq!(e.message, "material `steel` has no properties");
    assert_eq!(pointed(y, &e), "steel:");

    for bad in ["[1, 2]", "true", "{a: 1}"] {
        let y = format!("steel:\n  E: {bad}\n  nu: 0.3\n  rho: 1 kg/m^3\n  source: x\n");
        let e = lib_err(&y);
        assert_eq!(e.message, "expected a number with a unit here", "{bad}");
        assert_eq!(pointed(&y, &e), bad);
    }

    let y = "steel:\n  E: 1 GPa\n  nu: 0.3\n  rho: 1 kg/m^3\n  source: [a]\n";
    assert_eq!(lib_err(y).message, "expected text here");

    // Duplicate material names.
    let one = "a:\n  E: 1 GPa\n  nu: 0.3\n  rho: 1 kg/m^3\n  source: s\n";
    let y = format!("{one}{one}");
    let e = lib_err(&y);
    assert_eq!(e.message, "`a` is given twice");
    assert_eq!(e.offset, Some(one.len()));

    let y = "my steel:\n  E: 200 GPa\n  nu: 0.3\n  rho: 7850 kg/m^3\n  source: x\n";
    assert!(lib_err(y).message.contains("not an identifier"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Arbitrary edits of a valid library never panic, and every offset lies
    /// inside the text on a character boundary.
    #[test]
    fn mutated_libraries_never_panic(pos in 0usize..400, cut in 0usize..8, insert in "\\PC{0,4}") {
        let text = GOOD;
        let mut p = pos.min(text.len());
        while !text.is_char_boundary(p) { p -= 1; }
        let mut q = (p + cut).min(text.len());
        while !text.is_char_boundary(q) { q -= 1; }
        let mutated = format!("{}{}{}", &text[..p], insert, &text[q..]);
        if let Err(e) = materials::parse_library(&mutated) {
            if let Some(o) = e.offset {
                prop_assert!(o + e.len <= mutated.len());
                prop_assert!(mutated.is_char_boundary(o));
                prop_assert!(mutated.is_char_boundary(o + e.len));
            }
        }
    }
}
