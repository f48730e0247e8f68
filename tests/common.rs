//! Helpers shared by the test modules: running a mechanism and reading its
//! columns.

use cmech::analysis::testing::{cantilever, fidelity, rect_link};
use cmech::analysis::transient::{run, RunOptions, SimResult};
use cmech::model::{Mechanism, Theory};

/// Run `m`; panics if the setup is refused (a failure mid-run is kept in
/// the result).
pub fn go(m: &Mechanism) -> SimResult {
    match run(m, &RunOptions::default(), &mut ()) {
        Ok(r) => r,
        Err(e) => panic!("setup refused: {e} ({})", e.hint),
    }
}

/// Run `m` to the end; panics on a refused setup or a failure.
pub fn solve(m: &Mechanism) -> SimResult {
    let r = go(m);
    assert!(r.failure.is_none(), "{:?}", r.failure);
    r
}

/// Index of the column `name` in the rows.
pub fn col(r: &SimResult, name: &str) -> usize {
    r.columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// The column `name` over time.
pub fn series(r: &SimResult, name: &str) -> Vec<f64> {
    let c = col(r, name);
    r.rows.iter().map(|row| row[c]).collect()
}

/// A unit-ish cantilever clamped at the origin: L = 1 m, steel
/// (E = 200 GPa, G = 80 GPa, ρ = 7850 kg/m³), rectangle 20 mm ×
/// `thickness`, `theory`, no rotary inertia.
pub fn bar(theory: Theory, extensible: bool, thickness: f64, nodes: u32) -> Mechanism {
    let mut l = rect_link(
        "bar",
        1.0,
        200e9,
        80e9,
        7850.0,
        0.02,
        thickness,
        fidelity(theory, extensible, false),
        [0.0, 0.0],
        0.0,
    );
    l.nodes = Some(nodes);
    cantilever(l)
}

/// The shipped `mechanisms/NAME` checked, its duration set to `duration`
/// \[s\]; panics if it does not check clean.
pub fn load_shipped(name: &str, duration: f64) -> Mechanism {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("mechanisms")
        .join(name);
    let text = std::fs::read_to_string(p).unwrap();
    let src = cmech::SourceFile::new(name, text.as_str());
    let Ok(checked) = cmech::check::check(&src, &cmech::check::NoLibraries) else {
        panic!("{name} should check clean")
    };
    let mut m = checked.model;
    m.sim.duration = duration;
    m
}

/// The richest model of an advisor's recommendation, rebuilt from its
/// reported per-link choices.
pub fn rich_of(m: &Mechanism, r: &cmech::analysis::advise::Recommended) -> Mechanism {
    let mut x = m.clone();
    for (l, c) in x.links.iter_mut().zip(&r.richest) {
        l.fidelity.theory = match c.model {
            "rigid" => Theory::Rigid,
            "euler_bernoulli" => Theory::EulerBernoulli,
            _ => Theory::Timoshenko,
        };
        l.fidelity.extensible = c.extensible;
        l.fidelity.rotary_inertia = c.rotary_inertia;
    }
    x
}

/// `m` with an advisor's `edits` made (its per-link setting changes).
pub fn with_edits(m: &Mechanism, edits: &[cmech::analysis::advise::Edit]) -> Mechanism {
    let mut x = m.clone();
    for e in edits {
        let l = x.links.iter_mut().find(|l| l.name == e.link).unwrap();
        match e.key {
            "model" => {
                l.fidelity.theory = match e.to {
                    "rigid" => Theory::Rigid,
                    "euler_bernoulli" => Theory::EulerBernoulli,
                    _ => Theory::Timoshenko,
                }
            }
            "extensible" => l.fidelity.extensible = e.to == "on",
            _ => l.fidelity.rotary_inertia = e.to == "on",
        }
    }
    x
}

/// The time column \[s\] of a written `timeseries.csv` (header skipped).
pub fn csv_times(csv: &str) -> Vec<f64> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}
