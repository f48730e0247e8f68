//! The pest error adapter: a pest parse error becomes one plain-words
//! syntax diagnostic at its source span, naming the tokens that were
//! expected rather than grammar rules.

use super::Rule;
use crate::diag::MechError;
use pest::error::{ErrorVariant, InputLocation};

/// Plain-words name of a rule in "expected ..." messages.
pub(super) fn describe(rule: Rule) -> Option<&'static str> {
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
        kw_param => "`param`",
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
        | input_decl | gravity_decl | initial_decl | simulate_decl | probe_decl | param_decl => {
            "a declaration"
        }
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
pub(super) fn refine(text: &str, e: MechError) -> MechError {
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

pub(super) fn join_words(words: &[&str]) -> String {
    match words {
        [] => String::new(),
        [a] => (*a).to_string(),
        [a, b] => format!("{a} or {b}"),
        [init @ .., last] => format!("{}, or {last}", init.join(", ")),
    }
}

pub(super) fn syntax_error(e: pest::error::Error<Rule>) -> MechError {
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
                "`param`",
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
