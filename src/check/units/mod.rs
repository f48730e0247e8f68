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
//!
//! # Rooms
//!
//! [`Dim`] and its algebra are in `dimension`; the symbol, prefix, alias
//! and conversion tables in `table`; the grammar above in `parse`; and
//! [`Unit`], [`UnitError`], SI conversion and printing in `quantity`;
//! [`quantity`], which joins them (parse, check, convert), here.

mod dimension;
mod parse;
mod quantity;
mod table;
#[cfg(test)]
mod tests;

pub use dimension::Dim;
pub use parse::parse_unit;
pub use quantity::{expect_dim, from_si, missing_unit, pretty, to_si, Unit, UnitError};
pub use table::symbol_name;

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
