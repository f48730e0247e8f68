//! The `report.html` of `cmech sweep` and `cmech merge`: the caller's page
//! head (title, source, the swept parameters) with the case table and the
//! max-against-parameter charts inline.

use crate::analysis::sweep::CaseStatus;
use crate::output::report::{Body, Report};
use crate::output::sweep::SweepTable;
use crate::output::table::num;

/// `page` with the case table of `table` (case, parameter values in SI,
/// status, failure time \[s\], wall time \[s\], each column's maximum) and
/// the `charts` (file name, SVG document) appended.
pub fn sweep_report(page: Report, table: &SweepTable, charts: Vec<(String, String)>) -> Report {
    let completed = table
        .rows
        .iter()
        .filter(|r| r.status == CaseStatus::Completed)
        .count();
    let counts = vec![
        ("cases".to_string(), table.rows.len().to_string()),
        ("completed".into(), completed.to_string()),
        ("failed".into(), (table.rows.len() - completed).to_string()),
    ];
    let mut header = vec!["case".to_string()];
    header.extend(table.params.iter().map(|p| format!("{p} (SI)")));
    header.extend(["status", "failed at [s]", "wall [s]"].map(String::from));
    header.extend(table.columns.iter().map(|c| format!("{c}.max")));
    let rows = table
        .rows
        .iter()
        .map(|r| {
            let mut row = vec![r.case.to_string()];
            row.extend(r.params.iter().map(|p| num(*p)));
            let (status, at) = match r.status {
                CaseStatus::Completed => ("completed", String::new()),
                CaseStatus::Failed { t } => ("failed", t.map_or_else(String::new, num)),
            };
            row.push(status.into());
            row.push(at);
            row.push(format!("{:.3}", r.wall_s));
            row.extend(table.columns.iter().map(|c| {
                r.stats
                    .iter()
                    .find(|(n, _)| n == c)
                    .map_or_else(String::new, |(_, s)| num(s.max))
            }));
            row
        })
        .collect();
    let mut page = page
        .section("outcome", "Outcome", Body::Facts(counts))
        .section("cases", "Cases", Body::Table { header, rows });
    if charts.is_empty() {
        page = page.section(
            "charts",
            "Charts",
            Body::Text(if table.params.len() == 1 {
                "no probe columns to chart".into()
            } else {
                "the max-against-parameter charts are drawn for a one-parameter sweep only".into()
            }),
        );
    }
    charts
        .into_iter()
        .fold(page, |p, (caption, svg)| p.plot(&caption, svg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::sweep::{CaseRow, ColumnStats};

    fn row(case: usize, t: f64, status: CaseStatus, max: Option<f64>) -> CaseRow {
        CaseRow {
            case,
            params: vec![t],
            status,
            wall_s: 0.25 * case as f64,
            stats: max
                .map(|m| {
                    vec![(
                        "tip.x".to_string(),
                        ColumnStats {
                            max: m,
                            min: 0.0,
                            last: m,
                        },
                    )]
                })
                .unwrap_or_default(),
        }
    }

    #[test]
    fn the_case_table_holds_every_row_and_the_charts_are_inline() {
        let table = SweepTable::new(
            vec!["t".into()],
            vec![
                row(2, 3e-4, CaseStatus::Failed { t: Some(0.125) }, Some(0.5)),
                row(1, 2e-4, CaseStatus::Completed, Some(1.5)),
                row(3, 0.0, CaseStatus::Failed { t: None }, None),
            ],
        );
        let page = sweep_report(
            Report::new("flexure sweep", "flexure.mech", "sweep"),
            &table,
            vec![("sweep_tip.svg".into(), "<svg id=\"c\"></svg>".into())],
        );
        let h = page.html().unwrap();
        assert!(h.contains("<th>t (SI)</th><th>status</th>"), "{h}");
        assert!(h.contains("<th>tip.x.max</th>"));
        assert!(h.contains(
            "<tr><td>1</td><td>0.0002</td><td>completed</td><td></td><td>0.250</td><td>1.5</td></tr>"
        ));
        assert!(h.contains(
            "<tr><td>2</td><td>0.0003</td><td>failed</td><td>0.125</td><td>0.500</td><td>0.5</td></tr>"
        ));
        assert!(h.contains(
            "<tr><td>3</td><td>0.0</td><td>failed</td><td></td><td>0.750</td><td></td></tr>"
        ));
        assert!(h.contains("<tr><th>failed</th><td>2</td></tr>"));
        assert!(h.contains("<figure><svg id=\"c\"></svg><figcaption>sweep_tip.svg"));
        assert!(!h.contains("<h2>Charts</h2>"));
    }
}
