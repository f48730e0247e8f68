//! The change between two runs, per column: `max_t |a(t) − b(t)|` over
//! `a`'s recorded times within both runs (`b` cubic-interpolated onto them),
//! divided by the column's peak `max_t |b(t)|` in the reference `b`.
//!
//! Energy columns (unit `J`) share one scale, the largest peak among them
//! (usually the input work): a small energy such as the dissipated one
//! would otherwise turn a round-off difference into a large ratio. Other
//! columns use their own peak, floored at 1e-6 of the largest peak of the
//! same unit ([`crate::analysis::study::scales`]). Dimensionless columns
//! (a stress probe's `at`, which jumps between grid points) are left out.

use crate::analysis::study::{column_errors, scales};
use crate::analysis::transient::SimResult;
use serde::Serialize;

/// Relative change of every compared column, in column order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// `(column, relative change)` in the reference's column order; `NaN`
    /// never appears (a non-finite value makes the whole change `None`).
    pub columns: Vec<(String, f64)>,
}

impl Change {
    /// The column with the largest change and that change.
    pub fn largest(&self) -> Option<(&str, f64)> {
        self.columns
            .iter()
            .fold(None, |best: Option<(&str, f64)>, (n, v)| match best {
                Some((_, b)) if b >= *v => best,
                _ => Some((n.as_str(), *v)),
            })
    }

    /// The largest change over the columns (0 without columns).
    pub fn max(&self) -> f64 {
        self.largest().map_or(0.0, |(_, v)| v)
    }

    /// The change of column `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.columns.iter().find(|(n, _)| n == name).map(|c| c.1)
    }
}
/// Per column of the reference `b`, what its difference is divided by
/// (see the module doc): `None` for a column not compared.
pub fn divisors(b: &SimResult) -> Vec<Option<f64>> {
    let sc = scales(b);
    let energy_scale = b
        .columns
        .iter()
        .zip(&sc)
        .filter(|(c, _)| c.unit == "J")
        .map(|(_, &s)| s)
        .fold(0.0f64, f64::max);
    b.columns
        .iter()
        .zip(sc)
        .map(|(c, s)| match c.unit {
            "-" => None,
            "J" => Some(energy_scale),
            _ => Some(s),
        })
        .collect()
}

/// The change of `a` against the reference `b` (see the module doc);
/// `None` when the runs share no time or a value is not finite.
pub fn change(a: &SimResult, b: &SimResult) -> Option<Change> {
    let errs = column_errors(a, b);
    let mut columns = Vec::new();
    for ((col, div), err) in b.columns.iter().zip(divisors(b)).zip(errs) {
        let Some(div) = div else {
            continue;
        };
        let abs = err?.abs;
        columns.push((col.name.clone(), if div > 0.0 { abs / div } else { abs }));
    }
    Some(Change { columns })
}
