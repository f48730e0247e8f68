//! The sweep table `sweep.csv`: one row per case — `case`, each parameter
//! (SI), `status` (`completed` or `failed`), `failed_at_s` (the failing
//! step's time; empty when completed or refused before the first step),
//! `wall_s`, then `<column>.max`, `<column>.min`, `<column>.final` for
//! every result column — its reader (for `cmech merge`) and the charts of
//! each probe's maximum against a one-parameter sweep.
//!
//! Numbers are written in shortest round-trip form, so a table read back
//! and written again is the same text: merging shards reproduces the
//! unsharded table byte for byte, `wall_s` aside.

use super::chart::{Chart, Panel, Series};
use super::table::{field, num};
use super::ENERGY_COLUMNS;
use crate::analysis::sweep::{CaseRow, CaseStatus, ColumnStats};
use std::io::{self, Write};

/// A sweep table: parameter names, result columns, rows by case number.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepTable {
    /// Parameter names, in axis order.
    pub params: Vec<String>,
    /// Result column names (`tip.x`, `energy.kinetic`, …).
    pub columns: Vec<String>,
    /// Rows, sorted by case number.
    pub rows: Vec<CaseRow>,
}

impl SweepTable {
    /// A table of `rows` (sorted by case here); its columns are those of
    /// the rows, in order of first appearance.
    pub fn new(params: Vec<String>, mut rows: Vec<CaseRow>) -> SweepTable {
        rows.sort_by_key(|r| r.case);
        let mut columns: Vec<String> = Vec::new();
        for r in &rows {
            for (c, _) in &r.stats {
                if !columns.contains(c) {
                    columns.push(c.clone());
                }
            }
        }
        SweepTable {
            params,
            columns,
            rows,
        }
    }

    /// Join tables of one sweep (shards): same parameters, rows by case;
    /// a case present in several is an error.
    pub fn merge(tables: Vec<SweepTable>) -> Result<SweepTable, String> {
        let mut it = tables.into_iter();
        let Some(first) = it.next() else {
            return Err("no tables to merge".into());
        };
        let params = first.params.clone();
        let mut rows = first.rows;
        for t in it {
            if t.params != params {
                return Err(format!(
                    "the tables sweep different parameters ({} and {})",
                    params.join(", "),
                    t.params.join(", ")
                ));
            }
            rows.extend(t.rows);
        }
        let mut seen = std::collections::HashSet::new();
        for r in &rows {
            if !seen.insert(r.case) {
                return Err(format!("case {} is in more than one table", r.case));
            }
        }
        Ok(SweepTable::new(params, rows))
    }

    /// Parse the text of a `sweep.csv`.
    pub fn parse(text: &str) -> Result<SweepTable, String> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<&str> = lines.next().ok_or("empty table")?.split(',').collect();
        let status = header
            .iter()
            .position(|h| *h == "status")
            .filter(|&s| {
                header.first() == Some(&"case")
                    && header.get(s + 1) == Some(&"failed_at_s")
                    && header.get(s + 2) == Some(&"wall_s")
            })
            .ok_or("not a sweep table (header `case,…,status,failed_at_s,wall_s,…`)")?;
        let params: Vec<String> = header[1..status].iter().map(|s| s.to_string()).collect();
        let stats_at = status + 3;
        let mut columns = Vec::new();
        for chunk in header[stats_at..].chunks(3) {
            match chunk {
                [a, b, c] => {
                    let name = a
                        .strip_suffix(".max")
                        .ok_or(format!("`{a}`: expected `.max`"))?;
                    if *b != format!("{name}.min") || *c != format!("{name}.final") {
                        return Err(format!("`{a},{b},{c}`: expected max, min, final"));
                    }
                    columns.push(name.to_string());
                }
                _ => return Err("the header's statistics do not come in threes".into()),
            }
        }
        let number = |s: &str, line: usize| -> Result<f64, String> {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("line {line}: `{s}` is not a number"))
        };
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let n = i + 2;
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != header.len() {
                return Err(format!(
                    "line {n}: {} fields, the header has {}",
                    f.len(),
                    header.len()
                ));
            }
            let case: usize = f[0]
                .parse()
                .map_err(|_| format!("line {n}: `{}` is not a case number", f[0]))?;
            let params = f[1..status]
                .iter()
                .map(|s| number(s, n))
                .collect::<Result<_, _>>()?;
            let status_v = match (f[status], f[status + 1]) {
                ("completed", _) => CaseStatus::Completed,
                ("failed", "") => CaseStatus::Failed { t: None },
                ("failed", t) => CaseStatus::Failed {
                    t: Some(number(t, n)?),
                },
                (s, _) => return Err(format!("line {n}: unknown status `{s}`")),
            };
            let wall_s = number(f[status + 2], n)?;
            let mut stats = Vec::new();
            for (k, c) in columns.iter().enumerate() {
                let at = stats_at + 3 * k;
                if f[at].is_empty() {
                    continue;
                }
                stats.push((
                    c.clone(),
                    ColumnStats {
                        max: number(f[at], n)?,
                        min: number(f[at + 1], n)?,
                        last: number(f[at + 2], n)?,
                    },
                ));
            }
            rows.push(CaseRow {
                case,
                params,
                status: status_v,
                wall_s,
                stats,
            });
        }
        let mut t = SweepTable::new(params, rows);
        // keep the header's column order even if early rows lack some
        t.columns = columns;
        Ok(t)
    }

    /// Write the table as CSV.
    pub fn write_csv(&self, w: &mut impl Write) -> io::Result<()> {
        write!(w, "case")?;
        for p in &self.params {
            write!(w, ",{}", field(p))?;
        }
        write!(w, ",status,failed_at_s,wall_s")?;
        for c in &self.columns {
            let c = field(c);
            write!(w, ",{c}.max,{c}.min,{c}.final")?;
        }
        writeln!(w)?;
        for r in &self.rows {
            write!(w, "{}", r.case)?;
            for p in &r.params {
                write!(w, ",{}", num(*p))?;
            }
            match r.status {
                CaseStatus::Completed => write!(w, ",completed,")?,
                CaseStatus::Failed { t: None } => write!(w, ",failed,")?,
                CaseStatus::Failed { t: Some(t) } => write!(w, ",failed,{}", num(t))?,
            }
            write!(w, ",{:.3}", r.wall_s)?;
            for c in &self.columns {
                match r.stats.iter().find(|(n, _)| n == c) {
                    Some((_, s)) => write!(w, ",{},{},{}", num(s.max), num(s.min), num(s.last))?,
                    None => write!(w, ",,,")?,
                }
            }
            writeln!(w)?;
        }
        Ok(())
    }

    /// One chart per probe (energies aside) of each component's maximum
    /// over the run against the single swept parameter (`None` unless
    /// exactly one parameter is swept). `x_label` names the parameter and
    /// its SI unit.
    pub fn max_charts(&self, x_label: &str) -> Vec<(String, Chart)> {
        if self.params.len() != 1 {
            return Vec::new();
        }
        let mut probes: Vec<(String, Vec<&String>)> = Vec::new();
        for c in self
            .columns
            .iter()
            .filter(|c| !ENERGY_COLUMNS.contains(&c.as_str()))
        {
            let probe = c.split('.').next().unwrap_or(c).to_string();
            match probes.iter_mut().find(|p| p.0 == probe) {
                Some(p) => p.1.push(c),
                None => probes.push((probe, vec![c])),
            }
        }
        probes
            .into_iter()
            .map(|(probe, cols)| {
                let panels = cols
                    .into_iter()
                    .map(|c| {
                        let (x, y): (Vec<f64>, Vec<f64>) = self
                            .rows
                            .iter()
                            .filter_map(|r| {
                                let s = r.stats.iter().find(|(n, _)| n == c)?;
                                Some((*r.params.first()?, s.1.max))
                            })
                            .unzip();
                        Panel {
                            y_label: format!("{c}.max"),
                            series: vec![Series {
                                label: format!("{c}.max"),
                                x,
                                y,
                                dashed: false,
                            }],
                        }
                    })
                    .collect();
                let chart = Chart {
                    title: format!(
                        "probe {probe}: maximum over the run against {}",
                        self.params[0]
                    ),
                    x_label: x_label.to_string(),
                    panels,
                };
                (probe, chart)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: usize, p: f64, status: CaseStatus, stats: bool) -> CaseRow {
        CaseRow {
            case,
            params: vec![p],
            status,
            wall_s: 0.25,
            stats: if stats {
                vec![
                    (
                        "tip.x".into(),
                        ColumnStats {
                            max: 0.1,
                            min: -1e-12,
                            last: 1.0 / 3.0,
                        },
                    ),
                    (
                        "energy.kinetic".into(),
                        ColumnStats {
                            max: 2.0,
                            min: 0.0,
                            last: 1.5,
                        },
                    ),
                ]
            } else {
                Vec::new()
            },
        }
    }

    #[test]
    fn written_tables_read_back_to_the_same_text() {
        let t = SweepTable::new(
            vec!["t".into()],
            vec![
                row(3, 3e-4, CaseStatus::Failed { t: Some(0.5) }, true),
                row(1, 2e-4, CaseStatus::Completed, true),
                row(2, 2.5e-4, CaseStatus::Failed { t: None }, false),
            ],
        );
        assert_eq!(t.rows.iter().map(|r| r.case).collect::<Vec<_>>(), [1, 2, 3]);
        let mut a = Vec::new();
        t.write_csv(&mut a).unwrap();
        let text = String::from_utf8(a).unwrap();
        assert!(text.starts_with(
            "case,t,status,failed_at_s,wall_s,tip.x.max,tip.x.min,tip.x.final,energy.kinetic.max"
        ));
        assert!(text.contains("\n2,0.00025,failed,,0.250,,,,,,\n"), "{text}");
        assert!(text.contains("\n3,0.0003,failed,0.5,0.250,0.1,-1e-12,0.3333333333333333,"));
        let back = SweepTable::parse(&text).unwrap();
        assert_eq!(back, t);
        let mut b = Vec::new();
        back.write_csv(&mut b).unwrap();
        assert_eq!(String::from_utf8(b).unwrap(), text);
    }

    #[test]
    fn merge_joins_shards_and_refuses_overlaps() {
        let p = vec!["t".to_string()];
        let a = SweepTable::new(
            p.clone(),
            vec![
                row(1, 1.0, CaseStatus::Completed, true),
                row(3, 3.0, CaseStatus::Completed, true),
            ],
        );
        let b = SweepTable::new(p.clone(), vec![row(2, 2.0, CaseStatus::Completed, true)]);
        let m = SweepTable::merge(vec![a.clone(), b]).unwrap();
        assert_eq!(m.rows.iter().map(|r| r.case).collect::<Vec<_>>(), [1, 2, 3]);
        assert!(SweepTable::merge(vec![a.clone(), a]).is_err());
        let other = SweepTable::new(vec!["L".into()], vec![]);
        assert!(SweepTable::merge(vec![m, other]).is_err());
    }

    #[test]
    fn one_chart_per_probe_without_energies() {
        let t = SweepTable::new(
            vec!["t".into()],
            vec![
                row(1, 1.0, CaseStatus::Completed, true),
                row(2, 2.0, CaseStatus::Failed { t: None }, false),
            ],
        );
        let charts = t.max_charts("t [m]");
        assert_eq!(charts.len(), 1);
        assert_eq!(charts[0].0, "tip");
        assert_eq!(charts[0].1.panels[0].series[0].x, vec![1.0]);
    }
}
