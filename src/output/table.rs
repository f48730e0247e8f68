//! CSV tables: `timeseries.csv` (`t,<columns…>`) and `shapes.csv`
//! (`t,link,i,x,y,psi,M,N,Q`). Numbers are SI, written in shortest round-trip
//! form (`0.1`, `1.0`, `1e-12`; the `zmij` formatter into one reused buffer:
//! −15 % of the four-bar's instructions per step against `{:?}` into a
//! `String` per cell), so reading them back gives the same `f64`.

use crate::analysis::transient::SimResult;
use std::io::{self, Write};

/// A CSV field, quoted when it holds `,`, `"` or a line break (RFC 4180).
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A number in shortest round-trip form.
pub fn num(x: f64) -> String {
    zmij::Buffer::new().format(x).to_string()
}

/// Write `,` (when `comma`) and `x` in shortest round-trip form, without
/// allocating.
fn put(w: &mut impl Write, buf: &mut zmij::Buffer, comma: bool, x: f64) -> io::Result<()> {
    let s = buf.format(x);
    if comma {
        w.write_all(b",")?;
    }
    w.write_all(s.as_bytes())
}

/// Write the time series: header `t,<column names>`, one row per recorded
/// time. Missing values of a short row are left empty.
pub fn write_timeseries(w: &mut impl Write, res: &SimResult) -> io::Result<()> {
    write!(w, "t")?;
    for c in &res.columns {
        write!(w, ",{}", field(&c.name))?;
    }
    writeln!(w)?;
    let mut buf = zmij::Buffer::new();
    for (i, t) in res.times.iter().enumerate() {
        put(w, &mut buf, false, *t)?;
        let row = res.rows.get(i).map(Vec::as_slice).unwrap_or(&[]);
        for k in 0..res.columns.len() {
            match row.get(k) {
                Some(v) => put(w, &mut buf, true, *v)?,
                None => w.write_all(b",")?,
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Header of `shapes.csv`.
pub const SHAPES_HEADER: &str = "t,link,i,x,y,psi,M,N,Q";

/// Write the recorded shapes: header [`SHAPES_HEADER`]; `link` is the
/// link's name (`link_names[k]` for the k-th link of a frame, else its
/// index), `i` the node index from the link's start (0) to its end, `x, y`
/// the centre line \[m\], then the internal resultants of
/// [`crate::analysis::transient::ShapeFrame::resultants`]: section angle `psi` \[rad\],
/// bending moment `M` \[N·m\] (what the part beyond the node exerts on the
/// part before it, counter-clockwise positive), axial force `N` \[N\]
/// (positive in tension) and shear force `Q` \[N\] (along the left normal
/// of the tangent). Resultants a frame lacks are left empty.
pub fn write_shapes(w: &mut impl Write, res: &SimResult, link_names: &[String]) -> io::Result<()> {
    writeln!(w, "{SHAPES_HEADER}")?;
    let mut buf = zmij::Buffer::new();
    // the line's start `t,link,` once per link, the node index by `itoa`:
    // the bytes `write!` gave, without `core::fmt` on every line
    let mut index = itoa::Buffer::new();
    let mut head = Vec::new();
    for frame in &res.shapes {
        let t = num(frame.t);
        for (k, pts) in frame.links.iter().enumerate() {
            let name = link_names
                .get(k)
                .map_or_else(|| k.to_string(), |n| field(n));
            head.clear();
            head.extend_from_slice(t.as_bytes());
            head.push(b',');
            head.extend_from_slice(name.as_bytes());
            head.push(b',');
            let forces = frame.resultants.get(k);
            for (i, p) in pts.iter().enumerate() {
                w.write_all(&head)?;
                w.write_all(index.format(i).as_bytes())?;
                put(w, &mut buf, true, p[0])?;
                put(w, &mut buf, true, p[1])?;
                match forces.and_then(|f| f.get(i)) {
                    Some(r) => {
                        for x in r {
                            put(w, &mut buf, true, *x)?;
                        }
                        w.write_all(b"\n")?;
                    }
                    None => w.write_all(b",,,,\n")?,
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::tests::synthetic;

    #[test]
    fn timeseries_header_and_rows_round_trip() {
        let res = synthetic();
        let mut buf = Vec::new();
        write_timeseries(&mut buf, &res).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            "t,tip.x,tip.y,energy.kinetic,energy.strain,energy.work,energy.dissipated"
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), res.times.len());
        for (i, r) in rows.iter().enumerate() {
            // Exact: shortest round-trip formatting parses back bit for bit.
            assert_eq!(r[0].to_bits(), res.times[i].to_bits());
            for (a, b) in r[1..].iter().zip(&res.rows[i]) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
    }

    #[test]
    fn numbers_are_shortest_and_exponents_for_tiny_values() {
        assert_eq!(num(0.1), "0.1");
        assert_eq!(num(1e-12), "1e-12");
        assert_eq!(num(2.0), "2.0");
        assert_eq!(num(-0.0), "-0.0");
        assert_eq!(num(f64::NAN), "NaN");
        for x in [1e300, 5e-324, 1.0 / 3.0, 123456.789, -2.5e-7, f64::MAX] {
            assert_eq!(num(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
        assert_eq!(field("a,b"), "\"a,b\"");
        assert_eq!(field("q\"x"), "\"q\"\"x\"");
    }

    #[test]
    fn shapes_rows() {
        let res = synthetic();
        let mut buf = Vec::new();
        write_shapes(&mut buf, &res, &["rod".to_string()]).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "t,link,i,x,y,psi,M,N,Q");
        let points: usize = res.shapes.iter().map(|f| f.links[0].len()).sum();
        assert_eq!(lines.len(), 1 + points);
        // the synthetic frames carry no resultants: those cells stay empty
        assert_eq!(lines[1], "0.0,rod,0,0.0,0.0,,,,");
        let cells: Vec<&str> = lines[2].split(',').collect();
        assert_eq!(cells[1], "rod");
        assert_eq!(cells[2], "1");
    }

    #[test]
    fn shapes_rows_carry_the_resultants() {
        let mut res = synthetic();
        for f in &mut res.shapes {
            f.resultants = vec![(0..f.links[0].len())
                .map(|i| [0.1 * i as f64, -2.5, 1e-12, 3.0])
                .collect()];
        }
        let mut buf = Vec::new();
        write_shapes(&mut buf, &res, &["rod".to_string()]).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[1], "0.0,rod,0,0.0,0.0,0.0,-2.5,1e-12,3.0");
        assert!(lines[2].ends_with(",0.1,-2.5,1e-12,3.0"), "{}", lines[2]);
        assert!(lines.iter().all(|l| l.split(',').count() == 9));
    }
}
