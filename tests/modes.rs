//! Linearized vibration and buckling (`cmech modes`, `--buckling`)
//! against exact references: the cantilever's βL, a column's frequency
//! under axial load, the paper's rod, and Euler's loads.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use cmech::analysis::modes::{buckling, modes};
use cmech::check::{check, NoLibraries};
use cmech::model::Mechanism;
use cmech::SourceFile;
use std::f64::consts::PI;

/// E = 200 GPa, ρ = 7850 kg/m³, 20 mm × 2 mm: `EI` \[N·m²\], `ρA` \[kg/m\].
const EI: f64 = 200e9 * 0.02 * 0.002 * 0.002 * 0.002 / 12.0;
const RHO_A: f64 = 7850.0 * 0.02 * 0.002;

/// A 1 m Euler–Bernoulli steel strip along +x from the origin (no rotary
/// inertia) on `nodes` intervals, held by `holds` (ground declarations
/// naming `bar.start`/`bar.end`), with `extra` appended. The time step is
/// long so that the grid is the one requested.
pub fn strip(nodes: u32, holds: &str, extra: &str) -> Mechanism {
    let text = format!(
        "mechanism strip
material steel {{ E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }}
link bar {{
    length = 1 m; section = rect(width = 20 mm, thickness = 2 mm); angle = 0 deg
    material = steel; model = euler_bernoulli; rotary_inertia = off; nodes = {nodes}
}}
{holds}
simulate {{ duration = 1 s; step = 1 s; tolerance = 1e-12 }}
{extra}"
    );
    match check(&SourceFile::new("strip.mech", text), &NoLibraries) {
        Ok(c) => c.model,
        Err(d) => panic!("{d:?}"),
    }
}

const CLAMPED: &str = "ground base = clamp at (0 m, 0 m) angle 0 deg holds bar.start";

#[test]
fn cantilever_frequencies_give_the_textbook_beta_l_on_default_nodes() {
    // ω_k = (β_k L)² √(EI/(ρA L⁴)), β_k L the roots of cos βL cosh βL = −1.
    // Measured errors of βL (20 intervals and 40, extrapolated): −2.9e-10,
    // 3.3e-9, 1.2e-7 (20 intervals alone: 2.0e-7, 2.0e-5, 1.3e-4).
    let m = strip(20, CLAMPED, "");
    let r = modes(&m, 3).unwrap();
    let w0 = (EI / RHO_A).sqrt();
    let exact = [1.875104069, 4.694091133, 7.854757438];
    assert_eq!(r.modes.len(), 3);
    assert_eq!(r.complex, 0, "complex eigenvalues among the lowest");
    for (md, b) in r.modes.iter().zip(exact) {
        let bl = (md.omega / w0).sqrt();
        assert!((bl - b).abs() < 1e-5, "βL = {bl}, exact {b}");
    }
}

const PINNED_ROLLER: &str = "ground left = revolute at (0 m, 0 m) holds bar.start
ground right = slider along x at (1 m, 0 m) holds bar.end";
const CLAMPED_GUIDED: &str = "ground left = clamp at (0 m, 0 m) angle 0 deg holds bar.start
ground right = slider along x at (1 m, 0 m) clamped holds bar.end";

/// `initial static` with an axial end force `−P` on `bar.end`.
fn pushed(p: f64) -> String {
    format!(
        "initial static {{ load P = force on bar.end = ({:.17e} N, 0 N) }}",
        -p
    )
}

#[test]
fn euler_loads_of_three_columns_from_the_critical_load_factor() {
    // A unit push: the critical factor is the Euler load in newtons.
    // Measured relative errors on 20 intervals (extrapolated with 40):
    // 1.2e-10, 1.9e-12, 7.8e-9.
    let pe = PI * PI * EI;
    for (holds, exact, what) in [
        (PINNED_ROLLER, pe, "pinned–pinned"),
        (CLAMPED, pe / 4.0, "clamped–free"),
        (CLAMPED_GUIDED, 4.0 * pe, "clamped–clamped"),
    ] {
        let m = strip(20, holds, &pushed(1.0));
        let b = buckling(&m, 2).unwrap();
        let lam = b.factors[0];
        assert!(
            (lam / exact - 1.0).abs() < 1e-6,
            "{what}: P_cr = {lam}, exact {exact}"
        );
        assert!(
            b.factors[1] > 1.9 * lam,
            "{what}: second factor {}",
            b.factors[1]
        );
    }
}

#[test]
fn axial_compression_lowers_the_first_frequency_squared_by_one_minus_p_over_pe() {
    // Pinned–pinned Euler–Bernoulli column: ω₁² = (π/L)⁴ EI/ρA (1 − P/P_E)
    // exactly (the preload is held: geometric stiffness). Measured: the
    // ratios within 1.2e-10.
    let pe = PI * PI * EI;
    let w2 = |p: f64| {
        let m = strip(20, PINNED_ROLLER, &pushed(p));
        modes(&m, 1).unwrap().modes[0].omega2
    };
    let free = w2(0.0);
    let exact = PI.powi(4) * EI / RHO_A;
    assert!(
        (free / exact - 1.0).abs() < 1e-8,
        "ω₁² = {free}, exact {exact}"
    );
    for f in [0.25, 0.5, 0.9] {
        let r = w2(f * pe) / free;
        assert!((r - (1.0 - f)).abs() < 1e-7, "P/P_E = {f}: ratio {r}");
    }
    // in tension the column stiffens by the same law
    let r = w2(-0.5 * pe) / free;
    assert!((r - 1.5).abs() < 1e-7, "tension: ratio {r}");
}

#[test]
fn papers_rod_first_period_about_the_straight_and_the_tip_loaded_state() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mechanisms/steel_rod.mech"
    ))
    .unwrap();
    let mut m = check(&SourceFile::new("steel_rod.mech", text), &NoLibraries)
        .unwrap()
        .model;
    let loaded = modes(&m, 2).unwrap();
    let with_find = m.clone();
    m.initial = cmech::model::Initial::Straight;
    let straight = modes(&m, 2).unwrap();
    // Euler–Bernoulli: T₁ = 2π/(1.875104² √(EI/ρAL⁴)) = 0.4722 s; the
    // rod is Timoshenko with rotary inertia, slender (t/L = 0.0029): the
    // shift is O((βr)²) ~ 1e-6 (measured T₁ = 0.4722134 s, +6.4e-6)
    let l = &m.links[0];
    let w0 = (l.ei() / (l.rho_a() * l.length.powi(4))).sqrt();
    let t_eb = std::f64::consts::TAU / (1.875104069f64.powi(2) * w0);
    let t = straight.modes[0].period;
    assert!((t_eb - 0.4722).abs() < 5e-5, "reference {t_eb}");
    assert!(
        (t / t_eb - 1.0).abs() < 1e-5,
        "T₁ = {t}, Euler–Bernoulli {t_eb}"
    );
    // The tip-loaded state with its load held (tip at y = 0.4061 m): the
    // dead load softens the first mode. Reference: transient runs under
    // the found load raised by 1e-3, which oscillate about the shifted
    // equilibrium with the linearized period. Their period read from the
    // crossings carries a bias of its own (1.4e-3 of T at Δt = 1.25 ms
    // against the straight rod's 0.472213 s, converged in Δt), the same
    // under both loads, so the ratio of the loaded to the (nearly)
    // unloaded period is compared: measured 0.90137 (modes) against
    // 0.90172 (runs at 1.25 ms).
    let tl = loaded.modes[0].period;
    let ratio_run = held_load_period(&with_find, 1.0) / held_load_period(&with_find, 1e-3);
    let ratio = tl / t;
    assert!(
        (ratio / ratio_run - 1.0).abs() < 1e-3,
        "loaded T₁ = {tl}: ratio {ratio} vs {ratio_run}"
    );
}

/// The period of the rod's small oscillation about its state under
/// `scale` × the found tip load, held, from a transient run (the load
/// raised by 1e-3 at t = 0⁺; upward crossings of the mean).
fn held_load_period(rod: &Mechanism, scale: f64) -> f64 {
    use cmech::model::{End, Initial, LinkEnd, LinkId, Load, Profile, Scheme};
    let mut once = rod.clone();
    once.sim.duration = 0.0;
    let p = cmech::analysis::transient::run(&once, &Default::default(), &mut ())
        .unwrap()
        .found_load
        .unwrap()
        * scale;
    let force = |name: &str, fy: f64| Load::Force {
        name: name.into(),
        on: LinkEnd {
            link: LinkId(0),
            end: End::End,
        },
        fx: Profile::Constant(0.0),
        fy: Profile::Constant(fy),
    };
    let mut m = rod.clone();
    m.initial = Initial::Static {
        loads: vec![force("F", p)],
        find: None,
    };
    m.loads.push(force("G", p * 1.001));
    m.sim.scheme = Scheme::GeneralizedAlpha { rho_inf: 0.8 };
    m.sim.step = 0.00125;
    m.sim.duration = 2.0;
    let r = cmech::analysis::transient::run(&m, &Default::default(), &mut ()).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let k = r.columns.iter().position(|c| c.name == "tip.y").unwrap();
    let y: Vec<f64> = r.rows.iter().map(|row| row[k]).collect();
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let mut ups = Vec::new();
    for i in 1..y.len() {
        let (a, b) = (y[i - 1] - mean, y[i] - mean);
        if a < 0.0 && b >= 0.0 {
            ups.push(r.times[i - 1] + (r.times[i] - r.times[i - 1]) * a / (a - b));
        }
    }
    assert!(ups.len() >= 3, "crossings {ups:?}");
    (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
}

#[test]
fn thick_pinned_beam_has_the_timoshenko_frequencies() {
    // Simply supported Timoshenko beam (shear and rotary inertia), mode
    // w ∝ sin(kx), k = nπ/L: the bending root of
    // EI k⁴ − ρA ω² − ρI (1 + E/κG) k² ω² + (ρ² I/κG) ω⁴ = 0.
    // Thick: L/t = 10 (E = 200 GPa, ν = 0.3, κ = 5/6, 20 × 100 mm): the
    // shift below Euler–Bernoulli is 3.3 % (mode 1) and 12 % (mode 2);
    // measured errors 2.4e-10 and 1.5e-8.
    let text = "mechanism thick
material steel { E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }
link bar {
    length = 1 m; section = rect(width = 20 mm, thickness = 100 mm); angle = 0 deg
    material = steel; model = timoshenko; rotary_inertia = on; nodes = 20
}
ground left = revolute at (0 m, 0 m) holds bar.start
ground right = slider along x at (1 m, 0 m) holds bar.end
simulate { duration = 1 s; step = 1 s; tolerance = 1e-12 }";
    let m = check(&SourceFile::new("thick.mech", text), &NoLibraries)
        .unwrap()
        .model;
    let l = &m.links[0];
    let (e, rho) = (l.youngs_modulus, l.density);
    let (ei, ra, ri, kg) = (l.ei(), l.rho_a(), l.rho_i(), l.kga() / l.area);
    let r = modes(&m, 2).unwrap();
    for (n, md) in r.modes.iter().enumerate() {
        let k = (n + 1) as f64 * PI;
        // a x² + b x + c = 0 in x = ω²
        let a = rho * ri / kg;
        let b = -(ra + ri * (1.0 + e / kg) * k * k);
        let c = ei * k.powi(4);
        let x = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        let eb = ei * k.powi(4) / ra;
        assert!(
            (md.omega2 / x - 1.0).abs() < 1e-6,
            "mode {}: ω² = {}, Timoshenko {x}",
            n + 1,
            md.omega2
        );
        // the shift from Euler–Bernoulli is what is being tested
        assert!(x / eb < 0.97, "shift {}", x / eb);
    }
}

#[test]
fn cli_writes_the_modes_and_buckling_files_of_the_guided_blade() {
    use std::process::Command;
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/mechanisms/guided_blade.mech");
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args(["modes", file, "-n", "3", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("modes.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("mode,omega,frequency,period"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0] as usize, i + 1);
        assert!((r[2] - r[1] / (2.0 * PI)).abs() < 1e-9 * r[1]);
        assert!((r[3] * r[2] - 1.0).abs() < 1e-12);
        if i > 0 {
            assert!(r[1] > rows[i - 1][1]);
        }
    }
    let shapes = std::fs::read_to_string(dir.path().join("mode_shapes.csv")).unwrap();
    assert!(shapes.starts_with("mode,link,i,x,y,dx,dy,dpsi\n"));
    // report.html: self-contained, the table's frequencies as printed, every
    // shape drawing inline (issue 16)
    let page = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(
        !page.contains("src=\"http") && !page.contains(" src="),
        "loads nothing"
    );
    assert_eq!(page.matches("<svg").count(), 3, "one drawing per mode");
    for r in &rows {
        assert!(
            page.contains(&format!("{:.9e}", r[2])),
            "frequency {} on the page",
            r[2]
        );
    }
    for k in 1..=3 {
        // the legend names the mode, its frequency and the amplitude drawn
        // (not the time of a transient run)
        let svg = std::fs::read_to_string(dir.path().join(format!("mode_{k}.svg"))).unwrap();
        let name = format!("mode {k}, {:.6} Hz", rows[k - 1][2]);
        assert!(svg.contains(&format!("{name}: +10 %")), "mode {k} legend");
        assert!(svg.contains(&format!("{name}: at rest")), "mode {k} legend");
        assert!(!svg.contains("t = "), "mode {k}: a time in the legend");
    }
    // buckling: 4π²EI/L² against the 10 N preload (Euler–Bernoulli; the
    // blade is Timoshenko, whose shear lowers it by O(P/κGA) ~ 1e-4)
    let out = Command::new(env!("CARGO_BIN_EXE_cmech"))
        .args(["modes", file, "--buckling", "-n", "1", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("buckling.csv")).unwrap();
    let f: f64 = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let ei = 205e9 * 0.01 * 0.2e-3f64.powi(3) / 12.0;
    let exact = 4.0 * PI * PI * ei / (0.05f64.powi(2) * 10.0);
    assert!((f / exact - 1.0).abs() < 3e-4, "factor {f}, Euler {exact}");
}

#[test]
fn buckling_without_a_preload_is_refused_with_a_hint() {
    let m = strip(20, CLAMPED, "");
    let e = buckling(&m, 1).unwrap_err();
    match e {
        cmech::analysis::modes::AnalysisError::Analysis { message, hint } => {
            assert!(message.contains("preload"), "{message}");
            assert!(hint.contains("initial static"), "{hint}");
        }
        other => panic!("{other:?}"),
    }
}

/// `ω_k²` of the 1 m steel cantilever from the textbook `β_k L`.
fn cantilever_omega2(k: usize) -> f64 {
    let bl: f64 = [
        1.875104069,
        4.694091133,
        7.854757438,
        10.99554073,
        14.13716839,
    ][k];
    bl.powi(4) * EI / RHO_A
}

#[test]
fn the_count_below_a_shift_between_two_cantilever_frequencies_is_the_mode_index() {
    // The argument principle on det(A − ω²C), independent of the Arnoldi
    // iteration: the disk with diameter (−ω₁²/2, (ω_k² + ω_{k+1}²)/2)
    // holds exactly the first k eigenvalues of the 20-interval pencil
    // (whose own error is below 1e-4 of these gaps).
    let m = strip(20, CLAMPED, "");
    let lo = -0.5 * cantilever_omega2(0);
    for k in 1..=4 {
        let hi = 0.5 * (cantilever_omega2(k - 1) + cantilever_omega2(k));
        assert_eq!(
            cmech::analysis::modes::count_modes(&m, lo, hi).unwrap(),
            k,
            "below mode {}",
            k + 1
        );
    }
    // and modes() reports the same agreement on both of its grids
    let r = modes(&m, 4).unwrap();
    assert_eq!(r.counts.len(), 2);
    for c in &r.counts {
        assert_eq!(c.counted, c.found, "{c:?}");
        assert!(c.counted >= 4, "{c:?}");
    }
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn twin_cantilevers_have_every_double_frequency_twice() {
    // Two identical, unconnected cantilevers: every frequency is exactly
    // double. A single Krylov sequence sees one vector of each double
    // eigenspace in exact arithmetic; the count must show two, and both
    // must be found, each at the cantilever's βL (to 1e-5, as the single
    // strip).
    let text = "mechanism twin
material steel { E = 200 GPa; nu = 0.3; rho = 7850 kg/m^3 }
link a {
    length = 1 m; section = rect(width = 20 mm, thickness = 2 mm); angle = 0 deg
    material = steel; model = euler_bernoulli; rotary_inertia = off; nodes = 20
}
link b {
    length = 1 m; section = rect(width = 20 mm, thickness = 2 mm); angle = 0 deg
    material = steel; model = euler_bernoulli; rotary_inertia = off; nodes = 20
}
ground ga = clamp at (0 m, 0 m) angle 0 deg holds a.start
ground gb = clamp at (0 m, 1 m) angle 0 deg holds b.start
simulate { duration = 1 s; step = 1 s; tolerance = 1e-12 }";
    let m = check(&SourceFile::new("twin.mech", text), &NoLibraries)
        .unwrap()
        .model;
    let r = modes(&m, 6).unwrap();
    assert_eq!(r.modes.len(), 6);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    let w0 = (EI / RHO_A).sqrt();
    for (i, md) in r.modes.iter().enumerate() {
        let exact = cantilever_omega2(i / 2).sqrt();
        assert!(
            ((md.omega / w0).sqrt() / (exact / w0).sqrt() - 1.0).abs() < 1e-5,
            "mode {}: ω = {}, cantilever {exact}",
            i + 1,
            md.omega
        );
    }
    // the two shapes of a pair are independent (not one vector twice)
    for k in [0, 2, 4] {
        let dy = |s: &cmech::analysis::modes::Shape| -> Vec<f64> {
            s.0.iter().flatten().map(|n| n[3]).collect()
        };
        let (u, v) = (dy(&r.modes[k].shape), dy(&r.modes[k + 1].shape));
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let cos = dot(&u, &v) / (dot(&u, &u) * dot(&v, &v)).sqrt();
        assert!(
            cos.abs() < 0.99,
            "modes {} and {}: cos = {cos}",
            k + 1,
            k + 2
        );
    }
    let lo = -0.5 * cantilever_omega2(0);
    let hi = 0.5 * (cantilever_omega2(0) + cantilever_omega2(1));
    assert_eq!(cmech::analysis::modes::count_modes(&m, lo, hi).unwrap(), 2);
}

#[test]
fn every_shipped_mechanism_has_counted_modes_and_its_free_motions_at_zero() {
    // Rigid and flexible links, every joint kind (ground revolute, clamp,
    // slider free and clamped, prescribed rotation; link pins and clamps),
    // closed chains. The four-bar and the slider-crank move on one degree
    // of freedom (a crank on its pivot): exactly one ω = 0. Every other
    // file is held: no zero. On both grids the count agrees with the modes
    // found, no complex eigenvalue is among them, ω rises, and each ω² is
    // extrapolated with an estimated error below 1e-4 of it.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/mechanisms");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mech"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "{files:?}");
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        let m = check(&SourceFile::new(&name, text), &NoLibraries)
            .unwrap()
            .model;
        let r = modes(&m, 4).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.modes.len(), 4, "{name}");
        assert_eq!(r.complex, 0, "{name}");
        assert!(r.warnings.is_empty(), "{name}: {:?}", r.warnings);
        for c in &r.counts {
            assert_eq!(c.counted, c.found, "{name}: {c:?}");
        }
        let zeros = r.modes.iter().filter(|md| md.omega == 0.0).count();
        let free = matches!(name.as_str(), "four_bar" | "slider_crank");
        assert_eq!(zeros, usize::from(free), "{name}: {zeros} zero frequencies");
        for (i, md) in r.modes.iter().enumerate() {
            assert!(md.omega >= 0.0 && md.omega.is_finite(), "{name}: {md:?}");
            if i > 0 {
                assert!(md.omega > r.modes[i - 1].omega, "{name}: mode {}", i + 1);
            }
            if md.omega > 0.0 {
                assert!(md.omega2_error < 1e-4 * md.omega2, "{name}: mode {}", i + 1);
                assert!((md.period * md.frequency - 1.0).abs() < 1e-12, "{name}");
            }
        }
    }
}

#[test]
fn a_double_eigenvalue_is_found_twice_and_counted() {
    // A v = λ v with A = diag(1, 1, 2, 3, …). In exact arithmetic one
    // Krylov sequence holds a single vector of the double eigenvalue's
    // plane; in floating point the second copy grows out of rounding
    // (measured: found from the first start vector). Either way it must be
    // listed twice, and the count in the disk up to (3 + 4)/2 must agree:
    // 4 (a deficit would bring in another start vector, `seeds`).
    use cmech::analysis::modes::eigen::smallest;
    use cmech::analysis::modes::linearize::Sparse;
    let n = 40;
    let d: Vec<f64> = (0..n)
        .map(|i| if i == 0 { 1.0 } else { i as f64 })
        .collect();
    let a = Sparse {
        n,
        entries: (0..n).map(|i| (i, i, d[i])).collect(),
    };
    let c = Sparse {
        n,
        entries: (0..n).map(|i| (i, i, 1.0)).collect(),
    };
    let f = smallest(&a, &c, 0.0, 4, |_| true).unwrap();
    let values: Vec<f64> = f.pairs.iter().map(|p| p.value).collect();
    assert_eq!(values.len(), 4, "{values:?}");
    for (v, want) in values.iter().zip([1.0, 1.0, 2.0, 3.0]) {
        assert!((v - want).abs() < 1e-10, "{values:?}");
    }
    assert!((1..=5).contains(&f.seeds), "{} start vectors", f.seeds);
    assert_eq!((f.counted, f.in_disk), (4, 4));
}
