//! Fuzz target: parse + check never panics, every diagnostic span lies on
//! character boundaries inside the text, and rendering the diagnostics (as
//! `cmech check` does) never panics either.
#![no_main]

use cmech::check::{check, NoLibraries};
use cmech::diag::Diagnostics;
use cmech::SourceFile;
use libfuzzer_sys::fuzz_target;
use miette::{GraphicalReportHandler, GraphicalTheme};

fn spans_ok(text: &str, d: &Diagnostics) {
    for item in &d.items {
        for s in item.all_spans() {
            let (a, b) = (s.offset(), s.offset() + s.len());
            assert!(
                b <= text.len(),
                "span {s:?} outside a text of {} bytes: {item:?}",
                text.len()
            );
            assert!(
                text.is_char_boundary(a) && text.is_char_boundary(b),
                "span {s:?} splits a character: {item:?}"
            );
        }
    }
}

fn render(d: &Diagnostics) {
    let mut out = String::new();
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor());
    let _ = handler.render_report(&mut out, d);
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let src = SourceFile::new("fuzz.mech", text);
    match check(&src, &NoLibraries) {
        Ok(c) => {
            if let Some(w) = &c.warnings {
                spans_ok(text, w);
                render(w);
            }
        }
        Err(d) => {
            spans_ok(text, &d);
            render(&d);
        }
    }
});
