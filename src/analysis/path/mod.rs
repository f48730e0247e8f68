//! Equilibrium paths (`cmech static`): pseudo-arclength continuation of
//! the static problem from the initial state (its preload held) over the
//! compiled shooting problem and the one Newton solve service.
//!
//! The path parameter is a swept load value (`vary`) or a link end's
//! prescribed coordinate (`drive`, whose reaction is then the target
//! search's found load). Each step predicts along the unit tangent and
//! corrects on the arclength constraint ([`system`]); the step grows after
//! an easy correction and shrinks after a hard or failed one or a sharp
//! turn. Limit points (the load's tangent component changes sign: the
//! snap-through loads) and bifurcations (the bordered Jacobian's
//! determinant changes sign) are located by bisection of the step and
//! marked; with `branch = secondary` the path turns onto the bifurcating
//! branch along the null vector there.
//!
//! Scaled units throughout (lengths by `L`, forces by `EI/L²`, moments by
//! `EI/L`, as [`crate::shooting`] scales its unknowns).

mod system;

use crate::analysis::failure::{self, SetupError, SimFailure, Solve};
use crate::analysis::statics::static_forcing;
use crate::analysis::transient::engine::{columns, segment_c, Engine};
use crate::analysis::transient::{Column, ShapeFrame};
use crate::model::{
    Coord, End, EquilibriumPath, Find, Initial, LinkId, Load, LoadComponent, Mechanism, PathBranch,
    PathControl, Profile,
};
use crate::numerics::beam::{NQ, PSI, X, Y};
use crate::numerics::newton::{self, Linear, NewtonReport, Termination};
use crate::shooting::{Layout, Problem, Workspace};
use serde::Serialize;
use system::{PathSystem, Row};

/// What a path point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    /// An ordinary point of the path.
    Regular,
    /// A limit point: the load is extremal along the path (a snap-through
    /// load under load control).
    Limit,
    /// A bifurcation: another equilibrium branch crosses the path.
    Bifurcation,
}

/// One converged point of the path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PathPoint {
    /// Arclength from the start (scaled unknowns).
    pub arc: f64,
    /// The path parameter (SI: the swept load in N or N·m, or the driven
    /// coordinate in m or rad).
    pub parameter: f64,
    /// The drive's reaction (N or N·m, applied to the driven end by the
    /// testing machine), `None` for a swept load.
    pub reaction: Option<f64>,
    /// Probe components, in [`PathResult::columns`] order.
    pub values: Vec<f64>,
    /// Strain energy \[J\].
    pub strain_energy: f64,
    /// What the point is.
    pub kind: PointKind,
    /// The shape (its `t` is the path parameter).
    #[serde(skip)]
    pub shape: ShapeFrame,
}

/// Work counters of a path.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PathStats {
    /// Steps accepted.
    pub accepted: usize,
    /// Steps rejected (shrunk and retried).
    pub rejected: usize,
    /// Corrector solves spent locating limit points and bifurcations.
    pub bisections: usize,
    /// Newton iterations, all solves.
    pub newton_iterations: usize,
}

/// A traced path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PathResult {
    /// The path parameter's column (`P` or `blade.end.y`).
    pub parameter: Column,
    /// The drive reaction's column (`blade.end.fy`), if driven.
    pub reaction: Option<Column>,
    /// Probe columns.
    pub columns: Vec<Column>,
    /// Points from the start.
    pub points: Vec<PathPoint>,
    /// Why the path stopped early (the points up to it are kept).
    pub failure: Option<SimFailure>,
    /// Whether it reached its `to` value.
    pub complete: bool,
    /// Whether it switched to a secondary branch.
    pub switched: bool,
    /// Work counters.
    pub stats: PathStats,
}

/// Largest scaled change of any geometric unknown (ψ, x/L, y/L) in one step.
const MAX_STATE_STEP: f64 = 0.08;
/// Fewest steps over the parameter range.
const MIN_STEPS: f64 = 40.0;
/// Smallest step relative to the largest.
const MIN_STEP_FRACTION: f64 = 1e-7;
/// Cosine of the sharpest turn of the tangent accepted in one step.
const MAX_TURN_COS: f64 = 0.9;
/// Bisections of a step to locate a special point.
const BISECTIONS: usize = 60;

/// A located point: the unknowns, the unit tangent and whether the
/// bordered Jacobian's determinant is positive.
type Located = (Vec<f64>, Vec<f64>, bool);

/// Trace `m`'s path (`m.path` must be set).
pub fn trace(m: &Mechanism) -> Result<PathResult, SetupError> {
    let Some(path) = &m.path else {
        return Err(SetupError {
            message: "the file declares no `path`".into(),
            origins: Vec::new(),
            hint: "add `path { drive LINK.end.y from 0 mm to 5 mm }`".into(),
        });
    };
    // the condensed form: it traces a singular limit further than the
    // defect form (a cantilever's tip driven towards its length: 45 mm and
    // beyond against 44.9 mm, `paths::an_unreachable_drive…`); the defect
    // form's gain was measured on transients only
    let mut condensed = m.clone();
    condensed.sim.defect = false;
    let m = &condensed;
    let mut eng = Engine::new(m)?;
    let (parameter, reaction) = names(m, path);
    let cols = columns(m);
    let cols = cols[..cols.len().saturating_sub(4)].to_vec();
    let mut res = PathResult {
        parameter,
        reaction,
        columns: cols,
        points: Vec::new(),
        failure: None,
        complete: false,
        switched: false,
        stats: PathStats::default(),
    };
    if let Err((f, worst)) = eng.initialize() {
        let load_factor = f.lambda;
        res.failure = Some(failure::record(
            &eng,
            Solve::Initial { load_factor },
            &f.report,
            worst,
        ));
        return Ok(res);
    }
    let mut tracer = Tracer::new(&mut eng, path)?;
    tracer.run(&mut res);
    res.stats.newton_iterations = tracer.iterations;
    Ok(res)
}

fn names(m: &Mechanism, path: &EquilibriumPath) -> (Column, Option<Column>) {
    match path.control {
        PathControl::Load { load, component } => {
            let name = match path.loads.get(load) {
                Some(Load::Force { name, .. } | Load::Torque { name, .. }) => name.clone(),
                None => "load".into(),
            };
            let (c, unit) = match component {
                LoadComponent::Fx => ("fx", "N"),
                LoadComponent::Fy => ("fy", "N"),
                LoadComponent::Torque => ("value", "N*m"),
            };
            (
                Column {
                    name: format!("{name}.{c}"),
                    unit,
                },
                None,
            )
        }
        PathControl::Drive { end, coord } => {
            let link = &m.links[end.link.index()].name;
            let e = if end.end == End::End { "end" } else { "start" };
            let (c, unit, r, ru) = match coord {
                Coord::X => ("x", "m", "fx", "N"),
                Coord::Y => ("y", "m", "fy", "N"),
                Coord::Angle => ("angle", "rad", "moment", "N*m"),
            };
            (
                Column {
                    name: format!("{link}.{e}.{c}"),
                    unit,
                },
                Some(Column {
                    name: format!("{link}.{e}.{r}"),
                    unit: ru,
                }),
            )
        }
    }
}

/// The continuation's state.
struct Tracer<'e, 'm> {
    eng: &'e mut Engine<'m>,
    sys: PathSystem,
    lin: Linear,
    settings: crate::numerics::newton::NewtonSettings,
    /// SI value of one scaled unit of the parameter and of the load.
    param_scale: f64,
    load_scale: f64,
    from: f64,
    to: f64,
    max_points: usize,
    branch: PathBranch,
    y: Vec<f64>,
    iterations: usize,
}

impl<'e, 'm> Tracer<'e, 'm> {
    fn new(eng: &'e mut Engine<'m>, path: &EquilibriumPath) -> Result<Self, SetupError> {
        let m = eng.m;
        // the preload held at its (found) value, the path's loads beside it
        let mut loads = match &m.initial {
            Initial::Static { loads, find } => {
                let mut l = loads.clone();
                if let (Some(f), Some(v)) = (find, eng.found_load) {
                    if let Some(load) = l.get_mut(f.load) {
                        set(load, f.component, v);
                    }
                }
                l
            }
            Initial::Straight => Vec::new(),
        };
        let base = loads.len();
        loads.extend(path.loads.iter().cloned());
        let unset = |what: &str| SetupError {
            message: format!("the path's {what}"),
            origins: Vec::new(),
            hint: "check the `path` block".into(),
        };
        let (find, mu0, param_scale) = match path.control {
            PathControl::Load { load, component } => (
                Find {
                    load: base + load,
                    component,
                    link: LinkId(0),
                    u: 1.0,
                    coord: Coord::X,
                    value: 0.0,
                },
                0.0,
                None,
            ),
            PathControl::Drive { end, coord } => {
                let (component, load) = match coord {
                    Coord::X | Coord::Y => (
                        if coord == Coord::X {
                            LoadComponent::Fx
                        } else {
                            LoadComponent::Fy
                        },
                        Load::Force {
                            name: "drive".into(),
                            on: end,
                            fx: Profile::Constant(0.0),
                            fy: Profile::Constant(0.0),
                        },
                    ),
                    Coord::Angle => (
                        LoadComponent::Torque,
                        Load::Torque {
                            name: "drive".into(),
                            joint: None,
                            on: end,
                            reaction: None,
                            value: Profile::Constant(0.0),
                        },
                    ),
                };
                loads.push(load);
                let q = eng.end_state(end);
                let now = match coord {
                    Coord::X => q[X],
                    Coord::Y => q[Y],
                    Coord::Angle => q[PSI],
                };
                let scale = match coord {
                    Coord::Angle => 1.0,
                    _ => m.links[end.link.index()].length,
                };
                (
                    Find {
                        load: loads.len() - 1,
                        component,
                        link: end.link,
                        u: if end.end == End::End { 1.0 } else { 0.0 },
                        coord,
                        value: now,
                    },
                    now,
                    Some(scale),
                )
            }
        };
        let mut mp = m.clone();
        mp.initial = Initial::Static {
            loads,
            find: Some(find),
        };
        let sz = eng.sizing;
        let c = eng.params.step(sz.dt_nodes, 0.0).c();
        let c_seg = segment_c(&eng.params, sz.dt_segments);
        let c_r = sz.requested_c(&eng.params);
        let lay = Layout::sized(&mp, c, c_seg, c_r, true).map_err(|e| SetupError {
            message: e.message,
            origins: e.origins,
            hint: "a drive needs a coordinate the joints leave free".into(),
        })?;
        let nd = eng.lay.dim();
        if lay.dim() != nd + 1 {
            return Err(unset("layout differs from the mechanism's"));
        }
        let mut ws = Workspace::new(&lay);
        static_forcing(m, &lay, &mut ws, 1.0);
        let load_scale = lay.unknowns[nd].scale;
        let sys = PathSystem::new(lay, ws, param_scale);
        let param_scale = param_scale.unwrap_or(load_scale);
        let mut y = eng.z.clone();
        y.push(0.0);
        if sys.drive.is_some() {
            y.push(mu0 / param_scale);
        }
        let lin = Linear::new(nd + 1 + usize::from(sys.drive.is_some()), &sys.pattern);
        let settings = eng.settings();
        Ok(Tracer {
            eng,
            sys,
            lin,
            settings,
            param_scale,
            load_scale,
            from: path.from / param_scale,
            to: path.to / param_scale,
            max_points: path.max_points,
            branch: path.branch,
            y,
            iterations: 0,
        })
    }

    /// Correct `y` (a prediction) on the current row.
    fn solve(&mut self, y: &mut [f64]) -> NewtonReport {
        let pattern = self.sys.pattern.clone();
        let rep = newton::solve(&mut self.sys, &mut self.lin, &pattern, y, &self.settings);
        self.iterations += rep.iterations;
        rep
    }

    fn state_change(a: &[f64], b: &[f64], n: usize) -> f64 {
        a[..n]
            .iter()
            .zip(&b[..n])
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Natural continuation of the parameter from the initial state to
    /// `from`.
    fn approach(&mut self) -> Result<(), NewtonReport> {
        let p = self.sys.param();
        let nz = self.eng.lay.dim();
        let mut cur = self.y[p];
        let mut h = self.from - cur;
        let mut first = true;
        loop {
            let next = if first { cur } else { cur + h };
            let next = if (h > 0.0 && next > self.from) || (h < 0.0 && next < self.from) {
                self.from
            } else {
                next
            };
            let mut y = self.y.clone();
            y[p] = next;
            self.sys.row = Row::Fixed(next);
            let rep = self.solve(&mut y);
            let ok = rep.termination == Termination::Converged
                && (first || Self::state_change(&y, &self.y, nz) <= 1.0);
            if ok {
                self.y = y;
                let reached = next.total_cmp(&self.from).is_eq();
                cur = next;
                first = false;
                if reached {
                    return Ok(());
                }
                h *= 2.0;
            } else {
                if first || h.abs() < 1e-6 * (self.to - self.from).abs() {
                    return Err(rep);
                }
                h *= 0.25;
            }
        }
    }

    /// The point record of the converged `y`.
    fn point(&mut self, y: &[f64], arc: f64, kind: PointKind) -> PathPoint {
        let nd = self.eng.lay.dim();
        let p = self.sys.param();
        let eng = &mut *self.eng;
        eng.z = y[..nd].to_vec();
        static_forcing(eng.m, &eng.lay, &mut eng.ws, 1.0);
        let mut prob = Problem::at_full_load(&eng.lay, &mut eng.ws);
        let _ = prob.integrate(&eng.z, false);
        eng.t = y[p] * self.param_scale;
        let row = eng.row();
        let values = row[..row.len().saturating_sub(4)].to_vec();
        let load = y[self.sys.load()] * self.load_scale;
        PathPoint {
            arc,
            parameter: y[p] * self.param_scale,
            reaction: self.sys.drive.map(|_| load),
            values,
            strain_energy: eng.strain_energy(),
            kind,
            shape: eng.shape(),
        }
    }

    /// The point at arclength `ds` along `t` from `y0`, its tangent and
    /// determinant sign.
    fn at(&mut self, y0: &[f64], t: &[f64], ds: f64) -> Option<Located> {
        let mut y: Vec<f64> = y0.iter().zip(t).map(|(a, b)| a + ds * b).collect();
        self.sys.row = Row::Arc {
            y0: y0.to_vec(),
            t: t.to_vec(),
            ds,
        };
        let rep = self.solve(&mut y);
        if rep.termination != Termination::Converged {
            return None;
        }
        let (tn, sign) = self.sys.tangent(&y, t)?;
        Some((y, tn, sign))
    }

    /// Bisect the step `(0, ds)` from `y0` along `t` for where `test`
    /// changes from its value at 0; the point found (just past the change).
    fn locate(
        &mut self,
        y0: &[f64],
        t: &[f64],
        ds: f64,
        test: &dyn Fn(&[f64], bool) -> bool,
        at_end: Located,
        stats: &mut PathStats,
    ) -> (f64, Located) {
        let (mut lo, mut hi) = (0.0, ds);
        let mut best = at_end;
        let p = self.sys.param();
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            stats.bisections += 1;
            let Some(pt) = self.at(y0, t, mid) else { break };
            if test(&pt.1, pt.2) {
                hi = mid;
                let dp = (pt.0[p] - best.0[p]).abs();
                best = pt;
                if dp <= 1e-13 * best.0[p].abs().max(1e-3) && hi - lo < 1e-9 {
                    break;
                }
            } else {
                lo = mid;
            }
        }
        (hi, best)
    }

    fn run(&mut self, res: &mut PathResult) {
        let nz = self.eng.lay.dim();
        if let Err(rep) = self.approach() {
            res.failure = Some(self.fail(&rep, 0, 0.0));
            return;
        }
        let p = self.sys.param();
        let q = self.sys.load();
        let dir = (self.to - self.from).signum();
        let mut e = vec![0.0; self.sys_dim()];
        e[p] = dir;
        let y0 = self.y.clone();
        let Some((mut t, mut sign)) = self.sys.tangent(&y0, &e) else {
            let rep = self.stalled(Termination::Singular { row: p, col: p });
            res.failure = Some(self.fail(&rep, 0, 0.0));
            return;
        };
        let mut arc = 0.0;
        let start = self.point(&y0, arc, PointKind::Regular);
        res.points.push(start);
        let range = (self.to - self.from).abs();
        // the geometry (ψ, x, y of each segment start) moves at most
        // MAX_STATE_STEP per step; forces and moments may change freely
        let cap = |t: &[f64]| {
            let big = t[..nz]
                .iter()
                .enumerate()
                .filter(|(i, _)| matches!(i % NQ, PSI | X | Y))
                .fold(0.0f64, |m, (_, a)| m.max(a.abs()));
            let by_state = MAX_STATE_STEP / big.max(1e-12);
            let by_param = range / MIN_STEPS / t[p].abs().max(1e-12);
            by_state.min(by_param)
        };
        let mut ds = 0.5 * cap(&t);
        let ds_min = MIN_STEP_FRACTION * ds;
        let mut y = y0;
        let mut fresh = false; // just switched: no bifurcation test this step
        while res.points.len() < self.max_points {
            ds = ds.min(cap(&t));
            let before = self.iterations;
            let Some((yn, tn, sn)) = self.at(&y, &t, ds) else {
                res.stats.rejected += 1;
                ds *= 0.5;
                if ds < ds_min {
                    let mut yy: Vec<f64> = y.iter().zip(&t).map(|(a, b)| a + ds * b).collect();
                    let rep = self.solve(&mut yy);
                    let point = res.points.len();
                    res.failure = Some(self.fail(&rep, point, arc));
                    return;
                }
                continue;
            };
            let its = self.iterations - before;
            let turn: f64 = t.iter().zip(&tn).map(|(a, b)| a * b).sum();
            if turn < MAX_TURN_COS && ds > 1e3 * ds_min {
                res.stats.rejected += 1;
                ds *= 0.5;
                continue;
            }
            res.stats.accepted += 1;
            // special points inside the step, in order along it
            let mut events: Vec<(f64, PointKind, Located)> = Vec::new();
            if !fresh && sn != sign {
                let s0 = sign;
                let (h, pt) = self.locate(
                    &y,
                    &t,
                    ds,
                    &|_, s| s != s0,
                    (yn.clone(), tn.clone(), sn),
                    &mut res.stats,
                );
                events.push((h, PointKind::Bifurcation, pt));
            }
            // (on the first step off a bifurcation the load's tangent
            // component starts from the null vector's, zero on a pitchfork)
            if !fresh && t[q] * tn[q] < 0.0 {
                let s0 = t[q] > 0.0;
                let (h, pt) = self.locate(
                    &y,
                    &t,
                    ds,
                    &|tt, _| (tt[q] > 0.0) != s0,
                    (yn.clone(), tn.clone(), sn),
                    &mut res.stats,
                );
                events.push((h, PointKind::Limit, pt));
            }
            events.sort_by(|a, b| a.0.total_cmp(&b.0));
            let crossed = (yn[p] - self.to) * dir >= 0.0;
            let mut switch_at = None;
            for (h, kind, pt) in events {
                if (pt.0[p] - self.to) * dir > 0.0 {
                    continue;
                }
                let rec = self.point(&pt.0, arc + h, kind);
                res.points.push(rec);
                if kind == PointKind::Bifurcation
                    && self.branch == PathBranch::Secondary
                    && !res.switched
                {
                    switch_at = Some((h, pt));
                    break;
                }
            }
            if let Some((h, (yb, tb, _))) = switch_at {
                let Some(v) = self.sys.null_direction(&yb, &tb) else {
                    let rep = self.stalled(Termination::Singular { row: p, col: p });
                    res.failure = Some(self.fail(&rep, res.points.len(), arc + h));
                    return;
                };
                res.switched = true;
                self.y.clone_from(&yb);
                arc += h;
                y = yb;
                t = v;
                ds = 0.5 * cap(&t);
                fresh = true;
                continue;
            }
            if crossed {
                // land on `to`
                let w = (self.to - y[p]) / (yn[p] - y[p]);
                let mut yl: Vec<f64> = y.iter().zip(&yn).map(|(a, b)| a + w * (b - a)).collect();
                self.sys.row = Row::Fixed(self.to);
                let rep = self.solve(&mut yl);
                if rep.termination == Termination::Converged {
                    let rec = self.point(&yl, arc + w * ds, PointKind::Regular);
                    res.points.push(rec);
                    res.complete = true;
                } else {
                    res.failure = Some(self.fail(&rep, res.points.len(), arc));
                }
                return;
            }
            arc += ds;
            let rec = self.point(&yn, arc, PointKind::Regular);
            res.points.push(rec);
            self.y.clone_from(&yn);
            y = yn;
            t = tn;
            sign = sn;
            fresh = false;
            if its <= 3 {
                ds *= 1.6;
            } else if its >= 7 {
                ds *= 0.6;
            }
        }
    }

    fn sys_dim(&self) -> usize {
        use crate::numerics::newton::System;
        self.sys.dim()
    }

    fn stalled(&self, termination: Termination) -> NewtonReport {
        NewtonReport {
            iterations: 0,
            residual_norm: f64::NAN,
            worst: 0,
            evaluations: 0,
            termination,
        }
    }

    fn fail(&self, rep: &NewtonReport, point: usize, arc: f64) -> SimFailure {
        let p = self.sys.param();
        let worst = match self.sys.lay.residuals.get(rep.worst) {
            Some(e) if rep.worst < self.sys_dim() - 1 => Some((e.name.clone(), e.origin)),
            _ => Some((
                "path: arclength constraint".into(),
                crate::model::Origin::Initial,
            )),
        };
        failure::record(
            self.eng,
            Solve::Path {
                point,
                arc,
                parameter: self.y.get(p).copied().unwrap_or(0.0) * self.param_scale,
            },
            rep,
            worst,
        )
    }
}

fn set(load: &mut Load, comp: LoadComponent, v: f64) {
    match (load, comp) {
        (Load::Force { fx, .. }, LoadComponent::Fx) => *fx = Profile::Constant(v),
        (Load::Force { fy, .. }, LoadComponent::Fy) => *fy = Profile::Constant(v),
        (Load::Torque { value, .. }, LoadComponent::Torque) => *value = Profile::Constant(v),
        _ => {}
    }
}
