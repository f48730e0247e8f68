//! Section shapes: `rect`, `circle`, `tube` and explicit `A`/`I` sections,
//! resolved to area \[m²\], second moment \[m⁴\], shear factor κ, extreme
//! fibre `c` \[m\] and peak-to-mean shear stress, with the shear-factor
//! constants they use.
//!
//! Raises: `UnknownName` (shape), and through the sink `UnknownProperty`,
//! `MissingProperty`, `WrongDimension`, `OutOfRange` (non-positive sizes,
//! a tube's inner ≥ outer).

use super::context::{Ck, Sec};
use crate::check::suggest;
use crate::check::units::Dim;
use crate::diag::MechError;
use crate::syntax::ast;

/// Shear factor of a rectangle: 5/6 (Timoshenko 1921; Cowper 1966 gives
/// 10(1+ν)/(12+11ν) ≈ 0.850 at ν = 0.3).
pub(crate) const KAPPA_RECT: f64 = 5.0 / 6.0;
/// Shear factor of a solid circle: 9/10 (Timoshenko; Cowper 1966 gives
/// 6(1+ν)/(7+6ν) ≈ 0.886 at ν = 0.3).
pub(crate) const KAPPA_CIRCLE: f64 = 0.9;

/// Peak-to-mean shear stress `τ_max/(Q/A)` of a rectangle (Jourawski).
pub(crate) const SHEAR_PEAK_RECT: f64 = 1.5;
/// Peak-to-mean shear stress of a solid circle (Jourawski, at the neutral
/// axis; the elasticity solution at ν = 0.3 gives 1.38).
pub(crate) const SHEAR_PEAK_CIRCLE: f64 = 4.0 / 3.0;

/// Peak-to-mean shear stress of a tube with `m = inner/outer` (Jourawski
/// at the neutral axis): `4/3 (1 + m + m²)/(1 + m²)`, from 4/3 (solid) to 2
/// (thin wall).
pub(crate) fn shear_peak_tube(m: f64) -> f64 {
    4.0 / 3.0 * (1.0 + m + m * m) / (1.0 + m * m)
}

/// Shear factor of a tube with `m = inner/outer`, Cowper (1966) eq. for a
/// hollow circle at ν = 0.3:
/// κ = 6(1+ν)(1+m²)² / ((7+6ν)(1+m²)² + (20+12ν)m²).
pub(crate) fn kappa_tube(m: f64) -> f64 {
    let nu = 0.3;
    let q = (1.0 + m * m).powi(2);
    6.0 * (1.0 + nu) * q / ((7.0 + 6.0 * nu) * q + (20.0 + 12.0 * nu) * m * m)
}

impl Ck<'_> {
    pub(super) fn section(&mut self, c: &ast::Call) -> Option<Sec> {
        const SHAPES: &[&str] = &["rect", "circle", "tube", "explicit"];
        let name = c.name.name.as_str();
        let keys: &crate::check::values::Keys = match name {
            "rect" => &[
                ("width", &["w", "b"]),
                ("thickness", &["t", "h"]),
                ("kappa", &["shear_factor"]),
            ],
            "circle" => &[("d", &["diameter"]), ("kappa", &["shear_factor"])],
            "tube" => &[
                ("outer", &["D"]),
                ("inner", &["d"]),
                ("kappa", &["shear_factor"]),
            ],
            "explicit" => &[
                ("A", &["area"]),
                ("I", &["second_moment"]),
                ("kappa", &["shear_factor"]),
                ("c", &["fibre_distance"]),
                ("shear_peak", &[]),
            ],
            _ => {
                self.s.err(MechError::UnknownName {
                    kind: "section shape".into(),
                    name: name.to_string(),
                    at: c.name.span,
                    help: suggest::help(name, SHAPES, "shape"),
                });
                return None;
            }
        };
        let owner = format!("`{name}`");
        let a = self.s.args(c, keys, &owner);
        let get = |ck: &mut Self, key: &'static str, dim: Dim, what: &str| -> Option<f64> {
            match a.get(key) {
                Some(v) => ck.s.positive(v, dim, what),
                None => {
                    let help = match name {
                        "rect" => "write `rect(width = 12.7 mm, thickness = 3.2 mm)`",
                        "circle" => "write `circle(d = 10 mm)`",
                        "tube" => "write `tube(outer = 20 mm, inner = 16 mm)`",
                        _ => "write `explicit(A = 7.854e-5 m^2, I = 4.909e-10 m^4, kappa = 0.9)`",
                    };
                    ck.s.missing(&format!("section {owner}"), key, c.span, Some(help.into()));
                    None
                }
            }
        };
        let kappa = match a.get("kappa") {
            Some(v) => Some(self.s.positive(v, Dim::DIMENSIONLESS, "the shear factor")),
            None => None,
        };
        // explicit only (other shapes reject the keys): stresses need them
        let fibre = a.get("c").map(|v| {
            self.s
                .positive(v, Dim::LENGTH, "the extreme-fibre distance")
        });
        let shear_peak = a.get("shear_peak").map(|v| {
            self.s
                .positive(v, Dim::DIMENSIONLESS, "the peak shear ratio")
        });
        if matches!(fibre, Some(None)) || matches!(shear_peak, Some(None)) {
            return None;
        }
        let (fibre, shear_peak) = (fibre.flatten(), shear_peak.flatten());
        let sec = match name {
            "rect" => {
                let w = get(self, "width", Dim::LENGTH, "the width");
                let t = get(self, "thickness", Dim::LENGTH, "the thickness");
                let (w, t) = (w?, t?);
                Sec {
                    a: w * t,
                    i: w * t.powi(3) / 12.0,
                    kappa: KAPPA_RECT,
                    c: Some(0.5 * t),
                    shear_peak: Some(SHEAR_PEAK_RECT),
                    at: c.span,
                }
            }
            "circle" => {
                let d = get(self, "d", Dim::LENGTH, "the diameter")?;
                Sec {
                    a: std::f64::consts::PI * d * d / 4.0,
                    i: std::f64::consts::PI * d.powi(4) / 64.0,
                    kappa: KAPPA_CIRCLE,
                    c: Some(0.5 * d),
                    shear_peak: Some(SHEAR_PEAK_CIRCLE),
                    at: c.span,
                }
            }
            "tube" => {
                let o = get(self, "outer", Dim::LENGTH, "the outer diameter");
                let i = get(self, "inner", Dim::LENGTH, "the inner diameter");
                let (o, i) = (o?, i?);
                if i >= o {
                    if let Some(v) = a.get("inner") {
                        self.s.out_of_range(
                            v.span,
                            "the inner diameter must be smaller than the outer".into(),
                            "inner ≥ outer",
                            None,
                        );
                    }
                    return None;
                }
                Sec {
                    a: std::f64::consts::PI * (o * o - i * i) / 4.0,
                    i: std::f64::consts::PI * (o.powi(4) - i.powi(4)) / 64.0,
                    kappa: kappa_tube(i / o),
                    c: Some(0.5 * o),
                    shear_peak: Some(shear_peak_tube(i / o)),
                    at: c.span,
                }
            }
            _ => {
                let ar = get(self, "A", Dim::AREA, "the area");
                let i = get(self, "I", Dim::SECOND_MOMENT, "the second moment");
                if !a.contains_key("kappa") {
                    get(self, "kappa", Dim::DIMENSIONLESS, "the shear factor");
                }
                Sec {
                    a: ar?,
                    i: i?,
                    kappa: 1.0,
                    c: fibre,
                    shear_peak,
                    at: c.span,
                }
            }
        };
        match kappa {
            Some(Some(k)) => Some(Sec { kappa: k, ..sec }),
            Some(None) => None,
            None if name == "explicit" => None,
            None => Some(sec),
        }
    }
}
