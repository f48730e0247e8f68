//! Design sweeps: the cases of a grid of parameter values, the shard of
//! them one process runs, a concurrent case runner, and the per-case row
//! of the sweep table (each probe column's max, min and final value).
//!
//! Stage: analysis (a peer of `transient`, `statics`, `study`). No I/O and
//! no clock: the caller runs a case (check with [`crate::check::check_with`],
//! [`crate::analysis::transient::run`]), times it and writes its files;
//! this module plans the cases ([`plan`]), runs any per-case work on
//! several threads ([`runner::run_concurrently`], reusable by other
//! many-run analyses) and reduces a [`SimResult`] to a [`CaseRow`].

pub mod plan;
pub mod runner;

use crate::analysis::transient::SimResult;

pub use plan::{grid, Axis, Case, Shard};
pub use runner::run_concurrently;

/// How a case ended.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseStatus {
    /// The run reached the end.
    Completed,
    /// The run stopped (solver failure at `t` \[s\], or `None` when the
    /// case was refused before the first step: a check or setup error).
    Failed {
        /// Time of the failing step \[s\], if it got that far.
        t: Option<f64>,
    },
}

/// Largest, smallest and last recorded value of one result column (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnStats {
    /// Largest value over the recorded times.
    pub max: f64,
    /// Smallest value.
    pub min: f64,
    /// Value at the last recorded time.
    pub last: f64,
}

/// One row of the sweep table.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseRow {
    /// Case number (1-based, grid order).
    pub case: usize,
    /// The case's parameter values, SI, in the table's parameter order.
    pub params: Vec<f64>,
    /// How it ended.
    pub status: CaseStatus,
    /// Wall time of the case \[s\] (measured by the caller).
    pub wall_s: f64,
    /// Per result column (name), its statistics over what was computed.
    pub stats: Vec<(String, ColumnStats)>,
}

/// Max, min and final value of every column of `res` (probe components and
/// energies), in column order; a column with no recorded rows is left out.
pub fn column_stats(res: &SimResult) -> Vec<(String, ColumnStats)> {
    let Some(last) = res.rows.last() else {
        return Vec::new();
    };
    res.columns
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let (mut max, mut min) = (f64::NEG_INFINITY, f64::INFINITY);
            for row in &res.rows {
                let v = row[k];
                if v.is_finite() {
                    max = max.max(v);
                    min = min.min(v);
                }
            }
            (
                c.name.clone(),
                ColumnStats {
                    max,
                    min,
                    last: last[k],
                },
            )
        })
        .collect()
}

/// The row of a case that ran (completely or up to a failure).
pub fn case_row(case: &Case, res: &SimResult, wall_s: f64) -> CaseRow {
    CaseRow {
        case: case.number,
        params: case.sets.iter().map(|s| s.si).collect(),
        status: match &res.failure {
            None if !res.interrupted => CaseStatus::Completed,
            None => CaseStatus::Failed {
                t: res.times.last().copied(),
            },
            Some(f) => CaseStatus::Failed { t: Some(f.t) },
        },
        wall_s,
        stats: column_stats(res),
    }
}

/// The row of a case refused before its first step (a check or setup
/// error): no statistics.
pub fn refused_row(case: &Case, wall_s: f64) -> CaseRow {
    CaseRow {
        case: case.number,
        params: case.sets.iter().map(|s| s.si).collect(),
        status: CaseStatus::Failed { t: None },
        wall_s,
        stats: Vec::new(),
    }
}

#[cfg(test)]
mod tests;
