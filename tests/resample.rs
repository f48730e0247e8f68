//! Output on the user's clock (`--output-every`): the cubic Hermite with
//! the scheme's own slopes, its order measured against the rows of the
//! run it thins, uniform rows in the files, deterministic output.

use crate::common::{col, csv_times, load_shipped};
use cmech::analysis::resample::{interpolate, Slopes};
use cmech::analysis::transient::{run, RunOptions, SimResult};
use std::path::Path;
use std::process::Command;

/// `res` with only the rows (and shapes) at `keep`.
fn thin(res: &SimResult, keep: &[usize]) -> SimResult {
    let mut out = res.clone();
    out.times = keep.iter().map(|&k| res.times[k]).collect();
    out.rows = keep.iter().map(|&k| res.rows[k].clone()).collect();
    out.rates = keep.iter().map(|&k| res.rates[k].clone()).collect();
    out.shapes = keep.iter().map(|&k| res.shapes[k].clone()).collect();
    out
}

/// `file` run for `duration` \[s\] at the fixed `step` \[s\], its record
/// thinned to the uneven gaps of 1, 2, 3 steps (as an adaptive run's
/// accepted steps): per slope rule ([`Slopes::Scheme`], then
/// [`Slopes::ThreePoint`]), the largest error of the columns `cols` and of
/// the shapes' `x, y` interpolated at the midpoints of the 2-step gaps,
/// against the run's own rows there (a fixed-step run whose steps land on
/// those times) \[column units\].
fn midpoint_errors(file: &str, cols: &[&str], duration: f64, step: f64) -> [(f64, f64); 2] {
    let mut m = load_shipped(file, duration);
    m.sim.step = step;
    let r = run(
        &m,
        &RunOptions {
            shapes_every: Some(1),
        },
        &mut (),
    )
    .unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let (mut keep, mut mids) = (vec![0usize], Vec::new());
    let mut k = 0;
    while k + 6 < r.times.len() {
        keep.extend([k + 1, k + 3, k + 6]);
        mids.push(k + 2);
        k += 6;
    }
    let coarse = thin(&r, &keep);
    let at: Vec<f64> = mids.iter().map(|&i| r.times[i]).collect();
    let cols: Vec<usize> = cols.iter().map(|c| col(&r, c)).collect();
    [Slopes::Scheme, Slopes::ThreePoint].map(|slopes| {
        let dense = interpolate(&coarse, &at, slopes);
        let (mut e_row, mut e_shape) = (0.0f64, 0.0f64);
        for (n, &i) in mids.iter().enumerate() {
            assert_eq!(dense.times[n].to_bits(), r.times[i].to_bits());
            for &c in &cols {
                e_row = e_row.max((dense.rows[n][c] - r.rows[i][c]).abs());
            }
            for (la, lb) in dense.shapes[n].links.iter().zip(&r.shapes[i].links) {
                for (a, b) in la.iter().zip(lb) {
                    e_shape = e_shape.max((a[0] - b[0]).abs().max((a[1] - b[1]).abs()));
                }
            }
        }
        (e_row, e_shape)
    })
}

/// The arm swung by its hub's smooth rotation (`base_rotation.mech`, 0.5 s):
/// from 4 ms to 1 ms steps (two halvings) the interpolation error with the
/// scheme's slopes falls 12.6× per halving (fourth order; measured 158×
/// over the two for `tip`, 4.5e-10 → 2.9e-12 m, and the shapes alike),
/// with three-point slopes 8.0× (third order, 4.9e-7 → 7.6e-9 m): 1000×
/// more accurate at 4 ms.
#[test]
fn scheme_slopes_interpolate_a_smooth_run_at_fourth_order() {
    let cols = ["tip.x", "tip.y"];
    let [s4, t4] = midpoint_errors("base_rotation.mech", &cols, 0.5, 4e-3);
    let [s1, t1] = midpoint_errors("base_rotation.mech", &cols, 0.5, 1e-3);
    let per_halving = |a: f64, b: f64| (a / b).sqrt();
    for (what, a, b, lo, hi) in [
        ("scheme, rows", s4.0, s1.0, 11.0, 22.0),
        ("scheme, shapes", s4.1, s1.1, 11.0, 22.0),
        ("three-point, rows", t4.0, t1.0, 6.5, 10.0),
        ("three-point, shapes", t4.1, t1.1, 6.5, 10.0),
    ] {
        let r = per_halving(a, b);
        assert!(
            (lo..=hi).contains(&r),
            "{what}: {a:.3e} -> {b:.3e}, {r:.2} per halving"
        );
    }
    assert!(s4.0 < 1e-2 * t4.0 && s1.0 < 1e-2 * t1.0, "{s4:?} {t4:?}");
}

/// The released rod (`steel_rod.mech`, 0.3 s at 1 ms) is not smooth at the
/// step's scale (the release puts an amplitude ∝ ω⁻² in every mode): both
/// rules converge at about order 1.5 there, but the scheme's slopes stay
/// 60× more accurate (measured 2.0e-6 against 1.2e-4 m).
#[test]
fn scheme_slopes_are_more_accurate_on_the_released_rod() {
    let [s, t] = midpoint_errors("steel_rod.mech", &["tip.x", "tip.y"], 0.3, 1e-3);
    assert!(s.0 < 0.05 * t.0 && s.1 < 0.05 * t.1, "{s:?} against {t:?}");
}

fn out_files(args: &[&str], dir: &Path) -> (String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cmech"))
        .arg("run")
        .args(args)
        .arg("-o")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    (read("timeseries.csv"), read("shapes.csv"))
}

/// `--output-every 5ms` on an adaptive run: `timeseries.csv` and
/// `shapes.csv` hold rows at `k · 5 ms` exactly (to the last bit of the
/// product) and nowhere else, and a second run writes the same bytes.
#[test]
fn output_every_rows_sit_on_the_uniform_times_and_repeat_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/slider_crank.mech");
    let args = [
        file.to_str().unwrap(),
        "--duration",
        "0.1",
        "--accuracy",
        "1e-3",
        "--output-every",
        "5ms",
    ];
    let (ts, sh) = out_files(&args, &dir.path().join("a"));
    let every = 5.0 * 1e-3;
    let t = csv_times(&ts);
    assert_eq!(t.len(), 21, "{t:?}");
    for (k, tk) in t.iter().enumerate() {
        assert_eq!(tk.to_bits(), (k as f64 * every).to_bits(), "row {k}: {t:?}");
    }
    let mut frames: Vec<f64> = sh
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    frames.dedup();
    assert_eq!(frames, t);
    let again = out_files(&args, &dir.path().join("b"));
    assert!(
        again.0 == ts && again.1 == sh,
        "a second run wrote other bytes"
    );
}
