//! Writers of run results: CSV tables ([`table`]), the run summary
//! ([`summary`]), the sweep table ([`sweep`]), plots drawn with `plotters` as
//! SVG or PNG ([`figure`], [`chart`], [`mechanism`]), the motion ([`motion`])
//! and the self-contained `report.html` ([`report`], [`run_report`],
//! [`advise_report`], [`sweep_report`]).
//!
//! Stage: output. Reads a [`SimResult`]; every writer takes an
//! `impl std::io::Write` (or returns bytes) and never opens files, reads the
//! clock or prints (the CLI does).

use crate::analysis::transient::SimResult;

pub mod advise_report;
pub mod chart;
pub mod figure;
pub mod mechanism;
pub mod modes;
pub mod motion;
pub mod pareto;
pub mod path;
pub mod report;
pub mod run_report;
pub mod summary;
pub mod sweep;
pub mod sweep_report;
pub mod table;

use chart::{Chart, Panel, Series};

/// Names of the energy columns, in the order K, V, W, D.
pub const ENERGY_COLUMNS: [&str; 4] = [
    "energy.kinetic",
    "energy.strain",
    "energy.work",
    "energy.dissipated",
];

/// Index of the column called `name` in [`SimResult::columns`].
pub fn column_index(res: &SimResult, name: &str) -> Option<usize> {
    res.columns.iter().position(|c| c.name == name)
}

/// Drop every column whose name repeats an earlier one (e.g. an `energy`
/// probe next to the always-present `energy.*` columns), so that CSV headers
/// are unique. Returns the names dropped.
pub fn drop_duplicate_columns(res: &mut SimResult) -> Vec<String> {
    let mut keep = Vec::with_capacity(res.columns.len());
    let mut dropped = Vec::new();
    for (k, c) in res.columns.iter().enumerate() {
        if res.columns[..k].iter().any(|d| d.name == c.name) {
            dropped.push(c.name.clone());
        } else {
            keep.push(k);
        }
    }
    if dropped.is_empty() {
        return dropped;
    }
    res.columns = keep.iter().map(|&k| res.columns[k].clone()).collect();
    for row in &mut res.rows {
        *row = keep
            .iter()
            .map(|&k| row.get(k).copied().unwrap_or(f64::NAN))
            .collect();
    }
    dropped
}

/// The values of column `k` over time (NaN where a row is short).
pub fn column_values(res: &SimResult, k: usize) -> Vec<f64> {
    res.times
        .iter()
        .enumerate()
        .map(|(i, _)| {
            res.rows
                .get(i)
                .and_then(|r| r.get(k))
                .copied()
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// The energy columns over time \[J\].
#[derive(Debug, Clone, PartialEq)]
pub struct Energies {
    /// Kinetic energy K.
    pub kinetic: Vec<f64>,
    /// Strain energy V.
    pub strain: Vec<f64>,
    /// Work W done by the loads since t = 0.
    pub work: Vec<f64>,
    /// Energy D dissipated by damping since t = 0.
    pub dissipated: Vec<f64>,
}

impl Energies {
    /// The four energy columns of `res`, if it has them all.
    pub fn of(res: &SimResult) -> Option<Energies> {
        let col = |n: &str| column_index(res, n).map(|k| column_values(res, k));
        Some(Energies {
            kinetic: col(ENERGY_COLUMNS[0])?,
            strain: col(ENERGY_COLUMNS[1])?,
            work: col(ENERGY_COLUMNS[2])?,
            dissipated: col(ENERGY_COLUMNS[3])?,
        })
    }

    /// The balance K + V − W + D at each time (constant for an exact
    /// solution).
    pub fn balance(&self) -> Vec<f64> {
        (0..self.kinetic.len())
            .map(|i| self.kinetic[i] + self.strain[i] - self.work[i] + self.dissipated[i])
            .collect()
    }

    /// max over t of |K + V − K₀ − V₀ − (W − W₀) + (D − D₀)| divided by
    /// max(K₀ + V₀, max |W − W₀|). W₀ = D₀ = 0 for the solver's columns;
    /// subtracting them keeps the measure meaningful for any time origin.
    /// `None` without rows, or when both scales are zero (or not finite).
    pub fn balance_error(&self) -> Option<f64> {
        let n = self.kinetic.len();
        if n == 0 {
            return None;
        }
        let (k0, v0, w0, d0) = (
            self.kinetic[0],
            self.strain[0],
            self.work[0],
            self.dissipated[0],
        );
        let mut num: f64 = 0.0;
        let mut wmax: f64 = 0.0;
        for i in 0..n {
            let dw = self.work[i] - w0;
            let e = self.kinetic[i] + self.strain[i] - k0 - v0 - dw + (self.dissipated[i] - d0);
            if !e.is_finite() || !dw.is_finite() {
                return None;
            }
            num = num.max(e.abs());
            wmax = wmax.max(dw.abs());
        }
        let den = (k0 + v0).max(wmax);
        (den.is_finite() && den > 0.0).then(|| num / den)
    }

    /// The largest energy *gain*, max over t of
    /// (K + V − W + D) − (K₀ + V₀ − W₀ + D₀), on the scale of
    /// [`Energies::balance_error`]; 0 when the balance never rises. No scheme
    /// cmech offers creates energy in a resolved run, so a gain is the sign
    /// of a numerical instability, not of dissipation.
    pub fn balance_gain(&self) -> Option<f64> {
        let b = self.balance();
        let b0 = *b.first()?;
        let gain = b.iter().map(|x| x - b0).fold(0.0, f64::max);
        let err = self.balance_error()?;
        let num = b.iter().map(|x| (x - b0).abs()).fold(0.0, f64::max);
        // same denominator as balance_error: err = num / den
        if num > 0.0 {
            Some(gain * err / num)
        } else {
            Some(0.0)
        }
    }
}

/// [`Energies::balance_gain`] of `res`, if it has energy columns.
pub fn energy_balance_gain(res: &SimResult) -> Option<f64> {
    Energies::of(res)?.balance_gain()
}

/// [`Energies::balance_error`] of `res`, if it has energy columns.
pub fn energy_balance_error(res: &SimResult) -> Option<f64> {
    Energies::of(res)?.balance_error()
}

/// The ground supports of `m` for the mechanism drawings.
pub fn ground_marks(m: &crate::model::Mechanism) -> Vec<mechanism::Ground> {
    use crate::model::JointKind;
    m.joints
        .iter()
        .filter_map(|j| match j.kind {
            JointKind::GroundRevolute { at } => Some(mechanism::Ground::Pivot(at)),
            JointKind::GroundClamp { at, .. } => Some(mechanism::Ground::Clamp(at)),
            JointKind::GroundSlider {
                through, direction, ..
            } => Some(mechanism::Ground::Line { through, direction }),
            JointKind::Pin | JointKind::Clamp | JointKind::GroundGuide => None,
        })
        .collect()
}

/// What a unit measures, for axis labels.
fn quantity(unit: &str) -> &'static str {
    match unit {
        "m" => "length",
        "rad" => "angle",
        "N" => "force",
        "N*m" => "moment",
        "J" => "energy",
        "Pa" => "stress",
        "-" => "dimensionless",
        _ => "value",
    }
}

/// One chart per probe (columns grouped by the name before the first `.`,
/// energy columns excluded), one panel per unit. Returns `(probe, chart)`.
pub fn probe_charts(res: &SimResult) -> Vec<(String, Chart)> {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (k, c) in res.columns.iter().enumerate() {
        if ENERGY_COLUMNS.contains(&c.name.as_str()) {
            continue;
        }
        let probe = c.name.split('.').next().unwrap_or(&c.name).to_string();
        match groups.iter_mut().find(|g| g.0 == probe) {
            Some(g) => g.1.push(k),
            None => groups.push((probe, vec![k])),
        }
    }
    groups
        .into_iter()
        .map(|(probe, cols)| {
            let mut panels: Vec<(&str, Panel)> = Vec::new();
            for k in cols {
                let unit = res.columns[k].unit;
                let series = Series {
                    label: res.columns[k].name.clone(),
                    x: res.times.clone(),
                    y: column_values(res, k),
                    dashed: false,
                };
                match panels.iter_mut().find(|p| p.0 == unit) {
                    Some(p) => p.1.series.push(series),
                    None => panels.push((
                        unit,
                        Panel {
                            y_label: format!("{} [{unit}]", quantity(unit)),
                            series: vec![series],
                        },
                    )),
                }
            }
            let chart = Chart {
                title: format!("probe {probe}"),
                x_label: "t [s]".into(),
                panels: panels.into_iter().map(|p| p.1).collect(),
            };
            (probe, chart)
        })
        .collect()
}

/// Energies over time: K, V, W (and D if any), and the balance K + V − W + D
/// (dashed), as in the paper's Figs. 6 and 13.
pub fn energy_chart(res: &SimResult, title: &str) -> Option<Chart> {
    let e = Energies::of(res)?;
    let s = |label: &str, y: Vec<f64>, dashed: bool| Series {
        label: label.into(),
        x: res.times.clone(),
        y,
        dashed,
    };
    let balance = e.balance();
    let mut series = vec![
        s("kinetic K", e.kinetic, false),
        s("strain V", e.strain, false),
        s("work W", e.work, false),
    ];
    if e.dissipated.iter().any(|d| *d != 0.0) {
        series.push(s("dissipated D", e.dissipated, false));
    }
    series.push(s("K + V - W + D", balance, true));
    Some(Chart {
        title: format!("{title}: energies"),
        x_label: "t [s]".into(),
        panels: vec![Panel {
            y_label: "energy [J]".into(),
            series,
        }],
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::analysis::transient::{Column, ShapeFrame, SimStats};
    use crate::model::*;

    /// A hand-made result: 5 times, a point probe, the energies.
    pub(crate) fn synthetic() -> SimResult {
        let times: Vec<f64> = (0..5).map(|i| i as f64 * 0.01).collect();
        // K, V, W, D chosen so the balance error is known (see below).
        let k = [0.0, 1.0, 2.0, 1.5, 0.5];
        let v = [10.0, 8.5, 8.0, 8.6, 9.7];
        let w = [0.0, 0.0, 1.0, 0.4, 0.3];
        let d = [0.0, 0.2, 0.5, 0.6, 0.7];
        let rows = (0..5)
            .map(|i| {
                vec![
                    1.11 - 0.01 * i as f64,
                    0.4061 * (1.0 - i as f64 / 4.0),
                    k[i],
                    v[i],
                    w[i],
                    d[i],
                ]
            })
            .collect();
        let mut columns = vec![
            Column {
                name: "tip.x".into(),
                unit: "m",
            },
            Column {
                name: "tip.y".into(),
                unit: "m",
            },
        ];
        columns.extend(ENERGY_COLUMNS.iter().map(|n| Column {
            name: (*n).into(),
            unit: "J",
        }));
        let shapes = [0usize, 2, 4]
            .iter()
            .map(|&i| ShapeFrame {
                t: times[i],
                links: vec![(0..5)
                    .map(|j| [j as f64 * 0.25, j as f64 * 0.1 * (1.0 - i as f64 / 4.0)])
                    .collect()],
                resultants: Vec::new(),
                rates: Vec::new(),
            })
            .collect();
        SimResult {
            columns,
            times,
            rows,
            rates: Vec::new(),
            shapes,
            found_load: Some(-3.25),
            stats: SimStats {
                steps: 4,
                newton_iterations: 12,
                max_newton_per_step: 4,
                residual_evaluations: 40,
            },
            failure: None,
            interrupted: false,
            peak_stress: Vec::new(),
        }
    }

    pub(crate) fn mechanism() -> Mechanism {
        Mechanism {
            name: "rod".into(),
            title: None,
            links: vec![Link {
                name: "rod".into(),
                length: 1.0,
                youngs_modulus: 2e11,
                shear_modulus: 8e10,
                density: 7850.0,
                area: 1e-4,
                second_moment: 1e-9,
                shear_factor: 5.0 / 6.0,
                fidelity: Fidelity {
                    theory: Theory::Timoshenko,
                    extensible: true,
                    rotary_inertia: true,
                },
                damping: 0.0,
                placement: Placement {
                    start: [0.0, 0.0],
                    angle: 0.0,
                },
                nodes: None,
                segments: None,
                integrator: None,
                fibre_distance: None,
                shear_peak: None,
            }],
            joints: vec![],
            loads: vec![],
            gravity: [0.0, 0.0],
            initial: Initial::Straight,
            sim: SimSettings {
                duration: 0.04,
                step: 0.01,
                scheme: Scheme::Newmark { a1: 0.5, a2: 0.5 },
                nodes: 40,
                newton_tol: 1e-10,
                max_iterations: 30,
                integrator: Default::default(),
                accuracy: None,
                defect: crate::model::defect_default(),
            },
            probes: vec![],
            path: None,
        }
    }

    #[test]
    fn energy_gain_is_only_the_rising_part() {
        // K + V − W + D: 1.0, 0.9 (loss), 1.05 (gain 0.05), on the scale
        // max(K₀ + V₀ = 1, max |W| = 0) = 1.
        let e = Energies {
            kinetic: vec![0.0, 0.4, 0.55],
            strain: vec![1.0, 0.5, 0.5],
            work: vec![0.0, 0.0, 0.0],
            dissipated: vec![0.0, 0.0, 0.0],
        };
        approx::assert_abs_diff_eq!(e.balance_error().unwrap(), 0.1, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(e.balance_gain().unwrap(), 0.05, epsilon = 1e-12);
        let lossy = Energies {
            kinetic: vec![0.0, 0.4],
            strain: vec![1.0, 0.5],
            work: vec![0.0, 0.0],
            dissipated: vec![0.0, 0.0],
        };
        approx::assert_abs_diff_eq!(lossy.balance_gain().unwrap(), 0.0, epsilon = 1e-15);
    }

    #[test]
    fn energy_balance_error_on_hand_made_numbers() {
        // b = K + V − K₀ − V₀ − W + D:
        //   t0: 0; t1: 1+8.5−10−0+0.2 = −0.3; t2: 2+8−10−1+0.5 = −0.5;
        //   t3: 1.5+8.6−10−0.4+0.6 = 0.3; t4: 0.5+9.7−10−0.3+0.7 = 0.6.
        // max |b| = 0.6; scale = max(K₀+V₀ = 10, max|W| = 1) = 10 → 0.06.
        let e = energy_balance_error(&synthetic()).unwrap();
        approx::assert_abs_diff_eq!(e, 0.06, epsilon = 1e-12);
    }

    #[test]
    fn energy_balance_error_scales_by_work_when_it_dominates() {
        // Start at rest, unloaded: K₀ + V₀ = 0, so W sets the scale.
        let mut res = synthetic();
        let w = [0.0, 2.0, 4.0, 4.0, 4.0];
        let k = [0.0, 1.0, 2.0, 2.0, 2.0];
        let v = [0.0, 0.9, 1.9, 2.0, 2.0];
        for i in 0..5 {
            res.rows[i][2] = k[i];
            res.rows[i][3] = v[i];
            res.rows[i][4] = w[i];
            res.rows[i][5] = 0.0;
        }
        // b = [0, −0.1, −0.1, 0, 0] → 0.1 / 4.
        let e = energy_balance_error(&res).unwrap();
        approx::assert_abs_diff_eq!(e, 0.025, epsilon = 1e-12);
    }

    #[test]
    fn energy_balance_error_undefined_cases() {
        let mut res = synthetic();
        for r in &mut res.rows {
            r[2..].iter_mut().for_each(|x| *x = 0.0);
        }
        assert_eq!(energy_balance_error(&res), None);
        res.columns.pop();
        assert_eq!(energy_balance_error(&res), None);
        let mut empty = synthetic();
        empty.times.clear();
        empty.rows.clear();
        assert_eq!(energy_balance_error(&empty), None);
    }

    #[test]
    fn duplicate_columns_are_dropped() {
        let mut res = synthetic();
        // An `energy` probe before the built-in energy columns.
        for (i, n) in ENERGY_COLUMNS.iter().enumerate() {
            res.columns.insert(
                2 + i,
                Column {
                    name: (*n).into(),
                    unit: "J",
                },
            );
        }
        for r in &mut res.rows {
            let e: Vec<f64> = r[2..6].to_vec();
            for (i, v) in e.into_iter().enumerate() {
                r.insert(2 + i, v + 100.0);
            }
        }
        let dropped = drop_duplicate_columns(&mut res);
        assert_eq!(dropped, ENERGY_COLUMNS);
        assert_eq!(res.columns.len(), 6);
        assert_eq!(res.rows[0].len(), 6);
        // The first occurrence (the probe's) is kept.
        approx::assert_abs_diff_eq!(res.rows[0][3], 110.0, epsilon = 1e-12);
        assert!(drop_duplicate_columns(&mut res).is_empty());
    }

    #[test]
    fn charts_group_probes_and_units() {
        let mut res = synthetic();
        res.columns.insert(
            2,
            Column {
                name: "tip.angle".into(),
                unit: "rad",
            },
        );
        for r in &mut res.rows {
            r.insert(2, 0.1);
        }
        let charts = probe_charts(&res);
        assert_eq!(charts.len(), 1);
        assert_eq!(charts[0].0, "tip");
        let panels = &charts[0].1.panels;
        assert_eq!(panels.len(), 2);
        assert_eq!(panels[0].series.len(), 2);
        assert_eq!(panels[0].y_label, "length [m]");
        assert_eq!(panels[1].y_label, "angle [rad]");
        let energy = energy_chart(&res, "rod").unwrap();
        let labels: Vec<&str> = energy.panels[0]
            .series
            .iter()
            .map(|s| s.label.as_str())
            .collect();
        assert_eq!(
            labels,
            [
                "kinetic K",
                "strain V",
                "work W",
                "dissipated D",
                "K + V - W + D"
            ]
        );
    }

    #[test]
    fn stress_probe_chart_has_a_stress_and_a_position_panel() {
        let mut res = synthetic();
        for (k, (name, unit)) in [("s.max", "Pa"), ("s.at", "-"), ("s.shear", "Pa")]
            .into_iter()
            .enumerate()
        {
            res.columns.insert(
                2 + k,
                Column {
                    name: name.into(),
                    unit,
                },
            );
            for r in &mut res.rows {
                r.insert(2 + k, 1e8);
            }
        }
        let charts = probe_charts(&res);
        let (name, chart) = &charts[1];
        assert_eq!(name, "s");
        let labels: Vec<&str> = chart.panels.iter().map(|p| p.y_label.as_str()).collect();
        assert_eq!(labels, ["stress [Pa]", "dimensionless [-]"]);
        assert_eq!(chart.panels[0].series.len(), 2);
    }
}
