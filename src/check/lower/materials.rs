//! Material declarations: `library` files, `material` blocks (with an
//! optional base), material references on links (`steel`, `library.x`,
//! `shop.x`) and the E/G/ν/ρ rules that turn them into SI `Mat`s. The YAML
//! library format itself lives in `check/materials.rs`.
//!
//! Raises: `Library` (unreadable or invalid library file), `UnknownName`
//! (material or library, with a close built-in as hint), `DuplicateName`,
//! `MissingProperty`, `WrongValue`, `OutOfRange`, `Invalid` (reserved
//! `library` name, inconsistent E/G/ν) and `Internal` (built-in library).

use super::context::{dup, Ck, Mat};
use crate::check::materials::{self, MaterialSpec};
use crate::check::units::Dim;
use crate::check::values::num;
use crate::check::{suggest, suspicious};
use crate::diag::MechError;
use crate::source::Span;
use crate::syntax::ast::{self, PathPart, Value, ValueKind};
use std::collections::HashMap;

const MATERIAL_KEYS: &crate::check::values::Keys = &[
    ("E", &["youngs_modulus"]),
    ("G", &["shear_modulus"]),
    ("nu", &["poisson_ratio", "ν"]),
    ("rho", &["density", "ρ"]),
];

impl Ck<'_> {
    pub(super) fn library(&mut self, name: &ast::Ident, path: &str, at: Span) {
        if name.name == "library" {
            self.s.invalid(
                name.span,
                "`library` is the name of the built-in library".into(),
                "reserved",
                Some("choose another name, e.g. `library shop = \"shop.yaml\"`".into()),
            );
            return;
        }
        let spans: HashMap<String, Span> = self
            .libraries
            .iter()
            .map(|(k, v)| (k.clone(), v.1))
            .collect();
        if dup(&mut self.s, &spans, "library", name) {
            return;
        }
        let specs = match self.libs.load(path) {
            Err(msg) => {
                self.s.err(MechError::Library {
                    message: format!("cannot read material library `{path}`: {msg}"),
                    at,
                    help: Some("the path is relative to the .mech file".into()),
                });
                None
            }
            Ok(text) => match materials::parse_library(&text) {
                Ok(specs) => Some(specs),
                Err(e) => {
                    let where_ = e
                        .offset
                        .map(|o| format!(" (at byte {o})"))
                        .unwrap_or_default();
                    self.s.err(MechError::Library {
                        message: format!(
                            "material library `{path}` is not valid: {}{where_}",
                            e.message
                        ),
                        at,
                        help: e.help,
                    });
                    None
                }
            },
        };
        self.libraries.insert(name.name.clone(), (specs, name.span));
    }

    /// A built-in material whose name resembles or contains `name`.
    fn builtin_like(&mut self, name: &str) -> Option<String> {
        let specs = self.builtin_specs()?;
        let names: Vec<&str> = specs.iter().map(|m| m.name.as_str()).collect();
        if let Some(c) = suggest::closest(name, names.iter().copied()) {
            return Some(format!("library.{c}"));
        }
        let lower = name.to_lowercase();
        if lower.len() < 3 {
            return None;
        }
        let mut hits: Vec<&str> = names
            .iter()
            .copied()
            .filter(|n| {
                n.contains(lower.as_str())
                    || n.split('_')
                        .any(|seg| suggest::closest(&lower, [seg]).is_some())
            })
            .collect();
        hits.sort_by_key(|n| n.len());
        hits.truncate(3);
        (!hits.is_empty()).then(|| {
            hits.iter()
                .map(|h| format!("library.{h}"))
                .collect::<Vec<_>>()
                .join("`, `")
        })
    }

    /// The built-in library, loaded once.
    fn builtin_specs(&mut self) -> Option<Vec<MaterialSpec>> {
        if self.builtin.is_none() {
            let b = match materials::builtin() {
                Ok(v) => Some(v),
                Err(e) => {
                    self.s.err(MechError::Internal {
                        message: format!("built-in material library: {}", e.message),
                    });
                    None
                }
            };
            self.builtin = Some(b);
        }
        self.builtin.clone().flatten()
    }

    /// Look a material up by path: `name` (declared) or `lib.name`.
    fn lookup_material(&mut self, path: &ast::Path) -> Option<(f64, f64, f64, f64)> {
        let names: Vec<&ast::Ident> = path
            .parts
            .iter()
            .filter_map(|p| match p {
                PathPart::Name(i) => Some(i),
                PathPart::AtU(..) => None,
            })
            .collect();
        match names.as_slice() {
            [one] => {
                match self.used_material(&one.name) {
                    Some((Some(m), _)) => Some((m.e, m.g, m.e / (2.0 * m.g) - 1.0, m.rho)),
                    Some((None, _)) => None,
                    None => {
                        let lib_match = self.builtin_like(&one.name);
                        let mut cands: Vec<&str> =
                            self.materials.keys().map(String::as_str).collect();
                        cands.sort_unstable();
                        let help = match (suggest::closest(&one.name, cands.iter().copied()), lib_match) {
                        (None, Some(l)) => Some(format!("did you mean `{l}` from the built-in library?")),
                        _ => suggest::help(&one.name, &cands, "material").map(|h| {
                            format!("{h} (library materials are written `library.structural_steel`)")
                        }),
                    };
                        self.s.err(MechError::UnknownName {
                            kind: "material".into(),
                            name: one.name.clone(),
                            at: one.span,
                            help,
                        });
                        None
                    }
                }
            }
            [lib, mat] => {
                let specs = if lib.name == "library" {
                    self.builtin_specs()
                } else {
                    match self.libraries.get(&lib.name) {
                        Some((specs, _)) => specs.clone(),
                        None => {
                            let mut cands: Vec<&str> =
                                self.libraries.keys().map(String::as_str).collect();
                            cands.push("library");
                            self.s.err(MechError::UnknownName {
                                kind: "library".into(),
                                name: lib.name.clone(),
                                at: lib.span,
                                help: suggest::help(&lib.name, &cands, "library"),
                            });
                            return None;
                        }
                    }
                }?;
                match specs.iter().find(|m| m.name == mat.name) {
                    Some(m) => {
                        let (e, g, nu, rho) = (m.youngs_modulus, m.shear(), m.poisson(), m.density);
                        // (the values the library gives; a derived G or ν
                        // is only as odd as what it is derived from)
                        let given = |x: Option<f64>| x.unwrap_or(f64::NAN);
                        self.s.warns.extend(suspicious::library_material(
                            &lib.name,
                            &mat.name,
                            [
                                ("E", e),
                                ("G", given(m.shear_modulus)),
                                ("nu", given(m.poisson_ratio)),
                                ("rho", rho),
                            ],
                            path.span,
                        ));
                        Some((e, g, nu, rho))
                    }
                    None => {
                        let cands: Vec<&str> = specs.iter().map(|m| m.name.as_str()).collect();
                        self.s.err(MechError::UnknownName {
                            kind: if lib.name == "library" {
                                "library material".to_string()
                            } else {
                                format!("material of library `{}`", lib.name)
                            },
                            name: mat.name.clone(),
                            at: mat.span,
                            help: suggest::help(&mat.name, &cands, "material"),
                        });
                        None
                    }
                }
            }
            _ => {
                self.s.invalid(
                    path.span,
                    "a material is a name or `library.name`".into(),
                    "not a material",
                    None,
                );
                None
            }
        }
    }

    /// A material from a base (optional) and properties (overrides).
    fn make_material(
        &mut self,
        base: Option<&ast::Path>,
        props: &[ast::Property],
        at: Span,
        owner: &str,
    ) -> Option<Mat> {
        let base_vals = match base {
            Some(p) => Some(self.lookup_material(p)?),
            None => None,
        };
        let m = self.s.props(props, MATERIAL_KEYS, "a material");
        let e = m
            .get("E")
            .map(|v| self.s.named_qty(v, Dim::PRESSURE, "Young's modulus"));
        let g = m
            .get("G")
            .map(|v| self.s.named_qty(v, Dim::PRESSURE, "the shear modulus"));
        let nu = m
            .get("nu")
            .map(|v| self.s.named_qty(v, Dim::DIMENSIONLESS, "Poisson's ratio"));
        let rho = m
            .get("rho")
            .map(|v| self.s.named_qty(v, Dim::DENSITY, "the density"));
        let mut ok = true;
        for (key, val, what) in [
            ("E", &e, "Young's modulus"),
            ("G", &g, "the shear modulus"),
            ("rho", &rho, "the density"),
        ] {
            if let (Some(Some(x)), Some(v)) = (val, m.get(key)) {
                if *x <= 0.0 {
                    let help = match key {
                        "E" => "typical values: steel 200 GPa, aluminium 69 GPa, PLA 3.5 GPa",
                        "rho" => "typical values: steel 7850 kg/m^3, PLA 1240 kg/m^3",
                        _ => "G = E / (2(1 + ν)); steel: 80 GPa",
                    };
                    self.s.out_of_range(
                        v.span,
                        format!("{what} must be positive"),
                        &format!("{key} ≤ 0"),
                        Some(help),
                    );
                    ok = false;
                }
            }
        }
        if let (Some(Some(x)), Some(v)) = (&nu, m.get("nu")) {
            if !(*x > -1.0 && *x < 0.5) {
                self.s.out_of_range(
                    v.span,
                    format!("Poisson's ratio must lie in (−1, 0.5), found {}", num(*x)),
                    "outside (−1, 0.5)",
                    Some("typical values: metals 0.3, rubber-like polymers up to 0.49"),
                );
                ok = false;
            }
        }
        let any_failed = [&e, &g, &nu, &rho].iter().any(|x| matches!(x, Some(None)));
        if any_failed || !ok {
            return None;
        }
        let (e, g, nu, rho) = (e.flatten(), g.flatten(), nu.flatten(), rho.flatten());
        let (be, bnu, brho) = match base_vals {
            Some((be, _bg, bnu, brho)) => (Some(be), Some(bnu), Some(brho)),
            None => (None, None, None),
        };
        let e_final = e.or(be);
        let rho_final = rho.or(brho);
        let nu_final = nu.or(bnu);
        let mut missing = false;
        if e_final.is_none() {
            self.s.missing(
                owner,
                "E",
                at,
                Some("add Young's modulus, e.g. `E = 200 GPa`".into()),
            );
            missing = true;
        }
        if rho_final.is_none() {
            self.s.missing(
                owner,
                "rho",
                at,
                Some("add the density, e.g. `rho = 7850 kg/m^3`".into()),
            );
            missing = true;
        }
        if g.is_none() && nu_final.is_none() {
            self.s.missing(
                owner,
                "G",
                at,
                Some("give the shear modulus `G = 80 GPa` or Poisson's ratio `nu = 0.3`".into()),
            );
            missing = true;
        }
        if missing {
            return None;
        }
        let e_final = e_final?;
        let g_final = match (g, nu_final) {
            (Some(g), Some(_)) => {
                if let Some(nu_v) = nu {
                    let implied = e_final / (2.0 * g) - 1.0;
                    if (implied - nu_v).abs() > 0.02 * (1.0 + nu_v.abs()) {
                        if let Some(v) = m.get("nu") {
                            self.s.warns.push(MechError::Suspicious {
                                message: format!(
                                    "E, G and ν disagree: E/(2G) − 1 = {} but ν = {}",
                                    num(implied),
                                    num(nu_v)
                                ),
                                at: v.span,
                                label: "G is used; ν is ignored".into(),
                                help: Some("give either G or ν".into()),
                            });
                        }
                    }
                }
                g
            }
            (Some(g), None) => g,
            (None, Some(nu)) => e_final / (2.0 * (1.0 + nu)),
            (None, None) => return None,
        };
        Some(Mat {
            e: e_final,
            g: g_final,
            rho: rho_final?,
        })
    }

    pub(super) fn material(
        &mut self,
        name: &ast::Ident,
        base: Option<&ast::Path>,
        props: &[ast::Property],
        _span: Span,
    ) {
        let owner = format!("material `{}`", name.name);
        let m = self.make_material(base, props, name.span, &owner);
        let spans: HashMap<String, Span> = self
            .materials
            .iter()
            .map(|(k, v)| (k.clone(), v.1))
            .collect();
        if !dup(&mut self.s, &spans, "material", name) {
            self.materials.insert(name.name.clone(), (m, name.span));
        }
    }

    /// A material value on a link: `steel`, `library.x`, `steel { E = ... }`.
    pub(super) fn material_value(&mut self, v: &Value, link: &str) -> Option<Mat> {
        match &v.kind {
            ValueKind::Path(p, overrides) => {
                let props = overrides.as_deref().unwrap_or(&[]);
                if props.is_empty() {
                    let (e, g, _nu, rho) = self.lookup_material(p)?;
                    return Some(Mat { e, g, rho });
                }
                self.make_material(
                    Some(p),
                    props,
                    v.span,
                    &format!("the material of link `{link}`"),
                )
            }
            _ => {
                self.s.wrong_value(
                    v,
                    "a material name",
                    Some("declare `material steel { E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }` and write `material = steel`".into()),
                );
                None
            }
        }
    }
}
