//! The unit table: symbols with their SI factors and dimensions, SI
//! prefixes, the names people write instead of a symbol and the non-SI
//! units with a conversion to suggest; identifier lookup, and the
//! suggestions for an identifier that is not a unit.
//!
//! Raises [`UnitError`]s for unknown identifiers, with a close symbol, a
//! segmentation (`kgm` → `kg*m`) or a conversion as help.

use super::dimension::Dim;
use super::quantity::UnitError;
use std::f64::consts::PI;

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
pub(super) struct Acc {
    pub(super) factor: f64,
    pub(super) exp10: i32,
    pub(super) dim: Dim,
}

impl Acc {
    pub(super) const ONE: Acc = Acc {
        factor: 1.0,
        exp10: 0,
        dim: Dim::DIMENSIONLESS,
    };
}

/// Look up one identifier (`kg`, `mm`, `GPa`, `deg`).
pub(super) fn lookup(ident: &str) -> Option<Acc> {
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

pub(super) fn levenshtein(a: &str, b: &str) -> usize {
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
pub(super) fn segment(ident: &str) -> Option<Vec<String>> {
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
pub(super) fn unknown_ident(ident: &str) -> UnitError {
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

/// The plain name of a unit symbol (`Pa` → "pascal"), if it is one.
pub fn symbol_name(symbol: &str) -> Option<&'static str> {
    SYMBOLS.iter().find(|s| s.text == symbol).map(|s| s.name)
}
