//! Property tests of the front end: arbitrary text and randomly mutated
//! valid files never panic, and every reported span lies inside the source.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers

use cmech::check::{check, NoLibraries};
use cmech::SourceFile;
use proptest::prelude::*;

const VALID: &[&str] = &[
    include_str!("../mechanisms/steel_rod.mech"),
    include_str!("../mechanisms/slider_crank.mech"),
    include_str!("../mechanisms/four_bar.mech"),
    include_str!("../mechanisms/parallel_flexure.mech"),
    include_str!("../mechanisms/base_rotation.mech"),
    include_str!("fixtures/ok/features.mech"),
];

/// Check `text`; on failure every span of every diagnostic must lie inside it.
fn assert_spans_inside(text: &str) -> Result<(), TestCaseError> {
    let src = SourceFile::new("prop.mech", text);
    let diags = match check(&src, &NoLibraries) {
        Ok(c) => match c.warnings {
            Some(w) => w,
            None => return Ok(()),
        },
        Err(d) => d,
    };
    for e in &diags.items {
        for s in e.all_spans() {
            prop_assert!(
                s.offset() + s.len() <= text.len(),
                "span {:?} outside a {}-byte source: {e:?}",
                s,
                text.len()
            );
            prop_assert!(
                text.is_char_boundary(s.offset()),
                "span starts inside a character: {e:?}"
            );
        }
    }
    Ok(())
}

/// Tokens that often appear in `.mech` files, to splice into valid text.
const TOKENS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "=",
    ",",
    ";",
    "m",
    "mm",
    "GPa",
    "deg",
    "1/2",
    "-",
    "t",
    "<=",
    "<",
    ":",
    "link",
    "joint",
    "ground",
    "probe",
    "holds",
    "at",
    "0",
    "1e309",
    "piecewise(t [s]) [N*m] {",
    "x.end",
    "[u = 2]",
    "\"",
    "//",
    "/*",
    "é",
    "∞",
    "\n",
];

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Duplicate(usize, usize),
    Insert(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), 1usize..80).prop_map(|(a, n)| Edit::Duplicate(a, n)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, t)| Edit::Insert(a, t)),
    ]
}

fn floor_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        if s.is_empty() {
            break;
        }
        match *e {
            Edit::Delete(a, n) => {
                let a = floor_boundary(&s, a % s.len());
                let b = floor_boundary(&s, a + n);
                s.replace_range(a..b, "");
            }
            Edit::Duplicate(a, n) => {
                let a = floor_boundary(&s, a % s.len());
                let b = floor_boundary(&s, a + n);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
            Edit::Insert(a, t) => {
                let a = floor_boundary(&s, a % s.len());
                s.insert_str(a, TOKENS[t]);
                s.insert(a, ' ');
            }
        }
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        assert_spans_inside(&text)?;
    }

    #[test]
    fn mechanism_prefixed_text_never_panics(body in "[a-z0-9 =(){},.;:\\[\\]*/^<-]{0,200}") {
        assert_spans_inside(&format!("mechanism m\n{body}"))?;
    }

    #[test]
    fn mutated_valid_files_never_panic(
        which in 0..VALID.len(),
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        assert_spans_inside(&apply(VALID[which], &edits))?;
    }
}

#[test]
fn deep_nesting_fails_cleanly() {
    let head = "mechanism m\ninput M = torque on a at b = formula(t [s]) [N*m] {";
    for body in [
        format!("{}t{}", "(".repeat(5000), ")".repeat(5000)),
        vec!["t"; 20_000].join("^"),
        vec!["t"; 200_000].join("+"),
        format!("{}t", "-".repeat(100_000)),
    ] {
        let text = format!("{head} {body} }}");
        assert_spans_inside(&text).unwrap();
        let e = check(&SourceFile::new("deep.mech", text), &NoLibraries).unwrap_err();
        assert!(
            matches!(e.items[0], cmech::diag::MechError::Syntax { .. }),
            "{e:?}"
        );
    }
}
