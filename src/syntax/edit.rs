//! Edit link settings in `.mech` text in place: the value of an existing
//! property is replaced at its source span, a missing one is appended after
//! the link's last property; every other byte (comments, layout) is kept.
//!
//! Stage: syntax (text and spans only). Used to write an advised model.

use super::ast::{Item, Property};
use crate::diag::MechError;

/// One setting to write: `key = value` in the block of link `link`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LinkSetting {
    /// Link name as declared.
    pub link: String,
    /// Property key (`model`, `extensible`, `rotary_inertia`, ...).
    pub key: String,
    /// Value text as it should appear (`rigid`, `on`, ...).
    pub value: String,
}

/// Why an edit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    /// The text does not parse.
    #[error("the file does not parse: {0}")]
    Parse(String),
    /// No link of that name is declared.
    #[error("no link `{0}` is declared")]
    NoLink(String),
}

/// `text` with every setting of `edits` written; a setting whose property
/// already has the same value text is left untouched.
pub fn set_link_properties(text: &str, edits: &[LinkSetting]) -> Result<String, EditError> {
    let file = super::parse(text).map_err(|e: MechError| EditError::Parse(e.to_string()))?;
    // (byte offset, bytes replaced, new text)
    let mut patches: Vec<(usize, usize, String)> = Vec::new();
    for e in edits {
        let props: &[Property] = file
            .items
            .iter()
            .find_map(|it| match it {
                Item::Link { name, props, .. } if name.name == e.link => Some(props.as_slice()),
                _ => None,
            })
            .ok_or_else(|| EditError::NoLink(e.link.clone()))?;
        if let Some(p) = props.iter().rev().find(|p| p.key.name == e.key) {
            let (at, len) = (p.value.span.offset(), p.value.span.len());
            if text.get(at..at + len) != Some(e.value.as_str()) {
                patches.push((at, len, e.value.clone()));
            }
        } else if let Some(last) = props.last() {
            let at = last.span.offset() + last.span.len();
            patches.push((at, 0, format!("; {} = {}", e.key, e.value)));
        } else {
            return Err(EditError::NoLink(e.link.clone()));
        }
    }
    // apply from the back so earlier offsets stay valid; insertions at the
    // same point keep their order
    patches.sort_by_key(|p| std::cmp::Reverse(p.0));
    let mut out = text.to_string();
    let mut i = 0;
    while i < patches.len() {
        let at = patches[i].0;
        let mut j = i;
        let mut inserted = String::new();
        let mut replace = 0;
        while j < patches.len() && patches[j].0 == at {
            replace = replace.max(patches[j].1);
            j += 1;
        }
        // same offset (insertions after one property): in edit order
        for p in &patches[i..j] {
            inserted.push_str(&p.2);
        }
        out.replace_range(at..at + replace, &inserted);
        i = j;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(link: &str, key: &str, value: &str) -> LinkSetting {
        LinkSetting {
            link: link.into(),
            key: key.into(),
            value: value.into(),
        }
    }

    const SRC: &str = "mechanism m\nlink a {\n    length = 1 m // the length\n    model = timoshenko; extensible = off   // eq. 18\n}\nlink b { length = 2 m }\n";

    #[test]
    fn replaces_values_and_appends_missing_keeping_comments() {
        let out = set_link_properties(
            SRC,
            &[
                set("a", "extensible", "on"),
                set("a", "model", "rigid"),
                set("b", "model", "rigid"),
                set("b", "rotary_inertia", "off"),
            ],
        )
        .unwrap();
        assert_eq!(
            out,
            "mechanism m\nlink a {\n    length = 1 m // the length\n    model = rigid; extensible = on   // eq. 18\n}\nlink b { length = 2 m; model = rigid; rotary_inertia = off }\n"
        );
    }

    #[test]
    fn unchanged_values_and_unknown_links() {
        assert_eq!(
            set_link_properties(SRC, &[set("a", "model", "timoshenko")]).unwrap(),
            SRC
        );
        assert_eq!(
            set_link_properties(SRC, &[set("zz", "model", "rigid")]),
            Err(EditError::NoLink("zz".into()))
        );
    }
}
