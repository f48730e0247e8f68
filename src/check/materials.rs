//! Material libraries: the built-in `materials/library.yaml` and user YAML
//! files with the same layout.
//!
//! Stage: check (helper). No file I/O: the caller hands in the YAML text.
//! Errors carry a byte offset into that text (the caller turns it into a
//! span). Parsed with `serde-saphyr` (serde_yaml is archived upstream).
//!
//! # Layout
//!
//! ```yaml
//! # one top-level key per material; values carry units as strings
//! structural_steel:
//!   E: 200 GPa          # Young's modulus, a pressure (required)
//!   nu: 0.30            # Poisson's ratio, a pure number (or give G)
//!   G: 77 GPa           # shear modulus, a pressure (or give nu)
//!   rho: 7850 kg/m^3    # density (required)
//!   source: "where the value comes from"   # required
//!   note: "caveats"     # optional
//! ```
//!
//! Names are identifiers (`[A-Za-z_][A-Za-z0-9_]*`) so a `.mech` file can
//! name them. At least one of `G`, `nu` is required; if both are given they
//! must imply a Poisson's ratio in (−1, 0.5) through G = E / (2(1 + ν)).

use crate::check::units::{self, Dim};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use serde_saphyr::Spanned;
use std::fmt;

/// One material, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialSpec {
    /// Name as written in the library (an identifier).
    pub name: String,
    /// Young's modulus E, Pa (> 0).
    pub youngs_modulus: f64,
    /// Shear modulus G, Pa (> 0), if given.
    pub shear_modulus: Option<f64>,
    /// Poisson's ratio ν, dimensionless, in (−1, 0.5), if given.
    pub poisson_ratio: Option<f64>,
    /// Density ρ, kg/m³ (> 0).
    pub density: f64,
    /// Where the values come from (handbook, datasheet).
    pub source: String,
    /// Caveats (anisotropy, temperature, processing), if any.
    pub note: Option<String>,
}

/// A property of a material that is out of range.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MaterialProblem {
    /// The property's key: `"E"`, `"G"`, `"nu"` or `"rho"`.
    pub property: &'static str,
    /// What is wrong, in plain words.
    pub message: String,
    /// How to fix it, if there is advice.
    pub help: Option<String>,
}

/// Keys of a library entry with a unit, and the dimension each must have.
pub const PROPERTIES: &[(&str, Dim)] = &[
    ("E", Dim::PRESSURE),
    ("G", Dim::PRESSURE),
    ("nu", Dim::DIMENSIONLESS),
    ("rho", Dim::DENSITY),
];

impl MaterialSpec {
    /// Shear modulus G in Pa: as given, else E / (2(1 + ν)).
    ///
    /// For an invalid spec with neither G nor ν, assumes ν = 0.3.
    pub fn shear(&self) -> f64 {
        match (self.shear_modulus, self.poisson_ratio) {
            (Some(g), _) => g,
            (None, Some(nu)) => self.youngs_modulus / (2.0 * (1.0 + nu)),
            (None, None) => self.youngs_modulus / 2.6,
        }
    }

    /// Poisson's ratio ν: as given, else E / (2G) − 1.
    ///
    /// For an invalid spec with neither G nor ν, returns 0.3.
    pub fn poisson(&self) -> f64 {
        match (self.poisson_ratio, self.shear_modulus) {
            (Some(nu), _) => nu,
            (None, Some(g)) => self.youngs_modulus / (2.0 * g) - 1.0,
            (None, None) => 0.3,
        }
    }

    /// Every range problem: E > 0, ρ > 0, G > 0, ν ∈ (−1, 0.5), at least one
    /// of G and ν, and (if both) E, G, ν consistent within 2 %.
    pub fn validate(&self) -> Result<(), Vec<MaterialProblem>> {
        let mut out = Vec::new();
        let mut push = |property, message: String, help: Option<&str>| {
            out.push(MaterialProblem {
                property,
                message,
                help: help.map(str::to_string),
            });
        };
        let e = self.youngs_modulus;
        if !(e.is_finite() && e > 0.0) {
            push(
                "E",
                format!("Young's modulus must be positive, found {e} Pa"),
                Some("typical values: steel 200 GPa, aluminium 69 GPa, PLA 3.5 GPa"),
            );
        }
        let rho = self.density;
        if !(rho.is_finite() && rho > 0.0) {
            push(
                "rho",
                format!("density must be positive, found {rho} kg/m^3"),
                Some("typical values: steel 7850 kg/m^3, PLA 1240 kg/m^3"),
            );
        }
        if let Some(g) = self.shear_modulus {
            if !(g.is_finite() && g > 0.0) {
                push(
                    "G",
                    format!("shear modulus must be positive, found {g} Pa"),
                    None,
                );
            }
        }
        if let Some(nu) = self.poisson_ratio {
            if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
                push(
                    "nu",
                    format!("Poisson's ratio must lie in (-1, 0.5), found {nu}"),
                    Some("typical values: metals 0.3, polymers 0.35-0.45"),
                );
            }
        }
        match (self.shear_modulus, self.poisson_ratio) {
            (None, None) => push(
                "G",
                "give the shear modulus `G` or Poisson's ratio `nu`".to_string(),
                Some("for most metals nu = 0.3 is a fair first guess"),
            ),
            (Some(g), Some(nu)) if e > 0.0 && g > 0.0 && nu > -1.0 && nu < 0.5 => {
                let implied = e / (2.0 * (1.0 + nu));
                if ((g - implied) / implied).abs() > 0.02 {
                    push(
                        "G",
                        format!(
                            "G = {:.4e} Pa disagrees with E/(2(1+nu)) = {:.4e} Pa by more than 2 %",
                            g, implied
                        ),
                        Some("give only one of `G` and `nu`"),
                    );
                }
            }
            (Some(g), None) if e > 0.0 && g > 0.0 => {
                let nu = e / (2.0 * g) - 1.0;
                if !(nu > -1.0 && nu < 0.5) {
                    push(
                        "G",
                        format!(
                            "E and G imply Poisson's ratio {nu:.3}, outside (-1, 0.5) \
                             (an isotropic material needs E/3 < G)"
                        ),
                        None,
                    );
                }
            }
            _ => {}
        }
        if out.is_empty() {
            Ok(())
        } else {
            Err(out)
        }
    }
}

/// A problem in a material library's YAML text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LibraryError {
    /// What is wrong, in plain words.
    pub message: String,
    /// Byte offset into the YAML text where the problem is, if known.
    pub offset: Option<usize>,
    /// Length in bytes of the offending text at `offset` (0 if unknown).
    pub len: usize,
    /// How to fix it, if there is advice.
    pub help: Option<String>,
}

impl fmt::Display for LibraryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LibraryError {}

/// The built-in library text (`materials/library.yaml`).
pub const BUILTIN_YAML: &str = include_str!("../../materials/library.yaml");

/// The built-in material library, in file order.
pub fn builtin() -> Result<Vec<MaterialSpec>, LibraryError> {
    parse_library(BUILTIN_YAML)
}

/// Parse a material library (YAML text, layout in the module docs).
///
/// Stops at the first problem (YAML errors cannot be recovered from, and a
/// library is small); the error points at the offending value.
pub fn parse_library(text: &str) -> Result<Vec<MaterialSpec>, LibraryError> {
    if text.trim().is_empty()
        || text
            .lines()
            .all(|l| l.trim().is_empty() || l.trim_start().starts_with('#'))
    {
        return Ok(Vec::new());
    }
    let raw: RawLibrary = serde_saphyr::from_str(text).map_err(|e| yaml_error(text, e))?;
    let mut out = Vec::with_capacity(raw.0.len());
    for (key, entry) in raw.0 {
        out.push(convert(text, key, entry)?);
    }
    Ok(out)
}

/// Byte offset and length of a saphyr span in `text`: its byte info when
/// present, else its character offset converted to bytes.
fn byte_range(text: &str, span: serde_saphyr::Span) -> Option<(usize, usize)> {
    if let (Some(o), Some(n)) = (span.byte_offset(), span.byte_len()) {
        let o = usize::try_from(o).ok()?;
        let n = usize::try_from(n).ok()?;
        if o.checked_add(n)? <= text.len() && text.is_char_boundary(o) {
            return Some((o, n));
        }
    }
    let chars = usize::try_from(span.offset()).ok()?;
    let len = usize::try_from(span.len()).ok()?;
    let mut it = text
        .char_indices()
        .map(|(i, _)| i)
        .chain(std::iter::once(text.len()));
    let start = it.nth(chars)?;
    let end = if len == 0 {
        start
    } else {
        it.nth(len - 1).unwrap_or(text.len())
    };
    Some((start, end - start))
}

const FIELDS: &[&str] = &["E", "G", "nu", "rho", "source", "note"];

fn yaml_error(text: &str, err: serde_saphyr::Error) -> LibraryError {
    let (offset, len) = err
        .location()
        .and_then(|l| byte_range(text, l.span()))
        .map_or((None, 0), |(o, n)| (Some(o), n));
    let raw = plain_message(&err);
    let layout = "each material is `name:` followed by indented `E:`, `nu:` or `G:`, `rho:` \
                  and `source:` lines";
    let (message, help) = if let Some(key) = raw.strip_prefix("duplicate mapping key: ") {
        let key = key.split(',').next().unwrap_or(key).trim();
        (
            format!("`{key}` is given twice"),
            "keep only one of them".to_string(),
        )
    } else if let Some(rest) = raw.strip_prefix("unknown field `") {
        let field = rest.split('`').next().unwrap_or("");
        let close = FIELDS
            .iter()
            .filter(|f| levenshtein(&f.to_lowercase(), &field.to_lowercase()) <= 2)
            .min_by_key(|f| levenshtein(&f.to_lowercase(), &field.to_lowercase()));
        (
            format!("unknown property `{field}`"),
            match close {
                Some(f) => format!("did you mean `{f}`?"),
                None => format!("a material has the properties {}", FIELDS.join(", ")),
            },
        )
    } else if raw.contains("untagged enum Scalar") {
        (
            "expected a number with a unit here".to_string(),
            "write e.g. `E: 200 GPa`, `nu: 0.3` or `rho: 7850 kg/m^3`".to_string(),
        )
    } else if raw.contains("expected string") {
        (
            "expected text here".to_string(),
            "write e.g. `source: \"ASM Handbook Vol. 1\"`".to_string(),
        )
    } else if raw.contains("expected mapping") {
        ("expected a mapping here".to_string(), layout.to_string())
    } else {
        (
            format!("invalid material library: {raw}"),
            layout.to_string(),
        )
    };
    LibraryError {
        message,
        offset,
        len,
        help: Some(help),
    }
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

/// The first line of the error's text without saphyr's snippet or position.
fn plain_message(err: &serde_saphyr::Error) -> String {
    let text = err.without_snippet().to_string();
    let first = text.lines().next().unwrap_or("").trim().to_string();
    // Drop a trailing " at line X, column Y" if present.
    match first.rfind(" at line ") {
        Some(i) => first[..i].to_string(),
        None => first,
    }
}

/// A YAML scalar: a number or a string (to carry a unit).
#[derive(Deserialize, Debug)]
#[serde(untagged)]
enum Scalar {
    Num(f64),
    Text(String),
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    #[serde(rename = "E")]
    e: Option<Spanned<Scalar>>,
    #[serde(rename = "G")]
    g: Option<Spanned<Scalar>>,
    nu: Option<Spanned<Scalar>>,
    rho: Option<Spanned<Scalar>>,
    source: Option<String>,
    note: Option<String>,
}

/// Top-level mapping, in file order.
struct RawLibrary(Vec<(Spanned<String>, Option<Spanned<RawEntry>>)>);

impl<'de> Deserialize<'de> for RawLibrary {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawLibrary;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a mapping from material names to their properties")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawLibrary, A::Error> {
                let mut out = Vec::new();
                while let Some(key) = map.next_key::<Spanned<String>>()? {
                    let value = map.next_value::<Option<Spanned<RawEntry>>>()?;
                    out.push((key, value));
                }
                Ok(RawLibrary(out))
            }
            fn visit_unit<E: de::Error>(self) -> Result<RawLibrary, E> {
                Ok(RawLibrary(Vec::new()))
            }
        }
        d.deserialize_map(V)
    }
}

fn err_at<T>(text: &str, at: &Spanned<T>, message: String, help: Option<String>) -> LibraryError {
    let (offset, len) =
        byte_range(text, at.referenced.span()).map_or((None, 0), |(o, n)| (Some(o), n));
    LibraryError {
        message,
        offset,
        len,
        help,
    }
}

fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Split `"200 GPa"` into `(200.0, "GPa")`; a bare number has unit `""`.
pub fn split_number(text: &str) -> Option<(f64, &str)> {
    let t = text.trim();
    let bytes = t.as_bytes();
    let mut i = 0;
    let digits = |i: &mut usize| {
        let s = *i;
        while *i < bytes.len() && bytes[*i].is_ascii_digit() {
            *i += 1;
        }
        *i > s
    };
    if i < bytes.len() && (bytes[i] == b'+' || bytes[i] == b'-') {
        i += 1;
    }
    let int = digits(&mut i);
    let mut frac = false;
    if i < bytes.len() && bytes[i] == b'.' {
        i += 1;
        frac = digits(&mut i);
    }
    if !int && !frac {
        return None;
    }
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        if digits(&mut j) {
            i = j;
        }
    }
    let value: f64 = t[..i].parse().ok()?;
    Some((value, t[i..].trim()))
}

/// Convert one property value to SI, checking its dimension.
fn quantity(
    text: &str,
    material: &str,
    key: &str,
    expected: Dim,
    value: &Spanned<Scalar>,
) -> Result<f64, LibraryError> {
    let (number, unit_text) = match &value.value {
        Scalar::Num(x) => (*x, ""),
        Scalar::Text(t) => split_number(t).ok_or_else(|| {
            err_at(
                text,
                value,
                format!("`{key}` of `{material}` must be a number with a unit, found `{t}`"),
                Some(example(key, expected)),
            )
        })?,
    };
    if unit_text.is_empty() {
        if expected == Dim::DIMENSIONLESS {
            return Ok(number);
        }
        return Err(err_at(
            text,
            value,
            format!(
                "`{key}` of `{material}` has no unit; it must be {}",
                expected.describe()
            ),
            Some(example(key, expected)),
        ));
    }
    let unit = units::parse_unit(unit_text).map_err(|e| {
        err_at(
            text,
            value,
            format!("in `{key}` of `{material}`: {}", e.message),
            e.help.clone(),
        )
    })?;
    units::expect_dim(&unit, unit_text, expected).map_err(|e| {
        err_at(
            text,
            value,
            format!("`{key}` of `{material}`: {}", e.message),
            e.help.clone(),
        )
    })?;
    Ok(units::to_si(number, &unit))
}

fn example(key: &str, expected: Dim) -> String {
    match key {
        "E" => "write e.g. `E: 200 GPa`".to_string(),
        "G" => "write e.g. `G: 77 GPa`".to_string(),
        "rho" => "write e.g. `rho: 7850 kg/m^3`".to_string(),
        "nu" => "write e.g. `nu: 0.3`".to_string(),
        _ => match expected.example_unit() {
            Some(u) => format!("write e.g. `{key}: 1 {u}`"),
            None => format!("write e.g. `{key}: 1`"),
        },
    }
}

fn convert(
    text: &str,
    key: Spanned<String>,
    entry: Option<Spanned<RawEntry>>,
) -> Result<MaterialSpec, LibraryError> {
    let name = key.value.clone();
    if !is_identifier(&name) {
        return Err(err_at(
            text,
            &key,
            format!("material name `{name}` is not an identifier"),
            Some("use letters, digits and `_`, starting with a letter, e.g. `steel_s355`".into()),
        ));
    }
    let Some(entry) = entry else {
        return Err(err_at(
            text,
            &key,
            format!("material `{name}` has no properties"),
            Some("add indented `E:`, `nu:` or `G:`, `rho:` and `source:` lines".into()),
        ));
    };
    let raw = &entry.value;
    let required = |v: &Option<Spanned<Scalar>>, what: &str, k: &str, dim: Dim| match v {
        Some(v) => quantity(text, &name, k, dim, v),
        None => Err(err_at(
            text,
            &key,
            format!("material `{name}` has no {what} `{k}`"),
            Some(example(k, dim)),
        )),
    };
    let e = required(&raw.e, "Young's modulus", "E", Dim::PRESSURE)?;
    let rho = required(&raw.rho, "density", "rho", Dim::DENSITY)?;
    let g = raw
        .g
        .as_ref()
        .map(|v| quantity(text, &name, "G", Dim::PRESSURE, v))
        .transpose()?;
    let nu = raw
        .nu
        .as_ref()
        .map(|v| quantity(text, &name, "nu", Dim::DIMENSIONLESS, v))
        .transpose()?;
    let source = match &raw.source {
        Some(s) if !s.trim().is_empty() => s.clone(),
        _ => {
            return Err(err_at(
                text,
                &key,
                format!("material `{name}` has no `source`"),
                Some("say where the values come from, e.g. `source: \"MatWeb typical\"`".into()),
            ))
        }
    };
    let spec = MaterialSpec {
        name: name.clone(),
        youngs_modulus: e,
        shear_modulus: g,
        poisson_ratio: nu,
        density: rho,
        source,
        note: raw.note.clone(),
    };
    if let Err(problems) = spec.validate() {
        // Report the first, pointing at its value (or the name if missing).
        let p = &problems[0];
        let at = match p.property {
            "E" => raw.e.as_ref(),
            "G" => raw.g.as_ref().or(raw.nu.as_ref()),
            "nu" => raw.nu.as_ref(),
            "rho" => raw.rho.as_ref(),
            _ => None,
        };
        let message = format!("material `{name}`: {}", p.message);
        return Err(match at {
            Some(v) => err_at(text, v, message, p.help.clone()),
            None => err_at(text, &key, message, p.help.clone()),
        });
    }
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_number_separates_value_and_unit() {
        assert_eq!(split_number("200 GPa"), Some((200.0, "GPa")));
        assert_eq!(split_number("  2.1e5 N/mm^2 "), Some((2.1e5, "N/mm^2")));
        assert_eq!(split_number("7850kg/m^3"), Some((7850.0, "kg/m^3")));
        assert_eq!(split_number("-0.5"), Some((-0.5, "")));
        assert_eq!(split_number(".5 mm"), Some((0.5, "mm")));
        // `e` not followed by digits belongs to the unit, not the number.
        assert_eq!(split_number("3 e"), Some((3.0, "e")));
        assert_eq!(split_number("GPa"), None);
        assert_eq!(split_number(""), None);
        assert_eq!(split_number("-"), None);
    }

    #[test]
    fn identifiers() {
        assert!(is_identifier("steel_s355"));
        assert!(is_identifier("_x1"));
        assert!(!is_identifier("1steel"));
        assert!(!is_identifier("my steel"));
        assert!(!is_identifier(""));
    }

    fn spec(e: f64, g: Option<f64>, nu: Option<f64>, rho: f64) -> MaterialSpec {
        MaterialSpec {
            name: "m".into(),
            youngs_modulus: e,
            shear_modulus: g,
            poisson_ratio: nu,
            density: rho,
            source: "test".into(),
            note: None,
        }
    }

    #[test]
    fn validate_collects_every_problem() {
        let bad = spec(-1.0, None, Some(0.7), 0.0);
        let problems = bad.validate().unwrap_err();
        let keys: Vec<&str> = problems.iter().map(|p| p.property).collect();
        assert_eq!(keys, ["E", "rho", "nu"]);
        assert!(spec(1e9, None, None, 1.0).validate().is_err());
        assert!(spec(1e9, None, Some(-0.99), 1.0).validate().is_ok());
        assert!(spec(1e9, None, Some(-1.0), 1.0).validate().is_err());
        assert!(spec(1e9, Some(f64::NAN), None, 1.0).validate().is_err());
    }

    #[test]
    fn shear_and_poisson_are_derived_from_each_other() {
        // G = E / (2 (1 + nu)) exactly for E = 260, nu = 0.3: G = 100.
        let m = spec(260.0, None, Some(0.3), 1.0);
        assert!((m.shear() - 100.0).abs() < 1e-12);
        let m = spec(260.0, Some(100.0), None, 1.0);
        assert!((m.poisson() - 0.3).abs() < 1e-12);
    }
}
