//! Profiles that are not finite inside the run, found at check time.
//!
//! Stage: check (after lowering, when the duration is known). Works on the
//! syntax tree so a fault points at the offending subexpression. Every
//! formula and every piece of a piecewise profile is examined on the part of
//! `[0, duration]` it covers, in the profile's written time unit:
//!
//! - *sampling*: the expression is evaluated densely, at every time step,
//!   at each piece's start and just before its (open) end, and at the end of
//!   the run; the first subexpression whose value stops being finite while
//!   its operands are finite is the fault (this finds `0/0`, `ln(0)`,
//!   overflow of `exp`, ... at times the solver will evaluate);
//! - *analysis*: each denominator, `ln`/`sqrt` argument, `tan` argument and
//!   power base is searched for roots and sign changes between the samples
//!   (bisection, and golden-section refinement of local minima for double
//!   roots); a root of a denominator is a fault only if it is a pole (the
//!   quotient grows without bound next to it), so removable cases such as
//!   `(t - 1)/(t - 1)` away from evaluated times pass.
//!
//! A pole exactly at the open end of a piece is not inside the piece and
//! passes; so does anything after the end of the run.

use super::units;
use super::values::num;
use crate::diag::MechError;
use crate::source::Span;
use crate::syntax::ast::{self, BinOp, ExprKind, Item, LoadSpec, Value, ValueKind};

/// Uniform samples per interval (besides breakpoints and time steps).
const SAMPLES: usize = 1024;
/// At most this many time steps are evaluated individually per interval.
const MAX_STEPS: f64 = 20_000.0;

/// Check every time profile of `file` on `[0, duration]` \[s\], with the
/// run's time `step` \[s\]; one error per faulty profile.
pub(crate) fn audit(file: &ast::File, duration: f64, step: f64) -> Vec<MechError> {
    let mut out = Vec::new();
    let mut one = |owner: String, v: &Value, duration: f64| {
        if let Some(e) = profile(&owner, v, duration, step) {
            out.push(e);
        }
    };
    for item in &file.items {
        match item {
            Item::Input(l) => load(l, "input", duration, &mut one),
            Item::Ground { name, opts, .. } => {
                for o in opts {
                    if let ast::GroundOpt::Rotation(v, _) = o {
                        one(format!("the rotation of `{}`", name.name), v, duration);
                    }
                }
            }
            // Static loads are evaluated at t = 0 only.
            Item::Initial(ast::Initial::Static { loads, .. }) => {
                for l in loads {
                    load(l, "static input", 0.0, &mut one);
                }
            }
            _ => {}
        }
    }
    out
}

fn load(l: &ast::LoadDecl, kind: &str, duration: f64, one: &mut impl FnMut(String, &Value, f64)) {
    let name = &l.name.name;
    match &l.spec {
        LoadSpec::Torque { value, .. } | LoadSpec::Moment { value, .. } => {
            one(format!("{kind} `{name}`"), value, duration)
        }
        LoadSpec::Force { value, .. } => {
            one(format!("{kind} `{name}` (x)"), &value.x, duration);
            one(format!("{kind} `{name}` (y)"), &value.y, duration);
        }
    }
}

/// One interval of a profile, in the written time unit.
struct Interval<'e> {
    expr: &'e ast::Expr,
    a: f64,
    b: f64,
    /// `b` itself is evaluated (the end of the run), not just approached.
    closed: bool,
    /// How to name the interval in a hint.
    what: String,
    /// Time steps in the written unit.
    step: f64,
}

fn profile(owner: &str, v: &Value, duration: f64, step: f64) -> Option<MechError> {
    let (head, intervals): (&ast::ProfileHead, Vec<Interval<'_>>) = match &v.kind {
        ValueKind::Formula(head, e) => {
            let ts = units::parse_unit(&head.time_unit.0).ok()?.scale;
            let end = finite(duration / ts)?;
            let u = &head.time_unit.0;
            let what = format!("the run, 0 ≤ t ≤ {} {u}", num(end));
            (
                head,
                vec![Interval {
                    expr: e,
                    a: 0.0,
                    b: end,
                    closed: true,
                    what,
                    step: step / ts,
                }],
            )
        }
        ValueKind::Piecewise(head, pieces) => {
            let ts = units::parse_unit(&head.time_unit.0).ok()?.scale;
            let end = finite(duration / ts)?;
            let u = &head.time_unit.0;
            let list = pieces
                .iter()
                .filter(|p| p.from <= end)
                .map(|p| {
                    let to = p.to.unwrap_or(f64::INFINITY);
                    let what = match p.to {
                        Some(to) => format!("the piece {} ≤ t < {} {u}", num(p.from), num(to)),
                        None => format!("the piece {} ≤ t", num(p.from)),
                    };
                    Interval {
                        expr: &p.value,
                        a: p.from.max(0.0),
                        b: to.min(end),
                        closed: to > end,
                        what,
                        step: step / ts,
                    }
                })
                .collect();
            (head, list)
        }
        _ => return None,
    };
    let u = &head.time_unit.0;
    let mut best: Option<Fault<'_>> = None;
    let mut best_what = String::new();
    for iv in &intervals {
        if let Some(f) = examine(iv) {
            if best.as_ref().is_none_or(|b| f.t < b.t) {
                best = Some(f);
                best_what.clone_from(&iv.what);
            }
        }
    }
    best.map(|f| f.diagnostic(owner, u, &best_what))
}

// ---------------------------------------------------------------- faults

/// What went wrong at one node.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// `x / 0` with `x ≠ 0`, or a pole found by analysis.
    DivZero,
    /// `0 / 0` at an evaluated time.
    ZeroOverZero,
    /// `ln(x)`, `x ≤ 0`.
    Ln,
    /// `sqrt(x)`, `x < 0`.
    Sqrt,
    /// `tan(x)` at an odd multiple of π/2.
    Tan,
    /// `x ^ y` undefined or infinite.
    Pow,
    /// A finite computation that overflowed.
    Overflow,
}

/// A fault: which node, what, when.
struct Fault<'e> {
    /// The subexpression to point at (a denominator, an argument, a node).
    at: &'e ast::Expr,
    kind: Kind,
    /// Time in the written unit.
    t: f64,
}

/// Evaluate `e` at `t`; the innermost node whose value is not finite while
/// its operands are is returned as the fault.
fn eval(e: &ast::Expr, t: f64) -> Result<f64, Fault<'_>> {
    let fault = |at, kind| Err(Fault { at, kind, t });
    match &e.kind {
        ExprKind::Num(x) if x.is_finite() => Ok(*x),
        ExprKind::Num(_) => fault(e, Kind::Overflow),
        ExprKind::T => Ok(t),
        // (bound before the audit runs; an unknown name is an error then)
        ExprKind::Param(_) => Ok(0.0),
        ExprKind::Neg(a) => Ok(-eval(a, t)?),
        ExprKind::Bin(op, x, y) => {
            let (a, b) = (eval(x, t)?, eval(y, t)?);
            let r = match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                BinOp::Pow => a.powf(b),
            };
            if r.is_finite() {
                return Ok(r);
            }
            match op {
                BinOp::Div if b == 0.0 && a == 0.0 => fault(y, Kind::ZeroOverZero),
                BinOp::Div if b == 0.0 => fault(y, Kind::DivZero),
                BinOp::Pow => fault(e, Kind::Pow),
                _ => fault(e, Kind::Overflow),
            }
        }
        ExprKind::Call(f, a) => {
            let x = eval(a, t)?;
            let (r, kind) = match f.as_str() {
                "sin" => (x.sin(), Kind::Overflow),
                "cos" => (x.cos(), Kind::Overflow),
                "tan" => (x.tan(), Kind::Tan),
                "exp" => (x.exp(), Kind::Overflow),
                "ln" => (x.ln(), Kind::Ln),
                "sqrt" => (x.sqrt(), Kind::Sqrt),
                _ => (x.abs(), Kind::Overflow),
            };
            match (r.is_finite(), kind) {
                (true, _) => Ok(r),
                (false, Kind::Ln | Kind::Sqrt | Kind::Tan) => fault(a, kind),
                (false, _) => fault(e, kind),
            }
        }
    }
}

/// Earliest fault of one interval: sampling, then analysis of every node.
fn examine<'e>(iv: &Interval<'e>) -> Option<Fault<'e>> {
    let ts = times(iv);
    let mut best = ts
        .iter()
        .position(|&t| eval(iv.expr, t).is_err())
        .and_then(|i| {
            // Bisect from the last good sample towards the first bad one.
            let (mut lo, mut hi) = (if i > 0 { ts[i - 1] } else { ts[i] }, ts[i]);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                match eval(iv.expr, mid) {
                    Ok(_) => lo = mid,
                    Err(_) => hi = mid,
                }
            }
            eval(iv.expr, hi).err()
        });
    let mut keep = |f: Fault<'e>| {
        if best.as_ref().is_none_or(|b| f.t < b.t) {
            best = Some(f);
        }
    };
    if iv.b > iv.a {
        visit(iv.expr, &mut |node| {
            if let Some(f) = analyse(node, iv) {
                keep(f);
            }
        });
    }
    best
}

fn visit<'e>(e: &'e ast::Expr, f: &mut impl FnMut(&'e ast::Expr)) {
    f(e);
    match &e.kind {
        ExprKind::Num(_) | ExprKind::T | ExprKind::Param(_) => {}
        ExprKind::Neg(a) | ExprKind::Call(_, a) => visit(a, f),
        ExprKind::Bin(_, x, y) => {
            visit(x, f);
            visit(y, f);
        }
    }
}

/// The times to sample: uniform, the breakpoints (the end's left side when
/// it is open), and the time steps when there are not too many.
fn times(iv: &Interval<'_>) -> Vec<f64> {
    let (a, b) = (iv.a, iv.b);
    if b <= a {
        return vec![a];
    }
    let w = b - a;
    let mut ts: Vec<f64> = (0..SAMPLES)
        .map(|i| a + w * i as f64 / SAMPLES as f64)
        .collect();
    ts.push(if iv.closed { b } else { b - w * 1e-9 });
    if iv.step > 0.0 && w / iv.step <= MAX_STEPS {
        let first = (a / iv.step).ceil();
        for k in 0..=(MAX_STEPS as usize + 1) {
            let t = (first + k as f64) * iv.step;
            if t > b || (!iv.closed && t >= b) {
                break;
            }
            ts.push(t);
        }
    }
    ts.sort_by(f64::total_cmp);
    ts
}

/// Uniform samples of the open or closed interval (for root searches).
fn grid(iv: &Interval<'_>) -> Vec<f64> {
    let w = iv.b - iv.a;
    let mut ts: Vec<f64> = (0..SAMPLES)
        .map(|i| iv.a + w * i as f64 / SAMPLES as f64)
        .collect();
    if iv.closed {
        ts.push(iv.b);
    }
    ts
}

/// Domain analysis of one node: a pole of a division, `tan` or a negative
/// power, or where an `ln`/`sqrt`/fractional-power argument goes negative.
fn analyse<'e>(node: &'e ast::Expr, iv: &Interval<'e>) -> Option<Fault<'e>> {
    let fault = |at, kind, t| Some(Fault { at, kind, t });
    match &node.kind {
        ExprKind::Bin(BinOp::Div, _, den) => {
            let t = pole(node, |t| eval(den, t).ok(), iv)?;
            fault(den, Kind::DivZero, t)
        }
        ExprKind::Bin(BinOp::Pow, base, exp) => {
            let p = constant(exp)?;
            let mut found = None;
            if p < 0.0 {
                found = pole(node, |t| eval(base, t).ok(), iv).map(|t| (t, Kind::Pow));
            }
            if p.fract() != 0.0 {
                if let Some(t) = first_below(|t| eval(base, t).ok(), iv, false) {
                    if found.is_none_or(|f| t < f.0) {
                        found = Some((t, Kind::Pow));
                    }
                }
            }
            found.and_then(|(t, k)| fault(base, k, t))
        }
        ExprKind::Call(f, arg) => match f.as_str() {
            "ln" => fault(arg, Kind::Ln, first_below(|t| eval(arg, t).ok(), iv, true)?),
            "sqrt" => fault(
                arg,
                Kind::Sqrt,
                first_below(|t| eval(arg, t).ok(), iv, false)?,
            ),
            "tan" => {
                let t = pole(node, |t| eval(arg, t).ok().map(f64::cos), iv)?;
                fault(arg, Kind::Tan, t)
            }
            _ => None,
        },
        _ => None,
    }
}

/// The value of an expression without `t`.
fn constant(e: &ast::Expr) -> Option<f64> {
    let mut has_t = false;
    visit(e, &mut |n| has_t |= matches!(n.kind, ExprKind::T));
    if has_t {
        None
    } else {
        eval(e, 0.0).ok()
    }
}

/// The earliest root of `g` on the interval at which `node` has a pole (its
/// magnitude grows without bound towards the root). Removable roots (the
/// node stays bounded) are skipped.
fn pole(node: &ast::Expr, g: impl Fn(f64) -> Option<f64>, iv: &Interval<'_>) -> Option<f64> {
    let w = iv.b - iv.a;
    roots(&g, iv).into_iter().find(|&r| {
        // A root at the open end is outside the piece.
        if !iv.closed && r >= iv.b {
            return false;
        }
        let mag = |h: f64| -> f64 {
            [r - h, r + h]
                .into_iter()
                .filter(|t| *t >= iv.a && *t <= iv.b)
                .filter_map(|t| eval(node, t).ok())
                .map(f64::abs)
                .fold(0.0, f64::max)
        };
        let (near, far) = (mag(w * 1e-7), mag(w * 1e-4));
        !(near.is_finite() && far.is_finite()) || near > 100.0 * far + f64::MIN_POSITIVE
    })
}

/// Roots of `g` on the interval, in increasing order: exact zeros at
/// samples, sign changes (bisection; a jump where `g` stays large is not a
/// root) and local minima of `|g|` that reach zero (double roots).
fn roots(g: &impl Fn(f64) -> Option<f64>, iv: &Interval<'_>) -> Vec<f64> {
    let ts = grid(iv);
    let vs: Vec<Option<f64>> = ts.iter().map(|&t| g(t)).collect();
    let scale = vs.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    let mut out = Vec::new();
    for i in 0..ts.len() {
        let Some(v) = vs[i] else { continue };
        if v == 0.0 {
            out.push(ts[i]);
            continue;
        }
        if i == 0 {
            continue;
        }
        let Some(u) = vs[i - 1] else { continue };
        if u != 0.0 && u.signum() != v.signum() {
            let (mut lo, mut hi, mut glo) = (ts[i - 1], ts[i], u);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                match g(mid) {
                    Some(0.0) => {
                        lo = mid;
                        hi = mid;
                        break;
                    }
                    Some(m) if m.signum() == glo.signum() => {
                        lo = mid;
                        glo = m;
                    }
                    Some(_) => hi = mid,
                    None => break,
                }
            }
            let small = [lo, hi]
                .into_iter()
                .filter_map(g)
                .map(f64::abs)
                .fold(f64::INFINITY, f64::min);
            if small <= 1e-6 * scale {
                out.push(if g(lo).is_some_and(|x| x == 0.0) {
                    lo
                } else {
                    hi
                });
            }
        } else if i + 1 < ts.len() {
            // A dip of |g| towards zero between samples.
            if let Some(n) = vs[i + 1] {
                if v.abs() <= u.abs() && v.abs() <= n.abs() && u.signum() == n.signum() {
                    let (t, m) = golden(|t| g(t).map(f64::abs), ts[i - 1], ts[i + 1]);
                    if m <= 1e-10 * scale {
                        out.push(t);
                    }
                }
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

/// The first time at which `g < 0` (or `g ≤ 0` with `or_zero`), at a sample,
/// by bisection towards the crossing, or inside a dip between samples.
fn first_below(g: impl Fn(f64) -> Option<f64>, iv: &Interval<'_>, or_zero: bool) -> Option<f64> {
    let bad = |x: f64| x < 0.0 || (or_zero && x == 0.0);
    let ts = grid(iv);
    let vs: Vec<Option<f64>> = ts.iter().map(|&t| g(t)).collect();
    for i in 0..ts.len() {
        let Some(v) = vs[i] else { continue };
        let prev = if i > 0 { vs[i - 1] } else { None };
        if bad(v) {
            let Some(u) = prev else { return Some(ts[i]) };
            let (mut lo, mut hi) = (ts[i - 1], ts[i]);
            debug_assert!(!bad(u));
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                match g(mid) {
                    Some(m) if bad(m) => hi = mid,
                    Some(_) => lo = mid,
                    None => break,
                }
            }
            return Some(hi);
        }
        if let (Some(u), Some(n)) = (prev, vs.get(i + 1).copied().flatten()) {
            if v <= u && v <= n {
                let (t, m) = golden(&g, ts[i - 1], ts[i + 1]);
                if bad(m) {
                    return Some(t);
                }
            }
        }
    }
    None
}

/// Golden-section search for the minimum of `f` on `[a, b]`: `(t, f(t))`.
fn golden(f: impl Fn(f64) -> Option<f64>, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let val = |t: f64| f(t).unwrap_or(f64::INFINITY);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (val(c), val(d));
    for _ in 0..80 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = val(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = val(d);
        }
    }
    if fc < fd {
        (c, fc)
    } else {
        (d, fd)
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// A time for messages: 6 significant digits, no float noise.
fn time(t: f64) -> String {
    if t == 0.0 {
        return "0".into();
    }
    let r: f64 = format!("{t:.5e}").parse().unwrap_or(t);
    format!("{r}")
}

impl Fault<'_> {
    fn diagnostic(&self, owner: &str, unit: &str, what: &str) -> MechError {
        let at: Span = self.at.span;
        let t = format!("t = {} {unit}", time(self.t));
        let (message, label, help) = match self.kind {
            Kind::DivZero => (
                format!("{owner} divides by zero at {t}"),
                format!("this is 0 at {t}"),
                format!(
                    "{what} holds {t}, where the profile is infinite; keep the denominator \
                     away from zero there, or end the piece before the pole"
                ),
            ),
            Kind::ZeroOverZero => (
                format!("{owner} is 0/0 at {t}"),
                format!("numerator and denominator are 0 at {t}"),
                format!(
                    "the limit may be finite, but the solver evaluates the formula as \
                     written at {t}: cancel the common factor, or give that time a piece \
                     of its own with the limit value"
                ),
            ),
            Kind::Ln => (
                format!("{owner} takes `ln` of a number ≤ 0 at {t}"),
                format!("this is ≤ 0 from {t}"),
                format!("`ln` needs a positive argument on all of {what}"),
            ),
            Kind::Sqrt => (
                format!("{owner} takes `sqrt` of a negative number at {t}"),
                format!("this is negative from {t}"),
                format!("`sqrt` needs an argument ≥ 0 on all of {what}"),
            ),
            Kind::Tan => (
                format!("{owner} reaches a pole of `tan` at {t}"),
                format!("this is an odd multiple of π/2 at {t}"),
                format!("`tan` is infinite at ±π/2, ±3π/2, ...; keep its argument away from them on {what}"),
            ),
            Kind::Pow => (
                format!("{owner} raises a number to a power where it is not defined, at {t}"),
                format!("this base is 0 or negative at {t}"),
                format!(
                    "a negative base needs an integer exponent, and 0 a positive one, on all of {what}"
                ),
            ),
            Kind::Overflow => (
                format!("{owner} overflows at {t}"),
                format!("this is infinite at {t}"),
                format!(
                    "the value exceeds the largest number (about 1.8e308) on {what}; \
                     `exp(x)` overflows for x > 709"
                ),
            ),
        };
        MechError::Invalid {
            message,
            at,
            label,
            help: Some(help),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Faults of `piecewise`/`formula` text `profile` with duration 2 s, step 5 ms.
    fn faults(profile: &str) -> Vec<String> {
        let text = format!("mechanism m\ninput M = torque on a at O = {profile}\n");
        let file = crate::syntax::parse(&text).expect("test profile parses");
        audit(&file, 2.0, 0.005)
            .into_iter()
            .map(|e| match e {
                MechError::Invalid { message, at, .. } => {
                    format!("{message} @ {}", &text[at.offset()..at.offset() + at.len()])
                }
                other => format!("{other:?}"),
            })
            .collect()
    }

    #[test]
    fn the_issue_profile_is_a_pole_at_0_9_s() {
        let f = faults(
            "piecewise(t [s]) [N*m] { 0 <= t < 0.7 : 0.01\n 0.7 <= t < 1.2 : 0.01 - 0.02(t - 0.7) / (t - 0.9)\n 1.2 <= t : 0 }",
        );
        assert_eq!(f, ["input `M` divides by zero at t = 0.9 s @ t - 0.9"]);
    }

    #[test]
    fn a_pole_between_samples_and_steps_is_found() {
        let f = faults("formula(t [s]) [N*m] { 1 / (t - 1.23456789) }");
        assert_eq!(
            f,
            ["input `M` divides by zero at t = 1.23457 s @ t - 1.23456789"]
        );
        // A double root has no sign change.
        let f = faults("formula(t [s]) [N*m] { 1 / ((t - 0.3333)*(t - 0.3333)) }");
        assert_eq!(f.len(), 1, "{f:?}");
        assert!(f[0].contains("t = 0.3333 s"), "{f:?}");
    }

    #[test]
    fn benign_profiles_pass() {
        for p in [
            // pole after the run, pole outside its piece, pole at an open end
            "formula(t [s]) [N*m] { 1 / (t - 2.5) }",
            "piecewise(t [s]) [N*m] { 0 <= t < 1 : 1/(t - 1.5)\n 1 <= t : 0 }",
            "piecewise(t [s]) [N*m] { 0 <= t < 1 : 1/(t - 1)\n 1 <= t : 0 }",
            // removable at a time no step hits
            "formula(t [s]) [N*m] { (t - 0.1234567)/(t - 0.1234567) }",
            "formula(t [s]) [N*m] { sqrt((t - 1)*(t - 1)) + ln(t + 1) + tan(t/2) }",
            "formula(t [s]) [N*m] { exp(t) + sqrt(t) + t^0.5 + (t+1)^(-2) }",
            // the run is 2000 ms
            "formula(t [ms]) [N*m] { 1 / (t - 2500) }",
        ] {
            assert_eq!(faults(p), Vec::<String>::new(), "{p}");
        }
    }

    #[test]
    fn domain_errors_point_at_the_argument() {
        assert_eq!(
            faults("formula(t [s]) [N*m] { sqrt(1 - t) }"),
            ["input `M` takes `sqrt` of a negative number at t = 1 s @ 1 - t"]
        );
        assert_eq!(
            faults("formula(t [s]) [N*m] { 0.1 * ln(t) }"),
            ["input `M` takes `ln` of a number ≤ 0 at t = 0 s @ t"]
        );
        let f = faults("formula(t [s]) [N*m] { tan(t) }");
        assert_eq!(f, ["input `M` reaches a pole of `tan` at t = 1.5708 s @ t"]);
        let f = faults("formula(t [s]) [N*m] { exp(400 t) }");
        assert_eq!(f.len(), 1, "{f:?}");
        assert!(
            f[0].starts_with("input `M` overflows at t = 1.7744"),
            "{f:?}"
        );
        assert_eq!(
            faults("formula(t [s]) [N*m] { sin(t)/t }"),
            ["input `M` is 0/0 at t = 0 s @ t"]
        );
    }
}
