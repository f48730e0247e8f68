//! "Did you mean" suggestions by edit distance.

/// Levenshtein distance between `a` and `b` (by characters).
pub(crate) fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The closest candidate within a distance of about a third of the name.
pub(crate) fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = name.to_lowercase();
    let limit = (name.chars().count() / 3).max(1) + 1;
    candidates
        .into_iter()
        .map(|c| (distance(&lower, &c.to_lowercase()), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// A help line: "did you mean `x`?", or the list of known names.
pub(crate) fn help<'a>(name: &str, candidates: &[&'a str], what: &str) -> Option<String> {
    if let Some(c) = closest(name, candidates.iter().copied()) {
        return Some(format!("did you mean `{c}`?"));
    }
    if candidates.is_empty() {
        return Some(format!("no {what} is declared"));
    }
    let mut list: Vec<String> = candidates.iter().take(12).map(|c| format!("`{c}`")).collect();
    if candidates.len() > 12 {
        list.push("…".to_string());
    }
    Some(format!("known {what}s: {}", list.join(", ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("lenght", "length"), 2);
    }

    #[test]
    fn suggests_close_names_only() {
        assert_eq!(closest("lenght", ["length", "material"]), Some("length"));
        assert_eq!(closest("xyz", ["length", "material"]), None);
    }
}
