//! The cases of a sweep: axes parsed from `NAME=FROM..TO:COUNT` or
//! `NAME=v1,v2,...`, their grid (the first axis varies slowest) numbered
//! from 1, and the shard `K/N` of it one process runs.

use crate::check::params::parse_quantity;
use crate::check::units::Dim;
use crate::check::ParamSet;

/// One swept parameter and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The parameter's name.
    pub name: String,
    /// Its values in SI units of `dim`, in sweep order.
    pub values: Vec<f64>,
    /// Their dimension.
    pub dim: Dim,
}

impl Axis {
    /// Parse `NAME=FROM..TO:COUNT` (COUNT values evenly spaced from FROM to
    /// TO inclusive) or `NAME=v1,v2,...`; values with units (`0.2mm`).
    pub fn parse(spec: &str) -> Result<Axis, String> {
        let (name, rhs) = spec
            .split_once('=')
            .ok_or_else(|| format!("`{spec}`: write NAME=FROM..TO:COUNT or NAME=v1,v2,..."))?;
        let name = name.trim();
        if name.is_empty()
            || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            || name.starts_with(|c: char| c.is_ascii_digit())
        {
            return Err(format!("`{name}` is not a parameter name"));
        }
        let (values, dim) = if let Some((from, rest)) = rhs.split_once("..") {
            let (to, count) = rest.rsplit_once(':').ok_or_else(|| {
                format!("`{rhs}`: a range needs a count, e.g. `{from}..{rest}:5`")
            })?;
            let count: usize = count
                .trim()
                .parse()
                .ok()
                .filter(|n| *n >= 1)
                .ok_or_else(|| format!("`{count}` is not a count of values (1 or more)"))?;
            let (a, da) = parse_quantity(from)?;
            let (b, db) = parse_quantity(to)?;
            if da != db {
                return Err(format!(
                    "`{from}` is {} but `{to}` is {}",
                    da.describe(),
                    db.describe()
                ));
            }
            (linspace(a, b, count), da)
        } else {
            let mut dim = None;
            let mut values = Vec::new();
            for v in rhs.split(',') {
                let (x, d) = parse_quantity(v)?;
                if dim.is_some_and(|e| e != d) {
                    return Err(format!("`{rhs}`: the values have different dimensions"));
                }
                dim = Some(d);
                values.push(x);
            }
            (values, dim.unwrap_or(Dim::DIMENSIONLESS))
        };
        Ok(Axis {
            name: name.to_string(),
            values,
            dim,
        })
    }
}

/// `n` values from `a` to `b` inclusive, evenly spaced; the ends exact,
/// the others rounded to 12 significant digits (so `0.2mm..0.4mm:5` gives
/// `0.0003`, not `0.00030000000000000003`).
fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|i| {
            if i == n - 1 {
                b
            } else {
                let x = a + (b - a) * (i as f64) / ((n - 1) as f64);
                format!("{x:.11e}").parse().unwrap_or(x)
            }
        })
        .collect()
}

/// One case: its number (1-based, grid order) and parameter values.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// 1-based position in the grid.
    pub number: usize,
    /// One value per axis, in axis order.
    pub sets: Vec<ParamSet>,
}

/// Every combination of the axes' values (the first axis varies slowest),
/// numbered from 1. No axes: one case with the file's own values.
pub fn grid(axes: &[Axis]) -> Vec<Case> {
    let mut cases: Vec<Vec<ParamSet>> = vec![Vec::new()];
    for axis in axes {
        let mut next = Vec::with_capacity(cases.len() * axis.values.len());
        for c in &cases {
            for &v in &axis.values {
                let mut c = c.clone();
                c.push(ParamSet {
                    name: axis.name.clone(),
                    si: v,
                    dim: axis.dim,
                });
                next.push(c);
            }
        }
        cases = next;
    }
    cases
        .into_iter()
        .enumerate()
        .map(|(i, sets)| Case {
            number: i + 1,
            sets,
        })
        .collect()
}

/// The shard `K/N`: cases K, K+N, K+2N, … (1-based, as Slurm's
/// `SLURM_ARRAY_TASK_ID` with `--array=1-N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1..=n.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// Parse `K/N` with 1 ≤ K ≤ N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: write K/N, e.g. `1/4`"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("`{k}` is not a number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("`{n}` is not a number"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!(
                "shard `{s}`: K counts from 1 to N (shards are numbered from 1)"
            ));
        }
        Ok(Shard { k, n })
    }

    /// Whether case `number` (1-based) belongs to this shard.
    pub fn holds(&self, number: usize) -> bool {
        number >= self.k && (number - self.k).is_multiple_of(self.n)
    }
}
