//! Helpers shared by the accuracy examples (`accuracy`, `step_history`).

use cmech::model::{Mechanism, Theory};

/// The mechanism file `path` checked, its duration set to `duration` \[s\];
/// with `flex`, every link Timoshenko and extensible. Panics if it does
/// not check clean.
pub fn load(path: &str, duration: f64, flex: bool) -> Mechanism {
    let text = std::fs::read_to_string(path).unwrap();
    let src = cmech::SourceFile::new(path, text.as_str());
    let Ok(checked) = cmech::check::check(&src, &cmech::check::NoLibraries) else {
        panic!("{path} should check clean")
    };
    let mut m = checked.model;
    m.sim.duration = duration;
    if flex {
        for l in &mut m.links {
            l.fidelity.theory = Theory::Timoshenko;
            l.fidelity.extensible = true;
        }
    }
    m
}
