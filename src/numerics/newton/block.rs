//! A block LU with partial pivoting for the staircase pattern of a link
//! chain's shooting Jacobian: every row's entries lie in two consecutive
//! 6-column blocks (a segment's six start unknowns and the next's), so the
//! elimination works on fixed 12-wide row windows, one block column at a
//! time, with no index work per entry.

// Index loops over small fixed-size state arrays read like the equations.
#![allow(clippy::needless_range_loop)]

/// Columns per block: the six start unknowns of a shooting segment.
const B: usize = 6;
/// Width of a row window: its block and the next \[columns\].
const W: usize = 2 * B;
/// Most rows live in one block column (its own and those carried over).
const CAP: usize = 16;

/// One block column's rows in slot order (slots `0..6` the pivot rows);
/// their 12-wide windows from the block's first column are in
/// [`BlockLu`]'s `a`.
#[derive(Debug, Clone, Copy)]
struct Panel {
    /// Where the solve finds each slot's right-hand side: `t < 16` the
    /// carried slot `t` (the last block's slot `t + 6`), else the original
    /// row `t − 16`.
    src: [usize; CAP],
    /// Slots in use.
    m: usize,
}

/// How [`BlockLu::refactor`] places the values into the windows, computed
/// once from the pattern: each window position of a block's new rows is
/// set by the first entry that hits it (`0 + v`, the textbook's sum from
/// zero), later hits add to it in pattern order, and the positions no
/// entry hits are zeroed (the elimination fills them in).
#[derive(Debug, Clone, Default)]
struct Scatter {
    /// First hits consecutive in both the values and the windows: `(value
    /// index, flat place, length)`.
    runs: Vec<(u32, u32, u32)>,
    /// Later hits in pattern order: `(value index, flat place)`.
    dups: Vec<(u32, u32)>,
    /// Flat places in new rows' windows that no entry hits.
    holes: Vec<u32>,
}

impl Scatter {
    /// The plan for these flat places (one per pattern entry) in windows
    /// of `nb` blocks whose new rows occupy the slots `new[b]`.
    fn new(place: &[u32], nb: usize, new: &[std::ops::Range<usize>]) -> Self {
        let mut hit = vec![false; nb * CAP * W];
        let mut sc = Scatter::default();
        for (k, &at) in place.iter().enumerate() {
            if std::mem::replace(&mut hit[at as usize], true) {
                sc.dups.push((k as u32, at));
                continue;
            }
            match sc.runs.last_mut() {
                Some((v, a, len)) if *v + *len == k as u32 && *a + *len == at => *len += 1,
                _ => sc.runs.push((k as u32, at, 1)),
            }
        }
        for (b, slots) in new.iter().enumerate() {
            for s in slots.clone() {
                for j in 0..W {
                    let at = ((b * CAP + s) * W + j) as u32;
                    if !hit[at as usize] {
                        sc.holes.push(at);
                    }
                }
            }
        }
        sc
    }
}

/// LU with partial pivoting (`P A = L U`) of an `n × n` matrix (`n` a
/// multiple of 6) whose every row `r` has its pattern entries within the
/// columns `[6b, 6b + 12)` of the block `b` of its first entry: the shooting
/// Jacobian of a chain of segments (continuity rows `[J_s | −I]`, boundary
/// rows within one block). Pivots are chosen among the same rows as the
/// textbook right-looking LU (the largest `|a_ik|`; ties by slot order,
/// not position order), and every update is the same floating-point
/// operation, so away from ties the factors are bit-identical to
/// [`super::DenseLu`]'s. Built by [`BlockLu::new`] only for patterns that
/// fit; [`BlockLu::refactor`] returns `false` (the caller falls back to the dense LU
/// for its diagnostic) on a pivot below `1e-14` of the largest value or a
/// non-finite one.
#[derive(Debug, Clone)]
pub struct BlockLu {
    n: usize,
    /// Pattern entries.
    nnz: usize,
    /// The values' placement into `a` (flat places `(block · 16 + slot) ·
    /// 12 + column`, the slot counting the block's new rows after the
    /// carried ones).
    scatter: Scatter,
    /// The panels before pivoting (the same every call).
    panels0: Vec<Panel>,
    panels: Vec<Panel>,
    /// Per block, the slot rows' windows: multipliers of `L` left of the
    /// slot's pivot column (all six for slots ≥ 6), `U` from it on (pivot
    /// slots only).
    a: Vec<[[f64; W]; CAP]>,
    /// Work: the solution by column position, `n + 6` long (the last
    /// block's window reads six zeros past the end).
    x: Vec<f64>,
    /// Work: the forward substitution's values of the pivot rows, by
    /// position (block `b`'s slot `k` at `6b + k`).
    y: Vec<f64>,
    growth: f64,
    factored: bool,
}

impl BlockLu {
    /// The block LU for this pattern, or `None` when it does not fit (an
    /// `n` not a multiple of 6, a row spanning more than its block and the
    /// next, more than 16 rows in one block column, or a block column
    /// without six rows to pivot).
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Option<Self> {
        if n == 0 || !n.is_multiple_of(B) {
            return None;
        }
        let nb = n / B;
        let mut start = vec![n; n];
        let mut end = vec![0; n];
        for &(r, c) in pattern {
            if r >= n || c >= n {
                return None;
            }
            start[r] = start[r].min(c);
            end[r] = end[r].max(c + 1);
        }
        let mut new_rows = vec![Vec::new(); nb];
        for r in 0..n {
            if start[r] >= n {
                return None;
            }
            let b = start[r] / B;
            if end[r] > B * b + W {
                return None;
            }
            new_rows[b].push(r);
        }
        let mut carried = vec![0; nb];
        let mut c = 0usize;
        for b in 0..nb {
            carried[b] = c;
            let m = c + new_rows[b].len();
            if !(B..=CAP).contains(&m) {
                return None;
            }
            c = m - B;
        }
        let mut slot_of = vec![0u8; n];
        for b in 0..nb {
            for (i, &r) in new_rows[b].iter().enumerate() {
                slot_of[r] = (carried[b] + i) as u8;
            }
        }
        let place: Vec<u32> = pattern
            .iter()
            .map(|&(r, c)| {
                let b = start[r] / B;
                ((b * CAP + slot_of[r] as usize) * W + c - B * b) as u32
            })
            .collect();
        let mut panels0 = vec![
            Panel {
                src: [0; CAP],
                m: 0
            };
            nb
        ];
        let mut new = Vec::with_capacity(nb);
        for (b, p) in panels0.iter_mut().enumerate() {
            let c = carried[b];
            p.m = c + new_rows[b].len();
            for t in 0..c {
                p.src[t] = t;
            }
            for (i, &r) in new_rows[b].iter().enumerate() {
                p.src[c + i] = CAP + r;
            }
            new.push(c..p.m);
        }
        Some(BlockLu {
            n,
            nnz: pattern.len(),
            scatter: Scatter::new(&place, nb, &new),
            panels: panels0.clone(),
            panels0,
            a: vec![[[0.0; W]; CAP]; nb],
            x: vec![0.0; n + B],
            y: vec![0.0; n],
            growth: 1.0,
            factored: false,
        })
    }

    /// Factor new values in pattern order (duplicates summed); `false`
    /// on a pivot at or below `1e-14` times the largest `|value|`, a
    /// non-finite value, or a value count other than the pattern length.
    pub fn refactor(&mut self, values: &[f64]) -> bool {
        self.factored = false;
        if values.len() != self.nnz {
            return false;
        }
        let nb = self.panels.len();
        self.panels.copy_from_slice(&self.panels0);
        // the largest |value| and a NaN sum unless all are finite (four
        // lanes: no long dependency chain)
        let (mut lanes, mut fin) = ([0.0f64; 4], [0.0f64; 4]);
        let mut chunks = values.chunks_exact(4);
        for c in &mut chunks {
            for i in 0..4 {
                let x = c[i].abs();
                lanes[i] = if x > lanes[i] { x } else { lanes[i] };
                fin[i] += c[i] * 0.0;
            }
        }
        for (i, &v) in chunks.remainder().iter().enumerate() {
            lanes[i] = lanes[i].max(v.abs());
            fin[i] += v * 0.0;
        }
        if fin.iter().sum::<f64>() != 0.0 {
            return false;
        }
        // the placement: first hits `0 + v` by runs, later hits summed in
        // pattern order, the holes zeroed
        let flat = self.a.as_flattened_mut().as_flattened_mut();
        let sc = &self.scatter;
        for &(k, at, len) in &sc.runs {
            let (k, at, len) = (k as usize, at as usize, len as usize);
            let (a, v) = (&mut flat[at..at + len], &values[k..k + len]);
            // a whole window (a continuity row's 12 entries), unrolled
            if let (Ok(a), Ok(v)) = (<&mut [f64; W]>::try_from(&mut *a), <&[f64; W]>::try_from(v)) {
                for j in 0..W {
                    a[j] = 0.0 + v[j];
                }
            } else {
                for (a, &v) in a.iter_mut().zip(v) {
                    *a = 0.0 + v;
                }
            }
        }
        for &(k, at) in &sc.dups {
            flat[at as usize] += values[k as usize];
        }
        for &at in &sc.holes {
            flat[at as usize] = 0.0;
        }
        let amax = lanes.iter().fold(0.0f64, |m, &x| m.max(x));
        let tiny = 1e-14 * amax.max(f64::MIN_POSITIVE);
        let mut ulanes = [0.0f64; W];
        for b in 0..nb {
            let (adone, arest) = self.a.split_at_mut(b + 1);
            let (p, pa) = (&mut self.panels[b], &mut adone[b]);
            let m = p.m;
            // the slot count known at compile time for the common panel (a
            // chain's interior: 3 carried rows and 6 new)
            let (src, u) = (&mut p.src, &mut ulanes);
            let ok = if m == 9 {
                panel(pa, src, 9, tiny, u)
            } else {
                panel(pa, src, m, tiny, u)
            };
            if !ok {
                return false;
            }
            // the unpivoted rows move on, their window shifted one block
            if let Some(na) = arest.first_mut() {
                if m == 9 {
                    carry_on(pa, na, 9);
                } else {
                    carry_on(pa, na, m);
                }
            }
        }
        let umax = ulanes.iter().fold(0.0f64, |m, &x| m.max(x));
        self.growth = if amax > 0.0 { umax / amax } else { 1.0 };
        self.factored = true;
        true
    }

    /// Dimension of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Growth factor of the last successful factorisation \[-\]: the
    /// largest `|U_ij|` over the largest `|A_ij|` (as
    /// [`super::DenseLu::growth`], the largest value taken before
    /// duplicates are summed).
    pub fn growth(&self) -> f64 {
        self.growth
    }

    /// Solve `A x = b` in place with the last factorisation; `false` (and
    /// `rhs` untouched) before a successful one or for a wrong length.
    pub fn solve(&mut self, rhs: &mut [f64]) -> bool {
        let n = self.n;
        if !self.factored || rhs.len() != n {
            return false;
        }
        // forward, one block's slots at a time in a local array (the
        // unpivoted slots carried on): each row's multipliers in ascending
        // column order, the same operations as by original row
        let mut carry = [0.0f64; CAP];
        for (b, (p, pa)) in self.panels.iter().zip(&self.a).enumerate() {
            // the common panel's slot count known at compile time
            let cur = if p.m == 9 {
                forward(p, 9, pa, &carry, rhs)
            } else {
                forward(p, p.m, pa, &carry, rhs)
            };
            self.y[B * b..B * b + B].copy_from_slice(&cur[..B]);
            carry = cur;
        }
        let y = &self.y;
        // backward: U row over its window, descending column order (the
        // six entries past `n` stay zero)
        let x = &mut self.x;
        for b in (0..self.panels.len()).rev() {
            let x0 = B * b;
            for k in (0..B).rev() {
                let u = &self.a[b][k];
                let mut xi = y[x0 + k];
                for j in (k + 1..W).rev() {
                    xi -= u[j] * x[x0 + j];
                }
                x[x0 + k] = xi / u[k];
            }
        }
        rhs.copy_from_slice(&x[..n]);
        true
    }
}

/// The unpivoted slots `6..m` of a factored panel `pa` into the next
/// panel's first slots, their windows shifted one block (the right half
/// zero).
#[inline(always)]
fn carry_on(pa: &[[f64; W]; CAP], na: &mut [[f64; W]; CAP], m: usize) {
    for s in B..m {
        let mut w = [0.0; W];
        w[..B].copy_from_slice(&pa[s][B..]);
        na[s - B] = w;
    }
}

/// One panel's forward substitution over its slots `0..m`: their
/// right-hand sides gathered (from the last panel's `carry` or `rhs`),
/// then each multiplier column in turn.
#[inline(always)]
fn forward(
    p: &Panel,
    m: usize,
    pa: &[[f64; W]; CAP],
    carry: &[f64; CAP],
    rhs: &[f64],
) -> [f64; CAP] {
    let mut cur = [0.0f64; CAP];
    for s in 0..m {
        let t = p.src[s];
        cur[s] = if t < CAP { carry[t + B] } else { rhs[t - CAP] };
    }
    for k in 0..B {
        let yk = cur[k];
        for s in k + 1..m {
            cur[s] -= pa[s][k] * yk;
        }
    }
    cur
}

/// Factor one block column's slots `0..m` (pivot search, row swap and
/// elimination of each of its six columns in turn); `false` on a pivot at
/// or below `tiny`.
#[inline(always)]
fn panel(
    pa: &mut [[f64; W]; CAP],
    src: &mut [usize; CAP],
    m: usize,
    tiny: f64,
    ulanes: &mut [f64; W],
) -> bool {
    column::<0>(pa, src, m, tiny, ulanes)
        && column::<1>(pa, src, m, tiny, ulanes)
        && column::<2>(pa, src, m, tiny, ulanes)
        && column::<3>(pa, src, m, tiny, ulanes)
        && column::<4>(pa, src, m, tiny, ulanes)
        && column::<5>(pa, src, m, tiny, ulanes)
}

/// Column `K` of a panel: the largest `|a_sK|` over the slots `K..m`
/// (the first by slot order on ties) swapped into slot `K`, then its
/// elimination; `false` on a pivot at or below `tiny`.
#[inline(always)]
fn column<const K: usize>(
    pa: &mut [[f64; W]; CAP],
    src: &mut [usize; CAP],
    m: usize,
    tiny: f64,
    ulanes: &mut [f64; W],
) -> bool {
    let (mut q, mut best) = (K, 0.0f64);
    for s in K..m {
        let x = pa[s][K].abs();
        if x > best {
            best = x;
            q = s;
        }
    }
    if best <= tiny {
        return false;
    }
    if q != K {
        pa.swap(q, K);
        src.swap(q, K);
    }
    eliminate::<K>(pa, m, ulanes);
    true
}

/// Eliminate window column `K` of one block column's slots `0..m` with the
/// pivot at slot `K`: each row's multiplier into column `K`, its update
/// over the columns `K + 1..12` (the textbook LU's operations, in its
/// order; a zero entry is left as it is), and the pivot row's `|U|` from
/// column `K` on into `ulanes`.
#[inline(always)]
fn eliminate<const K: usize>(pa: &mut [[f64; W]; CAP], m: usize, ulanes: &mut [f64; W]) {
    let u = pa[K];
    for j in K..W {
        let x = u[j].abs();
        ulanes[j] = if x > ulanes[j] { x } else { ulanes[j] };
    }
    let piv = u[K];
    for row in &mut pa[K + 1..m] {
        let x = row[K];
        if x != 0.0 {
            let l = x / piv;
            for j in K + 1..W {
                row[j] -= l * u[j];
            }
            row[K] = l;
        }
    }
}
