//! Parameters: `param NAME = VALUE` declarations, their `--set` overrides,
//! and their substitution into the syntax tree before the passes read it.
//!
//! A parameter is a quantity with its unit. It is written where a value of
//! its dimension is expected, as a bare name (`thickness = t`) or after a
//! number that scales it (`length = 2 L0`, which the grammar reads as the
//! number `2` with the "unit" `L0`). Substitution replaces each use by the
//! parameter's quantity (in the parameter's own unit) at the use's span, so
//! the passes check its dimension exactly as if it had been written there,
//! and a file with `param t = 0.3 mm; thickness = t` lowers bit for bit
//! like one with `thickness = 0.3 mm`.
//!
//! Raises: `DuplicateName` (a parameter declared twice), `Invalid` (a
//! parameter named like a unit), `UnknownUnit` (in a declaration),
//! `SetNotParam` (a `--set` of a name that is no `param`),
//! `WrongDimension` (a `--set` value of another dimension than the
//! declaration), `Suspicious` (a parameter nothing uses). Unknown names
//! where a quantity is expected are reported by `values::Sink`, which
//! knows the declared parameters (for "did you mean").

use super::suggest;
use super::units::{self, Dim};
use super::values::{num, Sink};
use crate::diag::{Diagnostics, MechError};
use crate::source::{SourceFile, Span};
use crate::syntax::ast::*;

/// A value given to a parameter from outside the file (`--set t=0.25mm`,
/// or one case of a sweep), in SI with its dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSet {
    /// The parameter's name.
    pub name: String,
    /// The value in SI units of `dim`.
    pub si: f64,
    /// Its dimension, checked against the declaration.
    pub dim: Dim,
}

impl ParamSet {
    /// Parse the value text of `--set NAME=VALUE`: a number with an
    /// optional unit (`0.25mm`, `2 N`, `-3e-2 rad`, `0.5`).
    pub fn parse(name: &str, text: &str) -> Result<ParamSet, String> {
        let (si, dim) = parse_quantity(text)?;
        Ok(ParamSet {
            name: name.to_string(),
            si,
            dim,
        })
    }
}

/// A number with an optional unit (`0.25mm`, `2 N`, `1e-3 m`, `1/2`) → its
/// SI value and dimension.
pub fn parse_quantity(text: &str) -> Result<(f64, Dim), String> {
    let t = text.trim();
    let b = t.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'-' || b[i] == b'+') {
        i += 1;
    }
    while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
        i += 1;
    }
    // an exponent only if digits follow (`1e-3`, not the `e` of a unit)
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    let (number, unit) = t.split_at(i);
    let value: f64 = number
        .parse()
        .map_err(|_| format!("`{text}` is not a number with a unit (write e.g. `0.25mm`)"))?;
    if !value.is_finite() {
        return Err(format!("`{text}` is not a finite number"));
    }
    let unit = unit.trim();
    if unit.is_empty() {
        return Ok((value, Dim::DIMENSIONLESS));
    }
    let u = units::parse_unit(unit).map_err(|e| format!("`{text}`: {}", e.message))?;
    Ok((units::to_si(value, &u), u.dim))
}

/// A declared parameter, after overrides.
#[derive(Debug, Clone)]
struct Param {
    name: String,
    name_span: Span,
    /// The value in the written unit, and the unit text (`None`:
    /// dimensionless). `None` if the declaration has an error.
    value: Option<(f64, Option<String>)>,
    used: bool,
}

/// Read the `param` declarations of `file`, apply `sets`, and return the
/// file with every use of a parameter replaced by its quantity. Problems
/// go to `s`; the parameter names are left in `s` for "did you mean".
pub(crate) fn bind(file: &File, sets: &[ParamSet], s: &mut Sink) -> File {
    let mut params = declare(file, s);
    for set in sets {
        override_one(file, set, &mut params, s);
    }
    let mut out = file.clone();
    {
        let mut sub = Subst {
            params: &mut params,
            uses: Vec::new(),
            errs: Vec::new(),
        };
        for item in &mut out.items {
            sub.item(item);
        }
        s.param_uses = sub.uses;
        for e in sub.errs {
            s.err(e);
        }
    }
    for p in params.iter().filter(|p| !p.used && p.value.is_some()) {
        s.warns.push(MechError::Suspicious {
            message: format!("parameter `{}` is never used", p.name),
            at: p.name_span,
            label: "declared here, used nowhere".to_string(),
            help: Some(format!(
                "use it where a value of its dimension goes (`thickness = {0}`, `length = 2 {0}`) or remove it",
                p.name
            )),
        });
    }
    s.broken_params = params
        .iter()
        // (one named like a unit is no parameter at all: `2 mm` stays mm)
        .filter(|p| p.value.is_none() && units::parse_unit(&p.name).is_err())
        .map(|p| p.name.clone())
        .collect();
    s.params = params.into_iter().map(|p| p.name).collect();
    out
}

/// The parameters declared in `file`, in source order.
fn declare(file: &File, s: &mut Sink) -> Vec<Param> {
    let mut params: Vec<Param> = Vec::new();
    for item in &file.items {
        let Item::Param { name, value, .. } = item else {
            continue;
        };
        if let Some(first) = params.iter().find(|p| p.name == name.name) {
            s.err(MechError::DuplicateName {
                kind: "parameter".to_string(),
                name: name.name.clone(),
                at: name.span,
                first: first.name_span,
                help: Some("rename one of them".into()),
            });
            continue;
        }
        let v = declared(name, value, &mut params, s);
        params.push(Param {
            name: name.name.clone(),
            name_span: name.span,
            value: v,
            used: false,
        });
    }
    params
}

/// Only the problems of `sets` themselves against the file's `param`
/// declarations (a name that is no parameter, a value of another
/// dimension), not of the model they make: what a sweep checks before it
/// runs any case. A syntax error of the file is returned too.
pub fn check_sets(src: &SourceFile, sets: &[ParamSet]) -> Result<(), Diagnostics> {
    let file = crate::syntax::parse(&src.text).map_err(|e| Diagnostics::new(src, vec![e]))?;
    let mut s = Sink::default();
    let mut params = declare(&file, &mut s);
    let before = s.errs.len();
    for set in sets {
        override_one(&file, set, &mut params, &mut s);
    }
    let errs = s.errs.split_off(before);
    if errs.is_empty() {
        Ok(())
    } else {
        Err(Diagnostics::new(src, errs))
    }
}

/// The value of one declaration: a quantity in a unit, or a number times
/// an earlier parameter.
fn declared(
    name: &Ident,
    q: &Quantity,
    earlier: &mut [Param],
    s: &mut Sink,
) -> Option<(f64, Option<String>)> {
    if units::parse_unit(&name.name).is_ok() {
        s.invalid(
            name.span,
            format!("parameter `{}` has the name of a unit", name.name),
            "a unit's name",
            Some(format!(
                "`2 {0}` would be ambiguous; rename it, e.g. `{0}_0`",
                name.name
            )),
        );
        // one error is enough: no "never used" warning for it
        return None;
    }
    match &q.unit {
        None => Some((q.value, None)),
        Some((text, at)) => {
            if let Some(p) = earlier.iter_mut().find(|p| &p.name == text) {
                p.used = true;
                let (v, unit) = p.value.clone()?;
                return Some((q.value * v, unit));
            }
            match units::parse_unit(text) {
                Ok(_) => Some((q.value, Some(text.clone()))),
                Err(e) => {
                    s.err(MechError::UnknownUnit {
                        message: e.message,
                        at: *at,
                        help: e.help,
                    });
                    None
                }
            }
        }
    }
}

/// Apply one `--set`: the name must be a parameter, the value of its
/// dimension.
fn override_one(file: &File, set: &ParamSet, params: &mut [Param], s: &mut Sink) {
    let decl = file.items.iter().find_map(|i| match i {
        Item::Param { name, value, .. } if name.name == set.name => Some(value),
        _ => None,
    });
    let Some(p) = params.iter_mut().find(|p| p.name == set.name) else {
        let names: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
        let help = match suggest::closest(&set.name, names.iter().copied()) {
            Some(c) => format!("did you mean `{c}`?"),
            None if names.is_empty() => format!(
                "the file declares no parameter; add e.g. `param {} = {}` at top level",
                set.name,
                example(set.si, set.dim)
            ),
            None => format!(
                "its parameters: {}",
                names
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        s.err(MechError::SetNotParam {
            name: set.name.clone(),
            at: file.name.span,
            help: Some(help),
        });
        return;
    };
    let Some((_, unit)) = p.value.clone() else {
        return;
    };
    let (dim, scale) = match &unit {
        None => (Dim::DIMENSIONLESS, None),
        Some(text) => match units::parse_unit(text) {
            Ok(u) => (u.dim, Some(u)),
            Err(_) => return,
        },
    };
    let at = decl.map_or(p.name_span, |q| q.span);
    if dim != set.dim {
        s.err(MechError::WrongDimension {
            message: format!(
                "`--set {}={}` is {}, but the parameter is {}",
                set.name,
                example(set.si, set.dim),
                set.dim.describe(),
                dim.describe()
            ),
            found: dim.describe(),
            at,
            help: Some(match dim.example_unit() {
                Some(u) => format!("give {}, e.g. `--set {}=1{u}`", dim.describe(), set.name),
                None => format!("give {} (in {})", dim.describe(), dim.si_unit()),
            }),
        });
        return;
    }
    let v = match &scale {
        Some(u) => units::from_si(set.si, u),
        None => set.si,
    };
    p.value = Some((v, unit));
}

/// `value_si` written with a fitting unit, for messages.
fn example(si: f64, dim: Dim) -> String {
    if dim.is_dimensionless() {
        num(si)
    } else {
        units::pretty(si, dim)
    }
}

/// The substitution walk over the tree.
struct Subst<'p> {
    params: &'p mut [Param],
    /// Where a parameter was substituted, and which.
    uses: Vec<(Span, String)>,
    /// Problems found while substituting (a parameter's dimension that no
    /// number of a profile expression can have).
    errs: Vec<MechError>,
}

impl Subst<'_> {
    /// The quantity `factor × param` at `at`, if `name` is a parameter.
    fn lookup(&mut self, name: &str, factor: f64, at: Span) -> Option<Quantity> {
        let p = self
            .params
            .iter_mut()
            .find(|p| p.name == name && (p.value.is_some() || units::parse_unit(name).is_err()))?;
        p.used = true;
        // A parameter whose declaration has an error is left in place;
        // `Sink` knows it as broken and reports nothing more there.
        let (v, unit) = p.value.clone()?;
        self.uses.push((at, name.to_string()));
        Some(Quantity {
            value: factor * v,
            unit: unit.map(|u| (u, at)),
            span: at,
        })
    }

    fn item(&mut self, item: &mut Item) {
        match item {
            Item::Material { props, .. } | Item::Link { props, .. } => self.props(props),
            Item::Simulate { props, .. } => self.props(props),
            Item::Section { shape, .. } => self.call(shape),
            Item::Joint { kind, at, .. } => {
                self.call(kind);
                if let Some(v) = at {
                    self.vector(v);
                }
            }
            Item::Ground { opts, .. } => {
                for o in opts {
                    match o {
                        GroundOpt::Holds(paths, _) => paths.iter_mut().for_each(|p| self.path(p)),
                        GroundOpt::At(v, _) | GroundOpt::Through(v, _) => self.vector(v),
                        GroundOpt::Angle(q, _) | GroundOpt::Along(Along::Angle(q), _) => {
                            self.quantity(q);
                        }
                        GroundOpt::Along(Along::Axis(_), _) | GroundOpt::Clamped(_) => {}
                        GroundOpt::Rotation(v, _) => self.value(v),
                    }
                }
            }
            Item::Input(l) => self.load(l),
            Item::Gravity { value, .. } => self.vector(value),
            Item::Initial(Initial::Static { loads, finds, .. }) => {
                loads.iter_mut().for_each(|l| self.load(l));
                for f in finds {
                    if let Some(g) = &mut f.guess {
                        self.quantity(g);
                    }
                    self.path(&mut f.target);
                    self.quantity(&mut f.value);
                }
            }
            Item::Initial(Initial::Straight(_)) => {}
            Item::Path(d) => {
                d.loads.iter_mut().for_each(|l| self.load(l));
                self.props(&mut d.props);
                for c in &mut d.controls {
                    let (from, to) = match c {
                        PathControl::Vary { from, to, .. } => (from, to),
                        PathControl::Drive {
                            target, from, to, ..
                        } => {
                            self.path(target);
                            (from, to)
                        }
                    };
                    self.quantity(from);
                    self.quantity(to);
                }
            }
            Item::Probe { what, .. } => self.call(what),
            Item::Library { .. } | Item::Param { .. } => {}
        }
    }

    fn load(&mut self, l: &mut LoadDecl) {
        match &mut l.spec {
            LoadSpec::Torque { value, .. } => self.value(value),
            LoadSpec::Force { on, value } => {
                self.path(on);
                self.vector(value);
            }
            LoadSpec::Moment { on, value } => {
                self.path(on);
                self.value(value);
            }
        }
    }

    fn props(&mut self, props: &mut [Property]) {
        for p in props {
            self.value(&mut p.value);
        }
    }

    fn call(&mut self, c: &mut Call) {
        for a in &mut c.args {
            self.value(&mut a.value);
        }
    }

    fn vector(&mut self, v: &mut Vector) {
        self.value(&mut v.x);
        self.value(&mut v.y);
    }

    fn path(&mut self, p: &mut Path) {
        for part in &mut p.parts {
            if let PathPart::AtU(q, _) = part {
                self.quantity(q);
            }
        }
    }

    /// `2 L0` → the quantity `2 × L0`.
    fn quantity(&mut self, q: &mut Quantity) {
        if let Some((text, _)) = &q.unit {
            let text = text.clone();
            if let Some(sub) = self.lookup(&text, q.value, q.span) {
                *q = sub;
            }
        }
    }

    fn value(&mut self, v: &mut Value) {
        let span = v.span;
        match &mut v.kind {
            ValueKind::Quantity(q) => self.quantity(q),
            ValueKind::Path(p, None) if p.parts.len() == 1 => {
                let name = p.head().map(|h| h.name.clone());
                if let Some(q) = name.and_then(|n| self.lookup(&n, 1.0, span)) {
                    v.kind = ValueKind::Quantity(q);
                }
            }
            ValueKind::Path(p, block) => {
                self.path(p);
                if let Some(b) = block {
                    self.props(b);
                }
            }
            ValueKind::Call(c) => self.call(c),
            ValueKind::Vector(x) => self.vector(x),
            ValueKind::Table(points) => {
                for (t, y) in points {
                    self.quantity(t);
                    self.quantity(y);
                }
            }
            ValueKind::Piecewise(head, pieces) => {
                let head = head.clone();
                for piece in pieces {
                    self.expr(&mut piece.value, &head, false);
                }
            }
            ValueKind::Formula(head, e) => {
                let head = head.clone();
                self.expr(e, &head, false);
            }
            ValueKind::Str(_) => {}
        }
    }

    /// Every parameter in a profile's expression becomes its number in
    /// the head's units (see [`in_head_units`]); inside a function's
    /// argument or an exponent (`inner`), where numbers are radians and
    /// pure numbers, it never takes the value unit. A name that is no
    /// parameter is left for `check::profile` to report.
    fn expr(&mut self, e: &mut Expr, head: &ProfileHead, inner: bool) {
        match &mut e.kind {
            ExprKind::Param(name) => {
                let name = name.clone();
                if let Some(q) = self.lookup(&name, 1.0, e.span) {
                    match in_head_units(&q, head, inner) {
                        Ok(Some(x)) => e.kind = ExprKind::Num(x),
                        Ok(None) => {}
                        Err(err) => {
                            self.errs.push(err);
                            // (reported once: not again as an unknown name)
                            e.kind = ExprKind::Num(0.0);
                        }
                    }
                }
            }
            ExprKind::Num(_) | ExprKind::T => {}
            ExprKind::Neg(a) => self.expr(a, head, inner),
            ExprKind::Call(_, a) => self.expr(a, head, true),
            ExprKind::Bin(BinOp::Pow, x, y) => {
                self.expr(x, head, inner);
                self.expr(y, head, true);
            }
            ExprKind::Bin(_, x, y) => {
                self.expr(x, head, inner);
                self.expr(y, head, inner);
            }
        }
    }
}

/// A parameter's quantity `q` as a number of a profile expression with
/// `head`: its SI value divided by `V^a · T^b`, where `V` and `T` are the
/// SI scales of the head's value and time units and `(a, b)` the one pair
/// with `a ∈ {0, 1}`, `|b| ≤ 4` such that the parameter's dimension is
/// `dim(V)^a · time^b` (a pure number: `(0, 0)`; an amplitude: `(1, 0)`; a
/// rate `w` in `sin(w t)`: `(0, −1)`; a slope in N·m/s: `(1, −1)`). The
/// radian counts as the pure number it is in SI where no exact pair fits,
/// and always `inner` (in a function's argument or an exponent, where
/// `a = 0`: `w = 2 rad/s` in `sin(w t)` is 2 per second in any profile).
/// `Ok(None)`: a unit of the head or the parameter does not parse (the
/// passes report it). `Err`: no pair, or more than one, fits.
fn in_head_units(q: &Quantity, head: &ProfileHead, inner: bool) -> Result<Option<f64>, MechError> {
    let (Ok(tu), Ok(vu)) = (
        units::parse_unit(&head.time_unit.0),
        units::parse_unit(&head.value_unit.0),
    ) else {
        return Ok(None);
    };
    let (si, dim) = match &q.unit {
        None => (q.value, Dim::DIMENSIONLESS),
        Some((text, _)) => match units::parse_unit(text) {
            Ok(u) => (units::to_si(q.value, &u), u.dim),
            Err(_) => return Ok(None),
        },
    };
    // Exactly first; then with the radian as the pure number it is in SI
    // (`w = 2 rad/s` in `sin(w t)` of a torque profile).
    let fits_with = |same: &dyn Fn(Dim, Dim) -> bool| {
        let mut fits = Vec::new();
        for a in 0..=i8::from(!inner) {
            for b in -4..=4i8 {
                let d = vu
                    .dim
                    .checked_powi(a)
                    .and_then(|v| Some((v, Dim::TIME.checked_powi(b)?)))
                    .and_then(|(v, t)| v.checked_mul(t));
                if d.is_some_and(|d| same(d, dim)) {
                    fits.push((a, b));
                }
            }
        }
        fits
    };
    let mut fits = fits_with(&|x, y| x == y);
    if fits.is_empty() || inner {
        fits = fits_with(&|x, y| x.without_angle() == y.without_angle());
    }
    let unit_text = |(a, b): (i8, i8)| {
        let v = (a == 1).then(|| head.value_unit.0.clone());
        let t = match b {
            0 => None,
            1 => Some(head.time_unit.0.clone()),
            _ => Some(format!("{}^{b}", head.time_unit.0)),
        };
        match (v, t) {
            (None, None) => "a pure number".to_string(),
            (Some(v), None) => v,
            (None, Some(t)) => t,
            (Some(v), Some(t)) => format!("{v}*{t}"),
        }
    };
    match fits.as_slice() {
        [(a, b)] => {
            let scale = vu.scale.powi(i32::from(*a)) * tu.scale.powi(i32::from(*b));
            Ok(Some(si / scale))
        }
        [] => Err(MechError::WrongDimension {
            message: format!(
                "this parameter is {}, which no number of this profile can be",
                dim.describe()
            ),
            found: dim.describe(),
            at: q.span,
            help: Some(if inner {
                format!(
                    "in a function's argument or an exponent a parameter is a pure number, an angle, or per or times a power of [{}] (a rate)",
                    head.time_unit.0
                )
            } else {
                format!(
                    "in `(t [{}]) [{}]` a parameter is a pure number, [{}] (an amplitude), or either per or times a power of [{}] (a rate, a slope)",
                    head.time_unit.0, head.value_unit.0, head.value_unit.0, head.time_unit.0
                )
            }),
        }),
        several => Err(MechError::WrongDimension {
            message: format!(
                "this parameter ({}) could be read as {} in this profile",
                dim.describe(),
                several
                    .iter()
                    .map(|&f| unit_text(f))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
            found: dim.describe(),
            at: q.span,
            help: Some("write the number in the profile's units here instead".to_string()),
        }),
    }
}
