//! Values: quantities with units, property blocks, arguments, integers and
//! switches; every problem pushed to the checker's list, never returned early.

use super::suggest;
use super::units::{self, Dim};
use crate::diag::MechError;
use crate::source::Span;
use crate::syntax::ast::*;
use std::collections::HashMap;

/// Collects problems while checking.
#[derive(Debug, Default)]
pub(crate) struct Sink {
    /// Errors.
    pub(crate) errs: Vec<MechError>,
    /// Warnings.
    pub(crate) warns: Vec<MechError>,
    /// The property being read, for help lines ("Young's modulus").
    ctx: Option<&'static str>,
    /// The declared parameters (for "did you mean").
    pub(crate) params: Vec<String>,
    /// Where a parameter was substituted, and which (for help lines).
    pub(crate) param_uses: Vec<(Span, String)>,
    /// Parameters whose declaration has an error (already reported): their
    /// uses are not reported again.
    pub(crate) broken_params: Vec<String>,
}

/// Allowed keys: canonical name and aliases.
pub(crate) type Keys = [(&'static str, &'static [&'static str])];

/// Properties by canonical key.
pub(crate) type PropMap<'p> = HashMap<&'static str, &'p Value>;

/// Number formatting for messages: short, 4 significant digits.
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    let rounded: f64 = format!("{x:.3e}").parse().unwrap_or(x);
    format!("{rounded}")
}

/// A short description of what a value is, for "found ..." messages.
pub(crate) fn describe(v: &Value) -> String {
    match &v.kind {
        ValueKind::Quantity(q) => match &q.unit {
            None => "a plain number".to_string(),
            Some(_) => "a quantity".to_string(),
        },
        ValueKind::Path(p, _) => match p.head() {
            Some(h) if p.parts.len() == 1 => format!("the name `{}`", h.name),
            _ => "a dotted name".to_string(),
        },
        ValueKind::Call(c) => format!("`{}(…)`", c.name.name),
        ValueKind::Vector(_) => "a pair `(…, …)`".to_string(),
        ValueKind::Str(_) => "a string".to_string(),
        ValueKind::Piecewise(..) => "a piecewise profile".to_string(),
        ValueKind::Formula(..) => "a formula".to_string(),
        ValueKind::Table(_) => "a table".to_string(),
    }
}

/// The single name of a plain path value (`steel`, `on`), if it is one.
pub(crate) fn as_ident(v: &Value) -> Option<&Ident> {
    match &v.kind {
        ValueKind::Path(p, None) if p.parts.len() == 1 => p.head(),
        _ => None,
    }
}

impl Sink {
    pub(crate) fn err(&mut self, e: MechError) {
        self.errs.push(e);
    }

    pub(crate) fn wrong_value(&mut self, v: &Value, expected: &str, help: Option<String>) {
        self.err(MechError::WrongValue {
            message: format!("expected {expected}, found {}", describe(v)),
            at: v.span,
            label: format!("expected {expected}"),
            help,
        });
    }

    pub(crate) fn out_of_range(
        &mut self,
        at: Span,
        message: String,
        label: &str,
        help: Option<&str>,
    ) {
        self.err(MechError::OutOfRange {
            message,
            at,
            label: label.to_string(),
            help: help.map(str::to_string),
        });
    }

    pub(crate) fn invalid(&mut self, at: Span, message: String, label: &str, help: Option<String>) {
        self.err(MechError::Invalid {
            message,
            at,
            label: label.to_string(),
            help,
        });
    }

    /// A unit, checked against `dim`.
    pub(crate) fn unit(&mut self, text: &str, at: Span, dim: Dim) -> Option<units::Unit> {
        if self.broken_params.iter().any(|p| p == text) {
            return None;
        }
        match units::parse_unit(text) {
            Err(e) => {
                let help = match suggest::closest(text, self.params.iter().map(String::as_str)) {
                    Some(p) => Some(format!("did you mean the parameter `{p}`?")),
                    None => e.help,
                };
                self.err(MechError::UnknownUnit {
                    message: e.message,
                    at,
                    help,
                });
                None
            }
            Ok(u) if u.dim != dim => {
                let param = self.param_uses.iter().find(|(s, _)| *s == at);
                let help = match (param, self.ctx, dim.example_unit()) {
                    (Some((_, name)), _, _) => Some(format!(
                        "the parameter `{name}` is {} (`{text}`), but {} goes here",
                        u.dim.describe(),
                        dim.describe()
                    )),
                    (None, Some(what), Some(ex)) => {
                        Some(format!("{what} takes {}, e.g. `1 {ex}`", dim.describe()))
                    }
                    _ => units::expect_dim(&u, text, dim).err().and_then(|e| e.help),
                };
                self.err(MechError::WrongDimension {
                    message: format!("expected {}, found {}", dim.describe(), u.dim.describe()),
                    found: u.dim.describe(),
                    at,
                    help,
                });
                None
            }
            Ok(u) => Some(u),
        }
    }

    /// A quantity in SI, checked against `dim`; finite.
    pub(crate) fn qty(&mut self, q: &Quantity, dim: Dim) -> Option<f64> {
        let si = match &q.unit {
            None if dim.is_dimensionless() => Some(q.value),
            None => {
                let example = dim.example_unit().unwrap_or("…");
                let help = if dim == Dim::ANGLE {
                    format!("write `{} deg` or `{} rad`", num(q.value), num(q.value))
                } else if let Some(what) = self.ctx {
                    format!(
                        "{what} takes {}: write e.g. `{} {example}`",
                        dim.describe(),
                        num(q.value)
                    )
                } else {
                    format!(
                        "write it with a unit of {}, e.g. `{} {example}`",
                        dim.describe(),
                        num(q.value)
                    )
                };
                self.err(MechError::MissingUnit {
                    expected: dim.describe(),
                    at: q.span,
                    help: Some(help),
                });
                None
            }
            Some((text, at)) => {
                let u = self.unit(text, *at, dim)?;
                Some(units::to_si(q.value, &u))
            }
        }?;
        if !si.is_finite() {
            self.out_of_range(
                q.span,
                "this number is too large".to_string(),
                "not a finite number",
                None,
            );
            return None;
        }
        Some(si)
    }

    /// A value that must be a quantity of `dim`.
    pub(crate) fn val_qty(&mut self, v: &Value, dim: Dim) -> Option<f64> {
        match &v.kind {
            ValueKind::Quantity(q) => self.qty(q, dim),
            // A declared parameter was substituted; a bare name left here
            // is one the file does not declare.
            _ if as_ident(v).is_some() => {
                let name = as_ident(v).map_or(String::new(), |i| i.name.clone());
                if self.broken_params.contains(&name) {
                    return None;
                }
                let help = match suggest::closest(&name, self.params.iter().map(String::as_str)) {
                    Some(p) => format!("did you mean `{p}`?"),
                    None => format!(
                        "declare it at top level, e.g. `param {name} = 1 {}`, or write the value here",
                        dim.example_unit().unwrap_or("")
                    )
                    .replace(" = 1 `", " = 1`"),
                };
                self.err(MechError::UnknownName {
                    kind: "parameter".to_string(),
                    name,
                    at: v.span,
                    help: Some(help),
                });
                None
            }
            _ => {
                let expected = if dim.is_dimensionless() {
                    "a number".to_string()
                } else {
                    dim.describe()
                };
                let help = dim.example_unit().map(|u| format!("write e.g. `1 {u}`"));
                self.wrong_value(v, &expected, help);
                None
            }
        }
    }

    /// A quantity of `dim` for the property `what` (named in help lines).
    pub(crate) fn named_qty(&mut self, v: &Value, dim: Dim, what: &'static str) -> Option<f64> {
        self.ctx = Some(what);
        let x = self.val_qty(v, dim);
        self.ctx = None;
        x
    }

    /// A positive quantity of `dim`.
    pub(crate) fn positive(&mut self, v: &Value, dim: Dim, what: &str) -> Option<f64> {
        let x = self.val_qty(v, dim)?;
        if x <= 0.0 {
            self.out_of_range(
                v.span,
                format!("{what} must be positive"),
                "must be positive",
                None,
            );
            return None;
        }
        Some(x)
    }

    /// A whole number ≥ `min`.
    pub(crate) fn int(&mut self, v: &Value, min: u32, what: &str) -> Option<u32> {
        let x = self.val_qty(v, Dim::DIMENSIONLESS)?;
        if x.fract() != 0.0 || x < f64::from(min) || x > 1e6 {
            self.out_of_range(
                v.span,
                format!("{what} must be a whole number from {min} to 1000000"),
                "not allowed",
                None,
            );
            return None;
        }
        Some(x as u32)
    }

    /// `on`/`off` (also `yes`/`no`, `true`/`false`).
    pub(crate) fn flag(&mut self, v: &Value) -> Option<bool> {
        match as_ident(v).map(|i| i.name.as_str()) {
            Some("on" | "yes" | "true") => Some(true),
            Some("off" | "no" | "false") => Some(false),
            _ => {
                self.wrong_value(v, "`on` or `off`", None);
                None
            }
        }
    }

    /// Check a property block against the allowed keys: unknown keys (with
    /// "did you mean"), duplicates. Returns values by canonical key.
    pub(crate) fn props<'p>(
        &mut self,
        props: &'p [Property],
        keys: &Keys,
        owner: &str,
    ) -> PropMap<'p> {
        let mut map: PropMap<'p> = HashMap::new();
        let mut seen: HashMap<&'static str, Span> = HashMap::new();
        for p in props {
            match canonical(&p.key.name, keys) {
                Some(k) => {
                    if let Some(first) = seen.get(k) {
                        self.err(MechError::DuplicateName {
                            kind: "property".to_string(),
                            name: p.key.name.clone(),
                            at: p.key.span,
                            first: *first,
                            help: Some("remove one of them".into()),
                        });
                    } else {
                        seen.insert(k, p.key.span);
                        map.insert(k, &p.value);
                    }
                }
                None => {
                    self.unknown_key(&p.key, keys, owner);
                    // Read a misspelt key as the key it resembles, so its
                    // value is still checked and no "missing" follows.
                    let cands = keys.iter().map(|k| k.0);
                    if let Some(k) = suggest::closest(&p.key.name, cands) {
                        if let Some(k) = keys.iter().map(|k| k.0).find(|c| *c == k) {
                            if !seen.contains_key(k) {
                                seen.insert(k, p.key.span);
                                map.insert(k, &p.value);
                            }
                        }
                    }
                }
            }
        }
        map
    }

    /// Bind a call's arguments (positional in `keys` order, or named).
    pub(crate) fn args<'p>(&mut self, call: &'p Call, keys: &Keys, owner: &str) -> PropMap<'p> {
        let mut map: PropMap<'p> = HashMap::new();
        let mut seen: HashMap<&'static str, Span> = HashMap::new();
        let mut named_seen = false;
        for (i, a) in call.args.iter().enumerate() {
            let k = match &a.key {
                Some(key) => {
                    named_seen = true;
                    match canonical(&key.name, keys) {
                        Some(k) => Some((k, key.span)),
                        None => {
                            self.unknown_key(key, keys, owner);
                            None
                        }
                    }
                }
                None if named_seen => {
                    self.invalid(
                        a.span,
                        "a positional argument after a named one".to_string(),
                        "name this argument",
                        Some(format!(
                            "arguments of {owner}: {}",
                            keys.iter()
                                .map(|k| format!("`{}`", k.0))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )),
                    );
                    None
                }
                None => match keys.get(i) {
                    Some(k) => Some((k.0, a.span)),
                    None => {
                        self.invalid(
                            a.span,
                            format!("too many arguments for {owner}"),
                            "extra argument",
                            Some(format!("{owner} takes {} argument(s)", keys.len())),
                        );
                        None
                    }
                },
            };
            if let Some((k, span)) = k {
                if let Some(first) = seen.get(k) {
                    self.err(MechError::DuplicateName {
                        kind: "argument".to_string(),
                        name: k.to_string(),
                        at: span,
                        first: *first,
                        help: Some("remove one of them".into()),
                    });
                } else {
                    seen.insert(k, span);
                    map.insert(k, &a.value);
                }
            }
        }
        map
    }

    fn unknown_key(&mut self, key: &Ident, keys: &Keys, owner: &str) {
        let all: Vec<&str> = keys.iter().map(|k| k.0).collect();
        let mut cands: Vec<&str> = all.clone();
        for k in keys {
            cands.extend(k.1.iter().copied());
        }
        let help = match suggest::closest(&key.name, cands.iter().copied()) {
            Some(c) => Some(format!("did you mean `{c}`?")),
            None => Some(format!(
                "{owner} takes: {}",
                all.iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        };
        self.err(MechError::UnknownProperty {
            property: key.name.clone(),
            owner: owner.to_string(),
            at: key.span,
            help,
        });
    }

    /// Report a missing required key.
    pub(crate) fn missing(&mut self, owner: &str, property: &str, at: Span, help: Option<String>) {
        self.err(MechError::MissingProperty {
            owner: owner.to_string(),
            property: property.to_string(),
            at,
            help,
        });
    }
}

fn canonical(name: &str, keys: &Keys) -> Option<&'static str> {
    keys.iter()
        .find(|(k, aliases)| *k == name || aliases.contains(&name))
        .map(|(k, _)| *k)
}
