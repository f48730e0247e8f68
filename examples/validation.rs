//! Regenerates `docs/validation.md` and its plots in `docs/validation/`:
//! every check against an exact solution, the paper's reference numbers
//! and the measured convergence orders.
//!
//! ```text
//! cargo run --release --example validation
//! ```
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use cmech::analysis::study;
use cmech::analysis::testing::*;
use cmech::analysis::transient::{run, RunOptions, SimResult};
use cmech::model::{
    End, Initial, JointId, LinkId, Load, Mechanism, Probe, ProbeKind, Profile, Scheme, Theory,
};
use std::fmt::Write as _;
use std::path::Path;

const TRAP: Scheme = Scheme::Newmark { a1: 0.5, a2: 0.5 };
const GA9: Scheme = Scheme::GeneralizedAlpha { rho_inf: 0.9 };

fn go(m: &Mechanism, shapes: bool) -> SimResult {
    let opts = RunOptions {
        shapes_every: shapes.then_some(1),
    };
    run(m, &opts, &mut ()).expect("setup")
}

fn col(r: &SimResult, name: &str) -> usize {
    r.columns.iter().position(|c| c.name == name).expect(name)
}

fn series(r: &SimResult, name: &str) -> Vec<f64> {
    let c = col(r, name);
    r.rows.iter().map(|row| row[c]).collect()
}

// ------------------------------------------------------------ exact

// ------------------------------------------------------------ svg

struct Series {
    name: String,
    pts: Vec<(f64, f64)>,
    color: &'static str,
    dots: bool,
}

fn s(name: &str, pts: Vec<(f64, f64)>, color: &'static str, dots: bool) -> Series {
    Series {
        name: name.into(),
        pts,
        color,
        dots,
    }
}

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&st| span / st <= 6.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A line plot; `log` = (log x, log y).
fn plot(title: &str, xl: &str, yl: &str, series: &[Series], log: (bool, bool)) -> String {
    let (w, h, ml, mr, mt, mb) = (640.0, 400.0, 80.0, 150.0, 36.0, 48.0);
    let tx = |v: f64| if log.0 { v.log10() } else { v };
    let ty = |v: f64| if log.1 { v.log10() } else { v };
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for se in series {
        for &(x, y) in &se.pts {
            if x.is_finite() && y.is_finite() && (!log.0 || x > 0.0) && (!log.1 || y > 0.0) {
                xs.push(tx(x));
                ys.push(ty(y));
            }
        }
    }
    let mm = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi - lo < 1e-12 * (hi.abs() + 1.0) {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        }
    };
    let (mut x0, mut x1) = mm(&xs);
    let (mut y0, mut y1) = mm(&ys);
    if log.0 {
        x0 = x0.floor();
        x1 = x1.ceil();
    }
    if log.1 {
        y0 = y0.floor();
        y1 = y1.ceil();
    } else {
        let pad = 0.05 * (y1 - y0);
        y0 -= pad;
        y1 += pad;
    }
    let px = |x: f64| ml + (tx(x) - x0) / (x1 - x0) * (w - ml - mr);
    let py = |y: f64| h - mb - (ty(y) - y0) / (y1 - y0) * (h - mt - mb);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
        (ml + w - mr) / 2.0,
        esc(title)
    );
    let _ = writeln!(
        o,
        "<rect x=\"{ml}\" y=\"{mt}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
        w - ml - mr,
        h - mt - mb
    );
    let xt: Vec<f64> = if log.0 {
        ((x0 as i32)..=(x1 as i32)).map(|d| 10f64.powi(d)).collect()
    } else {
        nice_ticks(x0, x1)
    };
    let yt: Vec<f64> = if log.1 {
        ((y0 as i32)..=(y1 as i32)).map(|d| 10f64.powi(d)).collect()
    } else {
        nice_ticks(y0, y1)
    };
    for v in xt {
        let x = px(v);
        let _ = writeln!(
            o,
            "<line x1=\"{x:.1}\" y1=\"{mt}\" x2=\"{x:.1}\" y2=\"{}\" stroke=\"#e4e4e4\"/><text x=\"{x:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            h - mb,
            h - mb + 16.0,
            fmt_tick(v)
        );
    }
    for v in yt {
        let y = py(v);
        let _ = writeln!(
            o,
            "<line x1=\"{ml}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#e4e4e4\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            w - mr,
            ml - 6.0,
            y + 4.0,
            fmt_tick(v)
        );
    }
    let _ = writeln!(
        o,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n<text x=\"18\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 18 {})\">{}</text>",
        (ml + w - mr) / 2.0,
        h - 10.0,
        esc(xl),
        (mt + h - mb) / 2.0,
        (mt + h - mb) / 2.0,
        esc(yl)
    );
    for (i, se) in series.iter().enumerate() {
        let pts: Vec<String> = se
            .pts
            .iter()
            .filter(|&&(x, y)| {
                x.is_finite() && y.is_finite() && (!log.0 || x > 0.0) && (!log.1 || y > 0.0)
            })
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect();
        if se.dots {
            for p in &pts {
                let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
                let _ = writeln!(
                    o,
                    "<circle cx=\"{x}\" cy=\"{y}\" r=\"3.5\" fill=\"{}\"/>",
                    se.color
                );
            }
        } else if pts.len() > 1 {
            let _ = writeln!(
                o,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"/>",
                pts.join(" "),
                se.color
            );
        }
        let ly = mt + 14.0 + 18.0 * i as f64;
        let lx = w - mr + 10.0;
        let _ = writeln!(
            o,
            "<rect x=\"{lx}\" y=\"{}\" width=\"14\" height=\"4\" fill=\"{}\"/><text x=\"{}\" y=\"{ly}\">{}</text>",
            ly - 5.0,
            se.color,
            lx + 20.0,
            esc(&se.name)
        );
    }
    o.push_str("</svg>\n");
    o
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

// ------------------------------------------------------------ models

fn bar(theory: Theory, extensible: bool, rot: bool, thickness: f64, nodes: u32) -> Mechanism {
    let mut l = rect_link(
        "bar",
        1.0,
        200e9,
        80e9,
        7850.0,
        0.02,
        thickness,
        fidelity(theory, extensible, rot),
        [0.0, 0.0],
        0.0,
    );
    l.nodes = Some(nodes);
    let mut m = cantilever(l);
    m.probes.push(Probe {
        name: "a".into(),
        kind: ProbeKind::Angle {
            link: LinkId(0),
            u: 1.0,
        },
    });
    m
}

fn preload(mut m: Mechanism, loads: Vec<Load>) -> Mechanism {
    m.initial = Initial::Static { loads, find: None };
    m
}

fn tip(r: &SimResult) -> (f64, f64, f64) {
    let row = &r.rows[0];
    (
        row[col(r, "tip.x")],
        row[col(r, "tip.y")],
        row[col(r, "a.angle")],
    )
}

/// Crossing times of `y` through its mean, downward.
fn crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let mut out = Vec::new();
    for i in 1..y.len() {
        let (a, b) = (y[i - 1] - mean, y[i] - mean);
        if a > 0.0 && b <= 0.0 {
            out.push(t[i - 1] + a / (a - b) * (t[i] - t[i - 1]));
        }
    }
    out
}

fn period(t: &[f64], y: &[f64]) -> f64 {
    let c = crossings(t, y);
    if c.len() < 2 {
        return f64::NAN;
    }
    (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
}

/// The smoothly forced rod of `physics` with 4 fixed segments, generalized-α 0.9.
fn forced_rod_4seg(step: f64, duration: f64, nodes: u32) -> Mechanism {
    let mut m = forced_rod(0.5, step, duration, GA9, nodes);
    m.links[0].segments = Some(4);
    m
}

fn pass(ok: bool) -> &'static str {
    if ok {
        "pass"
    } else {
        "**FAIL**"
    }
}

fn main() {
    let dir = Path::new("docs/validation");
    std::fs::create_dir_all(dir).expect("create docs/validation");
    let mut md = String::new();
    let write_svg = |name: &str, body: String| {
        std::fs::write(dir.join(name), body).expect("write svg");
    };
    md.push_str(
        "# Validation\n\nGenerated by `cargo run --release --example validation` (do not edit by hand).\n\
Every number below is computed by cmech's solver (`cmech::analysis::transient::run`) on models built in code\n\
(`cmech::analysis::testing`), compared with an exact solution, the paper, or a refined run.\n\n",
    );

    // ---------------------------------------------------------- elastica
    md.push_str("## Elastica: cantilever under a vertical tip load\n\n");
    md.push_str("Euler–Bernoulli, inextensible, 200 intervals (collocation), load continuation; exact: Bisshopp & Drucker (1945) elliptic integrals. Errors in units of L.\n\n| α = PL²/EI | x/L | y/L | tip angle [rad] | max error | |\n|--:|--:|--:|--:|--:|---|\n");
    let mut shapes = Vec::new();
    let colors = [
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
    ];
    for (i, alpha) in [0.5, 1.0, 2.0, 5.0, 10.0, 20.0].into_iter().enumerate() {
        let m = bar(Theory::EulerBernoulli, false, false, 0.005, 200);
        let p = alpha * m.links[0].ei();
        let m = preload(m, vec![force("P", end(0, End::End), 0.0, p)]);
        let r = go(&m, true);
        let (x, y, a) = tip(&r);
        let (xe, ye, ae) = elastica(alpha);
        let e = (x - xe).abs().max((y - ye).abs()).max((a - ae).abs());
        let _ = writeln!(
            md,
            "| {alpha} | {x:.7} | {y:.7} | {a:.7} | {e:.1e} | {} |",
            pass(e < 1e-6)
        );
        if let Some(f) = r.shapes.first() {
            shapes.push(s(
                &format!("α = {alpha}"),
                f.links[0].iter().map(|p| (p[0], p[1])).collect(),
                colors[i % colors.len()],
                false,
            ));
        }
    }
    write_svg(
        "elastica.svg",
        plot("Elastica shapes", "x [m]", "y [m]", &shapes, (false, false)),
    );
    md.push_str("\n![elastica shapes](validation/elastica.svg)\n\n");

    // ---------------------------------------------------------- arc
    md.push_str("## Tip moment: exact circular arc\n\nκ = M/EI: tip at (sin κL/κ, (1 − cos κL)/κ), angle κL. 200 intervals; Euler–Bernoulli inextensible and Timoshenko extensible (a pure moment has no shear or axial force, so both are the same arc).\n\n| M·L/EI | fidelity | max tip error | |\n|--:|---|--:|---|\n");
    let mut arcs = Vec::new();
    for (i, turns) in [0.25, 0.5, 1.0].into_iter().enumerate() {
        for (fname, th, ext) in [
            ("Euler–Bernoulli", Theory::EulerBernoulli, false),
            ("Timoshenko, extensible", Theory::Timoshenko, true),
        ] {
            let m = bar(th, ext, true, 0.005, 200);
            let kl = std::f64::consts::TAU * turns;
            let torque = Load::Torque {
                name: "M".into(),
                joint: Some(JointId(0)),
                on: end(0, End::End),
                reaction: None,
                value: Profile::Constant(kl * m.links[0].ei()),
            };
            let r = go(&preload(m, vec![torque]), true);
            let (x, y, a) = tip(&r);
            let e = (x - kl.sin() / kl)
                .abs()
                .max((y - (1.0 - kl.cos()) / kl).abs())
                .max((a - kl).abs());
            let _ = writeln!(
                md,
                "| {:.4} (= {turns}·2π) | {fname} | {e:.1e} | {} |",
                kl,
                pass(e < 1e-9)
            );
            if th == Theory::EulerBernoulli {
                if let Some(f) = r.shapes.first() {
                    arcs.push(s(
                        &format!("ML/EI = {turns}·2π"),
                        f.links[0].iter().map(|p| (p[0], p[1])).collect(),
                        colors[i],
                        false,
                    ));
                }
            }
        }
    }
    write_svg(
        "arc.svg",
        plot(
            "Roll-up under a tip moment",
            "x [m]",
            "y [m]",
            &arcs,
            (false, false),
        ),
    );
    md.push_str("\n![arcs](validation/arc.svg)\n\n");

    // ---------------------------------------------------------- Timoshenko
    md.push_str("## Thick and slender cantilevers: bending + shear\n\nSmall tip load (δ/L ≈ 1e-5), Timoshenko, 40 intervals: δ = PL³/3EI + PL/κGA; Euler–Bernoulli: PL³/3EI. No shear locking at any slenderness.\n\n| L/h | shear share of δ | Timoshenko δ / exact − 1 | Euler–Bernoulli δ / (PL³/3EI) − 1 | |\n|--:|--:|--:|--:|---|\n");
    for slender in [2.0, 5.0, 10.0, 100.0, 1e3, 1e4] {
        let m = bar(Theory::Timoshenko, false, false, 1.0 / slender, 40);
        let (ei, kga) = (m.links[0].ei(), m.links[0].kga());
        let exact = 1.0 / (3.0 * ei) + 1.0 / kga;
        let p = 1e-5 / exact;
        let mt = preload(m.clone(), vec![force("P", end(0, End::End), 0.0, p)]);
        let (_, yt, _) = tip(&go(&mt, false));
        let mut me = mt.clone();
        me.links[0].fidelity.theory = Theory::EulerBernoulli;
        let (_, ye, _) = tip(&go(&me, false));
        let (et, ee) = (yt / (p * exact) - 1.0, ye / (p / (3.0 * ei)) - 1.0);
        let _ = writeln!(
            md,
            "| {slender} | {:.2e} | {et:.1e} | {ee:.1e} | {} |",
            (1.0 / kga) / exact,
            pass(et.abs() < 1e-6 && ee.abs() < 1e-6)
        );
    }

    // ---------------------------------------------------------- axial
    md.push_str("\n## Axial bar\n\nExtensible, end force P = 1e-3·EA: δ = PL/EA.\n\n| theory | δ / (PL/EA) − 1 | |\n|---|--:|---|\n");
    for (name, th) in [
        ("Euler–Bernoulli", Theory::EulerBernoulli),
        ("Timoshenko", Theory::Timoshenko),
    ] {
        let m = bar(th, true, false, 0.01, 10);
        let ea = m.links[0].ea();
        let p = 1e-3 * ea;
        let (x, _, _) = tip(&go(
            &preload(m, vec![force("P", end(0, End::End), p, 0.0)]),
            false,
        ));
        let e = (x - 1.0) / (p / ea) - 1.0;
        let _ = writeln!(md, "| {name} | {e:.1e} | {} |", pass(e.abs() < 1e-9));
    }

    // ---------------------------------------------------------- frequency
    md.push_str("\n## First cantilever frequency\n\nEuler–Bernoulli, no rotary inertia, released from a small tip deflection (δ/L = 1e-3): period against T₁ = 2π/(1.875104² √(EI/ρAL⁴)). 40 intervals, generalized-α (ρ∞ = 0.9), 100 steps per period, 10 periods.\n\n| period [s] | T₁ [s] | relative difference | |\n|--:|--:|--:|---|\n");
    {
        let m = bar(Theory::EulerBernoulli, false, false, 0.01, 40);
        let l = &m.links[0];
        let t1 = std::f64::consts::TAU
            / (1.875_104f64.powi(2) * (l.ei() / (l.rho_a() * l.length.powi(4))).sqrt());
        let p = 1e-3 * 3.0 * l.ei();
        let mut m = preload(m, vec![force("P", end(0, End::End), 0.0, p)]);
        m.sim = settings(10.0 * t1, t1 / 100.0, GA9, 40);
        let r = go(&m, false);
        let per = period(&r.times, &series(&r, "tip.y"));
        let d = per / t1 - 1.0;
        let _ = writeln!(
            md,
            "| {per:.6} | {t1:.6} | {d:.2e} | {} |",
            pass(d.abs() < 1e-3)
        );
    }

    // ---------------------------------------------------------- paper rod
    md.push_str("\n## The paper's steel rod (Table 1)\n\nTimoshenko, inextensible, released from the shape where a vertical tip force puts the tip at y = 0.4061 m. The paper: period ≈ 0.49 s simulated, 0.485 s measured.\n\n| scheme | Δt | period [s] | vs 0.49 s (paper, simulated) | vs 0.485 s (measured) | energy defect |\n|---|--:|--:|--:|--:|--:|\n");
    let mut rod_plots = Vec::new();
    for (i, (sch, dt)) in [
        (TRAP, 1e-2),
        (GA9, 1e-2),
        (GA9, 1e-3),
        (cmech::model::Scheme::EnergyMomentum, 1e-2),
    ]
    .into_iter()
    .enumerate()
    {
        let m = steel_rod(dt, if sch == TRAP { 0.7 } else { 2.0 }, sch, 40);
        let r = go(&m, false);
        let y = series(&r, "tip.y");
        let per = period(&r.times, &y);
        let e = rod_energy_defect(&r);
        let _ = writeln!(
            md,
            "| {} | {} ms | {per:.4} | {:+.1} % | {:+.1} % | {e:.1e}{} |",
            study::scheme_label(&sch),
            dt * 1e3,
            (per / 0.49 - 1.0) * 100.0,
            (per / 0.485 - 1.0) * 100.0,
            r.failure.as_ref().map_or(String::new(), |f| format!(
                " (stopped at {:.2} s: {})",
                f.t, f.reason
            ))
        );
        rod_plots.push(s(
            &format!("{} {} ms", study::scheme_label(&sch), dt * 1e3),
            r.times.iter().copied().zip(y).collect(),
            colors[i],
            false,
        ));
    }
    let m = steel_rod(1e-2, 0.0, GA9, 40);
    let l = &m.links[0];
    let t_eb = std::f64::consts::TAU
        / (1.875_104f64.powi(2) * (l.ei() / (l.rho_a() * l.length.powi(4))).sqrt());
    let _ = writeln!(
        md,
        "\nThe small-amplitude Euler–Bernoulli period of this rod (T₁ = 2π/(1.875104² √(EI/ρAL⁴))) is {t_eb:.4} s: \
cmech's large-amplitude period is within 0.2 % of it, so the release amplitude (tip at 0.37 L) barely changes the period. \
The paper's 0.49 s (simulated) and 0.485 s (measured) are 3.8 % and 2.7 % longer. Since T ∝ L², the measurement corresponds \
to an effective length of {:.3} m instead of 1.11 m, e.g. compliance of the experimental clamp; the paper's initial tip \
x = 1.0177 m (a vertical tip force gives 1.0164 m) also suggests slightly different data. The trapezoidal run is \
shown for 0.7 s only: at 10 ms its step-to-step oscillation grows later (physics.md, trap 2; BENCHMARKS.md). \
The energy–momentum scheme (`scheme = energy_momentum`) runs the 2 s at 10 ms conserving K + V (its defect is the Newton \
tolerance's); generalized-α's defect is its numerical loss, most of it in the release step (modes a 10 ms step cannot resolve).\n",
        1.11 * (0.485 / t_eb).sqrt()
    );
    write_svg(
        "rod_tip.svg",
        plot(
            "Steel rod: tip y",
            "t [s]",
            "tip y [m]",
            &rod_plots,
            (false, false),
        ),
    );
    md.push_str("![rod tip](validation/rod_tip.svg)\n\n");

    // ---------------------------------------------------------- four-bar energy
    md.push_str("## The paper's four-bar: energy balance (Fig. 13)\n\nThe shipped `mechanisms/four_bar.mech` as it is: Table 5's values, the soft coupler Timoshenko inextensible without rotary inertia (the paper's eq. 18) on 24 collocation intervals (20 requested, 6 segments), the steel crank and rocker rigid (1000× stiffer; as Timoshenko links they move the crank angle by < 4e-3 rad up to 0.9 s, a quarter of the step's error), crank torque M(t) (0–0.6 s), no gravity, Δt = 5 ms, generalized-α (ρ∞ = 0.8). K + V must equal the work input W (no damping; generalized-α's numerical loss shows as K + V < W). The soft coupler snaps through near t = 0.35 s.\n\n");
    {
        let text = include_str!("../mechanisms/four_bar.mech");
        let src = cmech::SourceFile::new("four_bar.mech", text);
        let m = match cmech::check(&src, &cmech::check::NoLibraries) {
            Ok(c) => c.model,
            Err(e) => panic!("mechanisms/four_bar.mech does not check: {e}"),
        };
        // the conservative scheme on the same file: K + V = W to its
        // Newton tolerance, the check the paper's Fig. 13 asks for
        let em = {
            let mut m = m.clone();
            m.sim.scheme = cmech::model::Scheme::EnergyMomentum;
            let r = go(&m, false);
            let (k, v, w) = (
                series(&r, "energy.kinetic"),
                series(&r, "energy.strain"),
                series(&r, "energy.work"),
            );
            let wmax = w.iter().copied().fold(0.0, f64::max);
            let bal = (0..k.len())
                .map(|i| (k[i] + v[i] - w[i]).abs())
                .fold(0.0, f64::max)
                / wmax.max(f64::MIN_POSITIVE);
            (bal, r.failure.map(|f| f.t))
        };
        let r = go(&m, false);
        let (k, v, w) = (
            series(&r, "energy.kinetic"),
            series(&r, "energy.strain"),
            series(&r, "energy.work"),
        );
        let wmax = w.iter().copied().fold(0.0, f64::max);
        let bal = k
            .iter()
            .zip(&v)
            .zip(&w)
            .map(|((k, v), w)| (k + v - w).abs())
            .fold(0.0, f64::max)
            / wmax.max(f64::MIN_POSITIVE);
        // kinetic-energy minimum after the input stops
        let (mut tmin, mut kmin) = (0.0, f64::INFINITY);
        for (i, &t) in r.times.iter().enumerate() {
            if t > 0.6 && k[i] < kmin {
                kmin = k[i];
                tmin = t;
            }
        }
        let kmax = k.iter().copied().fold(0.0, f64::max);
        let kmin_text = if kmin.is_finite() {
            format!("{:.2e} of max K", kmin / kmax.max(f64::MIN_POSITIVE))
        } else {
            "not reached (run stopped)".into()
        };
        let tmin_text = if kmin.is_finite() {
            format!("{tmin:.3}")
        } else {
            "-".into()
        };
        let _ = writeln!(
            md,
            "| work input [J] | max \\|K + V − W\\| / W | K minimum after 0.6 s | at t [s] (paper: ≈ 0.95 s) | |\n|--:|--:|--:|--:|---|\n| {wmax:.3} | {bal:.1e} | {kmin_text} | {tmin_text} | {} |\n",
            match &r.failure {
                Some(f) => format!(
                    "**FAIL**: the run stopped at t = {:.3} s: {}",
                    f.t, f.reason
                ),
                None => format!(
                    "balance within generalized-α's 2 % loss: {}; K minimum near 0.95 s: {}",
                    pass(bal < 2e-2),
                    if (tmin - 0.95).abs() < 0.1 {
                        "reproduced".to_string()
                    } else {
                        format!("**not reproduced** ({tmin:.2} s)")
                    }
                ),
            }
        );
        let _ = writeln!(
            md,
            "With `scheme = energy_momentum` (the conservative scheme, same file and step): max |K + V − W| / W = {:.1e} {}.\n",
            em.0,
            match em.1 {
                Some(t) => format!("**FAIL**: stopped at t = {t:.3} s"),
                None => format!("(≤ 1e-3, issue 4: {})", pass(em.0 <= 1e-3)),
            }
        );
        let t = &r.times;
        write_svg(
            "four_bar_energy.svg",
            plot(
                "Four-bar energies",
                "t [s]",
                "energy [J]",
                &[
                    s(
                        "kinetic K",
                        t.iter().copied().zip(k.clone()).collect(),
                        colors[0],
                        false,
                    ),
                    s(
                        "strain V",
                        t.iter().copied().zip(v.clone()).collect(),
                        colors[1],
                        false,
                    ),
                    s(
                        "work W",
                        t.iter().copied().zip(w.clone()).collect(),
                        colors[2],
                        false,
                    ),
                    s(
                        "K + V",
                        t.iter()
                            .zip(k.iter().zip(&v))
                            .map(|(&t, (k, v))| (t, k + v))
                            .collect(),
                        colors[3],
                        false,
                    ),
                ],
                (false, false),
            ),
        );
        md.push_str("![four-bar energy](validation/four_bar_energy.svg)\n\n");
    }

    // ---------------------------------------------------------- orders
    md.push_str("## Convergence orders\n\nObserved order p = log₂(d₁/d₂) from three levels halving one parameter (`cmech::analysis::study::richardson`); d = max over time of the tip-y difference between successive levels.\n\n| what | levels | d₁ | d₂ | observed p | expected |\n|---|---|--:|--:|--:|--:|\n");
    let mut conv = Vec::new();
    {
        // temporal: smooth forcing, fixed grid
        // max-in-time tip-y differences between successive runs of a ladder
        let successive = |rs: &[SimResult]| -> Vec<f64> {
            let ky = col(&rs[0], "tip.y");
            rs.windows(2)
                .map(|w| study::column_errors(&w[0], &w[1])[ky].map_or(f64::NAN, |e| e.abs))
                .collect()
        };
        // … over halvings of Δt
        let halvings = |run: &dyn Fn(f64) -> SimResult| -> Vec<f64> {
            let rs: Vec<SimResult> = [8e-3, 4e-3, 2e-3, 1e-3, 5e-4]
                .iter()
                .map(|&d| run(d))
                .collect();
            successive(&rs)
        };
        let d = halvings(&|dt| go(&forced_rod_4seg(dt, 0.3, 160), false));
        let p = study::richardson(d[2], d[3], 2.0, 0.0).map_or(f64::NAN, |x| x.0);
        let _ = writeln!(md, "| time, smoothly forced rod (160 intervals, ga(0.90)) | Δt = 2, 1, 0.5 ms | {:.2e} | {:.2e} | {p:.2} | 2 |", d[2], d[3]);
        conv.push(s(
            "time: forced rod",
            [8e-3, 4e-3, 2e-3, 1e-3]
                .iter()
                .copied()
                .zip(d.clone())
                .collect(),
            colors[0],
            true,
        ));
        // temporal: the released rod (the release lag)
        let d = halvings(&|dt| go(&steel_rod(dt, 0.3, GA9, 160), false));
        let p = study::richardson(d[2], d[3], 2.0, 0.0).map_or(f64::NAN, |x| x.0);
        let _ = writeln!(md, "| time, the paper's rod released from its loaded shape | Δt = 2, 1, 0.5 ms | {:.2e} | {:.2e} | {p:.2} | 2 (see note) |", d[2], d[3]);
        conv.push(s(
            "time: released rod",
            [8e-3, 4e-3, 2e-3, 1e-3].iter().copied().zip(d).collect(),
            colors[1],
            true,
        ));
        // spatial
        let sp = |n: u32, integrator: cmech::model::Integrator| {
            let mut m = steel_rod(4e-3, 0.1, GA9, n);
            m.sim.integrator = integrator;
            m.links[0].nodes = Some(n);
            m.links[0].segments = Some(2);
            go(&m, false)
        };
        // RK4 on its 4λ floor's grids; collocation (the default) on a
        // quarter of them
        let mut d = Vec::new();
        let mut ns = Vec::new();
        for (it, grid, label) in [
            (cmech::model::Integrator::Rk4, [48u32, 96, 192, 384], "RK4"),
            (
                cmech::model::Integrator::Collocation,
                [12, 24, 48, 96],
                "collocation, the default",
            ),
        ] {
            let rs: Vec<SimResult> = grid.iter().map(|&n| sp(n, it)).collect();
            d = successive(&rs);
            ns = grid.to_vec();
            let p = study::richardson(d[0], d[1], 2.0, 0.0).map_or(f64::NAN, |x| x.0);
            let _ = writeln!(md, "| space, rod at Δt = 4 ms ({label}) | {}, {}, {} intervals | {:.2e} | {:.2e} | {p:.2} | 4 |", grid[0], grid[1], grid[2], d[0], d[1]);
        }
        conv.push(s(
            "space: 1/intervals",
            ns.iter().map(|&n| 1.0 / n as f64).zip(d).collect(),
            colors[2],
            true,
        ));
    }
    write_svg(
        "convergence.svg",
        plot(
            "Differences between successive halvings",
            "Δt [s]  or  1/intervals",
            "max |Δ tip y| [m]",
            &conv,
            (true, true),
        ),
    );
    md.push_str(
        "\n![convergence](validation/convergence.svg)\n\n\
**Note on the released rod.** The release is a jump: at t = 0⁺ the acceleration is concentrated at the \
loaded end, which no field on the grid can hold. Started like any other step the schemes remove the load \
over one step (a half-step lag, error ≈ ωΔt/2 of every mode's amplitude: first order). cmech takes the \
first step after a release with Newmark (β, γ) = (½, 1), which needs neither the initial acceleration nor \
the initial force density: a smooth time average of the rod's `tip.y` then converges at order 2.0 (it was \
1.3), and the tip at a fixed time is 2–7× closer to the converged value. Pointwise the error stays erratic: \
the release gives each mode a tip amplitude ∝ ω⁻², the phase error grows like ω³Δt², so the barely \
resolved mode leads (a 40-mode linear model with the exact start does the same). `cargo run --release \
--example release_start` measures the starts (see BENCHMARKS.md).\n",
    );

    // Hand-written: the fuzz campaign's record (issue 18), kept on regeneration.
    md.push_str(include_str!("../docs/validation/fuzzing.md"));
    std::fs::write("docs/validation.md", md).expect("write docs/validation.md");
    println!("wrote docs/validation.md and docs/validation/*.svg");
}

fn rod_energy_defect(r: &SimResult) -> f64 {
    let (k, v, w, d) = (
        series(r, "energy.kinetic"),
        series(r, "energy.strain"),
        series(r, "energy.work"),
        series(r, "energy.dissipated"),
    );
    let e0 = k[0] + v[0];
    (0..k.len())
        .map(|i| (k[i] + v[i] + d[i] - w[i] - e0).abs())
        .fold(0.0, f64::max)
        / e0
}
