//! The residual equations of the shooting problem and their scales: per
//! interior segment boundary six continuity equations, per joint its
//! position, force-balance and moment conditions written joint-centrically
//! (`docs/physics.md`), applied loads on the right-hand side, and the
//! target search of a static preload.

use super::naming::{end_name, COMP};
use super::{Builder, Entry, Equation, LayoutError, LinkPlan, Rhs, Src, Term};
use crate::model::{
    Coord, End, Initial, JointId, JointKind, LinkEnd, LinkId, Load, LoadComponent, Origin,
    SliderAngle,
};
use crate::numerics::beam::{H, MOM, PSI, V, X, Y};

impl Builder<'_> {
    pub(super) fn continuity(&mut self) {
        let plans = self.lay.links.clone();
        for p in &plans {
            for s in 0..p.segments.saturating_sub(1) {
                let g = p.first_seg + s;
                for (c, comp) in COMP.iter().enumerate() {
                    self.push(
                        format!("{}: continuity seg{s}/seg{} {comp}", p.name, s + 1),
                        "continuity",
                        Origin::Link(p.link),
                        Equation {
                            terms: vec![
                                Term {
                                    src: Src::End(g),
                                    comp: c,
                                    coef: 1.0,
                                },
                                Term {
                                    src: Src::Start(g + 1),
                                    comp: c,
                                    coef: -1.0,
                                },
                            ],
                            rhs: Vec::new(),
                            scale: p.scale[c],
                        },
                    );
                }
            }
        }
    }

    fn src(&self, e: LinkEnd) -> Src {
        let p = &self.lay.links[e.link.index()];
        match e.end {
            End::Start => Src::Start(p.first_seg),
            End::End => Src::End(p.first_seg + p.segments - 1),
        }
    }

    /// `f` (comp H/V) or `m` (MOM) on an end: +F(1), −F(0).
    fn action(&self, e: LinkEnd, comp: usize, coef: f64) -> Term {
        let sign = match e.end {
            End::End => 1.0,
            End::Start => -1.0,
        };
        Term {
            src: self.src(e),
            comp,
            coef: sign * coef,
        }
    }

    fn value(&self, e: LinkEnd, comp: usize, coef: f64) -> Term {
        Term {
            src: self.src(e),
            comp,
            coef,
        }
    }

    fn plan(&self, e: LinkEnd) -> &LinkPlan {
        &self.lay.links[e.link.index()]
    }

    /// External forces applied at these ends, component `axis` (H or V),
    /// as rhs entries (and found-load terms to move to the left side).
    fn applied_force(&self, ends: &[LinkEnd], axis: usize) -> (Vec<Rhs>, Vec<Term>) {
        let comp = if axis == H {
            LoadComponent::Fx
        } else {
            LoadComponent::Fy
        };
        let mut rhs = Vec::new();
        let mut terms = Vec::new();
        for (preload, set) in [(false, &self.lay.loads), (true, &self.lay.preload)] {
            for (i, l) in set.iter().enumerate() {
                if let Load::Force { on, .. } = l {
                    if ends.contains(on) {
                        self.load_entry(preload, i, comp, 1.0, &mut rhs, &mut terms);
                    }
                }
            }
        }
        (rhs, terms)
    }

    /// Applied torque on one end (+ for `on`, − for `reaction`).
    fn applied_torque(&self, e: LinkEnd) -> (Vec<Rhs>, Vec<Term>) {
        let mut rhs = Vec::new();
        let mut terms = Vec::new();
        for (preload, set) in [(false, &self.lay.loads), (true, &self.lay.preload)] {
            for (i, l) in set.iter().enumerate() {
                if let Load::Torque { on, reaction, .. } = l {
                    let coef = if *on == e {
                        1.0
                    } else if *reaction == Some(e) {
                        -1.0
                    } else {
                        continue;
                    };
                    self.load_entry(
                        preload,
                        i,
                        LoadComponent::Torque,
                        coef,
                        &mut rhs,
                        &mut terms,
                    );
                }
            }
        }
        (rhs, terms)
    }

    fn load_entry(
        &self,
        preload: bool,
        index: usize,
        comp: LoadComponent,
        coef: f64,
        rhs: &mut Vec<Rhs>,
        terms: &mut Vec<Term>,
    ) {
        let found = match (&self.m.initial, preload) {
            (Initial::Static { find: Some(f), .. }, true) => f.load == index && f.component == comp,
            _ => false,
        };
        if found {
            if !self.with_find {
                // the preload is zero in dynamics except on the release
                // step of the energy–momentum scheme
                rhs.push(Rhs::Found { coef });
                return;
            }
            terms.push(Term {
                src: Src::Found,
                comp: 0,
                coef: -coef,
            });
        } else {
            rhs.push(Rhs::Load {
                preload,
                index,
                comp,
                coef,
            });
        }
    }

    fn eq(&self, terms: Vec<Term>, extra: (Vec<Rhs>, Vec<Term>), scale: f64) -> Equation {
        let (rhs, more) = extra;
        let mut terms = terms;
        terms.extend(more);
        Equation { terms, rhs, scale }
    }

    pub(super) fn ends(&mut self) -> Result<(), LayoutError> {
        let m = self.m;
        let mut held = vec![[false; 2]; m.links.len()];
        for (ji, j) in m.joints.iter().enumerate() {
            let origin = Origin::Joint(JointId(ji as u32));
            if j.ends.is_empty() {
                return Err(LayoutError {
                    message: format!("joint `{}` holds no link end", j.name),
                    origins: vec![origin],
                });
            }
            for e in &j.ends {
                if e.link.index() >= m.links.len() {
                    return Err(LayoutError {
                        message: format!("joint `{}` names a link that does not exist", j.name),
                        origins: vec![origin],
                    });
                }
                let slot = &mut held[e.link.index()][(e.end == End::End) as usize];
                if *slot {
                    return Err(LayoutError {
                        message: format!(
                            "link end `{}` is held by more than one joint",
                            end_name(m, *e)
                        ),
                        origins: vec![origin, Origin::Link(e.link)],
                    });
                }
                *slot = true;
            }
            self.joint(ji, j)?;
        }
        for (li, l) in m.links.iter().enumerate() {
            for (k, end) in [End::Start, End::End].into_iter().enumerate() {
                if held[li][k] {
                    continue;
                }
                let e = LinkEnd {
                    link: LinkId(li as u32),
                    end,
                };
                let p = self.plan(e).clone();
                let en = end_name(m, e);
                let origin = Origin::Link(LinkId(li as u32));
                for (axis, an) in [(H, "x"), (V, "y")] {
                    let eq = self.eq(
                        vec![self.action(e, axis, 1.0)],
                        self.applied_force(&[e], axis),
                        p.scale[H],
                    );
                    self.push(
                        format!("{}: free end {en} force {an}", l.name),
                        "force balance",
                        origin,
                        eq,
                    );
                }
                let eq = self.eq(
                    vec![self.action(e, MOM, 1.0)],
                    self.applied_torque(e),
                    p.scale[MOM],
                );
                self.push(
                    format!("{}: free end {en} moment", l.name),
                    "moment condition",
                    origin,
                    eq,
                );
            }
        }
        Ok(())
    }

    fn min_scale(&self, ends: &[LinkEnd], comp: usize) -> f64 {
        ends.iter()
            .map(|e| self.plan(*e).scale[comp])
            .fold(f64::INFINITY, f64::min)
    }

    fn same_point(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd]) {
        let m = self.m;
        let sc = self.min_scale(ends, X);
        for e in &ends[1..] {
            for (axis, an) in [(X, "x"), (Y, "y")] {
                let eq = Equation {
                    terms: vec![self.value(*e, axis, 1.0), self.value(ends[0], axis, -1.0)],
                    rhs: Vec::new(),
                    scale: sc,
                };
                self.push(
                    format!(
                        "joint {jn}: position {an} ({} = {})",
                        end_name(m, *e),
                        end_name(m, ends[0])
                    ),
                    "position",
                    origin,
                    eq,
                );
            }
        }
    }

    fn force_balance(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd]) {
        let sc = self.min_scale(ends, H);
        for (axis, an) in [(H, "x"), (V, "y")] {
            let terms = ends.iter().map(|e| self.action(*e, axis, 1.0)).collect();
            let eq = self.eq(terms, self.applied_force(ends, axis), sc);
            self.push(
                format!("joint {jn}: force balance {an}"),
                "force balance",
                origin,
                eq,
            );
        }
    }

    fn moment_each(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd]) {
        for e in ends {
            let sc = self.plan(*e).scale[MOM];
            let eq = self.eq(vec![self.action(*e, MOM, 1.0)], self.applied_torque(*e), sc);
            let en = end_name(self.m, *e);
            self.push(
                format!("joint {jn}: moment on {en}"),
                "moment condition",
                origin,
                eq,
            );
        }
    }

    fn at_point(&mut self, jn: &str, origin: Origin, ends: &[LinkEnd], at: [f64; 2]) {
        for e in ends {
            let sc = self.plan(*e).scale[X];
            for (axis, an, v) in [(X, "x", at[0]), (Y, "y", at[1])] {
                let eq = Equation {
                    terms: vec![self.value(*e, axis, 1.0)],
                    rhs: vec![Rhs::Const(v)],
                    scale: sc,
                };
                let en = end_name(self.m, *e);
                self.push(
                    format!("joint {jn}: {en} at {an} = {v}"),
                    "position",
                    origin,
                    eq,
                );
            }
        }
    }

    fn built_angle(&self, e: LinkEnd) -> f64 {
        self.m.links[e.link.index()].placement.angle
    }

    fn joint(&mut self, ji: usize, j: &crate::model::Joint) -> Result<(), LayoutError> {
        let origin = Origin::Joint(JointId(ji as u32));
        let ends = j.ends.clone();
        let jn = j.name.clone();
        match &j.kind {
            JointKind::Pin => {
                self.same_point(&jn, origin, &ends);
                self.force_balance(&jn, origin, &ends);
                self.moment_each(&jn, origin, &ends);
            }
            JointKind::Clamp => {
                self.same_point(&jn, origin, &ends);
                for e in &ends[1..] {
                    let eq = Equation {
                        terms: vec![self.value(*e, PSI, 1.0), self.value(ends[0], PSI, -1.0)],
                        rhs: vec![Rhs::Const(self.built_angle(*e) - self.built_angle(ends[0]))],
                        scale: 1.0,
                    };
                    let name = format!(
                        "joint {jn}: angle {} − {} as built",
                        end_name(self.m, *e),
                        end_name(self.m, ends[0])
                    );
                    self.push(name, "angle", origin, eq);
                }
                self.force_balance(&jn, origin, &ends);
                let sc = self.min_scale(&ends, MOM);
                let terms = ends.iter().map(|e| self.action(*e, MOM, 1.0)).collect();
                let (mut rhs, mut more) = (Vec::new(), Vec::new());
                for e in &ends {
                    let (r, t) = self.applied_torque(*e);
                    rhs.extend(r);
                    more.extend(t);
                }
                let eq = self.eq(terms, (rhs, more), sc);
                self.push(
                    format!("joint {jn}: moment balance"),
                    "moment condition",
                    origin,
                    eq,
                );
            }
            JointKind::GroundRevolute { at } => {
                self.at_point(&jn, origin, &ends, *at);
                self.moment_each(&jn, origin, &ends);
            }
            JointKind::GroundClamp { at, rotation } => {
                self.at_point(&jn, origin, &ends, *at);
                for e in &ends {
                    let eq = Equation {
                        terms: vec![self.value(*e, PSI, 1.0)],
                        rhs: vec![
                            Rhs::Const(self.built_angle(*e)),
                            Rhs::Rotation(rotation.clone()),
                        ],
                        scale: 1.0,
                    };
                    let en = end_name(self.m, *e);
                    self.push(format!("joint {jn}: angle of {en}"), "angle", origin, eq);
                }
            }
            JointKind::GroundSlider {
                through,
                direction,
                angle,
            } => {
                self.same_point(&jn, origin, &ends);
                let (s, c) = direction.sin_cos();
                // normal n = (−sin, cos): n·(p − through) = 0
                let sc = self.min_scale(&ends, X);
                let eq = Equation {
                    terms: vec![self.value(ends[0], X, -s), self.value(ends[0], Y, c)],
                    rhs: vec![Rhs::Const(-s * through[0] + c * through[1])],
                    scale: sc,
                };
                self.push(
                    format!("joint {jn}: on the slider line"),
                    "position",
                    origin,
                    eq,
                );
                let fs = self.min_scale(&ends, H);
                let mut terms = Vec::new();
                for e in &ends {
                    terms.push(self.action(*e, H, c));
                    terms.push(self.action(*e, V, s));
                }
                let (mut rhs, mut more) = (Vec::new(), Vec::new());
                for (axis, k) in [(H, c), (V, s)] {
                    let (r, t) = self.applied_force(&ends, axis);
                    rhs.extend(r.into_iter().map(|x| match x {
                        Rhs::Load {
                            preload,
                            index,
                            comp,
                            coef,
                        } => Rhs::Load {
                            preload,
                            index,
                            comp,
                            coef: coef * k,
                        },
                        other => other,
                    }));
                    more.extend(t.into_iter().map(|mut t| {
                        t.coef *= k;
                        t
                    }));
                }
                let eq = self.eq(terms, (rhs, more), fs);
                self.push(
                    format!("joint {jn}: no force along the slider"),
                    "force balance",
                    origin,
                    eq,
                );
                match angle {
                    SliderAngle::Revolute => self.moment_each(&jn, origin, &ends),
                    SliderAngle::Clamped => {
                        for e in &ends {
                            let eq = Equation {
                                terms: vec![self.value(*e, PSI, 1.0)],
                                rhs: vec![Rhs::Const(self.built_angle(*e))],
                                scale: 1.0,
                            };
                            let en = end_name(self.m, *e);
                            self.push(format!("joint {jn}: angle of {en}"), "angle", origin, eq);
                        }
                    }
                }
            }
            JointKind::GroundGuide => {
                // free to translate: the applied forces balance the end forces
                self.same_point(&jn, origin, &ends);
                self.force_balance(&jn, origin, &ends);
                for e in &ends {
                    let eq = Equation {
                        terms: vec![self.value(*e, PSI, 1.0)],
                        rhs: vec![Rhs::Const(self.built_angle(*e))],
                        scale: 1.0,
                    };
                    let en = end_name(self.m, *e);
                    self.push(format!("joint {jn}: angle of {en}"), "angle", origin, eq);
                }
            }
        }
        Ok(())
    }

    pub(super) fn find(&mut self) -> Result<(), LayoutError> {
        let m = self.m;
        let Initial::Static {
            loads,
            find: Some(f),
        } = &m.initial
        else {
            return Ok(());
        };
        let Some(load) = loads.get(f.load) else {
            return Err(LayoutError {
                message: "the target search names a load that does not exist".into(),
                origins: vec![Origin::Initial],
            });
        };
        let Some(p) = self.lay.links.get(f.link.index()).cloned() else {
            return Err(LayoutError {
                message: "the target search names a link that does not exist".into(),
                origins: vec![Origin::Initial],
            });
        };
        let used = self
            .lay
            .eqs
            .iter()
            .any(|e| e.terms.iter().any(|t| t.src == Src::Found));
        if !used {
            return Err(LayoutError {
                message: "the load to be found acts on no equation (is it on a ground joint?)"
                    .into(),
                origins: vec![Origin::Initial],
            });
        }
        let (lp, scale, unit_kind) = match (load, f.component) {
            (Load::Torque { on, .. }, _) => (on.link.index(), self.plan(*on).scale[MOM], "load"),
            (Load::Force { on, .. }, _) => (on.link.index(), self.plan(*on).scale[H], "load"),
        };
        let _ = lp;
        let name = match load {
            Load::Torque { name, .. } | Load::Force { name, .. } => name.clone(),
        };
        let comp_name = match f.component {
            LoadComponent::Fx => "fx",
            LoadComponent::Fy => "fy",
            LoadComponent::Torque => "value",
        };
        self.lay.unknowns.push(Entry {
            name: format!("initial: found load {name}.{comp_name}"),
            kind: unit_kind,
            scale,
            origin: Origin::Initial,
        });
        self.lay.has_found = true;
        let (comp, csc) = match f.coord {
            Coord::X => (X, p.scale[X]),
            Coord::Y => (Y, p.scale[X]),
            Coord::Angle => (PSI, 1.0),
        };
        let l = &m.links[f.link.index()];
        let (sn, cs) = l.placement.angle.sin_cos();
        let straight = match f.coord {
            Coord::X => l.placement.start[0] + f.u * l.length * cs,
            Coord::Y => l.placement.start[1] + f.u * l.length * sn,
            Coord::Angle => l.placement.angle,
        };
        let eq = Equation {
            terms: vec![Term {
                src: Src::Point(f.link.index(), f.u),
                comp,
                coef: 1.0,
            }],
            rhs: vec![Rhs::Target {
                straight,
                target: f.value,
            }],
            scale: csc,
        };
        let cn = ["x", "y", "angle"][match f.coord {
            Coord::X => 0,
            Coord::Y => 1,
            Coord::Angle => 2,
        }];
        self.push(
            format!("initial: target {}(u = {}).{cn} = {}", l.name, f.u, f.value),
            "target",
            Origin::Initial,
            eq,
        );
        Ok(())
    }
}
