//! Unit text parsing: the grammar of the module docs (products, one `/`,
//! powers with `^n`, `^(n)` or superscripts, parentheses) evaluated to a
//! [`Unit`].
//!
//! Raises [`UnitError`]s for ambiguous division (`kg/m*s`), unbalanced
//! parentheses, bad exponents, too deep nesting, out-of-range scales and
//! (through the table) unknown identifiers. Never panics.

use super::quantity::{Unit, UnitError};
use super::table::{lookup, unknown_ident, Acc};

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
