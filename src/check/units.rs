//! Units of measure: dimension algebra and unit text → SI scale factor.
//!
//! Stage: check (helper). Pure and span-free, in typst's `StrResult` style:
//! functions here return [`UnitError`] (plain message + optional help) and
//! the caller attaches the source span.
//!
//! # Dimensions
//!
//! A [`Dim`] is a vector of exponents over four base dimensions: length (m),
//! mass (kg), time (s) and **angle (rad)**. Angle is kept as its own base
//! dimension so that `30 deg` written where a length is expected (or `2 m`
//! where an angle is expected) is caught. The rule, applied strictly:
//!
//! - `rad`, `deg`, `rev` carry [`Dim::ANGLE`]; a property that wants an
//!   angle accepts [`Dim::ANGLE`] only (a bare number is *not* an angle);
//! - a dimensionless property (Poisson's ratio ν, shear factor κ) accepts
//!   [`Dim::DIMENSIONLESS`] only;
//! - `1/s` and `Hz` are [`Dim::FREQUENCY`] (also the dimension of a
//!   mass-proportional damping coefficient); `rad/s` and `rpm` are
//!   [`Dim::ANGULAR_VELOCITY`], a different dimension;
//! - `J` and `N*m` share [`Dim::MOMENT`] (moment, torque and energy have the
//!   same dimension; the angle does not appear in a torque).
//!
//! # Unit text
//!
//! ```text
//! unit    := product
//! product := power (('*' | '·') power)* ('/' power)?      (at most one '/')
//!          | power '/' power                               (after '/', no '*')
//! power   := atom ('^' int | '^(' int ')' | superscript digits)?
//! atom    := symbol | '1' | '(' product ')'
//! int     := ['+' | '-'] digits
//! ```
//!
//! A `/` divides by the single power that follows it; `kg/m*s` and `kg/m/s`
//! are rejected as ambiguous (write `kg/(m*s)` or `kg*s/m`). Whitespace around
//! operators is ignored. Symbols: `m`, `g`, `s`, `N`, `Pa`, `J`, `W`, `Hz`,
//! `rad` (all of which take an SI prefix `p n u µ μ m c d k M G T`), and
//! `min`, `h`, `deg` (or `°`), `rev`, `rpm` (no prefix). So `kg` is a
//! kilogram, `mm` a millimetre, `ms` a millisecond, `min` a minute and
//! `mN*m` a millinewton metre.

use std::f64::consts::PI;
use std::fmt;
use std::ops::{Div, Mul};

/// Physical dimension as exponents of length (m), mass (kg), time (s) and
/// angle (rad).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default)]
pub struct Dim {
    /// Exponent of length (metre).
    pub length: i8,
    /// Exponent of mass (kilogram).
    pub mass: i8,
    /// Exponent of time (second).
    pub time: i8,
    /// Exponent of plane angle (radian).
    pub angle: i8,
}

const fn dim(length: i8, mass: i8, time: i8, angle: i8) -> Dim {
    Dim {
        length,
        mass,
        time,
        angle,
    }
}

impl Dim {
    /// A pure number (ν, κ, ratios).
    pub const DIMENSIONLESS: Dim = dim(0, 0, 0, 0);
    /// Length, m.
    pub const LENGTH: Dim = dim(1, 0, 0, 0);
    /// Mass, kg.
    pub const MASS: Dim = dim(0, 1, 0, 0);
    /// Time, s.
    pub const TIME: Dim = dim(0, 0, 1, 0);
    /// Plane angle, rad.
    pub const ANGLE: Dim = dim(0, 0, 0, 1);
    /// Area, m².
    pub const AREA: Dim = dim(2, 0, 0, 0);
    /// Volume, m³.
    pub const VOLUME: Dim = dim(3, 0, 0, 0);
    /// Second moment of area, m⁴.
    pub const SECOND_MOMENT: Dim = dim(4, 0, 0, 0);
    /// Pressure, stress or elastic modulus, Pa = kg m⁻¹ s⁻².
    pub const PRESSURE: Dim = dim(-1, 1, -2, 0);
    /// Density, kg/m³.
    pub const DENSITY: Dim = dim(-3, 1, 0, 0);
    /// Force, N = kg m s⁻².
    pub const FORCE: Dim = dim(1, 1, -2, 0);
    /// Moment, torque or energy, N·m = J = kg m² s⁻² (J and N*m share it).
    pub const MOMENT: Dim = dim(2, 1, -2, 0);
    /// Power, W = J/s.
    pub const POWER: Dim = dim(2, 1, -3, 0);
    /// Frequency or rate, 1/s = Hz (also mass-proportional damping).
    pub const FREQUENCY: Dim = dim(0, 0, -1, 0);
    /// Angular velocity, rad/s.
    pub const ANGULAR_VELOCITY: Dim = dim(0, 0, -1, 1);
    /// Angular acceleration, rad/s².
    pub const ANGULAR_ACCELERATION: Dim = dim(0, 0, -2, 1);
    /// Velocity, m/s.
    pub const VELOCITY: Dim = dim(1, 0, -1, 0);
    /// Acceleration, m/s² (gravity).
    pub const ACCELERATION: Dim = dim(1, 0, -2, 0);
    /// Mass per unit length, kg/m.
    pub const MASS_PER_LENGTH: Dim = dim(-1, 1, 0, 0);
    /// Mass moment of inertia, kg·m².
    pub const MASS_MOMENT_OF_INERTIA: Dim = dim(2, 1, 0, 0);
    /// Translational stiffness or force per length, N/m = kg s⁻².
    pub const STIFFNESS: Dim = dim(0, 1, -2, 0);
    /// Rotational stiffness, N·m/rad.
    pub const ROTATIONAL_STIFFNESS: Dim = dim(2, 1, -2, -1);
    /// Bending stiffness EI, N·m².
    pub const BENDING_STIFFNESS: Dim = dim(3, 1, -2, 0);

    /// Named dimensions, with their description and an example unit.
    const NAMED: &'static [(Dim, &'static str, &'static str)] = &[
        (Dim::DIMENSIONLESS, "a dimensionless number", ""),
        (Dim::LENGTH, "a length", "mm"),
        (Dim::MASS, "a mass", "kg"),
        (Dim::TIME, "a time", "s"),
        (Dim::ANGLE, "an angle", "deg"),
        (Dim::AREA, "an area", "mm^2"),
        (Dim::VOLUME, "a volume", "m^3"),
        (Dim::SECOND_MOMENT, "a second moment of area", "mm^4"),
        (Dim::PRESSURE, "a pressure", "GPa"),
        (Dim::DENSITY, "a density", "kg/m^3"),
        (Dim::FORCE, "a force", "N"),
        (Dim::MOMENT, "a moment", "N*m"),
        (Dim::POWER, "a power", "W"),
        (Dim::FREQUENCY, "a frequency", "1/s"),
        (Dim::ANGULAR_VELOCITY, "an angular velocity", "rad/s"),
        (
            Dim::ANGULAR_ACCELERATION,
            "an angular acceleration",
            "rad/s^2",
        ),
        (Dim::VELOCITY, "a velocity", "m/s"),
        (Dim::ACCELERATION, "an acceleration", "m/s^2"),
        (Dim::MASS_PER_LENGTH, "a mass per length", "kg/m"),
        (
            Dim::MASS_MOMENT_OF_INERTIA,
            "a mass moment of inertia",
            "kg*m^2",
        ),
        (Dim::STIFFNESS, "a stiffness", "N/m"),
        (
            Dim::ROTATIONAL_STIFFNESS,
            "a rotational stiffness",
            "N*m/rad",
        ),
        (Dim::BENDING_STIFFNESS, "a bending stiffness", "N*m^2"),
    ];

    /// `self` raised to the integer power `n` (exponents saturate at ±127).
    pub fn powi(self, n: i8) -> Dim {
        dim(
            self.length.saturating_mul(n),
            self.mass.saturating_mul(n),
            self.time.saturating_mul(n),
            self.angle.saturating_mul(n),
        )
    }

    /// Product, or `None` if an exponent leaves the `i8` range.
    pub fn checked_mul(self, other: Dim) -> Option<Dim> {
        Some(dim(
            self.length.checked_add(other.length)?,
            self.mass.checked_add(other.mass)?,
            self.time.checked_add(other.time)?,
            self.angle.checked_add(other.angle)?,
        ))
    }

    /// Quotient, or `None` if an exponent leaves the `i8` range.
    pub fn checked_div(self, other: Dim) -> Option<Dim> {
        Some(dim(
            self.length.checked_sub(other.length)?,
            self.mass.checked_sub(other.mass)?,
            self.time.checked_sub(other.time)?,
            self.angle.checked_sub(other.angle)?,
        ))
    }

    /// Integer power, or `None` if an exponent leaves the `i8` range.
    pub fn checked_powi(self, n: i8) -> Option<Dim> {
        Some(dim(
            self.length.checked_mul(n)?,
            self.mass.checked_mul(n)?,
            self.time.checked_mul(n)?,
            self.angle.checked_mul(n)?,
        ))
    }

    /// Whether this is [`Dim::DIMENSIONLESS`].
    pub fn is_dimensionless(self) -> bool {
        self == Dim::DIMENSIONLESS
    }

    /// Plain-words name with an article, e.g. "a pressure", "an angle";
    /// for compounds without a name, "a quantity in kg*m/s^3".
    pub fn describe(&self) -> String {
        match Dim::NAMED.iter().find(|(d, _, _)| d == self) {
            Some((_, name, _)) => (*name).to_string(),
            None => format!("a quantity in {}", self.si_unit()),
        }
    }

    /// A typical unit to write for this dimension (e.g. `GPa` for a
    /// pressure), if it has a name; `None` for compounds and pure numbers.
    pub fn example_unit(&self) -> Option<&'static str> {
        Dim::NAMED
            .iter()
            .find(|(d, _, _)| d == self)
            .map(|(_, _, u)| *u)
            .filter(|u| !u.is_empty())
    }

    /// The coherent SI unit of this dimension in base symbols, written in
    /// the syntax [`parse_unit`] reads: `kg/m^3`, `kg*m^2/s^2`, `1/s`,
    /// `rad/s`; `1` for a pure number.
    pub fn si_unit(&self) -> String {
        let parts = [
            ("kg", self.mass),
            ("m", self.length),
            ("s", self.time),
            ("rad", self.angle),
        ];
        let fmt_side = |positive: bool| -> Vec<String> {
            parts
                .iter()
                .filter(|(_, e)| if positive { *e > 0 } else { *e < 0 })
                .map(|(sym, e)| {
                    let e = e.unsigned_abs();
                    if e == 1 {
                        (*sym).to_string()
                    } else {
                        format!("{sym}^{e}")
                    }
                })
                .collect()
        };
        let num = fmt_side(true);
        let den = fmt_side(false);
        let num_text = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        match den.len() {
            0 => num_text,
            1 => format!("{num_text}/{}", den[0]),
            _ => format!("{num_text}/({})", den.join("*")),
        }
    }
}

impl Mul for Dim {
    type Output = Dim;
    /// Product of dimensions (exponents add; saturate at ±127).
    fn mul(self, rhs: Dim) -> Dim {
        dim(
            self.length.saturating_add(rhs.length),
            self.mass.saturating_add(rhs.mass),
            self.time.saturating_add(rhs.time),
            self.angle.saturating_add(rhs.angle),
        )
    }
}

impl Div for Dim {
    type Output = Dim;
    /// Quotient of dimensions (exponents subtract; saturate at ±127).
    fn div(self, rhs: Dim) -> Dim {
        dim(
            self.length.saturating_sub(rhs.length),
            self.mass.saturating_sub(rhs.mass),
            self.time.saturating_sub(rhs.time),
            self.angle.saturating_sub(rhs.angle),
        )
    }
}

impl fmt::Display for Dim {
    /// Same as [`Dim::describe`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe())
    }
}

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
    fn new(message: impl Into<String>) -> Self {
        UnitError {
            message: message.into(),
            help: None,
        }
    }

    fn with_help(mut self, help: impl Into<String>) -> Self {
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
fn integer_reciprocal(scale: f64) -> Option<f64> {
    if !(scale > 0.0 && scale < 1.0) {
        return None;
    }
    let r = 1.0 / scale;
    let n = r.round();
    (n <= 9_007_199_254_740_992.0 && (r - n).abs() <= 1e-12 * n).then_some(n)
}

/// Parse `text` as a unit and check that it has dimension `expected`;
/// returns `value` converted to SI.
///
/// Empty (or blank) `text` means the number was written without a unit:
/// fine for a dimensionless `expected`, otherwise a "missing unit" error.
/// The error for a wrong dimension reads "expected a pressure, found a
/// length (`mm`)" with a help naming a typical unit.
pub fn quantity(value: f64, text: &str, expected: Dim) -> Result<f64, UnitError> {
    if text.trim().is_empty() {
        if expected.is_dimensionless() {
            return Ok(value);
        }
        return Err(missing_unit(value, expected));
    }
    let unit = parse_unit(text)?;
    expect_dim(&unit, text, expected)?;
    Ok(to_si(value, &unit))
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
fn sig4(v: f64) -> String {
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

// ---------------------------------------------------------------------------
// Symbols and prefixes

struct Symbol {
    text: &'static str,
    name: &'static str,
    factor: f64,
    exp10: i32,
    dim: Dim,
    prefixable: bool,
}

const fn sym(
    text: &'static str,
    name: &'static str,
    factor: f64,
    exp10: i32,
    dim: Dim,
    prefixable: bool,
) -> Symbol {
    Symbol {
        text,
        name,
        factor,
        exp10,
        dim,
        prefixable,
    }
}

const SYMBOLS: &[Symbol] = &[
    sym("m", "metre", 1.0, 0, Dim::LENGTH, true),
    sym("g", "gram", 1.0, -3, Dim::MASS, true),
    sym("s", "second", 1.0, 0, Dim::TIME, true),
    sym("N", "newton", 1.0, 0, Dim::FORCE, true),
    sym("Pa", "pascal", 1.0, 0, Dim::PRESSURE, true),
    sym("J", "joule", 1.0, 0, Dim::MOMENT, true),
    sym("W", "watt", 1.0, 0, Dim::POWER, true),
    sym("Hz", "hertz", 1.0, 0, Dim::FREQUENCY, true),
    sym("rad", "radian", 1.0, 0, Dim::ANGLE, true),
    sym("min", "minute", 60.0, 0, Dim::TIME, false),
    sym("h", "hour", 3600.0, 0, Dim::TIME, false),
    sym("deg", "degree", PI / 180.0, 0, Dim::ANGLE, false),
    sym("°", "degree", PI / 180.0, 0, Dim::ANGLE, false),
    sym("rev", "revolution", 2.0 * PI, 0, Dim::ANGLE, false),
    sym(
        "rpm",
        "revolution per minute",
        2.0 * PI / 60.0,
        0,
        Dim::ANGULAR_VELOCITY,
        false,
    ),
];

/// SI prefixes (text, power of ten). `u`, `µ` (micro sign) and `μ` (Greek
/// mu) all mean micro.
const PREFIXES: &[(&str, i32)] = &[
    ("p", -12),
    ("n", -9),
    ("u", -6),
    ("µ", -6),
    ("μ", -6),
    ("m", -3),
    ("c", -2),
    ("d", -1),
    ("k", 3),
    ("M", 6),
    ("G", 9),
    ("T", 12),
];

/// Names people write instead of a symbol, with the symbol to suggest.
const ALIASES: &[(&str, &str)] = &[
    ("sec", "s"),
    ("secs", "s"),
    ("second", "s"),
    ("seconds", "s"),
    ("hr", "h"),
    ("hrs", "h"),
    ("hour", "h"),
    ("hours", "h"),
    ("mins", "min"),
    ("minute", "min"),
    ("minutes", "min"),
    ("degree", "deg"),
    ("degrees", "deg"),
    ("degs", "deg"),
    ("radian", "rad"),
    ("radians", "rad"),
    ("rads", "rad"),
    ("meter", "m"),
    ("meters", "m"),
    ("metre", "m"),
    ("metres", "m"),
    ("gram", "g"),
    ("grams", "g"),
    ("kilogram", "kg"),
    ("kilograms", "kg"),
    ("newton", "N"),
    ("newtons", "N"),
    ("pascal", "Pa"),
    ("hertz", "Hz"),
    ("joule", "J"),
    ("watt", "W"),
    ("revs", "rev"),
    ("kgs", "kg"),
];

/// Non-SI units with the conversion to suggest.
const FOREIGN: &[(&str, &str)] = &[
    ("psi", "1 psi = 6.894757 kPa"),
    ("ksi", "1 ksi = 6.894757 MPa"),
    ("in", "1 in = 25.4 mm"),
    ("inch", "1 in = 25.4 mm"),
    ("ft", "1 ft = 0.3048 m"),
    ("lb", "1 lb = 0.45359237 kg"),
    ("lbm", "1 lb = 0.45359237 kg"),
    ("lbf", "1 lbf = 4.448222 N"),
    ("kgf", "1 kgf = 9.80665 N"),
    ("bar", "1 bar = 100 kPa"),
    ("mbar", "1 mbar = 100 Pa"),
    ("atm", "1 atm = 101.325 kPa"),
    ("l", "1 l = 1e-3 m^3"),
    ("L", "1 L = 1e-3 m^3"),
    (
        "t",
        "1 t (tonne) = 1000 kg; `t` is the time variable in expressions",
    ),
    ("cal", "1 cal = 4.184 J"),
    ("dyn", "1 dyn = 1e-5 N"),
];

/// Value of a parsed unit while parsing: `factor · 10^exp10` to SI.
#[derive(Clone, Copy, Debug)]
struct Acc {
    factor: f64,
    exp10: i32,
    dim: Dim,
}

impl Acc {
    const ONE: Acc = Acc {
        factor: 1.0,
        exp10: 0,
        dim: Dim::DIMENSIONLESS,
    };
}

/// Look up one identifier (`kg`, `mm`, `GPa`, `deg`).
fn lookup(ident: &str) -> Option<Acc> {
    if let Some(s) = SYMBOLS.iter().find(|s| s.text == ident) {
        return Some(Acc {
            factor: s.factor,
            exp10: s.exp10,
            dim: s.dim,
        });
    }
    for (p, e) in PREFIXES {
        if let Some(rest) = ident.strip_prefix(p) {
            if let Some(s) = SYMBOLS.iter().find(|s| s.prefixable && s.text == rest) {
                return Some(Acc {
                    factor: s.factor,
                    exp10: s.exp10 + e,
                    dim: s.dim,
                });
            }
        }
    }
    None
}

/// Every valid identifier (ASCII prefixes only), for suggestions.
fn valid_idents() -> Vec<String> {
    let mut out: Vec<String> = SYMBOLS.iter().map(|s| s.text.to_string()).collect();
    for (p, _) in PREFIXES {
        if !p.is_ascii() {
            continue;
        }
        for s in SYMBOLS.iter().filter(|s| s.prefixable) {
            out.push(format!("{p}{}", s.text));
        }
    }
    out
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != *cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Split `ident` into two or more valid identifiers (`kgm` → `kg*m`).
fn segment(ident: &str) -> Option<Vec<String>> {
    fn go(rest: &str, out: &mut Vec<String>, depth: usize) -> bool {
        if rest.is_empty() {
            return true;
        }
        if depth > 6 {
            return false;
        }
        // Longest first.
        let ends: Vec<usize> = rest.char_indices().map(|(i, c)| i + c.len_utf8()).collect();
        for &end in ends.iter().rev() {
            let head = &rest[..end];
            if lookup(head).is_some() {
                out.push(head.to_string());
                if go(&rest[end..], out, depth + 1) {
                    return true;
                }
                out.pop();
            }
        }
        false
    }
    let mut out = Vec::new();
    (go(ident, &mut out, 0) && out.len() >= 2).then_some(out)
}

/// The error for an identifier that is not a unit, with a suggestion.
fn unknown_ident(ident: &str) -> UnitError {
    let err = UnitError::new(format!("unknown unit `{ident}`"));
    if let Some((_, s)) = ALIASES.iter().find(|(a, _)| *a == ident) {
        return err.with_help(format!("did you mean `{s}`?"));
    }
    if let Some((_, conv)) = FOREIGN.iter().find(|(a, _)| *a == ident) {
        return err.with_help(format!("cmech takes SI units only; {conv}"));
    }
    let valid = valid_idents();
    let mut candidates: Vec<String> = Vec::new();
    // Two symbols run together: `kgm` → `kg*m`, `Nm` → `N*m`.
    if let Some(parts) = segment(ident) {
        candidates.push(parts.join("*"));
    }
    // Same letters, wrong case: `Gpa` → `GPa`, `KN` → `kN`.
    let mut by_case: Vec<(usize, &String)> = valid
        .iter()
        .filter(|v| v.eq_ignore_ascii_case(ident) && v.as_str() != ident)
        .map(|v| {
            (
                v.chars().zip(ident.chars()).filter(|(a, b)| a != b).count(),
                v,
            )
        })
        .collect();
    by_case.sort();
    candidates.extend(by_case.into_iter().map(|(_, v)| v.clone()));
    if !candidates.is_empty() {
        let names: Vec<String> = candidates.iter().map(|v| format!("`{v}`")).collect();
        let mut help = format!("did you mean {}?", names.join(" or "));
        if candidates[0].contains('*') {
            help.push_str(" (write products with `*`)");
        }
        return err.with_help(help);
    }
    if ident.chars().count() >= 2 {
        let mut close: Vec<&String> = valid
            .iter()
            .filter(|v| levenshtein(v, ident) == 1)
            .collect();
        close.sort();
        close.truncate(3);
        if !close.is_empty() {
            let names: Vec<String> = close.iter().map(|v| format!("`{v}`")).collect();
            return err.with_help(format!("did you mean {}?", names.join(" or ")));
        }
    }
    err.with_help(
        "known units: m, g, s, N, Pa, J, W, Hz, rad (with prefixes p n u m c d k M G T), \
         min, h, deg, rev, rpm",
    )
}

// ---------------------------------------------------------------------------
// Parser

/// Deepest parenthesis nesting accepted (guards the recursion).
const MAX_DEPTH: usize = 16;
/// Largest exponent magnitude accepted after `^`.
const MAX_EXPONENT: i32 = 12;

struct Parser<'a> {
    text: &'a str,
    pos: usize,
}

fn is_ident_char(c: char) -> bool {
    c.is_alphabetic() || c == '°'
}

fn superscript_digit(c: char) -> Option<i32> {
    Some(match c {
        '⁰' => 0,
        '¹' => 1,
        '²' => 2,
        '³' => 3,
        '⁴' => 4,
        '⁵' => 5,
        '⁶' => 6,
        '⁷' => 7,
        '⁸' => 8,
        '⁹' => 9,
        _ => return None,
    })
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<char> {
        self.text[self.pos..].chars().next()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        Some(c)
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.bump();
        }
    }

    /// `product := power (('*'|'·') power)* ('/' power)?`
    fn product(&mut self, depth: usize) -> Result<Acc, UnitError> {
        let mut acc = self.power(depth)?;
        let mut divided = false;
        loop {
            self.skip_ws();
            match self.peek() {
                Some('*' | '·') => {
                    self.bump();
                    if divided {
                        return Err(ambiguous(self.text));
                    }
                    let rhs = self.power(depth)?;
                    acc = combine(acc, rhs, false)?;
                }
                Some('/') => {
                    self.bump();
                    if divided {
                        return Err(ambiguous(self.text));
                    }
                    divided = true;
                    let rhs = self.power(depth)?;
                    acc = combine(acc, rhs, true)?;
                }
                _ => return Ok(acc),
            }
        }
    }

    /// `power := atom ('^' int | superscripts)?`
    fn power(&mut self, depth: usize) -> Result<Acc, UnitError> {
        let base = self.atom(depth)?;
        self.skip_ws();
        let exp = match self.peek() {
            Some('^') => {
                self.bump();
                self.skip_ws();
                Some(self.exponent()?)
            }
            Some(c) if c == '⁻' || superscript_digit(c).is_some() => Some(self.superscript()?),
            _ => None,
        };
        match exp {
            None => Ok(base),
            Some(n) => raise(base, n),
        }
    }

    fn exponent(&mut self) -> Result<i32, UnitError> {
        let paren = self.peek() == Some('(');
        if paren {
            self.bump();
            self.skip_ws();
        }
        let mut sign = 1;
        match self.peek() {
            Some('-' | '−') => {
                self.bump();
                sign = -1;
            }
            Some('+') => {
                self.bump();
            }
            _ => {}
        }
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.bump();
        }
        let digits = &self.text[start..self.pos];
        if digits.is_empty() {
            let found = match self.peek() {
                Some(c) => format!("`{c}`"),
                None => "the end".to_string(),
            };
            return Err(UnitError::new(format!(
                "expected a whole-number exponent after `^`, found {found}"
            ))
            .with_help("write powers as `m^4` or `s^-2`"));
        }
        let n = digits
            .parse::<i32>()
            .ok()
            .filter(|n| *n <= MAX_EXPONENT)
            .ok_or_else(|| {
                UnitError::new(format!("exponent `{digits}` is too large"))
                    .with_help(format!("unit exponents go up to {MAX_EXPONENT}"))
            })?;
        if paren {
            self.skip_ws();
            if self.bump() != Some(')') {
                return Err(UnitError::new("expected `)` after the exponent")
                    .with_help("write e.g. `m^(-2)` or `m^-2`"));
            }
        }
        Ok(sign * n)
    }

    fn superscript(&mut self) -> Result<i32, UnitError> {
        let mut sign = 1;
        if self.peek() == Some('⁻') {
            self.bump();
            sign = -1;
        }
        let mut n: i32 = 0;
        let mut any = false;
        while let Some(d) = self.peek().and_then(superscript_digit) {
            self.bump();
            any = true;
            n = n.saturating_mul(10).saturating_add(d);
        }
        if !any {
            return Err(UnitError::new("expected a superscript digit after `⁻`")
                .with_help("write e.g. `s⁻¹` or `s^-1`"));
        }
        if n > MAX_EXPONENT {
            return Err(UnitError::new(format!("exponent {n} is too large"))
                .with_help(format!("unit exponents go up to {MAX_EXPONENT}")));
        }
        Ok(sign * n)
    }

    /// `atom := ident | '1' | '(' product ')'`
    fn atom(&mut self, depth: usize) -> Result<Acc, UnitError> {
        self.skip_ws();
        let Some(c) = self.peek() else {
            return Err(UnitError::new(format!(
                "unit `{}` ends where a unit symbol is expected",
                self.text.trim()
            ))
            .with_help("complete the unit, e.g. `N*m` or `kg/m^3`"));
        };
        if c == '(' {
            if depth >= MAX_DEPTH {
                return Err(UnitError::new("too many nested parentheses in unit")
                    .with_help(format!("units nest at most {MAX_DEPTH} parentheses deep")));
            }
            self.bump();
            let inner = self.product(depth + 1)?;
            self.skip_ws();
            if self.bump() != Some(')') {
                return Err(
                    UnitError::new(format!("unclosed `(` in unit `{}`", self.text.trim()))
                        .with_help("add the missing `)`"),
                );
            }
            return Ok(inner);
        }
        if c.is_ascii_digit() || c == '.' {
            let start = self.pos;
            while self.peek().is_some_and(|c| c.is_ascii_digit() || c == '.') {
                self.bump();
            }
            let num = &self.text[start..self.pos];
            if num == "1" {
                return Ok(Acc::ONE);
            }
            return Err(
                UnitError::new(format!("a number (`{num}`) cannot appear inside a unit"))
                    .with_help("only `1` may appear, as in `1/s`; put factors in the value"),
            );
        }
        if is_ident_char(c) {
            let start = self.pos;
            while self.peek().is_some_and(is_ident_char) {
                self.bump();
            }
            let ident = &self.text[start..self.pos];
            return lookup(ident).ok_or_else(|| unknown_ident(ident));
        }
        let help = match c {
            '.' => "write products with `*`, e.g. `N*m`",
            '-' => "write negative powers with `^`, e.g. `s^-1`, or use `/`",
            _ => "units are symbols such as `mm`, `GPa`, `kg/m^3`, `N*m`",
        };
        Err(UnitError::new(format!("unexpected `{c}` in unit")).with_help(help))
    }
}

fn ambiguous(text: &str) -> UnitError {
    UnitError::new(format!(
        "unit `{}` is ambiguous: a `/` may only be followed by one factor",
        text.trim()
    ))
    .with_help("use parentheses, e.g. `kg/(m*s)`, or move factors before the `/`")
}

fn out_of_range() -> UnitError {
    UnitError::new("unit is out of range (its exponents or scale are too large)")
        .with_help("write the unit with smaller powers, e.g. `mm^4`")
}

fn combine(a: Acc, b: Acc, divide: bool) -> Result<Acc, UnitError> {
    let (factor, exp10, dim) = if divide {
        (
            a.factor / b.factor,
            a.exp10.checked_sub(b.exp10),
            a.dim.checked_div(b.dim),
        )
    } else {
        (
            a.factor * b.factor,
            a.exp10.checked_add(b.exp10),
            a.dim.checked_mul(b.dim),
        )
    };
    match (exp10, dim) {
        (Some(exp10), Some(dim)) if factor.is_finite() && factor > 0.0 => {
            Ok(Acc { factor, exp10, dim })
        }
        _ => Err(out_of_range()),
    }
}

fn raise(a: Acc, n: i32) -> Result<Acc, UnitError> {
    let n8 = i8::try_from(n).map_err(|_| out_of_range())?;
    let dim = a.dim.checked_powi(n8).ok_or_else(out_of_range)?;
    let exp10 = a.exp10.checked_mul(n).ok_or_else(out_of_range)?;
    let factor = a.factor.powi(n);
    if !(factor.is_finite() && factor > 0.0) {
        return Err(out_of_range());
    }
    Ok(Acc { factor, exp10, dim })
}

/// Parse unit text such as `GPa`, `kg/m^3`, `N*m/s`, `m^4`, `1/s`, `deg`.
///
/// Unknown symbols are reported with a suggestion (`Gpa` → `GPa`, `kgm` →
/// `kg*m`). See the module docs for the grammar. Never panics.
pub fn parse_unit(text: &str) -> Result<Unit, UnitError> {
    if text.trim().is_empty() {
        return Err(
            UnitError::new("empty unit").with_help("write a unit such as `mm`, `GPa` or `kg/m^3`")
        );
    }
    let mut p = Parser { text, pos: 0 };
    let acc = p.product(0)?;
    p.skip_ws();
    if let Some(c) = p.peek() {
        let help = if c == ')' {
            "remove the extra `)`"
        } else if is_ident_char(c) || c == '(' || c == '.' {
            "write products with `*`, e.g. `N*m`"
        } else {
            "units are symbols such as `mm`, `GPa`, `kg/m^3`, `N*m`"
        };
        return Err(
            UnitError::new(format!("unexpected `{c}` in unit `{}`", text.trim())).with_help(help),
        );
    }
    let pow10: f64 = format!("1e{}", acc.exp10)
        .parse()
        .map_err(|_| out_of_range())?;
    let scale = acc.factor * pow10;
    if !(scale.is_finite() && scale > 0.0) {
        return Err(out_of_range());
    }
    Ok(Unit {
        scale,
        dim: acc.dim,
    })
}

/// The plain name of a unit symbol (`Pa` → "pascal"), if it is one.
pub fn symbol_name(symbol: &str) -> Option<&'static str> {
    SYMBOLS.iter().find(|s| s.text == symbol).map(|s| s.name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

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
}
