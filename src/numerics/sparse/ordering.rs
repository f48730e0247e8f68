//! The symbolic analysis behind [`super::SparseLu::analyse`], on the pattern
//! only: maximum bipartite matching (Hopcroft–Karp), the
//! Dulmage–Mendelsohn diagnosis of a structurally singular pattern,
//! reverse Cuthill–McKee ordering, the band extent, and in-place
//! permutation along cycles.

use super::{LinearError, NONE};

/// In-place gather `v[k] ← v[map[k]]` along the cycles of a permutation.
#[derive(Debug, Clone)]
pub(super) struct Gather {
    /// The permutation.
    map: Vec<usize>,
    /// One element of every cycle of length ≥ 2.
    leaders: Vec<usize>,
}

impl Gather {
    pub(super) fn new(map: Vec<usize>) -> Self {
        let mut seen = vec![false; map.len()];
        let mut leaders = Vec::new();
        for k in 0..map.len() {
            if seen[k] || map[k] == k {
                continue;
            }
            leaders.push(k);
            let mut i = k;
            while !seen[i] {
                seen[i] = true;
                i = map[i];
            }
        }
        Gather { map, leaders }
    }

    pub(super) fn apply(&self, v: &mut [f64]) {
        for &k0 in &self.leaders {
            let first = v[k0];
            let mut k = k0;
            loop {
                let next = self.map[k];
                if next == k0 {
                    v[k] = first;
                    break;
                }
                v[k] = v[next];
                k = next;
            }
        }
    }
}

/// Compressed adjacency lists (sorted, no duplicates).
#[derive(Debug, Clone)]
pub(super) struct Csr {
    start: Vec<usize>,
    idx: Vec<usize>,
}

impl Csr {
    pub(super) fn from_pairs(n: usize, pairs: impl Iterator<Item = (usize, usize)> + Clone) -> Csr {
        let mut count = vec![0usize; n + 1];
        for (a, _) in pairs.clone() {
            count[a + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut idx = vec![0usize; count[n]];
        for (a, b) in pairs {
            idx[fill[a]] = b;
            fill[a] += 1;
        }
        // Sort and deduplicate each list, compacting in place.
        let mut start = vec![0usize; n + 1];
        let mut w = 0;
        for a in 0..n {
            let (lo, hi) = (count[a], count[a + 1]);
            idx[lo..hi].sort_unstable();
            for k in lo..hi {
                if k == lo || idx[k] != idx[k - 1] {
                    idx[w] = idx[k];
                    w += 1;
                }
            }
            start[a + 1] = w;
        }
        idx.truncate(w);
        Csr { start, idx }
    }

    fn row(&self, a: usize) -> &[usize] {
        &self.idx[self.start[a]..self.start[a + 1]]
    }

    fn degree(&self, a: usize) -> usize {
        self.start[a + 1] - self.start[a]
    }
}

/// Maximum matching of rows to columns (Hopcroft–Karp with a greedy start).
/// Returns (`match_row[r]` = column or NONE, `match_col[c]` = row or NONE).
pub(super) fn max_matching(by_row: &Csr, n: usize) -> (Vec<usize>, Vec<usize>) {
    let mut match_row = vec![NONE; n];
    let mut match_col = vec![NONE; n];
    for (r, mr) in match_row.iter_mut().enumerate() {
        if let Some(&c) = by_row.row(r).iter().find(|&&c| match_col[c] == NONE) {
            *mr = c;
            match_col[c] = r;
        }
    }
    let mut dist = vec![usize::MAX; n];
    let mut queue = Vec::with_capacity(n);
    let mut next = vec![0usize; n];
    let mut stack: Vec<usize> = Vec::new();
    loop {
        // BFS layers from the free rows.
        queue.clear();
        for r in 0..n {
            if match_row[r] == NONE {
                dist[r] = 0;
                queue.push(r);
            } else {
                dist[r] = usize::MAX;
            }
        }
        let mut found = false;
        let mut head = 0;
        while head < queue.len() {
            let r = queue[head];
            head += 1;
            for &c in by_row.row(r) {
                let r2 = match_col[c];
                if r2 == NONE {
                    found = true;
                } else if dist[r2] == usize::MAX {
                    dist[r2] = dist[r] + 1;
                    queue.push(r2);
                }
            }
        }
        if !found {
            break;
        }
        // Iterative DFS along the layers from every free row.
        next.copy_from_slice(&by_row.start[..n]);
        for root in 0..n {
            if match_row[root] != NONE {
                continue;
            }
            stack.clear();
            stack.push(root);
            while let Some(&r) = stack.last() {
                if next[r] == by_row.start[r + 1] {
                    dist[r] = usize::MAX;
                    stack.pop();
                    continue;
                }
                let c = by_row.idx[next[r]];
                next[r] += 1;
                let r2 = match_col[c];
                if r2 == NONE {
                    // Augment along the stack: each row takes the column
                    // that led to the row above it.
                    let mut col = c;
                    for &s in stack.iter().rev() {
                        let prev = match_row[s];
                        match_row[s] = col;
                        match_col[col] = s;
                        col = prev;
                    }
                    break;
                } else if dist[r2] != usize::MAX && dist[r2] == dist[r] + 1 {
                    stack.push(r2);
                }
            }
        }
    }
    (match_row, match_col)
}

/// The Dulmage–Mendelsohn over- and underdetermined parts of a
/// structurally singular pattern, as an error.
pub(super) fn structural_error(
    by_row: &Csr,
    pattern: &[(usize, usize)],
    n: usize,
    match_row: &[usize],
    match_col: &[usize],
) -> LinearError {
    let by_col = Csr::from_pairs(n, pattern.iter().map(|&(r, c)| (c, r)));
    let mut row_in = vec![false; n];
    let mut col_in = vec![false; n];
    let mut queue = Vec::new();
    // Overdetermined: alternate row → (any edge) column → (matching) row.
    for r in (0..n).filter(|&r| match_row[r] == NONE) {
        row_in[r] = true;
        queue.push(r);
    }
    while let Some(r) = queue.pop() {
        for &c in by_row.row(r) {
            if !col_in[c] {
                col_in[c] = true;
                let r2 = match_col[c];
                if r2 != NONE && !row_in[r2] {
                    row_in[r2] = true;
                    queue.push(r2);
                }
            }
        }
    }
    // Underdetermined: column → (any edge) row → (matching) column.
    let mut col_u = vec![false; n];
    let mut row_u = vec![false; n];
    for c in (0..n).filter(|&c| match_col[c] == NONE) {
        col_u[c] = true;
        queue.push(c);
    }
    while let Some(c) = queue.pop() {
        for &r in by_col.row(c) {
            if !row_u[r] {
                row_u[r] = true;
                let c2 = match_row[r];
                if c2 != NONE && !col_u[c2] {
                    col_u[c2] = true;
                    queue.push(c2);
                }
            }
        }
    }
    LinearError::StructurallySingular {
        rows: (0..n).filter(|&r| row_in[r] || row_u[r]).collect(),
        cols: (0..n).filter(|&c| col_in[c] || col_u[c]).collect(),
    }
}

/// Breadth-first level structure from `root`, in `queue` (BFS order);
/// returns (eccentricity, index in `queue` where the last level starts).
fn bfs_levels(
    g: &Csr,
    root: usize,
    mark: &mut [u32],
    stamp: u32,
    level: &mut [usize],
    queue: &mut Vec<usize>,
) -> (usize, usize) {
    queue.clear();
    queue.push(root);
    mark[root] = stamp;
    level[root] = 0;
    let mut head = 0;
    let mut last_start = 0;
    while head < queue.len() {
        let v = queue[head];
        head += 1;
        for &w in g.row(v) {
            if mark[w] != stamp {
                mark[w] = stamp;
                level[w] = level[v] + 1;
                if level[w] > level[queue[last_start]] {
                    last_start = queue.len();
                }
                queue.push(w);
            }
        }
    }
    (level[queue[last_start]], last_start)
}

/// Reverse Cuthill–McKee ordering: `order[k]` is the node at position `k`.
pub(super) fn rcm(g: &Csr, n: usize) -> Vec<usize> {
    let mut order = Vec::with_capacity(n);
    let mut placed = vec![false; n];
    let mut mark = vec![0u32; n];
    let mut level = vec![0usize; n];
    let mut queue = Vec::new();
    let mut stamp = 0u32;
    let min_degree = |nodes: &[usize]| {
        nodes
            .iter()
            .copied()
            .min_by_key(|&v| (g.degree(v), v))
            .unwrap_or(0)
    };
    for s0 in 0..n {
        if placed[s0] {
            continue;
        }
        // Start at a pseudo-peripheral node of this component (George–Liu).
        stamp = stamp.wrapping_add(1);
        bfs_levels(g, s0, &mut mark, stamp, &mut level, &mut queue);
        let mut root = min_degree(&queue);
        stamp = stamp.wrapping_add(1);
        let (mut ecc, mut last) = bfs_levels(g, root, &mut mark, stamp, &mut level, &mut queue);
        loop {
            let cand = min_degree(&queue[last..]);
            stamp = stamp.wrapping_add(1);
            let (e2, l2) = bfs_levels(g, cand, &mut mark, stamp, &mut level, &mut queue);
            if e2 > ecc {
                root = cand;
                ecc = e2;
                last = l2;
            } else {
                break;
            }
        }
        // Cuthill–McKee from the root: neighbours by ascending degree.
        placed[root] = true;
        let mut head = order.len();
        order.push(root);
        while head < order.len() {
            let v = order[head];
            head += 1;
            let first_new = order.len();
            for &w in g.row(v) {
                if !placed[w] {
                    placed[w] = true;
                    order.push(w);
                }
            }
            order[first_new..].sort_unstable_by_key(|&w| (g.degree(w), w));
        }
    }
    order.reverse();
    order
}

/// Inverse of a permutation.
pub(super) fn inverse(p: &[usize]) -> Vec<usize> {
    let mut inv = vec![0; p.len()];
    for (k, &v) in p.iter().enumerate() {
        inv[v] = k;
    }
    inv
}

/// (lower, upper) bandwidth of the matched matrix under a column ordering.
pub(super) fn band_of(
    pattern: &[(usize, usize)],
    match_row: &[usize],
    pos_of_col: &[usize],
) -> (usize, usize) {
    let mut kl = 0;
    let mut ku = 0;
    for &(r, c) in pattern {
        let (i, j) = (pos_of_col[match_row[r]], pos_of_col[c]);
        if i > j {
            kl = kl.max(i - j);
        } else {
            ku = ku.max(j - i);
        }
    }
    (kl, ku)
}
