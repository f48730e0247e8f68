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
    let raw: RawLibrary = serde_saphyr::from_str(text).map_err(yaml_error)?;
    let mut out = Vec::with_capacity(raw.0.len());
    for (key, entry) in raw.0 {
        out.push(convert(key, entry)?);
    }
    Ok(out)
}

fn yaml_error(err: serde_saphyr::Error) -> LibraryError {
    let loc = err.location();
    let (offset, len) = loc
        .and_then(|l| {
            let s = l.span();
            Some((usize::try_from(s.byte_offset()?).ok()?, s.byte_len()))
        })
        .map_or((None, 0), |(o, n)| {
            (
                Some(o),
                n.and_then(|n| usize::try_from(n).ok()).unwrap_or(0),
            )
        });
    let message = plain_message(&err);
    LibraryError {
        message: format!("invalid material library: {message}"),
        offset,
        len,
        help: Some(
            "each material is `name:` followed by indented `E:`, `nu:` or `G:`, `rho:` and \
             `source:` lines"
                .to_string(),
        ),
    }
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
struct RawLibrary(Vec<(Spanned<String>, Spanned<RawEntry>)>);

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
                    let value = map.next_value::<Spanned<RawEntry>>()?;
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

fn span_of<T>(s: &Spanned<T>) -> (Option<usize>, usize) {
    let span = s.referenced.span();
    let offset = span.byte_offset().and_then(|o| usize::try_from(o).ok());
    let len = span
        .byte_len()
        .and_then(|n| usize::try_from(n).ok())
        .unwrap_or(0);
    (offset, len)
}

fn err_at<T>(at: &Spanned<T>, message: String, help: Option<String>) -> LibraryError {
    let (offset, len) = span_of(at);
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
    material: &str,
    key: &str,
    expected: Dim,
    value: &Spanned<Scalar>,
) -> Result<f64, LibraryError> {
    let (number, unit_text) = match &value.value {
        Scalar::Num(x) => (*x, ""),
        Scalar::Text(t) => split_number(t).ok_or_else(|| {
            err_at(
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
            value,
            format!("in `{key}` of `{material}`: {}", e.message),
            e.help.clone(),
        )
    })?;
    units::expect_dim(&unit, unit_text, expected).map_err(|e| {
        err_at(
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

fn convert(key: Spanned<String>, entry: Spanned<RawEntry>) -> Result<MaterialSpec, LibraryError> {
    let name = key.value.clone();
    if !is_identifier(&name) {
        return Err(err_at(
            &key,
            format!("material name `{name}` is not an identifier"),
            Some("use letters, digits and `_`, starting with a letter, e.g. `steel_s355`".into()),
        ));
    }
    let raw = &entry.value;
    let required = |v: &Option<Spanned<Scalar>>, what: &str, k: &str, dim: Dim| match v {
        Some(v) => quantity(&name, k, dim, v).map(Some),
        None => Err(err_at(
            &key,
            format!("material `{name}` has no {what} `{k}`"),
            Some(example(k, dim)),
        )),
    };
    let e = required(&raw.e, "Young's modulus", "E", Dim::PRESSURE)?.unwrap_or(0.0);
    let rho = required(&raw.rho, "density", "rho", Dim::DENSITY)?.unwrap_or(0.0);
    let g = raw
        .g
        .as_ref()
        .map(|v| quantity(&name, "G", Dim::PRESSURE, v))
        .transpose()?;
    let nu = raw
        .nu
        .as_ref()
        .map(|v| quantity(&name, "nu", Dim::DIMENSIONLESS, v))
        .transpose()?;
    let source = match &raw.source {
        Some(s) if !s.trim().is_empty() => s.clone(),
        _ => {
            return Err(err_at(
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
            Some(v) => err_at(v, message, p.help.clone()),
            None => err_at(&key, message, p.help.clone()),
        });
    }
    Ok(spec)
}
