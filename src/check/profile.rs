//! Time profiles: constant, piecewise, formula, ramp, sine, table → SI
//! [`Profile`]s; piecewise intervals checked for overlaps and gaps.

use super::suggest;
use super::units::{self, Dim};
use super::values::{as_ident, num, Sink};
use crate::diag::MechError;
use crate::model::{Expr, Func, Piece as MPiece, Profile};
use crate::syntax::ast::{self, BinOp, ExprKind, Value, ValueKind};

const PROFILE_KINDS: &[&str] = &["ramp", "sine", "piecewise", "formula", "table"];

impl Sink {
    /// A profile of dimension `dim` (value in SI, time in seconds).
    pub(crate) fn profile(&mut self, v: &Value, dim: Dim) -> Option<Profile> {
        match &v.kind {
            ValueKind::Quantity(q) => self.qty(q, dim).map(Profile::Constant),
            ValueKind::Piecewise(head, pieces) => {
                let (ts, vs) = self.head(head, dim)?;
                let mut bound = true;
                for p in pieces {
                    bound &= self.names_bound(&p.value);
                }
                if !bound {
                    return None;
                }
                self.piecewise(pieces, ts, vs)
            }
            ValueKind::Formula(head, e) => {
                let (ts, vs) = self.head(head, dim)?;
                if !self.names_bound(e) {
                    return None;
                }
                Some(Profile::Expr(scaled(lower_expr(e), ts, vs)))
            }
            ValueKind::Table(points) => self.table(points, v, dim),
            ValueKind::Call(c) => match c.name.name.as_str() {
                "ramp" => {
                    let a = self.args(
                        c,
                        &[
                            ("from", &[]),
                            ("to", &[]),
                            ("start", &["t0"]),
                            ("end", &["t1"]),
                        ],
                        "`ramp`",
                    );
                    let v0 = a.get("from").and_then(|x| self.val_qty(x, dim));
                    let v1 = a.get("to").and_then(|x| self.val_qty(x, dim));
                    let t0 = a.get("start").and_then(|x| self.val_qty(x, Dim::TIME));
                    let t1 = a.get("end").and_then(|x| self.val_qty(x, Dim::TIME));
                    for k in ["from", "to", "start", "end"] {
                        if !a.contains_key(k) {
                            self.missing(
                                "`ramp`",
                                k,
                                c.span,
                                Some(
                                    "write `ramp(from = 0 N, to = 5 N, start = 0 s, end = 1 s)`"
                                        .into(),
                                ),
                            );
                        }
                    }
                    let (v0, v1, t0, t1) = (v0?, v1?, t0?, t1?);
                    if t1 <= t0 {
                        self.out_of_range(
                            c.span,
                            format!(
                                "the ramp ends ({} s) before it starts ({} s)",
                                num(t1),
                                num(t0)
                            ),
                            "end ≤ start",
                            Some("`end` must be later than `start`"),
                        );
                        return None;
                    }
                    Some(Profile::Ramp { t0, t1, v0, v1 })
                }
                "sine" => {
                    let a = self.args(
                        c,
                        &[
                            ("amplitude", &[]),
                            ("frequency", &["f"]),
                            ("phase", &[]),
                            ("offset", &[]),
                        ],
                        "`sine`",
                    );
                    let amplitude = a.get("amplitude").and_then(|x| self.val_qty(x, dim));
                    let frequency = a
                        .get("frequency")
                        .and_then(|x| self.val_qty(x, Dim::FREQUENCY));
                    let phase = match a.get("phase") {
                        Some(x) => self.val_qty(x, Dim::ANGLE),
                        None => Some(0.0),
                    };
                    let offset = match a.get("offset") {
                        Some(x) => self.val_qty(x, dim),
                        None => Some(0.0),
                    };
                    for k in ["amplitude", "frequency"] {
                        if !a.contains_key(k) {
                            self.missing(
                                "`sine`",
                                k,
                                c.span,
                                Some("write `sine(amplitude = 1 N*m, frequency = 2 Hz)`".into()),
                            );
                        }
                    }
                    Some(Profile::Sine {
                        amplitude: amplitude?,
                        frequency: frequency?,
                        phase: phase?,
                        offset: offset?,
                    })
                }
                other => {
                    self.err(MechError::UnknownName {
                        kind: "profile".to_string(),
                        name: other.to_string(),
                        at: c.name.span,
                        help: suggest::help(other, PROFILE_KINDS, "profile"),
                    });
                    None
                }
            },
            _ => {
                let help = Some(format!(
                    "write a constant like `1 {}`, or `piecewise`, `formula`, `ramp`, `sine`, `table`",
                    dim.example_unit().unwrap_or("N")
                ));
                let expected = format!("{} or a profile", dim.describe());
                if let Some(i) = as_ident(v) {
                    if PROFILE_KINDS.contains(&i.name.as_str()) {
                        self.wrong_value(
                            v,
                            &expected,
                            Some(format!("`{}` needs its arguments", i.name)),
                        );
                        return None;
                    }
                }
                self.wrong_value(v, &expected, help);
                None
            }
        }
    }

    /// Whether every name in `e` was a parameter (substituted by
    /// `check::params`); each one that was not is reported.
    fn names_bound(&mut self, e: &ast::Expr) -> bool {
        match &e.kind {
            ExprKind::Param(name) => {
                if !self.broken_params.contains(name) {
                    let help = match suggest::closest(name, self.params.iter().map(String::as_str)) {
                        Some(p) => format!("did you mean `{p}`?"),
                        None => format!(
                            "an expression knows `t`, `pi`, sin, cos, tan, exp, ln, sqrt, abs and the file's parameters; declare it at top level, e.g. `param {name} = 2`"
                        ),
                    };
                    self.err(MechError::UnknownName {
                        kind: "parameter".to_string(),
                        name: name.clone(),
                        at: e.span,
                        help: Some(help),
                    });
                }
                false
            }
            ExprKind::Num(_) | ExprKind::T => true,
            ExprKind::Neg(a) | ExprKind::Call(_, a) => self.names_bound(a),
            ExprKind::Bin(_, x, y) => self.names_bound(x) & self.names_bound(y),
        }
    }

    /// Scales of `t` and the value from a profile head.
    fn head(&mut self, head: &ast::ProfileHead, dim: Dim) -> Option<(f64, f64)> {
        let t = self.unit(&head.time_unit.0, head.time_unit.1, Dim::TIME);
        let v = self.unit(&head.value_unit.0, head.value_unit.1, dim);
        Some((t?.scale, v?.scale))
    }

    fn piecewise(&mut self, pieces: &[ast::Piece], ts: f64, vs: f64) -> Option<Profile> {
        let mut ok = true;
        let mut order: Vec<&ast::Piece> = pieces.iter().collect();
        order.sort_by(|a, b| a.from.total_cmp(&b.from));
        for p in &order {
            if let Some(to) = p.to {
                if to <= p.from {
                    self.out_of_range(
                        p.bounds_span,
                        format!("empty interval: {} ≤ t < {}", num(p.from), num(to)),
                        "the end is not after the start",
                        None,
                    );
                    ok = false;
                }
            }
        }
        if let Some(first) = order.first() {
            if first.from > 0.0 {
                self.err(MechError::PiecewiseGap {
                    message: format!("no piece covers 0 ≤ t < {}", num(first.from)),
                    at: first.bounds_span,
                    label: "the first piece starts after 0".to_string(),
                });
                ok = false;
            }
        } else {
            return Some(Profile::Constant(0.0));
        }
        for w in order.windows(2) {
            let (a, b) = (w[0], w[1]);
            match a.to {
                None => {
                    self.err(MechError::PiecewiseOverlap {
                        message: format!(
                            "the open piece `{} <= t` overlaps the piece from t = {}",
                            num(a.from),
                            num(b.from)
                        ),
                        at: b.bounds_span,
                        other: a.bounds_span,
                    });
                    ok = false;
                }
                Some(to) if to > b.from => {
                    self.err(MechError::PiecewiseOverlap {
                        message: format!(
                            "pieces overlap on {} ≤ t < {}",
                            num(b.from),
                            num(to.min(b.to.unwrap_or(f64::INFINITY)))
                        ),
                        at: b.bounds_span,
                        other: a.bounds_span,
                    });
                    ok = false;
                }
                Some(to) if to < b.from => {
                    self.err(MechError::PiecewiseGap {
                        message: format!("no piece covers {} ≤ t < {}", num(to), num(b.from)),
                        at: b.bounds_span,
                        label: format!("the previous piece ends at t = {}", num(to)),
                    });
                    ok = false;
                }
                _ => {}
            }
        }
        if !ok {
            return None;
        }
        let out = order
            .iter()
            .map(|p| MPiece {
                from: p.from * ts,
                to: p.to.map_or(f64::INFINITY, |t| t * ts),
                value: scaled(lower_expr(&p.value), ts, vs),
            })
            .collect();
        Some(Profile::Piecewise(out))
    }

    fn table(
        &mut self,
        points: &[(ast::Quantity, ast::Quantity)],
        v: &Value,
        dim: Dim,
    ) -> Option<Profile> {
        let mut out = Vec::new();
        let mut ok = true;
        for (t, x) in points {
            let t_si = self.qty(t, Dim::TIME);
            let x_si = self.qty(x, dim);
            match (t_si, x_si) {
                (Some(a), Some(b)) => {
                    if let Some((prev, _)) = out.last() {
                        if a <= *prev {
                            self.out_of_range(
                                t.span,
                                "table times must increase".to_string(),
                                "not after the previous time",
                                None,
                            );
                            ok = false;
                        }
                    }
                    out.push((a, b));
                }
                _ => ok = false,
            }
        }
        if points.is_empty() {
            self.invalid(
                v.span,
                "a table needs at least one point".to_string(),
                "empty",
                Some("write `table { 0 s: 0 N, 1 s: 5 N }`".into()),
            );
            return None;
        }
        ok.then_some(Profile::Table(out))
    }
}

/// The expression with `t` in the written time unit and the value in the
/// written unit, converted to SI: `vs · e(t / ts)`.
fn scaled(e: Expr, ts: f64, vs: f64) -> Expr {
    #[allow(clippy::float_cmp)] // exact: only skip the no-op scaling
    let e = if ts == 1.0 { e } else { subst_t(e, ts) };
    #[allow(clippy::float_cmp)]
    let unit_scale = vs == 1.0;
    if unit_scale {
        e
    } else {
        Expr::Mul(Box::new(Expr::Num(vs)), Box::new(e))
    }
}

fn subst_t(e: Expr, ts: f64) -> Expr {
    let r = |a: Box<Expr>| Box::new(subst_t(*a, ts));
    match e {
        Expr::T => Expr::Div(Box::new(Expr::T), Box::new(Expr::Num(ts))),
        Expr::Num(x) => Expr::Num(x),
        Expr::Neg(a) => Expr::Neg(r(a)),
        Expr::Add(a, b) => Expr::Add(r(a), r(b)),
        Expr::Sub(a, b) => Expr::Sub(r(a), r(b)),
        Expr::Mul(a, b) => Expr::Mul(r(a), r(b)),
        Expr::Div(a, b) => Expr::Div(r(a), r(b)),
        Expr::Pow(a, b) => Expr::Pow(r(a), r(b)),
        Expr::Call(f, a) => Expr::Call(f, r(a)),
    }
}

/// AST expression → model expression (numbers as written).
pub(crate) fn lower_expr(e: &ast::Expr) -> Expr {
    let b = |x: &ast::Expr| Box::new(lower_expr(x));
    match &e.kind {
        ExprKind::Num(x) => Expr::Num(*x),
        // (reported by `names_bound` before any expression is lowered)
        ExprKind::Param(_) => Expr::Num(f64::NAN),
        ExprKind::T => Expr::T,
        ExprKind::Neg(a) => Expr::Neg(b(a)),
        ExprKind::Bin(op, x, y) => match op {
            BinOp::Add => Expr::Add(b(x), b(y)),
            BinOp::Sub => Expr::Sub(b(x), b(y)),
            BinOp::Mul => Expr::Mul(b(x), b(y)),
            BinOp::Div => Expr::Div(b(x), b(y)),
            BinOp::Pow => Expr::Pow(b(x), b(y)),
        },
        ExprKind::Call(f, a) => {
            let func = match f.as_str() {
                "sin" => Func::Sin,
                "cos" => Func::Cos,
                "tan" => Func::Tan,
                "exp" => Func::Exp,
                "ln" => Func::Ln,
                "sqrt" => Func::Sqrt,
                _ => Func::Abs,
            };
            Expr::Call(func, b(a))
        }
    }
}

#[allow(dead_code)]
fn _dim_check(_: units::Unit) {}
