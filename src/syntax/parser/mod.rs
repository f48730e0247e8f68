//! pest parser for `grammar/mech.pest` and the conversion of pest pairs into
//! the [`ast`](super::ast). The only module that names pest types:
//!
//! - this file: the entry point, the stack-safety prescan, and the helpers
//!   every builder shares (spans, children, identifiers, numbers);
//! - [`errors`]: the pest error adapter (pest errors → plain-words
//!   diagnostics that name tokens, not grammar rules);
//! - [`declarations`]: lowering of the file and of each declaration kind
//!   (materials, sections, links, joints, grounds, loads, initial state,
//!   simulate, probes) into the AST;
//! - [`values`]: lowering of values: strings, property blocks, paths, calls, vectors, quantities, profiles,
//!   pieces and arithmetic expressions.

mod declarations;
mod errors;
#[cfg(test)]
mod tests;
mod values;

use super::ast::*;
use crate::diag::MechError;
use crate::source::Span;
use declarations::build_file;
use errors::{refine, syntax_error};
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
                | Rule::kw_param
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
                | Rule::kw_path
                | Rule::kw_vary
                | Rule::kw_drive
                | Rule::kw_to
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
