//! Writers of the linearized analyses (`cmech modes`): `modes.csv`,
//! `mode_shapes.csv`, `buckling.csv` and the frames of the shape drawings.

use crate::analysis::modes::{Buckling, Modes, Shape};
use crate::analysis::transient::ShapeFrame;
use std::io::{self, Write};

/// `modes.csv`: `mode,omega,frequency,period` (rad/s, Hz, s), one row per
/// mode, ascending. An unstable state's mode has a negative `omega` (its
/// growth rate) and `frequency`.
pub fn write_modes_csv(w: &mut impl Write, r: &Modes) -> io::Result<()> {
    writeln!(w, "mode,omega,frequency,period")?;
    for (i, m) in r.modes.iter().enumerate() {
        writeln!(
            w,
            "{},{:e},{:e},{:e}",
            i + 1,
            m.omega,
            m.frequency,
            m.period
        )?;
    }
    Ok(())
}

/// `buckling.csv`: `mode,load_factor,error` (the factor's error estimate).
pub fn write_buckling_csv(w: &mut impl Write, b: &Buckling) -> io::Result<()> {
    writeln!(w, "mode,load_factor,error")?;
    for (i, (f, e)) in b.factors.iter().zip(&b.errors).enumerate() {
        writeln!(w, "{},{:e},{:e}", i + 1, f, e)?;
    }
    Ok(())
}

/// `mode_shapes.csv`: `mode,link,i,x,y,dx,dy,dpsi` — per mode and link
/// node, the expanded state's centre line (m) and the shape (largest
/// displacement 1; `dpsi` in rad per the same unit).
pub fn write_shapes_csv(w: &mut impl Write, links: &[String], shapes: &[&Shape]) -> io::Result<()> {
    writeln!(w, "mode,link,i,x,y,dx,dy,dpsi")?;
    for (k, s) in shapes.iter().enumerate() {
        for (l, nodes) in s.0.iter().enumerate() {
            let name = links.get(l).map_or("?", |n| n.as_str());
            for (i, n) in nodes.iter().enumerate() {
                writeln!(
                    w,
                    "{},{name},{i},{:e},{:e},{:e},{:e},{:e}",
                    k + 1,
                    n[0],
                    n[1],
                    n[2],
                    n[3],
                    n[4]
                )?;
            }
        }
    }
    Ok(())
}

/// Frames for a drawing of one shape: the expanded state displaced by
/// `−a, −a/2, 0, a/2, a` × the shape, `a` = `fraction` of the largest
/// extent of the mechanism (m); each frame's `t` is its multiple of `a`
/// (`−1 … 1`), which the snapshot legend shows.
pub fn shape_frames(s: &Shape, fraction: f64) -> Vec<ShapeFrame> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for n in s.0.iter().flatten() {
        for c in 0..2 {
            lo[c] = lo[c].min(n[c]);
            hi[c] = hi[c].max(n[c]);
        }
    }
    let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    let a = fraction * size;
    [-1.0, -0.5, 0.0, 0.5, 1.0]
        .iter()
        .map(|f| ShapeFrame {
            t: *f,
            links: s
                .0
                .iter()
                .map(|nodes| {
                    nodes
                        .iter()
                        .map(|n| [n[0] + f * a * n[2], n[1] + f * a * n[3]])
                        .collect()
                })
                .collect(),
            resultants: Vec::new(),
            rates: Vec::new(),
        })
        .collect()
}
