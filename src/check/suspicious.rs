//! Values far outside anything physical: warnings, not errors.
//!
//! Stage: check (after lowering succeeded, so every value here already
//! parsed with the right dimension). A slip of an exponent or a unit
//! (`E = 2.1e-11 Pa` for `2.1e11 Pa`, `length = 152 m` for `152 mm`) still
//! describes a valid model, so it is a `cmech::check::suspicious` warning
//! naming the value and the usual range; exit codes are unchanged.
//!
//! Ranges (SI): moduli `E`, `G` 1 kPa – 2 TPa; density 1 – 25 000 kg/m³;
//! Poisson's ratio 0 – 0.5 (negative values are rare auxetics; outside
//! (−1, 0.5) is an error elsewhere); link length 1 µm – 1 km; section sizes
//! 1 µm – 10 m, area 1e-12 – 100 m², second moment 1e-26 – 1e4 m⁴; a time
//! step at most a tenth of the duration.

use super::units::{self, Dim};
use super::values::num;
use crate::diag::MechError;
use crate::syntax::ast::{self, Item, Property, Value, ValueKind};

/// One plausibility rule: property names, dimension, SI range, wording.
struct Rule {
    keys: &'static [&'static str],
    dim: Dim,
    lo: f64,
    hi: f64,
    what: &'static str,
    range: &'static str,
    typical: &'static str,
}

const MATERIAL: &[Rule] = &[
    Rule {
        keys: &["E", "youngs_modulus"],
        dim: Dim::PRESSURE,
        lo: 1e3,
        hi: 2e12,
        what: "Young's modulus",
        range: "1 kPa – 2 TPa",
        typical: "steel 200 GPa, aluminium 69 GPa, PLA 3.5 GPa, rubber 10 MPa",
    },
    Rule {
        keys: &["G", "shear_modulus"],
        dim: Dim::PRESSURE,
        lo: 1e3,
        hi: 2e12,
        what: "the shear modulus",
        range: "1 kPa – 2 TPa",
        typical: "steel 80 GPa, aluminium 26 GPa, PLA 1.3 GPa",
    },
    Rule {
        keys: &["rho", "density", "ρ"],
        dim: Dim::DENSITY,
        lo: 1.0,
        hi: 25_000.0,
        what: "the density",
        range: "1 – 25 000 kg/m^3",
        typical: "steel 7850 kg/m^3, aluminium 2700 kg/m^3, PLA 1240 kg/m^3",
    },
    Rule {
        keys: &["nu", "poisson_ratio", "ν"],
        dim: Dim::DIMENSIONLESS,
        lo: 0.0,
        hi: 0.5,
        what: "Poisson's ratio",
        range: "0 – 0.5 (negative only for auxetic materials)",
        typical: "metals 0.3, polymers 0.35–0.45",
    },
];

const LENGTH: Rule = Rule {
    keys: &["length", "L"],
    dim: Dim::LENGTH,
    lo: 1e-6,
    hi: 1e3,
    what: "the link length",
    range: "1 µm – 1 km",
    typical: "check the unit: `152 mm`, `1.1 m`",
};

const SECTION: &[Rule] = &[
    Rule {
        keys: &[
            "width",
            "w",
            "b",
            "thickness",
            "t",
            "h",
            "d",
            "diameter",
            "outer",
            "D",
            "inner",
            "c",
            "fibre_distance",
        ],
        dim: Dim::LENGTH,
        lo: 1e-6,
        hi: 10.0,
        what: "a section size",
        range: "1 µm – 10 m",
        typical: "check the unit: `10 mm`, `0.5 mm`",
    },
    Rule {
        keys: &["A", "area"],
        dim: Dim::AREA,
        lo: 1e-12,
        hi: 100.0,
        what: "the section area",
        range: "1e-12 – 100 m^2",
        typical: "a 10 mm rod has 7.854e-5 m^2",
    },
    Rule {
        keys: &["I", "second_moment"],
        dim: Dim::SECOND_MOMENT,
        lo: 1e-26,
        hi: 1e4,
        what: "the second moment of area",
        range: "1e-26 – 1e4 m^4",
        typical: "a 10 mm rod has 4.909e-10 m^4",
    },
];

/// Every suspicious value of a file that checked clean.
pub(crate) fn audit(file: &ast::File) -> Vec<MechError> {
    let mut out = Vec::new();
    for item in &file.items {
        match item {
            Item::Material { props, .. } => rules(props, MATERIAL, &mut out),
            Item::Section { shape, .. } => call(shape, &mut out),
            Item::Link { props, .. } => {
                rules(props, std::slice::from_ref(&LENGTH), &mut out);
                for p in props {
                    match (&p.key.name[..], &p.value.kind) {
                        ("section", ValueKind::Call(c)) => call(c, &mut out),
                        ("material", ValueKind::Path(_, Some(over))) => {
                            rules(over, MATERIAL, &mut out);
                        }
                        _ => {}
                    }
                }
            }
            Item::Simulate { props, .. } => step(props, &mut out),
            _ => {}
        }
    }
    out
}

/// The suspicious values of material `name` of YAML library `lib`, as
/// used at `at` (the reference `lib.name` in the file): E, G, ρ in SI and
/// ν (NaN: not given), each against the rules a material written in the
/// file meets.
pub(crate) fn library_material(
    lib: &str,
    name: &str,
    values: [(&str, f64); 4],
    at: crate::source::Span,
) -> Vec<MechError> {
    let mut out = Vec::new();
    for (key, x) in values {
        let Some(r) = MATERIAL.iter().find(|r| r.keys.contains(&key)) else {
            continue;
        };
        if !x.is_finite() || (x >= r.lo && x <= r.hi) {
            continue;
        }
        let shown = if r.dim.is_dimensionless() {
            num(x)
        } else {
            units::pretty(x, r.dim)
        };
        out.push(MechError::Suspicious {
            message: format!(
                "library `{lib}` gives material `{name}` {} {shown}, far outside the usual range",
                r.what
            ),
            at,
            label: format!("usual range {}", r.range),
            help: Some(format!(
                "a slip of the exponent or the unit in the library file? typical: {}",
                r.typical
            )),
        });
    }
    out
}

fn call(c: &ast::Call, out: &mut Vec<MechError>) {
    for a in &c.args {
        if let Some(k) = &a.key {
            one(&k.name, &a.value, SECTION, out);
        }
    }
}

fn rules(props: &[Property], rules: &[Rule], out: &mut Vec<MechError>) {
    for p in props {
        one(&p.key.name, &p.value, rules, out);
    }
}

/// The SI value of a plain quantity.
fn si(v: &Value, dim: Dim) -> Option<(f64, String)> {
    let ValueKind::Quantity(q) = &v.kind else {
        return None;
    };
    let unit = q.unit.as_ref().map_or("", |u| u.0.as_str());
    let x = units::quantity(q.value, unit, dim).ok()?;
    let written = if unit.is_empty() {
        num(q.value)
    } else {
        format!("{} {unit}", num(q.value))
    };
    Some((x, written))
}

fn one(key: &str, v: &Value, rules: &[Rule], out: &mut Vec<MechError>) {
    let Some(r) = rules.iter().find(|r| r.keys.contains(&key)) else {
        return;
    };
    let Some((x, written)) = si(v, r.dim) else {
        return;
    };
    if x >= r.lo && x <= r.hi {
        return;
    }
    let pretty = units::pretty(x, r.dim);
    let si_text = if r.dim.is_dimensionless() || pretty == written {
        String::new()
    } else {
        format!(" (= {pretty})")
    };
    out.push(MechError::Suspicious {
        message: format!(
            "{} {written}{si_text} is far outside the usual range",
            r.what
        ),
        at: v.span,
        label: format!("usual range {}", r.range),
        help: Some(format!(
            "a slip of the exponent or the unit? typical: {}",
            r.typical
        )),
    });
}

/// A time step longer than a tenth of the duration resolves almost nothing.
fn step(props: &[Property], out: &mut Vec<MechError>) {
    let find = |keys: &[&str]| {
        props
            .iter()
            .find(|p| keys.contains(&p.key.name.as_str()))
            .and_then(|p| si(&p.value, Dim::TIME).map(|x| (x, &p.value)))
    };
    let (Some((d, _)), Some(((s, written), v))) =
        (find(&["duration", "t_end"]), find(&["step", "dt"]))
    else {
        return;
    };
    if s > d.0 / 10.0 && s <= d.0 {
        out.push(MechError::Suspicious {
            message: format!(
                "the step {written} is more than a tenth of the duration ({})",
                d.1
            ),
            at: v.span,
            label: format!("{} step(s) in the whole run", (d.0 / s).floor()),
            help: Some(format!(
                "a run resolves nothing faster than a few steps; try `step = {} s` or smaller",
                num(d.0 / 100.0)
            )),
        });
    }
}
