//! Units and the material library (public API of `check::units`, `check::materials`).

use cmech::check::materials;

#[test]
fn builtin_library_parses() {
    let lib = materials::builtin().unwrap_or_else(|e| panic!("{e:?}"));
    assert!(lib.len() >= 20);
}
