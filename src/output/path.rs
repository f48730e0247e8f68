//! The files of `cmech static`: `path.csv` (one row per path point),
//! `path_shapes.csv` (every link at every point), the force–deflection
//! chart with its limit and bifurcation points marked, and the
//! `summary.json` record.

use crate::analysis::path::{PathResult, PointKind};
use crate::analysis::transient::ShapeFrame;
use crate::output::chart::{Chart, Panel, Series};
use serde::Serialize;
use std::io::{self, Write};

/// The `point` column's word for a kind (empty for a regular point).
pub fn kind_word(k: PointKind) -> &'static str {
    match k {
        PointKind::Regular => "",
        PointKind::Limit => "limit",
        PointKind::Bifurcation => "bifurcation",
    }
}

/// The column names of `path.csv`, in order.
pub fn path_columns(r: &PathResult) -> Vec<String> {
    let mut c = vec![r.parameter.name.clone()];
    c.extend(r.columns.iter().map(|c| c.name.clone()));
    if let Some(rc) = &r.reaction {
        c.push(rc.name.clone());
    }
    c.extend(["energy.strain", "arc", "point"].map(String::from));
    c
}

/// `path.csv`: the path parameter (SI), every probe component, the
/// drive's reaction (driven paths), the strain energy \[J\], the
/// arclength (scaled unknowns) and `point` (`limit`, `bifurcation` or
/// empty).
pub fn write_path_csv(w: &mut impl Write, r: &PathResult) -> io::Result<()> {
    writeln!(w, "{}", path_columns(r).join(","))?;
    for p in &r.points {
        write!(w, "{:e}", p.parameter)?;
        for v in &p.values {
            write!(w, ",{v:e}")?;
        }
        if let Some(f) = p.reaction {
            write!(w, ",{f:e}")?;
        }
        writeln!(
            w,
            ",{:e},{:e},{}",
            p.strain_energy,
            p.arc,
            kind_word(p.kind)
        )?;
    }
    Ok(())
}

/// `path_shapes.csv`: `point,parameter,link,i,x,y,psi,M,N,Q` per path
/// point and grid node (m, rad, N·m, N; resultants as in `shapes.csv`).
pub fn write_shapes_csv(w: &mut impl Write, r: &PathResult, links: &[String]) -> io::Result<()> {
    writeln!(w, "point,parameter,link,i,x,y,psi,M,N,Q")?;
    for (k, p) in r.points.iter().enumerate() {
        let s = &p.shape;
        for (l, nodes) in s.links.iter().enumerate() {
            let name = links.get(l).map_or("?", |n| n.as_str());
            for (i, xy) in nodes.iter().enumerate() {
                let q = s
                    .resultants
                    .get(l)
                    .and_then(|v| v.get(i))
                    .copied()
                    .unwrap_or([f64::NAN; 4]);
                writeln!(
                    w,
                    "{k},{:e},{name},{i},{:e},{:e},{:e},{:e},{:e},{:e}",
                    p.parameter, xy[0], xy[1], q[0], q[1], q[2], q[3]
                )?;
            }
        }
    }
    Ok(())
}

/// A panel before drawing: y label, curves (label, ordinates), abscissae.
type PanelData = (String, Vec<(String, Vec<f64>)>, Vec<f64>);

/// The force–deflection chart: for a drive the reaction against the
/// driven coordinate, for a swept load the load against every probe
/// component that moves; limit points and bifurcations marked by crosses.
pub fn force_deflection(r: &PathResult, title: &str) -> Chart {
    let param: Vec<f64> = r.points.iter().map(|p| p.parameter).collect();
    let x_label = format!("{} [{}]", r.parameter.name, r.parameter.unit);
    let mut panels: Vec<PanelData> = Vec::new();
    if let Some(rc) = &r.reaction {
        let curves = vec![(
            rc.name.clone(),
            r.points
                .iter()
                .map(|p| p.reaction.unwrap_or(f64::NAN))
                .collect(),
        )];
        panels.push((format!("{} [{}]", rc.name, rc.unit), curves, param));
    } else {
        // one panel per moving probe component, against the swept load
        for (c, col) in r.columns.iter().enumerate() {
            let v: Vec<f64> = r.points.iter().map(|p| p.values[c]).collect();
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            if hi - lo > 1e-12 * (1.0 + hi.abs().max(lo.abs())) {
                panels.push((
                    format!("{} [{}]", col.name, col.unit),
                    vec![(col.name.clone(), v)],
                    param.clone(),
                ));
            }
        }
    }
    let marks = |x: &[f64], y: &[f64], kind: PointKind| {
        let (mut mx, mut my) = (Vec::new(), Vec::new());
        let span = |v: &[f64]| {
            let (lo, hi) = v
                .iter()
                .filter(|a| a.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            (hi - lo).max(1e-30)
        };
        let (ex, ey) = (0.012 * span(x), 0.03 * span(y));
        for (k, p) in r.points.iter().enumerate() {
            if p.kind == kind {
                mx.extend([x[k] - ex, x[k] + ex, f64::NAN, x[k], x[k], f64::NAN]);
                my.extend([y[k], y[k], f64::NAN, y[k] - ey, y[k] + ey, f64::NAN]);
            }
        }
        (mx, my)
    };
    let panels = panels
        .into_iter()
        .map(|(y_label, curves, x)| {
            let mut series = Vec::new();
            for (label, y) in curves {
                for (kind, word) in [
                    (PointKind::Limit, "limit points"),
                    (PointKind::Bifurcation, "bifurcations"),
                ] {
                    let (mx, my) = marks(&x, &y, kind);
                    if !mx.is_empty() {
                        series.push(Series {
                            label: word.into(),
                            x: mx,
                            y: my,
                            dashed: false,
                        });
                    }
                }
                series.insert(
                    0,
                    Series {
                        label,
                        x: x.clone(),
                        y,
                        dashed: false,
                    },
                );
            }
            Panel { y_label, series }
        })
        .collect();
    Chart {
        title: title.into(),
        x_label,
        panels,
    }
}

/// A special point in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Special {
    /// Row of `path.csv` (0-based, header excluded).
    pub point: usize,
    /// `limit` or `bifurcation`.
    pub kind: &'static str,
    /// The path parameter there (SI).
    pub parameter: f64,
    /// The drive's reaction there (SI), if driven.
    pub reaction: Option<f64>,
    /// Arclength.
    pub arc: f64,
}

/// `summary.json` of `cmech static`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PathSummary<'a> {
    /// Mechanism name.
    pub mechanism: &'a str,
    /// Source file.
    pub file: String,
    /// `path.csv`'s columns.
    pub columns: Vec<String>,
    /// The parameter's unit.
    pub parameter_unit: &'a str,
    /// The reaction's unit, if driven.
    pub reaction_unit: Option<&'a str>,
    /// Points written.
    pub points: usize,
    /// Whether the path reached its `to` value.
    pub complete: bool,
    /// Whether it switched to a secondary branch.
    pub switched: bool,
    /// Limit points and bifurcations, in path order.
    pub special: Vec<Special>,
    /// Work counters.
    pub stats: crate::analysis::path::PathStats,
    /// Why it stopped early.
    pub failure: Option<&'a crate::analysis::failure::SimFailure>,
    /// Wall time \[s\].
    pub wall_s: f64,
}

impl<'a> PathSummary<'a> {
    /// The summary of `r`.
    pub fn of(r: &'a PathResult, mechanism: &'a str, file: String, wall_s: f64) -> Self {
        PathSummary {
            mechanism,
            file,
            columns: path_columns(r),
            parameter_unit: r.parameter.unit,
            reaction_unit: r.reaction.as_ref().map(|c| c.unit),
            points: r.points.len(),
            complete: r.complete,
            switched: r.switched,
            special: r
                .points
                .iter()
                .enumerate()
                .filter(|(_, p)| p.kind != PointKind::Regular)
                .map(|(k, p)| Special {
                    point: k,
                    kind: kind_word(p.kind),
                    parameter: p.parameter,
                    reaction: p.reaction,
                    arc: p.arc,
                })
                .collect(),
            stats: r.stats,
            failure: r.failure.as_ref(),
            wall_s,
        }
    }
}

/// Shapes at about `n` evenly spread points of the path and at every
/// limit point and bifurcation, with their legend text
/// (`left.end.y = 1.738 mm, limit`).
pub fn snapshot_frames(r: &PathResult, n: usize) -> (Vec<ShapeFrame>, Vec<String>) {
    let len = r.points.len();
    let mut pick: Vec<usize> = crate::output::figure::pick_frames(len, n.max(2));
    pick.extend(
        r.points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.kind != PointKind::Regular)
            .map(|(k, _)| k),
    );
    pick.sort_unstable();
    pick.dedup();
    let label = |p: &crate::analysis::path::PathPoint| {
        let value = format!(
            "{} = {} {}",
            r.parameter.name,
            crate::output::figure::short(p.parameter),
            r.parameter.unit
        );
        match p.kind {
            PointKind::Regular => value,
            PointKind::Limit => format!("{value}, limit"),
            PointKind::Bifurcation => format!("{value}, bifurcation"),
        }
    };
    pick.into_iter()
        .map(|k| (r.points[k].shape.clone(), label(&r.points[k])))
        .unzip()
}
