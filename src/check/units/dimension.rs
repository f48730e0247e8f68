//! Dimension algebra: [`Dim`], a vector of exponents over length, mass,
//! time and angle, its named dimensions (with the words and example units
//! used in messages), products, quotients and powers. Raises nothing: the
//! checked operations return `None` on exponent overflow.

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

pub(super) const fn dim(length: i8, mass: i8, time: i8, angle: i8) -> Dim {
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
    pub(super) const NAMED: &'static [(Dim, &'static str, &'static str)] = &[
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

    /// The same dimension with the radian counted as the pure number it
    /// is in SI (rad/s → 1/s).
    pub fn without_angle(self) -> Dim {
        Dim { angle: 0, ..self }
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
