//! The README's language tour must stay a valid mechanism: a newcomer copies it.

use cmech::check::NoLibraries;
use cmech::SourceFile;

/// The first ```-fenced block of README.md that starts with `// The paper's Example I`.
fn tour() -> String {
    let readme = include_str!("../README.md");
    let start = readme
        .find("// The paper's Example I")
        .expect("README has the tour");
    let len = readme[start..].find("```").expect("tour block closes");
    readme[start..start + len].to_string()
}

#[test]
fn readme_tour_checks_clean_and_matches_the_paper_table_4() {
    let src = SourceFile::new("README.md", tour());
    let checked = cmech::check(&src, &NoLibraries).expect("the README tour checks clean");
    assert!(checked.warnings.is_none(), "README tour has warnings");
    let m = &checked.model;
    assert_eq!(m.links.len(), 2);
    // Table 4: A = 7.854e-5 m², I = 4.909e-10 m⁴ (d = 10 mm circle).
    for l in &m.links {
        assert!((l.area / 7.854e-5 - 1.0).abs() < 1e-4, "A = {}", l.area);
        assert!(
            (l.second_moment / 4.909e-10 - 1.0).abs() < 1e-4,
            "I = {}",
            l.second_moment
        );
    }
    // M(t) at t = 0.25 s is 0.02·0.25 = 0.005 N·m.
    let torque = m
        .loads
        .iter()
        .find_map(|l| match l {
            cmech::model::Load::Torque { value, .. } => Some(value.eval(0.25)),
            _ => None,
        })
        .expect("one torque");
    assert!((torque - 0.005).abs() < 1e-15, "M(0.25) = {torque}");
}
