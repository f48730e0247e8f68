//! Test support: small builders of [`Mechanism`] values, so the solver can
//! be tested (and benchmarked) without the front end. Not part of the stable
//! API; the paper's three reference problems are built here in code.

use crate::model::{
    Coord, End, Expr, Fidelity, Find, Initial, Joint, JointId, JointKind, Link, LinkEnd, LinkId,
    Load, LoadComponent, Mechanism, Piece, Placement, Probe, ProbeKind, Profile, Scheme,
    SimSettings, SliderAngle, Theory,
};

/// A link with a rectangular `width × thickness` section of an isotropic
/// material (`κ = 5/6`, bending in the thickness: `c = thickness/2`, peak
/// shear `3/2 · Q/A`), placed from `start` at `angle`.
#[allow(clippy::too_many_arguments)]
pub fn rect_link(
    name: &str,
    length: f64,
    e: f64,
    g: f64,
    rho: f64,
    width: f64,
    thickness: f64,
    fidelity: Fidelity,
    start: [f64; 2],
    angle: f64,
) -> Link {
    Link {
        name: name.into(),
        length,
        youngs_modulus: e,
        shear_modulus: g,
        density: rho,
        area: width * thickness,
        second_moment: width * thickness.powi(3) / 12.0,
        shear_factor: 5.0 / 6.0,
        fidelity,
        damping: 0.0,
        placement: Placement { start, angle },
        nodes: None,
        segments: None,
        integrator: None,
        fibre_distance: Some(0.5 * thickness),
        shear_peak: Some(1.5),
    }
}

/// A link with a given area and second moment (paper tables); no
/// fibre distance, so no stresses.
#[allow(clippy::too_many_arguments)]
pub fn table_link(
    name: &str,
    length: f64,
    e: f64,
    rho: f64,
    area: f64,
    second_moment: f64,
    fidelity: Fidelity,
    start: [f64; 2],
    angle: f64,
) -> Link {
    Link {
        name: name.into(),
        length,
        youngs_modulus: e,
        shear_modulus: e / 2.6,
        density: rho,
        area,
        second_moment,
        shear_factor: 0.9,
        fidelity,
        damping: 0.0,
        placement: Placement { start, angle },
        nodes: None,
        segments: None,
        integrator: None,
        fibre_distance: None,
        shear_peak: None,
    }
}

/// Fidelity shorthand.
pub fn fidelity(theory: Theory, extensible: bool, rotary_inertia: bool) -> Fidelity {
    Fidelity {
        theory,
        extensible,
        rotary_inertia,
    }
}

/// Settings: `duration`, `step`, `scheme`, `nodes`, tolerance `1e-10`.
pub fn settings(duration: f64, step: f64, scheme: Scheme, nodes: u32) -> SimSettings {
    SimSettings {
        duration,
        step,
        scheme,
        nodes,
        newton_tol: 1e-10,
        max_iterations: 30,
        integrator: Default::default(),
        accuracy: None,
        defect: crate::model::defect_default(),
    }
}

/// A mechanism with no probes, no gravity, straight start.
pub fn mechanism(name: &str, links: Vec<Link>, joints: Vec<Joint>, loads: Vec<Load>) -> Mechanism {
    Mechanism {
        name: name.into(),
        title: None,
        links,
        joints,
        loads,
        gravity: [0.0, 0.0],
        initial: Initial::Straight,
        sim: settings(0.0, 1e-3, Scheme::GeneralizedAlpha { rho_inf: 0.9 }, 40),
        probes: Vec::new(),
        path: None,
    }
}

/// End shorthand.
pub fn end(link: u32, end: End) -> LinkEnd {
    LinkEnd {
        link: LinkId(link),
        end,
    }
}

/// A joint.
pub fn joint(name: &str, kind: JointKind, ends: Vec<LinkEnd>) -> Joint {
    Joint {
        name: name.into(),
        kind,
        ends,
    }
}

/// A fixed ground clamp at the start of link 0.
pub fn clamp_at(at: [f64; 2]) -> JointKind {
    JointKind::GroundClamp {
        at,
        rotation: Profile::Constant(0.0),
    }
}

/// A constant force on an end.
pub fn force(name: &str, on: LinkEnd, fx: f64, fy: f64) -> Load {
    Load::Force {
        name: name.into(),
        on,
        fx: Profile::Constant(fx),
        fy: Profile::Constant(fy),
    }
}

/// A cantilever along +x clamped at the origin, its end free, with a `tip`
/// point probe; `link` must start at the origin with angle 0.
pub fn cantilever(link: Link) -> Mechanism {
    let mut m = mechanism(
        "cantilever",
        vec![link],
        vec![joint(
            "base",
            clamp_at([0.0, 0.0]),
            vec![end(0, End::Start)],
        )],
        Vec::new(),
    );
    m.probes.push(Probe {
        name: "tip".into(),
        kind: ProbeKind::Point {
            link: LinkId(0),
            u: 1.0,
        },
    });
    m
}

/// The paper's steel rod (Table 1), Timoshenko, inextensible, released from
/// the shape where a vertical tip force puts the tip at `y = 0.4061 m`.
pub fn steel_rod(step: f64, duration: f64, scheme: Scheme, nodes: u32) -> Mechanism {
    let rod = rect_link(
        "rod",
        1.11,
        200e9,
        80e9,
        7850.0,
        0.0127,
        0.0032,
        fidelity(Theory::Timoshenko, false, true),
        [0.0, 0.0],
        0.0,
    );
    let mut m = cantilever(rod);
    m.name = "steel_rod".into();
    m.initial = Initial::Static {
        loads: vec![force("F", end(0, End::End), 0.0, 1.0)],
        find: Some(Find {
            load: 0,
            component: LoadComponent::Fy,
            link: LinkId(0),
            u: 1.0,
            coord: Coord::Y,
            value: 0.4061,
        }),
    };
    m.sim = settings(duration, step, scheme, nodes);
    m
}

fn pw(pieces: Vec<(f64, f64, Expr)>) -> Profile {
    Profile::Piecewise(
        pieces
            .into_iter()
            .map(|(from, to, value)| Piece { from, to, value })
            .collect(),
    )
}

fn lin(a: f64, b: f64, t0: f64) -> Expr {
    // a + b (t − t0)
    Expr::Add(
        Box::new(Expr::Num(a)),
        Box::new(Expr::Mul(
            Box::new(Expr::Num(b)),
            Box::new(Expr::Sub(Box::new(Expr::T), Box::new(Expr::Num(t0)))),
        )),
    )
}

/// The paper's slider-crank (Table 4), dead-centre straight start, with
/// probes `slider` (point), `mid` (deflection), `crank` (angle).
pub fn slider_crank(step: f64, duration: f64, scheme: Scheme, nodes: u32) -> Mechanism {
    let a = 7.854e-5;
    let i = 4.909e-10;
    let f = fidelity(Theory::Timoshenko, true, true);
    let crank = table_link("crank", 0.152, 1e9, 2770.0, a, i, f, [0.0, 0.0], 0.0);
    let conrod = table_link("conrod", 0.304, 5e7, 2770.0, a, i, f, [0.152, 0.0], 0.0);
    let torque = pw(vec![
        (0.0, 0.5, lin(0.0, 0.02, 0.0)),
        (0.5, 0.7, Expr::Num(0.01)),
        (0.7, 1.2, lin(0.01, -0.02, 0.7)),
        (1.2, f64::INFINITY, Expr::Num(0.0)),
    ]);
    let mut m = mechanism(
        "slider_crank",
        vec![crank, conrod],
        vec![
            joint(
                "O",
                JointKind::GroundRevolute { at: [0.0, 0.0] },
                vec![end(0, End::Start)],
            ),
            joint(
                "C",
                JointKind::Pin,
                vec![end(0, End::End), end(1, End::Start)],
            ),
            joint(
                "S",
                JointKind::GroundSlider {
                    through: [0.0, 0.0],
                    direction: 0.0,
                    angle: SliderAngle::Revolute,
                },
                vec![end(1, End::End)],
            ),
        ],
        vec![Load::Torque {
            name: "M".into(),
            joint: Some(JointId(0)),
            on: end(0, End::Start),
            reaction: None,
            value: torque,
        }],
    );
    m.probes = vec![
        Probe {
            name: "slider".into(),
            kind: ProbeKind::Point {
                link: LinkId(1),
                u: 1.0,
            },
        },
        Probe {
            name: "mid".into(),
            kind: ProbeKind::MidDeflection(LinkId(1)),
        },
        Probe {
            name: "crank".into(),
            kind: ProbeKind::Angle {
                link: LinkId(0),
                u: 0.0,
            },
        },
    ];
    m.sim = settings(duration, step, scheme, nodes);
    m
}

/// The paper's four-bar (Table 5) in the configuration of `docs/physics.md`;
/// `stiff` is the theory of the steel crank and rocker, `coupler` that of
/// the soft, extensible coupler. The coupler snaps through near
/// t ≈ 0.35 s; generalized-α (ρ∞ = 0.8) runs through it at 5 ms (with the
/// segment counts of [`crate::analysis::transient::engine::SEGMENT_HALVINGS`]).
pub fn four_bar(
    step: f64,
    duration: f64,
    scheme: Scheme,
    nodes: u32,
    stiff: Theory,
    coupler: Theory,
) -> Mechanism {
    let a = 1.257e-3;
    let i = 1.257e-7;
    let rho = 7847.0;
    let py = (1.0f64 - 0.25 * 0.25).sqrt();
    let coupler_angle = py.atan2(0.25);
    let rocker_angle = (-py).atan2(0.25);
    let fs = fidelity(stiff, false, true);
    let fc = fidelity(coupler, true, true);
    let crank = table_link("crank", 0.5, 2.1e11, rho, a, i, fs, [0.0, 0.0], 0.0);
    let coupler = table_link(
        "coupler",
        1.0,
        2.1e8,
        rho,
        a,
        i,
        fc,
        [0.5, 0.0],
        coupler_angle,
    );
    let rocker = table_link(
        "rocker",
        1.0,
        2.1e11,
        rho,
        a,
        i,
        fs,
        [0.75, py],
        rocker_angle,
    );
    let torque = pw(vec![
        (0.0, 0.2, lin(0.0, 500.0, 0.0)),
        (0.2, 0.4, Expr::Num(100.0)),
        (0.4, 0.6, lin(100.0, -500.0, 0.4)),
        (0.6, f64::INFINITY, Expr::Num(0.0)),
    ]);
    let mut m = mechanism(
        "four_bar",
        vec![crank, coupler, rocker],
        vec![
            joint(
                "A",
                JointKind::GroundRevolute { at: [0.0, 0.0] },
                vec![end(0, End::Start)],
            ),
            joint(
                "B",
                JointKind::Pin,
                vec![end(0, End::End), end(1, End::Start)],
            ),
            joint(
                "P",
                JointKind::Pin,
                vec![end(1, End::End), end(2, End::Start)],
            ),
            joint(
                "D",
                JointKind::GroundRevolute { at: [1.0, 0.0] },
                vec![end(2, End::End)],
            ),
        ],
        vec![Load::Torque {
            name: "M".into(),
            joint: Some(JointId(0)),
            on: end(0, End::Start),
            reaction: None,
            value: torque,
        }],
    );
    m.probes = vec![
        Probe {
            name: "crank".into(),
            kind: ProbeKind::Angle {
                link: LinkId(0),
                u: 0.0,
            },
        },
        Probe {
            name: "mid".into(),
            kind: ProbeKind::MidDeflection(LinkId(1)),
        },
    ];
    m.sim = settings(duration, step, scheme, nodes);
    m
}

/// Gauss–Legendre on `[a, b]` with `n` panels of 5 points (smooth integrands).
fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let x = [
        0.0,
        -0.538_469_310_105_683,
        0.538_469_310_105_683,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    let w = [
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
        0.236_926_885_056_189,
    ];
    let h = (b - a) / n as f64;
    let mut s = 0.0;
    for i in 0..n {
        let c = a + (i as f64 + 0.5) * h;
        for k in 0..5 {
            s += w[k] * f(c + 0.5 * h * x[k]) * 0.5 * h;
        }
    }
    s
}

/// Exact elastica of a cantilever under a tip force perpendicular to its
/// undeformed axis, α = PL²/EI (Bisshopp & Drucker 1945): with
/// k² = (1 + sin φ₀)/2 and sin φ₁ = 1/(k√2),
/// √α = K(k) − F(φ₁, k), x/L = √(2 sin φ₀/α),
/// y/L = 1 − (2/√α)(E(k) − E(φ₁, k)); φ₀ is the tip angle.
/// Returns `(x/L, y/L, φ₀)`; the integrals are 200-panel 5-point
/// Gauss–Legendre and φ₀ is bisected to round-off.
pub fn elastica(alpha: f64) -> (f64, f64, f64) {
    let parts = |phi0: f64| {
        let k2 = 0.5 * (1.0 + phi0.sin());
        let phi1 = (1.0 / (2.0 * k2).sqrt()).asin();
        let hp = std::f64::consts::FRAC_PI_2;
        let f = integrate(|p| 1.0 / (1.0 - k2 * p.sin().powi(2)).sqrt(), phi1, hp, 200);
        let e = integrate(|p| (1.0 - k2 * p.sin().powi(2)).sqrt(), phi1, hp, 200);
        (f, e)
    };
    let (mut lo, mut hi) = (1e-12, std::f64::consts::FRAC_PI_2 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if parts(mid).0 < alpha.sqrt() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let phi0 = 0.5 * (lo + hi);
    let (f, e) = parts(phi0);
    let p = alpha.sqrt();
    ((2.0 * phi0.sin() / alpha).sqrt(), (f - 2.0 * e) / p, phi0)
}

/// `(1 − cos 4πt)²`: rises from 0 with three vanishing derivatives at
/// t = 0, so a load shaped by it starts smoothly (the time schemes then show
/// their order).
pub fn smooth_pulse() -> crate::model::Expr {
    use crate::model::{Expr, Func};
    let b = |e: Expr| Box::new(e);
    let w = 4.0 * std::f64::consts::PI;
    Expr::Pow(
        b(Expr::Sub(
            b(Expr::Num(1.0)),
            b(Expr::Call(
                Func::Cos,
                b(Expr::Mul(b(Expr::Num(w)), b(Expr::T))),
            )),
        )),
        b(Expr::Num(2.0)),
    )
}

/// The rod, straight at rest, driven by a smooth tip force
/// `F₀ (1 − cos 4πt)²` (zero with three derivatives at t = 0: a smooth
/// solution, so the time schemes show their order).
pub fn forced_rod(f0: f64, dt: f64, duration: f64, scheme: Scheme, nodes: u32) -> Mechanism {
    use crate::model::Expr;
    let b = |e: Expr| Box::new(e);
    let shape = smooth_pulse();
    let mut m = steel_rod(dt, duration, scheme, nodes);
    m.initial = Initial::Straight;
    m.links[0].nodes = Some(nodes);
    m.loads.push(Load::Force {
        name: "F".into(),
        on: end(0, End::End),
        fx: Profile::Constant(0.0),
        fy: Profile::Expr(Expr::Mul(b(Expr::Num(f0)), b(shape))),
    });
    m
}
