//! pest parser for `grammar/mech.pest` and the conversion of pest pairs into
//! the [`ast`](super::ast). The only file that names pest types.

use super::ast::*;
use crate::diag::MechError;
use crate::source::Span;
use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;
use pest::Parser as _;

#[derive(pest_derive::Parser)]
#[grammar = "grammar/mech.pest"]
struct MechParser;

/// Parse a whole file.
pub(crate) fn parse_file(text: &str) -> Result<File, MechError> {
    // Deeply nested input must fail cleanly, not overflow the stack.
    pest::set_call_limit(std::num::NonZeroUsize::new(5_000_000));
    prescan(text)?;
    let mut pairs =
        MechParser::parse(Rule::file, text).map_err(|e| refine(text, syntax_error(e)))?;
    let file = pairs.next().ok_or_else(|| internal("empty parse"))?;
    build_file(file)
}

/// Deepest bracket nesting accepted (parser and tree builder recurse).
const MAX_DEPTH: usize = 32;
/// Most `^` accepted in a file (`^` nests to the right).
const MAX_POWERS: usize = 256;
/// Most operands in one sum or product (its tree is that deep).
const MAX_OPERANDS: usize = 256;

/// Reject input whose nesting could exhaust the stack, before parsing.
fn prescan(text: &str) -> Result<(), MechError> {
    let mut depth = 0usize;
    let mut powers = 0usize;
    let mut in_comment = false;
    let mut prev = ' ';
    for (i, c) in text.char_indices() {
        if in_comment {
            in_comment = c != '\n';
            continue;
        }
        match c {
            '/' if prev == '/' => in_comment = true,
            '(' | '[' | '{' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(MechError::Syntax {
                        message: format!("brackets nested more than {MAX_DEPTH} deep"),
                        at: (i, c.len_utf8()).into(),
                    });
                }
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            '^' => {
                powers += 1;
                if powers > MAX_POWERS {
                    return Err(MechError::Syntax {
                        message: format!("more than {MAX_POWERS} powers `^` in one file"),
                        at: (i, 1).into(),
                    });
                }
            }
            _ => {}
        }
        prev = c;
    }
    Ok(())
}

fn too_long(span: Span) -> MechError {
    MechError::Syntax {
        message: format!("expression with more than {MAX_OPERANDS} terms"),
        at: span,
    }
}

fn internal(what: &str) -> MechError {
    MechError::Internal {
        message: format!("parser: {what}"),
    }
}

/// The span of a pair without the whitespace and comments pest skipped
/// after its last token.
fn span_of(p: &Pair<'_, Rule>) -> Span {
    let start = p.as_span().start();
    (start, end_of(p) - start).into()
}

fn end_of(p: &Pair<'_, Rule>) -> usize {
    let full = p.as_span();
    let Some(last) = p.clone().into_inner().last() else {
        return full.end();
    };
    // After the last inner pair only literal tokens (e.g. a closing quote)
    // and skipped whitespace or comments can follow.
    let mut end = end_of(&last);
    let tail = &p.get_input()[end..full.end()];
    for (i, c) in tail.char_indices() {
        if c.is_whitespace() || tail[i..].starts_with("//") || tail[i..].starts_with("/*") {
            break;
        }
        end += c.len_utf8();
    }
    end
}

// ------------------------------------------------------------------ errors

/// Plain-words name of a rule in "expected ..." messages.
fn describe(rule: Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match rule {
        EOI => "end of file",
        ident | ground_kind => "a name",
        string | string_body => "a quoted string",
        number | signed_number => "a number",
        quantity => "a number with its unit",
        unit | unit_factor | unit_box => "a unit like `mm`",
        ratio => "`/`",
        minus => "`-`",
        plus => "`+`",
        lbrace => "`{`",
        rbrace => "`}`",
        lparen => "`(`",
        rparen => "`)`",
        lbracket => "`[`",
        rbracket => "`]`",
        eq => "`=`",
        comma => "`,`",
        semicolon => "`;`",
        colon => "`:`",
        kw_mechanism => "`mechanism`",
        kw_library => "`library`",
        kw_material => "`material`",
        kw_section => "`section`",
        kw_link => "`link`",
        kw_joint => "`joint`",
        kw_ground => "`ground`",
        kw_input => "`input`",
        kw_gravity => "`gravity`",
        kw_initial => "`initial`",
        kw_simulate => "`simulate`",
        kw_probe => "`probe`",
        kw_holds | holds_opt => "`holds`",
        kw_at | at_opt => "`at`",
        kw_angle | angle_opt => "`angle`",
        kw_along | along_opt => "`along`",
        kw_through | through_opt => "`through`",
        kw_rotation | rotation_opt => "`rotation`",
        kw_clamped | clamped_opt => "`clamped`",
        kw_torque | torque_spec => "`torque`",
        kw_force | force_spec => "`force`",
        kw_moment | moment_spec => "`moment`",
        kw_on => "`on`",
        kw_against | against => "`against`",
        kw_straight | initial_straight => "`straight`",
        kw_static | initial_static => "`static`",
        kw_load | static_load => "`load`",
        kw_find | find_stmt => "`find`",
        kw_from | find_guess => "`from`",
        kw_such => "`such`",
        kw_that => "`that`",
        kw_piecewise | piecewise => "`piecewise`",
        kw_formula | formula => "`formula`",
        kw_table | table => "`table`",
        mechanism_decl => "`mechanism`",
        library_decl | material_decl | section_decl | link_decl | joint_decl | ground_decl
        | input_decl | gravity_decl | initial_decl | simulate_decl | probe_decl => "a declaration",
        property => "a property `name = value`",
        value | path_value | call | arg => "a value",
        vector => "`(`",
        path => "a name",
        at_u => "`[`",
        block => "`{`",
        piece => "a piece `a <= t < b : value`",
        table_point => "a point `time: value`",
        le => "`<=`",
        lt => "`<`",
        expr | term | unary | power | implicit => "an expression",
        times => "`*`",
        divide => "`/`",
        t_var => "`t`",
        u_var => "`u`",
        pi => "`pi`",
        func | func_call => "a function",
        profile_head => "`(`",
        _ => return None,
    })
}

/// Plain-words special cases pest's furthest-failure report gets wrong.
fn refine(text: &str, e: MechError) -> MechError {
    let MechError::Syntax { at, .. } = &e else {
        return e;
    };
    let pos = at.offset();
    if text[pos.min(text.len())..].starts_with('"') {
        return MechError::Syntax {
            message: "unterminated string: close it with `\"` on the same line".to_string(),
            at: (pos, 1).into(),
        };
    }
    // `key =` followed by the next `key2 = ...`: the value is missing.
    if text[pos.min(text.len())..].starts_with('=') {
        let before = text[..pos].trim_end();
        let word_start = before
            .char_indices()
            .rev()
            .find(|(_, c)| !(c.is_alphanumeric() || *c == '_'))
            .map_or(0, |(i, c)| i + c.len_utf8());
        let prev = text[..word_start].trim_end();
        if word_start < before.len() && prev.ends_with('=') {
            return MechError::Syntax {
                message: "expected a value after `=`".to_string(),
                at: (prev.len() - 1, 1).into(),
            };
        }
    }
    e
}

fn join_words(words: &[&str]) -> String {
    match words {
        [] => String::new(),
        [a] => (*a).to_string(),
        [a, b] => format!("{a} or {b}"),
        [init @ .., last] => format!("{}, or {last}", init.join(", ")),
    }
}

fn syntax_error(e: pest::error::Error<Rule>) -> MechError {
    let (start, end) = match e.location {
        InputLocation::Pos(p) => (p, p),
        InputLocation::Span((a, b)) => (a, b),
    };
    let message = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => {
            let mut words: Vec<&str> = Vec::new();
            for r in positives {
                if let Some(w) = describe(*r) {
                    if !words.contains(&w) {
                        words.push(w);
                    }
                }
            }
            // The top-level keywords all fit wherever a declaration may
            // start: say so once instead of listing a dozen of them.
            const DECLS: &[&str] = &[
                "`library`",
                "`material`",
                "`section`",
                "`link`",
                "`joint`",
                "`ground`",
                "`input`",
                "`gravity`",
                "`initial`",
                "`simulate`",
                "`probe`",
                "a declaration",
            ];
            if words.iter().filter(|w| DECLS.contains(w)).count() >= 4 {
                words.retain(|w| !DECLS.contains(w) && *w != "end of file");
                words.push("a new declaration (`link`, `joint`, `ground`, `probe`, …)");
            }
            if words.is_empty() {
                "unexpected text".to_string()
            } else {
                format!("expected {}", join_words(&words))
            }
        }
        ErrorVariant::CustomError { message } => message.clone(),
    };
    MechError::Syntax {
        message,
        at: (start, end.saturating_sub(start)).into(),
    }
}

// ------------------------------------------------------------------ building

/// Non-token children of a pair.
fn kids<'a>(p: Pair<'a, Rule>) -> impl Iterator<Item = Pair<'a, Rule>> {
    p.into_inner().filter(|c| {
        !matches!(
            c.as_rule(),
            Rule::lbrace
                | Rule::rbrace
                | Rule::lparen
                | Rule::rparen
                | Rule::lbracket
                | Rule::rbracket
                | Rule::eq
                | Rule::comma
                | Rule::semicolon
                | Rule::colon
                | Rule::EOI
                | Rule::kw_mechanism
                | Rule::kw_library
                | Rule::kw_material
                | Rule::kw_section
                | Rule::kw_link
                | Rule::kw_joint
                | Rule::kw_ground
                | Rule::kw_input
                | Rule::kw_gravity
                | Rule::kw_initial
                | Rule::kw_simulate
                | Rule::kw_probe
                | Rule::kw_holds
                | Rule::kw_at
                | Rule::kw_angle
                | Rule::kw_along
                | Rule::kw_through
                | Rule::kw_rotation
                | Rule::kw_clamped
                | Rule::kw_torque
                | Rule::kw_force
                | Rule::kw_moment
                | Rule::kw_on
                | Rule::kw_against
                | Rule::kw_straight
                | Rule::kw_static
                | Rule::kw_load
                | Rule::kw_find
                | Rule::kw_from
                | Rule::kw_such
                | Rule::kw_that
                | Rule::kw_piecewise
                | Rule::kw_formula
                | Rule::kw_table
        )
    })
}

fn next<'a>(
    it: &mut impl Iterator<Item = Pair<'a, Rule>>,
    what: &str,
) -> Result<Pair<'a, Rule>, MechError> {
    it.next().ok_or_else(|| internal(what))
}

fn ident(p: Pair<'_, Rule>) -> Ident {
    Ident {
        span: span_of(&p),
        name: p.as_str().to_string(),
    }
}

fn parse_num(p: &Pair<'_, Rule>) -> Result<f64, MechError> {
    p.as_str().parse::<f64>().map_err(|_| MechError::Syntax {
        message: format!("`{}` is not a number", p.as_str()),
        at: span_of(p),
    })
}

fn build_file(p: Pair<'_, Rule>) -> Result<File, MechError> {
    let mut it = kids(p);
    let mech = next(&mut it, "mechanism")?;
    let mut mi = kids(mech);
    let name = ident(next(&mut mi, "mechanism name")?);
    let title = mi.next().map(|s| string_text(&s));
    let mut items = Vec::new();
    for item in it {
        items.push(build_item(item)?);
    }
    Ok(File { name, title, items })
}

fn string_text(p: &Pair<'_, Rule>) -> String {
    let s = p.as_str();
    s.trim_start_matches('"').trim_end_matches('"').to_string()
}

fn build_item(p: Pair<'_, Rule>) -> Result<Item, MechError> {
    let span = span_of(&p);
    let rule = p.as_rule();
    let mut it = kids(p.clone());
    Ok(match rule {
        Rule::library_decl => {
            let name = ident(next(&mut it, "library name")?);
            let s = next(&mut it, "library path")?;
            Item::Library {
                name,
                path: string_text(&s),
                path_span: span_of(&s),
                span,
            }
        }
        Rule::material_decl => {
            let name = ident(next(&mut it, "material name")?);
            let mut base = None;
            let mut props = Vec::new();
            for c in it {
                match c.as_rule() {
                    Rule::path => base = Some(build_path(c)?),
                    Rule::block => props = build_block(c)?,
                    _ => return Err(internal("material")),
                }
            }
            Item::Material {
                name,
                base,
                props,
                span,
            }
        }
        Rule::section_decl => {
            let name = ident(next(&mut it, "section name")?);
            let shape = build_call(next(&mut it, "section shape")?)?;
            Item::Section { name, shape, span }
        }
        Rule::link_decl => {
            let name = ident(next(&mut it, "link name")?);
            let props = build_block(next(&mut it, "link block")?)?;
            Item::Link { name, props, span }
        }
        Rule::joint_decl => {
            let name = ident(next(&mut it, "joint name")?);
            let kind = build_call(next(&mut it, "joint kind")?)?;
            let at = match it.next() {
                Some(a) => Some(build_vector(next(&mut kids(a), "at vector")?)?),
                None => None,
            };
            Item::Joint {
                name,
                kind,
                at,
                span,
            }
        }
        Rule::ground_decl => {
            let name = ident(next(&mut it, "ground name")?);
            let kind_pair = next(&mut it, "ground kind")?;
            let kind = ident(next(&mut kids(kind_pair), "ground kind ident")?);
            let mut opts = Vec::new();
            for o in it {
                opts.push(build_ground_opt(o)?);
            }
            Item::Ground {
                name,
                kind,
                opts,
                span,
            }
        }
        Rule::input_decl => Item::Input(build_load(p)?),
        Rule::gravity_decl => Item::Gravity {
            value: build_vector(next(&mut it, "gravity vector")?)?,
            span,
        },
        Rule::initial_decl => {
            let inner = next(&mut it, "initial kind")?;
            match inner.as_rule() {
                Rule::initial_straight => Item::Initial(Initial::Straight(span)),
                _ => {
                    let mut loads = Vec::new();
                    let mut finds = Vec::new();
                    for s in kids(inner) {
                        match s.as_rule() {
                            Rule::static_load => loads.push(build_load(s)?),
                            Rule::find_stmt => finds.push(build_find(s)?),
                            _ => return Err(internal("initial static")),
                        }
                    }
                    Item::Initial(Initial::Static { loads, finds, span })
                }
            }
        }
        Rule::simulate_decl => {
            let keyword = p.clone().into_inner().next().map_or(span, |k| span_of(&k));
            Item::Simulate {
                props: build_block(next(&mut it, "simulate block")?)?,
                keyword,
                span,
            }
        }
        Rule::probe_decl => {
            let name = ident(next(&mut it, "probe name")?);
            let w = next(&mut it, "probe kind")?;
            let what = match w.as_rule() {
                Rule::call => build_call(w)?,
                _ => Call {
                    span: span_of(&w),
                    name: ident(w),
                    args: Vec::new(),
                },
            };
            Item::Probe { name, what, span }
        }
        _ => return Err(internal("unknown item")),
    })
}

fn build_ground_opt(o: Pair<'_, Rule>) -> Result<GroundOpt, MechError> {
    let span = span_of(&o);
    let rule = o.as_rule();
    let mut it = kids(o);
    Ok(match rule {
        Rule::holds_opt => {
            let mut paths = Vec::new();
            for p in it {
                paths.push(build_path(p)?);
            }
            GroundOpt::Holds(paths, span)
        }
        Rule::at_opt => GroundOpt::At(build_vector(next(&mut it, "at")?)?, span),
        Rule::angle_opt => GroundOpt::Angle(build_quantity(next(&mut it, "angle")?)?, span),
        Rule::along_opt => {
            let a = next(&mut it, "along")?;
            let along = match a.as_rule() {
                Rule::quantity => Along::Angle(build_quantity(a)?),
                _ => Along::Axis(ident(a)),
            };
            GroundOpt::Along(along, span)
        }
        Rule::through_opt => GroundOpt::Through(build_vector(next(&mut it, "through")?)?, span),
        Rule::rotation_opt => GroundOpt::Rotation(build_value(next(&mut it, "rotation")?)?, span),
        Rule::clamped_opt => GroundOpt::Clamped(span),
        _ => return Err(internal("ground option")),
    })
}

fn build_load(p: Pair<'_, Rule>) -> Result<LoadDecl, MechError> {
    let span = span_of(&p);
    let mut it = kids(p);
    let name = ident(next(&mut it, "load name")?);
    let spec = next(&mut it, "load spec")?;
    let spec = match spec.as_rule() {
        Rule::torque_spec => {
            let mut si = kids(spec);
            let on = ident(next(&mut si, "torque link")?);
            let at = ident(next(&mut si, "torque joint")?);
            let mut against = None;
            let mut v = next(&mut si, "torque value")?;
            if v.as_rule() == Rule::against {
                against = Some(ident(next(&mut kids(v), "against link")?));
                v = next(&mut si, "torque value")?;
            }
            LoadSpec::Torque {
                on,
                at,
                against,
                value: build_value(v)?,
            }
        }
        Rule::moment_spec => {
            let mut si = kids(spec);
            let on = build_path(next(&mut si, "moment end")?)?;
            let value = build_value(next(&mut si, "moment value")?)?;
            LoadSpec::Moment { on, value }
        }
        _ => {
            let mut si = kids(spec);
            let on = build_path(next(&mut si, "force end")?)?;
            let value = build_vector(next(&mut si, "force vector")?)?;
            LoadSpec::Force { on, value }
        }
    };
    Ok(LoadDecl { name, spec, span })
}

fn build_find(p: Pair<'_, Rule>) -> Result<FindStmt, MechError> {
    let span = span_of(&p);
    let mut it = kids(p);
    let unknown = ident(next(&mut it, "find unknown")?);
    let mut guess = None;
    let mut t = next(&mut it, "find target")?;
    if t.as_rule() == Rule::find_guess {
        guess = Some(build_quantity(next(&mut kids(t), "guess")?)?);
        t = next(&mut it, "find target")?;
    }
    let target = build_path(t)?;
    let value = build_quantity(next(&mut it, "find value")?)?;
    Ok(FindStmt {
        unknown,
        guess,
        target,
        value,
        span,
    })
}

fn build_block(p: Pair<'_, Rule>) -> Result<Vec<Property>, MechError> {
    let mut props = Vec::new();
    for prop in kids(p) {
        let span = span_of(&prop);
        let mut it = kids(prop);
        let key = ident(next(&mut it, "property key")?);
        let value = build_value(next(&mut it, "property value")?)?;
        props.push(Property { key, value, span });
    }
    Ok(props)
}

fn build_path(p: Pair<'_, Rule>) -> Result<Path, MechError> {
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

fn build_call(p: Pair<'_, Rule>) -> Result<Call, MechError> {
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

fn build_vector(p: Pair<'_, Rule>) -> Result<Vector, MechError> {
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

fn build_quantity(p: Pair<'_, Rule>) -> Result<Quantity, MechError> {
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

fn build_value(p: Pair<'_, Rule>) -> Result<Value, MechError> {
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

fn build_head(p: Pair<'_, Rule>) -> Result<ProfileHead, MechError> {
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

fn signed(p: Pair<'_, Rule>) -> Result<f64, MechError> {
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

fn build_piece(p: Pair<'_, Rule>) -> Result<Piece, MechError> {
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

fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    let start = a.span.offset();
    let end = b.span.offset() + b.span.len();
    Expr {
        kind: ExprKind::Bin(op, Box::new(a), Box::new(b)),
        span: (start, end.saturating_sub(start)).into(),
    }
}

fn build_expr(p: Pair<'_, Rule>) -> Result<Expr, MechError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> File {
        match parse_file(s) {
            Ok(f) => f,
            Err(e) => panic!("{e:?}"),
        }
    }

    #[test]
    fn paper_profile_as_printed() {
        let f = parse(
            "mechanism m\ninput M = torque on crank at O = piecewise(t [s]) [N*m] {\n\
             0 <= t < 0.2 : 500t\n 0.2 <= t < 0.4 : 100\n\
             0.4 <= t < 0.6 : 100 - 500(t - 0.4)\n 0.6 <= t : 0\n}\n",
        );
        let Item::Input(LoadDecl {
            spec: LoadSpec::Torque { value, .. },
            ..
        }) = &f.items[0]
        else {
            panic!("not a torque")
        };
        let ValueKind::Piecewise(_, pieces) = &value.kind else {
            panic!("not piecewise")
        };
        assert_eq!(pieces.len(), 4);
        assert_eq!(pieces[3].to, None);
        assert!(matches!(
            pieces[2].value.kind,
            ExprKind::Bin(BinOp::Sub, _, _)
        ));
    }

    #[test]
    fn unit_is_not_the_next_property() {
        let f = parse("mechanism m material s { nu = 0.3 rho = 2770 kg/m^3 E = 1 GPa }");
        let Item::Material { props, .. } = &f.items[0] else {
            panic!()
        };
        assert_eq!(props.len(), 3);
        let ValueKind::Quantity(q) = &props[1].value.kind else {
            panic!()
        };
        assert_eq!(q.unit.as_ref().map(|u| u.0.as_str()), Some("kg/m^3"));
    }

    fn quantity(text: &str) -> Quantity {
        let f = parse(&format!("mechanism m\nsimulate {{ step = {text} }}"));
        let Item::Simulate { props, .. } = &f.items[0] else {
            panic!()
        };
        let ValueKind::Quantity(q) = &props[0].value.kind else {
            panic!("not a quantity: {:?}", props[0].value)
        };
        q.clone()
    }

    #[test]
    fn quantities() {
        let q = quantity("1/2");
        assert!((q.value - 0.5).abs() < 1e-15 && q.unit.is_none());
        let q = quantity("\u{2212}9.81 m/s^2");
        assert!((q.value + 9.81).abs() < 1e-15);
        assert_eq!(q.unit.map(|u| u.0), Some("m/s^2".to_string()));
        assert_eq!(quantity("2 1/s").unit.map(|u| u.0), Some("1/s".to_string()));
        assert!((quantity("2.1e11 Pa").value - 2.1e11).abs() < 1.0);
        // The span ends at the last token, not at trailing space or comments.
        let q = quantity("5 mm   /* five */");
        assert_eq!(q.span.len(), 4);
    }

    #[test]
    fn keywords_end_a_quantity() {
        let f = parse("mechanism m\nground g = clamp at (0 m, 0 m) angle 0 deg holds a.start");
        let Item::Ground { opts, .. } = &f.items[0] else {
            panic!()
        };
        assert_eq!(opts.len(), 3);
        // A missing unit does not swallow the next keyword.
        let f = parse("mechanism m\nground g = clamp at (0 m, 0 m) angle 0 holds a.start");
        let Item::Ground { opts, .. } = &f.items[0] else {
            panic!()
        };
        assert!(matches!(&opts[1], GroundOpt::Angle(q, _) if q.unit.is_none()));
        assert!(matches!(&opts[2], GroundOpt::Holds(..)));
    }

    #[test]
    fn keywords_need_a_word_boundary() {
        assert!(parse_file("mechanism m\nlinkage { }").is_err());
        assert!(parse_file("mechanismm").is_err());
    }

    #[test]
    fn expressions_precedence() {
        let f = parse(
            "mechanism m\ninput x = torque on a at b = formula(t [s]) [N*m] { -2^2 + 3t / 2 }",
        );
        let Item::Input(LoadDecl {
            spec: LoadSpec::Torque { value, .. },
            ..
        }) = &f.items[0]
        else {
            panic!()
        };
        let ValueKind::Formula(_, e) = &value.kind else {
            panic!()
        };
        // (-(2^2)) + ((3 t) / 2)
        let ExprKind::Bin(BinOp::Add, l, r) = &e.kind else {
            panic!("{e:?}")
        };
        assert!(
            matches!(&l.kind, ExprKind::Neg(p) if matches!(p.kind, ExprKind::Bin(BinOp::Pow, _, _)))
        );
        assert!(
            matches!(&r.kind, ExprKind::Bin(BinOp::Div, m, _) if matches!(m.kind, ExprKind::Bin(BinOp::Mul, _, _)))
        );
    }

    #[test]
    fn missing_value_is_reported_at_the_equals_sign() {
        let text = "mechanism m\nlink a {\n  length =\n  material = s\n}";
        let MechError::Syntax { message, at } = parse_file(text).unwrap_err() else {
            panic!()
        };
        assert_eq!(message, "expected a value after `=`");
        assert_eq!(&text[at.offset()..at.offset() + 1], "=");
        assert_eq!(
            at.offset(),
            text.find("= \n").unwrap_or(text.find("=\n").unwrap())
        );
    }

    #[test]
    fn syntax_error_names_tokens_not_rules() {
        let e = parse_file("mechanism m\nlink crank length = 1 m }").unwrap_err();
        let MechError::Syntax { message, .. } = e else {
            panic!()
        };
        assert_eq!(message, "expected `{`");
    }
}
