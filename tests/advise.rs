//! The model advisor: its numbers are the numbers of direct runs, its
//! recommendation is verified, and it refuses a rigid link the mechanism
//! cannot move with.

use crate::common::{go, rich_of};
use cmech::analysis::advise::{self, rigid_blocked, Advice, Effect, Options, Verdict};
use cmech::analysis::testing::{end, fidelity, joint, mechanism, rect_link};
use cmech::analysis::transient::SimResult;
use cmech::check::{check, NoLibraries};
use cmech::model::{End, JointKind, Mechanism, Theory};
use cmech::SourceFile;
use std::path::Path;
use std::sync::OnceLock;

const REL: f64 = 1e-2;

fn shipped(name: &str) -> Mechanism {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("mechanisms")
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap();
    check(&SourceFile::new(name, text), &NoLibraries)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"))
        .model
}

/// A clock that only counts readings (the advice must not depend on it).
fn ticks() -> impl Fn() -> f64 + Sync {
    let n = std::sync::atomic::AtomicU64::new(0);
    move || n.fetch_add(1, std::sync::atomic::Ordering::Relaxed) as f64
}

/// The shipped four-bar up to 0.5 s: through the coupler's snap-through
/// near 0.35 s, where the effects interact.
fn four_bar() -> Mechanism {
    let mut m = shipped("four_bar.mech");
    m.sim.duration = 0.5;
    m
}

fn four_bar_advice() -> &'static Advice {
    static A: OnceLock<Advice> = OnceLock::new();
    A.get_or_init(|| {
        let opts = Options {
            accuracy: REL,
            jobs: 2,
            full: false,
        };
        advise::advise(&four_bar(), &opts, &ticks()).unwrap()
    })
}

/// `r` up to time `t` (the rows of a run stopped there).
fn up_to(r: &SimResult, t: f64) -> SimResult {
    let n = r.times.iter().filter(|&&s| s <= t).count();
    let mut x = r.clone();
    x.times.truncate(n);
    x.rows.truncate(n);
    x
}

fn item<'a>(a: &'a Advice, link: &str, effect: Effect) -> &'a advise::Item {
    a.items
        .iter()
        .find(|i| i.link == link && i.effect == effect)
        .unwrap_or_else(|| panic!("no item {link} {effect:?}"))
}

#[test]
fn an_items_change_is_that_of_a_direct_run() {
    let a = four_bar_advice();
    let m = four_bar();
    let base = go(&m);
    for (link, effect, set) in [
        (
            "coupler",
            Effect::Extensible,
            (|m: &mut Mechanism| m.links[1].fidelity.extensible = true) as fn(&mut Mechanism),
        ),
        ("crank", Effect::Flexible, |m: &mut Mechanism| {
            m.links[0].fidelity.theory = Theory::Timoshenko
        }),
        ("coupler", Effect::Shear, |m: &mut Mechanism| {
            m.links[1].fidelity.theory = Theory::EulerBernoulli
        }),
    ] {
        let mut v = m.clone();
        set(&mut v);
        let run = go(&v);
        let full = advise::change(&run, &base).unwrap();
        let it = item(a, link, effect);
        // a stopped run's rows are the full run's up to its stop
        let direct = match it.stopped_at {
            Some(t) => advise::change(&up_to(&run, t), &base).unwrap(),
            None => full.clone(),
        };
        assert_eq!(it.change.len(), direct.columns.len());
        for (name, x) in &direct.columns {
            let y = it.change[name];
            // the same runs, concurrently: equal to round-off
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + x.abs()),
                "{link} {effect:?} {name}: {x} vs {y}"
            );
            // a lower bound of the full run's change
            assert!(y <= full.get(name).unwrap() + 1e-15, "{name}");
        }
        if it.stopped_at.is_some() {
            assert_eq!(it.verdict, Verdict::Needed);
            assert!(it.max_change.unwrap() > REL && full.max() > REL);
        }
    }
    // the coupler's extensibility (its real EA = 2.6e5 N) is needed beyond
    // doubt early (before the snap-through ends): its run was stopped there
    let ext = item(a, "coupler", Effect::Extensible);
    assert_eq!(ext.verdict, Verdict::Needed);
    let stop = ext.stopped_at.unwrap();
    assert!(stop > 0.0 && stop < 0.45, "stopped at {stop}");
    assert!(ext.max_change.unwrap() > advise::STOP_MARGIN * REL);
    let table = advise::to_table(a);
    let row = table
        .lines()
        .find(|l| l.starts_with("coupler    extensible"))
        .unwrap();
    assert!(
        row.contains(&format!("≥{:.2e}", ext.max_change.unwrap()))
            && row.contains(&format!("needed (lower bound: stopped at t = {stop:.3} s)")),
        "{row}"
    );
    // the rigid crank is judged: its flexibility changes little (3.6e-4)
    let crank = item(a, "crank", Effect::Flexible);
    assert_eq!(crank.verdict, Verdict::Negligible);
    assert!(crank.max_change.unwrap() < REL);
}

#[test]
fn the_numerical_estimates_match_converged_runs() {
    let a = four_bar_advice();
    let m = four_bar();
    let base = go(&m);
    let largest_change = a
        .items
        .iter()
        .filter_map(|i| i.max_change)
        .fold(0.0f64, f64::max);
    // the estimate and the file's run up to where the check was stopped
    // (once its estimate exceeded every item's change: a lower bound)
    let est = |setting: &str| {
        let n = a.numerical.iter().find(|n| n.setting == setting).unwrap();
        assert!(n.failure.is_none());
        let e = n.max_change.unwrap();
        match n.stopped_at {
            Some(t) => {
                assert!(e > largest_change, "{setting} stopped at {t} with {e}");
                assert!(a.numerical_error_bound);
                (e, up_to(&base, t))
            }
            None => (e, base.clone()),
        }
    };
    // the step: from a run at 7.5 ms (its change / 1.25) against the error
    // of the 5 ms run measured by a run at 0.625 ms (its own error 1/64 of
    // that); measured 3.5e-2 against 3.9e-2 to 0.5 s (`full`), 2.2e-2
    // against 2.3e-2 to 0.35 s, where it stops above every item's change
    let mut fine = m.clone();
    fine.sim.step /= 8.0;
    let (e, upto) = est("step");
    let truth = advise::change(&upto, &go(&fine)).unwrap().max();
    assert!(e > 0.5 * truth && e < 2.0 * truth, "{e} vs {truth}");
    // the grid: from the coupler at 18 intervals (its change / 2.16)
    // against the error of 24 measured by 96 (measured 1.4e-5 against
    // 1.4e-5: order 4)
    let mut fine = m.clone();
    fine.links[1].nodes = Some(96);
    let (e, upto) = est("nodes");
    let truth = advise::change(&upto, &go(&fine)).unwrap().max();
    assert!(e > 0.5 * truth && e < 2.0 * truth, "{e} vs {truth}");
    assert!(a.numerical_error >= est("step").0.max(e));
}

#[test]
fn a_full_advice_has_exact_changes_that_bound_the_stopped_ones() {
    let opts = Options {
        accuracy: REL,
        jobs: 2,
        full: true,
    };
    let f = advise::advise(&four_bar(), &opts, &ticks()).unwrap();
    let a = four_bar_advice();
    assert!(a.items.iter().any(|i| i.stopped_at.is_some()));
    assert!(f.numerical.iter().all(|n| n.stopped_at.is_none()) && !f.numerical_error_bound);
    for (x, y) in a.items.iter().zip(&f.items) {
        assert_eq!(y.stopped_at, None);
        // the verdict of a stopped run is the full run's
        assert_eq!(x.verdict, y.verdict, "{} {:?}", x.link, x.effect);
        for (name, lb) in &x.change {
            assert!(
                *lb <= y.change[name] + 1e-15,
                "{name}: {lb} > {}",
                y.change[name]
            );
        }
    }
    // the extensible coupler changes the input work by 2.4 % by 0.5 s
    // (4.7 % by 1.5 s)
    let work = item(&f, "coupler", Effect::Extensible).change["energy.work"];
    assert!(work > 1e-2 && work < 0.1, "work change {work}");
    // the same recommendation, verified the same
    assert_eq!(f.recommended.edits, a.recommended.edits);
    assert!(f.recommended.verified);
}

#[test]
fn the_recommended_model_is_within_rel_of_the_richest_by_direct_runs() {
    let a = four_bar_advice();
    let r = &a.recommended;
    assert!(r.verified, "{r:?}");
    assert!(r.max_change.unwrap() <= REL);
    // rebuild the richest model from its reported choices and rerun both
    let rich = rich_of(&four_bar(), r);
    let c = advise::change(&go(&a.model), &go(&rich)).unwrap();
    assert!(c.max() <= REL, "measured {}", c.max());
    assert!((c.max() - r.max_change.unwrap()).abs() <= 1e-12);
    // the recommendation switches the coupler's extensibility on
    assert!(r
        .edits
        .iter()
        .any(|e| e.link == "coupler" && e.key == "extensible" && e.to == "on"));
    assert!(a.model.links[1].fidelity.extensible);
}

#[test]
fn a_clamped_clamped_flexure_cannot_have_a_rigid_blade() {
    let mut m = shipped("parallel_flexure.mech");
    m.sim.duration = 0.02;
    let opts = Options {
        accuracy: REL,
        jobs: 2,
        full: false,
    };
    let a = advise::advise(&m, &opts, &ticks()).unwrap();
    for blade in ["left", "right"] {
        let it = item(&a, blade, Effect::Flexible);
        assert_eq!(it.verdict, Verdict::Skipped);
        assert!(it.change.is_empty());
        assert!(
            it.reason.as_deref().unwrap().contains("locked"),
            "{:?}",
            it.reason
        );
    }
    // the rigid stage may be made flexible: that is run and judged
    assert_ne!(
        item(&a, "stage", Effect::Flexible).verdict,
        Verdict::Skipped
    );
    // a blade stays flexible in the recommendation
    assert_ne!(a.model.links[0].fidelity.theory, Theory::Rigid);
}

#[test]
fn rigid_is_refused_only_where_the_chain_locks() {
    let link = |name: &str, theory, start, angle| {
        rect_link(
            name,
            1.0,
            200e9,
            80e9,
            7850.0,
            0.02,
            0.01,
            fidelity(theory, false, false),
            start,
            angle,
        )
    };
    // a triangle with the ground: a (rigid) and b pinned to ground at two
    // points and to each other — with b rigid too it is locked (3·2 − 6 = 0)
    let tri = mechanism(
        "tri",
        vec![
            link("a", Theory::Rigid, [0.0, 0.0], std::f64::consts::FRAC_PI_3),
            link(
                "b",
                Theory::Timoshenko,
                [1.0, 0.0],
                2.0 * std::f64::consts::FRAC_PI_3,
            ),
        ],
        vec![
            joint(
                "O",
                JointKind::GroundRevolute { at: [0.0, 0.0] },
                vec![end(0, End::Start)],
            ),
            joint(
                "Q",
                JointKind::GroundRevolute { at: [1.0, 0.0] },
                vec![end(1, End::Start)],
            ),
            joint(
                "P",
                JointKind::Pin,
                vec![end(0, End::End), end(1, End::End)],
            ),
        ],
        Vec::new(),
    );
    let why = rigid_blocked(&tri, 1).unwrap();
    assert!(why.contains("a–b") && why.contains("locked"), "{why}");
    // the four-bar moves with every link rigid (3·3 − 8 = 1)
    let fb = shipped("four_bar.mech");
    for l in 0..3 {
        assert_eq!(rigid_blocked(&fb, l), None);
    }
    // a cantilever clamped to ground cannot move as a rigid body; driven by
    // a prescribed base rotation it can
    let rod = shipped("steel_rod.mech");
    assert!(rigid_blocked(&rod, 0).is_some());
    let base = shipped("base_rotation.mech");
    assert_eq!(rigid_blocked(&base, 0), None);
}

#[test]
fn cli_writes_the_contract_and_the_recommended_file() {
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/four_bar.mech");
    let rec = dir.path().join("advised.mech");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args(["advise", src.to_str().unwrap(), "--accuracy", "1e-2"])
        .args(["--duration", "0.5", "--jobs", "2", "-o"])
        .arg(dir.path())
        .arg("--write")
        .arg(&rec)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("coupler    extensible"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("advice.json")).unwrap()).unwrap();
    assert_eq!(v["accuracy"], 1e-2);
    let ext = v["items"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["link"] == "coupler" && i["effect"] == "extensible")
        .unwrap();
    assert_eq!(ext["current"], "off");
    assert_eq!(ext["alternative"], "on");
    assert_eq!(ext["verdict"], "needed");
    // stopped once needed beyond doubt: its change is a lower bound
    let stop = ext["stopped_at"].as_f64().unwrap();
    assert!(ext["max_change"].as_f64().unwrap() > 1e-2);
    assert!(ext["change"]["energy.work"].as_f64().unwrap() > 0.0);
    assert!(ext["cost_ratio"].as_f64().is_some());
    assert_eq!(v["recommended"]["verified"], true);
    // report.html beside it: self-contained, the item with its measured
    // change and verdict, the recommendation verified
    let page = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(
        !page.contains("src=\"http") && !page.contains(" src="),
        "loads nothing"
    );
    assert_eq!(
        page.matches("<link").count(),
        1,
        "only the inline data: icon"
    );
    assert!(page.contains("<link rel=\"icon\" href=\"data:,\">"));
    let below = if ext["above_numerical_error"] == false {
        " (below the numerical error)"
    } else {
        ""
    };
    let row = format!(
        "<tr><td>coupler</td><td>extensible</td><td>off</td><td>on</td><td>≥{:.2e}</td>",
        ext["max_change"].as_f64().unwrap()
    );
    let at = page
        .find(&row)
        .unwrap_or_else(|| panic!("{row} in\n{page}"));
    let tail = &page[at..];
    let tail = &tail[..tail.find("</tr>").unwrap()];
    assert!(
        tail.ends_with(&format!(
            "<td>needed (lower bound: stopped at t = {stop:.3} s){below}</td>"
        )),
        "{tail}"
    );
    assert!(page.contains("<tr><th>accuracy (REL)</th><td>1.0e-2</td></tr>"));
    assert!(page.contains(&format!(
        "<tr><th>the file&#39;s run</th><td>{} steps,",
        v["reference"]["steps"]
    )));
    assert!(page.contains("<td>verified (within the accuracy)</td>"));
    assert!(page.contains(&format!(
        "<tr><th>largest change</th><td>{:.2e}</td></tr>",
        v["recommended"]["max_change"].as_f64().unwrap()
    )));
    // the written model: the original text, only the changed settings
    // edited (comments kept), and it checks clean
    let before = std::fs::read_to_string(&src).unwrap();
    let after = std::fs::read_to_string(&rec).unwrap();
    let changed: Vec<(&str, &str)> = before
        .lines()
        .zip(after.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(before.lines().count(), after.lines().count());
    assert!(!changed.is_empty());
    for (a, b) in &changed {
        assert!(
            a.contains("model =") || a.contains("extensible"),
            "{a} → {b}"
        );
    }
    assert!(
        after.contains("extensible = on; rotary_inertia = off   // eq. (18)")
            || after.contains("extensible = on; rotary_inertia = on   // eq. (18)"),
        "{after}"
    );
    let checked = check(&SourceFile::new("advised.mech", after), &NoLibraries).unwrap();
    assert!(checked.model.links[1].fidelity.extensible);
}
