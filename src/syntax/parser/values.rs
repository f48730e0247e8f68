//! Lowering of values into the AST: strings, property blocks, paths, calls, vectors, quantities with
//! units, property values, profile heads and pieces, and arithmetic
//! expressions (with the operand-count guard against deep trees).

use super::{ident, internal, kids, next, parse_num, span_of, too_long, Rule, MAX_OPERANDS};
use crate::diag::MechError;
use crate::source::Span;
use crate::syntax::ast::*;
use pest::iterators::Pair;

pub(super) fn string_text(p: &Pair<'_, Rule>) -> String {
    let s = p.as_str();
    s.trim_start_matches('"').trim_end_matches('"').to_string()
}

pub(super) fn build_block(p: Pair<'_, Rule>) -> Result<Vec<Property>, MechError> {
    let mut props = Vec::new();
    for prop in kids(p) {
        props.push(build_property(prop)?);
    }
    Ok(props)
}

/// One `key = value`.
pub(super) fn build_property(prop: Pair<'_, Rule>) -> Result<Property, MechError> {
    let span = span_of(&prop);
    let mut it = kids(prop);
    let key = ident(next(&mut it, "property key")?);
    let value = build_value(next(&mut it, "property value")?)?;
    Ok(Property { key, value, span })
}

pub(super) fn build_path(p: Pair<'_, Rule>) -> Result<Path, MechError> {
    let span = span_of(&p);
    let mut parts = Vec::new();
    for c in kids(p) {
        match c.as_rule() {
            Rule::ident => parts.push(PathPart::Name(ident(c))),
            Rule::at_u => {
                let s = span_of(&c);
                let q = kids(c)
                    .find(|x| x.as_rule() == Rule::quantity)
                    .ok_or_else(|| internal("at_u"))?;
                parts.push(PathPart::AtU(build_quantity(q)?, s));
            }
            _ => return Err(internal("path part")),
        }
    }
    Ok(Path { parts, span })
}

pub(super) fn build_call(p: Pair<'_, Rule>) -> Result<Call, MechError> {
    let span = span_of(&p);
    let mut it = kids(p);
    let name = ident(next(&mut it, "call name")?);
    let mut args = Vec::new();
    for a in it {
        let aspan = span_of(&a);
        let mut ai = kids(a);
        let first = next(&mut ai, "arg")?;
        let (key, value) = if first.as_rule() == Rule::ident {
            (
                Some(ident(first)),
                build_value(next(&mut ai, "arg value")?)?,
            )
        } else {
            (None, build_value(first)?)
        };
        args.push(Arg {
            key,
            value,
            span: aspan,
        });
    }
    Ok(Call { name, args, span })
}

pub(super) fn build_vector(p: Pair<'_, Rule>) -> Result<Vector, MechError> {
    let span = span_of(&p);
    let mut it = kids(p);
    let x = build_value(next(&mut it, "vector x")?)?;
    let y = build_value(next(&mut it, "vector y")?)?;
    Ok(Vector {
        x: Box::new(x),
        y: Box::new(y),
        span,
    })
}

pub(super) fn build_quantity(p: Pair<'_, Rule>) -> Result<Quantity, MechError> {
    let span = span_of(&p);
    let mut sign = 1.0;
    let mut value = 0.0;
    let mut unit = None;
    for c in kids(p) {
        match c.as_rule() {
            Rule::minus => sign = -1.0,
            Rule::plus => {}
            Rule::number => value = parse_num(&c)?,
            Rule::ratio => {
                let d = next(&mut kids(c), "ratio")?;
                value /= parse_num(&d)?;
            }
            Rule::unit => unit = Some((c.as_str().to_string(), span_of(&c))),
            _ => return Err(internal("quantity part")),
        }
    }
    Ok(Quantity {
        value: sign * value,
        unit,
        span,
    })
}

pub(super) fn build_value(p: Pair<'_, Rule>) -> Result<Value, MechError> {
    let span = span_of(&p);
    let inner = next(&mut kids(p), "value")?;
    let kind = match inner.as_rule() {
        Rule::quantity => ValueKind::Quantity(build_quantity(inner)?),
        Rule::call => ValueKind::Call(build_call(inner)?),
        Rule::vector => ValueKind::Vector(build_vector(inner)?),
        Rule::string => ValueKind::Str(string_text(&inner)),
        Rule::path_value => {
            let mut it = kids(inner);
            let path = build_path(next(&mut it, "path")?)?;
            let block = match it.next() {
                Some(b) => Some(build_block(b)?),
                None => None,
            };
            ValueKind::Path(path, block)
        }
        Rule::piecewise => {
            let mut it = kids(inner);
            let head = build_head(next(&mut it, "piecewise head")?)?;
            let mut pieces = Vec::new();
            for pc in it {
                pieces.push(build_piece(pc)?);
            }
            ValueKind::Piecewise(head, pieces)
        }
        Rule::formula => {
            let mut it = kids(inner);
            let head = build_head(next(&mut it, "formula head")?)?;
            let e = build_expr(next(&mut it, "formula expr")?)?;
            ValueKind::Formula(head, e)
        }
        Rule::table => {
            let mut pts = Vec::new();
            for tp in kids(inner) {
                let mut ti = kids(tp);
                let t = build_quantity(next(&mut ti, "table t")?)?;
                let v = build_quantity(next(&mut ti, "table v")?)?;
                pts.push((t, v));
            }
            ValueKind::Table(pts)
        }
        _ => return Err(internal("value kind")),
    };
    Ok(Value { kind, span })
}

pub(super) fn build_head(p: Pair<'_, Rule>) -> Result<ProfileHead, MechError> {
    let mut boxes = kids(p).filter(|c| c.as_rule() == Rule::unit_box);
    let mut unit_of = |what: &str| -> Result<(String, Span), MechError> {
        let b = boxes.next().ok_or_else(|| internal(what))?;
        let u = next(&mut kids(b), what)?;
        Ok((u.as_str().to_string(), span_of(&u)))
    };
    let time_unit = unit_of("time unit")?;
    let value_unit = unit_of("value unit")?;
    Ok(ProfileHead {
        time_unit,
        value_unit,
    })
}

pub(super) fn signed(p: Pair<'_, Rule>) -> Result<f64, MechError> {
    let mut sign = 1.0;
    let mut v = 0.0;
    for c in kids(p) {
        match c.as_rule() {
            Rule::minus => sign = -1.0,
            Rule::number => v = parse_num(&c)?,
            _ => return Err(internal("signed number")),
        }
    }
    Ok(sign * v)
}

pub(super) fn build_piece(p: Pair<'_, Rule>) -> Result<Piece, MechError> {
    let span = span_of(&p);
    let mut from = 0.0;
    let mut to = None;
    let mut value = None;
    let mut seen_lt = false;
    let mut bounds_end = span.offset();
    for c in kids(p) {
        match c.as_rule() {
            Rule::signed_number => {
                let v = signed(c.clone())?;
                bounds_end = c.as_span().end();
                if seen_lt {
                    to = Some(v);
                } else {
                    from = v;
                }
            }
            Rule::le => {}
            Rule::t_var => bounds_end = bounds_end.max(c.as_span().end()),
            Rule::lt => seen_lt = true,
            Rule::expr => value = Some(build_expr(c)?),
            _ => return Err(internal("piece part")),
        }
    }
    Ok(Piece {
        from,
        to,
        value: value.ok_or_else(|| internal("piece value"))?,
        bounds_span: (span.offset(), bounds_end - span.offset()).into(),
        span,
    })
}

pub(super) fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    let start = a.span.offset();
    let end = b.span.offset() + b.span.len();
    Expr {
        kind: ExprKind::Bin(op, Box::new(a), Box::new(b)),
        span: (start, end.saturating_sub(start)).into(),
    }
}

pub(super) fn build_expr(p: Pair<'_, Rule>) -> Result<Expr, MechError> {
    let span = span_of(&p);
    match p.as_rule() {
        Rule::expr => {
            let mut it = kids(p);
            let mut acc = build_expr(next(&mut it, "expr term")?)?;
            let mut n = 1;
            while let Some(op) = it.next() {
                n += 1;
                if n > MAX_OPERANDS {
                    return Err(too_long(span));
                }
                let rhs = build_expr(next(&mut it, "expr rhs")?)?;
                let op = if op.as_rule() == Rule::plus {
                    BinOp::Add
                } else {
                    BinOp::Sub
                };
                acc = bin(op, acc, rhs);
            }
            Ok(acc)
        }
        Rule::term => {
            let mut it = kids(p);
            let mut acc = build_expr(next(&mut it, "term factor")?)?;
            let mut n = 1;
            while let Some(c) = it.next() {
                n += 1;
                if n > MAX_OPERANDS {
                    return Err(too_long(span));
                }
                match c.as_rule() {
                    Rule::times | Rule::divide => {
                        let rhs = build_expr(next(&mut it, "term rhs")?)?;
                        let op = if c.as_rule() == Rule::times {
                            BinOp::Mul
                        } else {
                            BinOp::Div
                        };
                        acc = bin(op, acc, rhs);
                    }
                    Rule::implicit => {
                        let rhs = build_expr(next(&mut kids(c), "implicit")?)?;
                        acc = bin(BinOp::Mul, acc, rhs);
                    }
                    _ => return Err(internal("term part")),
                }
            }
            Ok(acc)
        }
        Rule::unary => {
            let parts: Vec<_> = kids(p).collect();
            let n_neg = parts.iter().filter(|c| c.as_rule() == Rule::minus).count();
            if n_neg > MAX_OPERANDS {
                return Err(too_long(span));
            }
            let base = parts
                .into_iter()
                .find(|c| c.as_rule() == Rule::power)
                .ok_or_else(|| internal("unary"))?;
            let mut e = build_expr(base)?;
            for _ in 0..n_neg {
                e = Expr {
                    kind: ExprKind::Neg(Box::new(e)),
                    span,
                };
            }
            Ok(e)
        }
        Rule::power => {
            let mut it = kids(p);
            let base = build_expr(next(&mut it, "power base")?)?;
            match it.next() {
                Some(ex) => {
                    let ex = build_expr(ex)?;
                    Ok(bin(BinOp::Pow, base, ex))
                }
                None => Ok(base),
            }
        }
        Rule::number => Ok(Expr {
            kind: ExprKind::Num(parse_num(&p)?),
            span,
        }),
        Rule::t_var => Ok(Expr {
            kind: ExprKind::T,
            span,
        }),
        Rule::pi => Ok(Expr {
            kind: ExprKind::Num(std::f64::consts::PI),
            span,
        }),
        Rule::param_ref => Ok(Expr {
            kind: ExprKind::Param(p.as_str().to_string()),
            span,
        }),
        Rule::func_call => {
            let mut it = kids(p);
            let f = next(&mut it, "func name")?.as_str().to_string();
            let a = build_expr(next(&mut it, "func arg")?)?;
            Ok(Expr {
                kind: ExprKind::Call(f, Box::new(a)),
                span,
            })
        }
        _ => Err(internal("expression")),
    }
}
