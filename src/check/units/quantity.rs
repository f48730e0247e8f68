//! Quantities: a parsed [`Unit`] (SI scale and dimension), the
//! [`UnitError`] every unit function returns, conversion to and from SI,
//! the dimension check of a written quantity and the readable printing of
//! an SI value ([`pretty`]).
//!
//! Raises [`UnitError`]s for a missing unit and a wrong dimension (the
//! caller attaches the span).

use super::dimension::Dim;
use std::f64::consts::PI;
use std::fmt;

/// A parsed unit: `value_si = value * scale`, with dimension `dim`.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Unit {
    /// Factor to SI (e.g. 1e9 for `GPa`, π/180 for `deg`); finite and > 0.
    pub scale: f64,
    /// Dimension of the unit.
    pub dim: Dim,
}

impl Unit {
    /// The unit of a pure number (scale 1, dimensionless).
    pub const ONE: Unit = Unit {
        scale: 1.0,
        dim: Dim::DIMENSIONLESS,
    };
}

/// A problem with a unit, in plain words; the caller adds the span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnitError {
    /// What is wrong, e.g. "unknown unit `Gpa`".
    pub message: String,
    /// How to fix it, e.g. "did you mean `GPa`?".
    pub help: Option<String>,
}

impl UnitError {
    pub(super) fn new(message: impl Into<String>) -> Self {
        UnitError {
            message: message.into(),
            help: None,
        }
    }

    pub(super) fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for UnitError {}

/// `value` written in `unit`, converted to SI.
pub fn to_si(value: f64, unit: &Unit) -> f64 {
    // Divide by an exact integer when the scale is one's reciprocal (mm,
    // mm^2, ms, ...): `5 / 1000` is correctly rounded, `5 * 0.001` may not be.
    match integer_reciprocal(unit.scale) {
        Some(r) => value / r,
        None => value * unit.scale,
    }
}

/// SI `value` expressed in `unit` (inverse of [`to_si`]).
pub fn from_si(value: f64, unit: &Unit) -> f64 {
    match integer_reciprocal(unit.scale) {
        Some(r) => value * r,
        None => value / unit.scale,
    }
}

/// If `scale < 1` and `1/scale` is (to rounding) an integer below 2⁵³,
/// that integer.
pub(super) fn integer_reciprocal(scale: f64) -> Option<f64> {
    if !(scale > 0.0 && scale < 1.0) {
        return None;
    }
    let r = 1.0 / scale;
    let n = r.round();
    (n <= 9_007_199_254_740_992.0 && (r - n).abs() <= 1e-12 * n).then_some(n)
}

/// The error for a number written without a unit where `expected` is
/// needed: "missing unit: expected a length", help "write e.g. `5 mm`".
pub fn missing_unit(value: f64, expected: Dim) -> UnitError {
    let help = if expected == Dim::ANGLE {
        format!("an angle needs a unit: write e.g. `{value} deg` or `{value} rad`")
    } else {
        match expected.example_unit() {
            Some(u) => format!("write the unit after the number, e.g. `{value} {u}`"),
            None => format!("write the unit after the number, in {}", expected.si_unit()),
        }
    };
    UnitError::new(format!("missing unit: expected {}", expected.describe())).with_help(help)
}

/// `value_si` (in SI units of `dim`) written for people with a fitting
/// unit and four significant digits: `0.0032` m → "3.2 mm", `2e11` Pa →
/// "200 GPa", `0.5236` rad → "30 deg". Falls back to SI base units.
pub fn pretty(value_si: f64, dim: Dim) -> String {
    // Candidate units per dimension, largest first: (text, scale).
    let candidates: &[(&str, f64)] = match dim {
        d if d == Dim::LENGTH => &[
            ("km", 1e3),
            ("m", 1.0),
            ("mm", 1e-3),
            ("um", 1e-6),
            ("nm", 1e-9),
        ],
        d if d == Dim::PRESSURE => &[("GPa", 1e9), ("MPa", 1e6), ("kPa", 1e3), ("Pa", 1.0)],
        d if d == Dim::FORCE => &[("kN", 1e3), ("N", 1.0), ("mN", 1e-3), ("uN", 1e-6)],
        d if d == Dim::MOMENT => &[("kN*m", 1e3), ("N*m", 1.0), ("N*mm", 1e-3), ("uN*m", 1e-6)],
        d if d == Dim::TIME => &[("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)],
        d if d == Dim::MASS => &[("kg", 1.0), ("g", 1e-3), ("mg", 1e-6)],
        d if d == Dim::ANGLE => &[("deg", PI / 180.0)],
        d if d == Dim::ANGULAR_VELOCITY => &[("rad/s", 1.0)],
        d if d == Dim::AREA => &[("m^2", 1.0), ("mm^2", 1e-6)],
        d if d == Dim::SECOND_MOMENT => &[("m^4", 1.0), ("mm^4", 1e-12)],
        d if d == Dim::DENSITY => &[("kg/m^3", 1.0)],
        d if d == Dim::FREQUENCY => &[("1/s", 1.0)],
        _ => &[],
    };
    if !value_si.is_finite() {
        let unit = candidates
            .first()
            .map_or_else(|| dim.si_unit(), |(u, _)| (*u).to_string());
        return format!("{value_si} {unit}");
    }
    let (unit, scale) = candidates
        .iter()
        .find(|(_, s)| {
            if value_si == 0.0 {
                (*s - 1.0).abs() < f64::EPSILON || candidates.len() == 1
            } else {
                value_si.abs() >= 0.9999 * s
            }
        })
        .or(candidates.last())
        .map_or_else(|| (dim.si_unit(), 1.0), |(u, s)| ((*u).to_string(), *s));
    let v = if value_si == 0.0 {
        0.0
    } else {
        value_si / scale
    };
    let number = sig4(v);
    if dim.is_dimensionless() {
        number
    } else {
        format!("{number} {unit}")
    }
}

/// `v` with at most four significant digits, no trailing zeros.
pub(super) fn sig4(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..=6).contains(&mag) {
        return format!("{v:.3e}");
    }
    let decimals = usize::try_from((3 - mag).max(0)).unwrap_or(0);
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Check that `unit` (written as `text`) has dimension `expected`.
pub fn expect_dim(unit: &Unit, text: &str, expected: Dim) -> Result<(), UnitError> {
    if unit.dim == expected {
        return Ok(());
    }
    let found = unit.dim.describe();
    let message = format!(
        "expected {}, found {found} (`{}`)",
        expected.describe(),
        text.trim()
    );
    let help = if expected == Dim::ANGLE && unit.dim == Dim::DIMENSIONLESS {
        "an angle needs a unit: write e.g. `30 deg` or `0.5 rad`".to_string()
    } else if expected == Dim::DIMENSIONLESS && unit.dim == Dim::ANGLE {
        "this is a pure number: write it without a unit".to_string()
    } else if expected == Dim::DIMENSIONLESS {
        "this is a pure number: write it without a unit (e.g. `0.3`)".to_string()
    } else if expected == Dim::FREQUENCY && unit.dim == Dim::ANGULAR_VELOCITY {
        "a rate is written in `1/s` or `Hz`; `rad/s` is an angular velocity".to_string()
    } else if expected == Dim::ANGULAR_VELOCITY && unit.dim == Dim::FREQUENCY {
        "an angular velocity is written in `rad/s`, `deg/s` or `rpm`; `1/s` and `Hz` are rates"
            .to_string()
    } else {
        match expected.example_unit() {
            Some(u) => format!("use a unit of {}, such as `{u}`", expected.describe()),
            None => format!("use a unit in {}", expected.si_unit()),
        }
    };
    Err(UnitError::new(message).with_help(help))
}
