//! Fuzz target: the parser never panics, and every syntax diagnostic points
//! inside the text.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = cmech::syntax::parse(text) {
        for s in e.all_spans() {
            assert!(
                s.offset() + s.len() <= text.len(),
                "span {s:?} outside a text of {} bytes",
                text.len()
            );
        }
    }
});
