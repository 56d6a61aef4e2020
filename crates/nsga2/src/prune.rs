//! Nearest-neighbour pruning of a front (Kukkonen & Deb, "A fast and effective method for
//! pruning of non-dominated solutions in many-objective problems", PPSN 2006).
//!
//! Objectives are normalised by the front's ranges. A member's crowding value is the product
//! of the Euclidean distances to its `k = max(M, 2)` nearest neighbours among the members
//! still kept. Members are removed one at a time, smallest value first (ties: the latest
//! position), and only the members that had the removed one among their neighbours are
//! re-evaluated. The members with the smallest and the largest value of each objective are
//! removed last. The result depends only on the set of kept members at each step, so the
//! grid used to find neighbours for large two- and three-objective fronts gives exactly the
//! brute-force result.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, DefaultHasher};

/// Fronts at least this large (with at most three objectives) find neighbours on a grid.
const GRID_MIN: usize = 256;

/// Each member keeps this many neighbours beyond the `k` it needs, so that most removals
/// only shorten neighbour lists instead of triggering a new search.
const SPARE: usize = 4;

/// Positions (ascending) of the `keep` members of `points` that survive the pruning.
pub(crate) fn nearest_neighbour_keep(points: &[&[f64]], keep: usize) -> Vec<usize> {
    let n = points.len();
    if keep >= n {
        return (0..n).collect();
    }
    let m = points[0].len();
    let grid = n >= GRID_MIN && (2..=3).contains(&m);
    nearest_neighbour_keep_with(points, keep, grid)
}

/// [`nearest_neighbour_keep`] with the neighbour search chosen explicitly (for tests).
pub(crate) fn nearest_neighbour_keep_with(
    points: &[&[f64]],
    keep: usize,
    use_grid: bool,
) -> Vec<usize> {
    let n = points.len();
    if keep >= n {
        return (0..n).collect();
    }
    let m = points[0].len();
    let k = m.max(2).min(n - 1);
    let stride = if m <= 4 { 4 } else { m };
    let mut z = vec![0.0; n * stride];
    let mut protected = vec![false; n];
    for obj in 0..m {
        let (mut lo, mut hi) = (0usize, 0usize);
        for i in 1..n {
            if points[i][obj] < points[lo][obj] {
                lo = i;
            }
            if points[i][obj] > points[hi][obj] {
                hi = i;
            }
        }
        protected[lo] = true;
        protected[hi] = true;
        let (min, range) = (points[lo][obj], points[hi][obj] - points[lo][obj]);
        let scale = if range > 0.0 { 1.0 / range } else { 0.0 };
        for i in 0..n {
            z[i * stride + obj] = (points[i][obj] - min) * scale;
        }
    }
    let pts = Coords { z, stride, dims: m };
    let cap = k + SPARE;
    let mut search = if use_grid {
        Search::Grid(Grid::new(&pts, n))
    } else {
        Search::Brute
    };
    let mut alive = vec![true; n];
    // knn[i]: up to `cap` nearest alive neighbours (squared distance, index), ascending. While
    // it holds at least `k` entries its first `k` are the `k` nearest: members only leave.
    let mut knn: Vec<Vec<(f64, usize)>> = vec![Vec::with_capacity(cap + 1); n];
    match &search {
        Search::Brute => {
            for i in 0..n {
                for j in i + 1..n {
                    let d = pts.dist2(i, j);
                    offer(&mut knn[i], cap, d, j);
                    offer(&mut knn[j], cap, d, i);
                }
            }
        }
        Search::Grid(g) => {
            for (i, list) in knn.iter_mut().enumerate() {
                g.neighbours(&pts, i, cap, list);
            }
        }
    }
    // With the grid, who lists whom (may hold stale entries, checked on use); brute force
    // simply scans every list, which is cheaper for small fronts.
    let mut listed_by: Vec<Vec<usize>> = vec![Vec::new(); if use_grid { n } else { 0 }];
    let mut val = vec![0.0; n];
    for i in 0..n {
        val[i] = value(&knn[i], k);
        if use_grid {
            for &(_, j) in &knn[i] {
                listed_by[j].push(i);
            }
        }
    }
    let mut affected: Vec<usize> = Vec::with_capacity(n);
    // Max-heaps on (smallest value, latest position), lazily invalidated.
    let mut heaps = [BinaryHeap::new(), BinaryHeap::new()];
    for i in 0..n {
        heaps[usize::from(protected[i])].push((Reverse(key(val[i])), i));
    }
    let mut remaining = n;
    while remaining > keep {
        let victim = loop {
            let h = if heaps[0].is_empty() { 1 } else { 0 };
            let (Reverse(kv), i) = heaps[h].pop().expect("a member is left to remove");
            if alive[i] && kv == key(val[i]) {
                break i;
            }
        };
        alive[victim] = false;
        search.remove(&pts, victim);
        remaining -= 1;
        affected.clear();
        if use_grid {
            affected.append(&mut listed_by[victim]);
        } else {
            affected.extend(0..n);
        }
        for &i in &affected {
            if !alive[i] {
                continue;
            }
            let Some(pos) = knn[i].iter().position(|&(_, j)| j == victim) else {
                continue;
            };
            knn[i].remove(pos);
            if knn[i].len() < k && knn[i].len() < remaining - 1 {
                let mut list = std::mem::take(&mut knn[i]);
                search.neighbours(&pts, i, cap, &alive, &mut list);
                if use_grid {
                    for &(_, j) in &list {
                        listed_by[j].push(i);
                    }
                }
                knn[i] = list;
            }
            let v = value(&knn[i], k);
            if key(v) != key(val[i]) {
                val[i] = v;
                heaps[usize::from(protected[i])].push((Reverse(key(v)), i));
            }
        }
    }
    (0..n).filter(|&j| alive[j]).collect()
}

/// Product of the distances to the (at most) `k` nearest neighbours.
fn value(list: &[(f64, usize)], k: usize) -> f64 {
    list.iter().take(k).map(|&(d2, _)| d2.sqrt()).product()
}

/// Order-preserving key of a non-negative, non-NaN `f64`.
fn key(x: f64) -> u64 {
    (x + 0.0).to_bits()
}

/// Normalised objective vectors, padded with zeros to a stride of 4 when `M <= 4` so the
/// distance is a fixed, unrolled sum (the zero terms do not change it).
struct Coords {
    z: Vec<f64>,
    stride: usize,
    dims: usize,
}

impl Coords {
    #[inline]
    fn get(&self, i: usize, obj: usize) -> f64 {
        self.z[i * self.stride + obj]
    }

    /// Squared Euclidean distance, summed in objective order.
    #[inline]
    fn dist2(&self, a: usize, b: usize) -> f64 {
        if self.stride == 4 {
            let x: &[f64; 4] = self.z[a * 4..a * 4 + 4].try_into().expect("stride 4");
            let y: &[f64; 4] = self.z[b * 4..b * 4 + 4].try_into().expect("stride 4");
            let d = [x[0] - y[0], x[1] - y[1], x[2] - y[2], x[3] - y[3]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + d[3] * d[3]
        } else {
            let s = self.stride;
            let mut d = 0.0;
            for obj in 0..s {
                let t = self.z[a * s + obj] - self.z[b * s + obj];
                d += t * t;
            }
            d
        }
    }
}

/// Inserts `(d, j)` into the ascending list of at most `k` nearest neighbours (ties keep the
/// earlier entry).
#[inline]
fn offer(list: &mut Vec<(f64, usize)>, k: usize, d: f64, j: usize) {
    if list.len() == k {
        if d >= list[k - 1].0 {
            return;
        }
        list.pop();
    }
    list.push((d, j));
    let mut p = list.len() - 1;
    while p > 0 && list[p - 1].0 > d {
        list.swap(p - 1, p);
        p -= 1;
    }
}

enum Search {
    Brute,
    Grid(Grid),
}

impl Search {
    fn neighbours(
        &mut self,
        pts: &Coords,
        i: usize,
        k: usize,
        alive: &[bool],
        out: &mut Vec<(f64, usize)>,
    ) {
        out.clear();
        match self {
            Search::Brute => {
                for j in 0..alive.len() {
                    if j != i && alive[j] {
                        offer(out, k, pts.dist2(i, j), j);
                    }
                }
            }
            Search::Grid(g) => g.neighbours(pts, i, k, out),
        }
    }

    fn remove(&mut self, pts: &Coords, i: usize) {
        if let Search::Grid(g) = self {
            g.remove(pts, i);
        }
    }
}

/// A uniform grid over the normalised unit cube, sized for a few members per occupied cell of
/// an `(M - 1)`-dimensional front; only occupied cells are stored.
struct Grid {
    side: f64,
    cells_per_dim: i64,
    /// Fixed-key hasher (no OS randomness); cells are only looked up, never iterated.
    cells: HashMap<u64, Vec<usize>, BuildHasherDefault<DefaultHasher>>,
}

impl Grid {
    fn new(pts: &Coords, n: usize) -> Grid {
        let m = pts.dims;
        let per_dim =
            ((n as f64 / 3.0).powf(1.0 / (m as f64 - 1.0)).ceil() as i64).clamp(1, 1 << 20);
        let mut g = Grid {
            side: 1.0 / per_dim as f64,
            cells_per_dim: per_dim,
            cells: HashMap::default(),
        };
        for i in 0..n {
            let c = g.cell_of(pts, i);
            g.cells.entry(g.pack(&c)).or_default().push(i);
        }
        g
    }

    fn cell_of(&self, pts: &Coords, i: usize) -> [i64; 3] {
        let mut c = [0i64; 3];
        for (obj, cell) in c.iter_mut().enumerate().take(pts.dims) {
            *cell = ((pts.get(i, obj) / self.side) as i64).clamp(0, self.cells_per_dim - 1);
        }
        c
    }

    fn pack(&self, c: &[i64; 3]) -> u64 {
        (c[0] as u64) | ((c[1] as u64) << 21) | ((c[2] as u64) << 42)
    }

    fn remove(&mut self, pts: &Coords, i: usize) {
        let key = self.pack(&self.cell_of(pts, i));
        if let Some(v) = self.cells.get_mut(&key) {
            if let Some(pos) = v.iter().position(|&j| j == i) {
                v.swap_remove(pos);
            }
            if v.is_empty() {
                self.cells.remove(&key);
            }
        }
    }

    /// Visits rings of cells around `i`'s cell until the `k`-th neighbour found is provably
    /// the `k`-th nearest: after ring `r`, every member closer than `r * side` was seen.
    fn neighbours(&self, pts: &Coords, i: usize, k: usize, out: &mut Vec<(f64, usize)>) {
        let m = pts.dims;
        let c = self.cell_of(pts, i);
        let max_r = self.cells_per_dim;
        let mut r = 0i64;
        loop {
            self.visit_ring(&c, m, r, &mut |j| {
                if j != i {
                    offer(out, k, pts.dist2(i, j), j);
                }
            });
            let reach = r as f64 * self.side;
            if out.len() == k && out[k - 1].0 <= reach * reach {
                return;
            }
            if r >= max_r {
                return;
            }
            r += 1;
        }
    }

    fn visit_ring(&self, c: &[i64; 3], m: usize, r: i64, f: &mut dyn FnMut(usize)) {
        let n = self.cells_per_dim;
        let range = |x: i64| (x - r).max(0)..=(x + r).min(n - 1);
        let mut visit = |cell: [i64; 3]| {
            if let Some(v) = self.cells.get(&self.pack(&cell)) {
                for &j in v {
                    f(j);
                }
            }
        };
        if m == 2 {
            if r == 0 {
                visit([c[0], c[1], 0]);
                return;
            }
            // The ring's perimeter: two full rows, then two columns without their corners.
            for y in [c[1] - r, c[1] + r] {
                if (0..n).contains(&y) {
                    for x in range(c[0]) {
                        visit([x, y, 0]);
                    }
                }
            }
            for x in [c[0] - r, c[0] + r] {
                if (0..n).contains(&x) {
                    for y in (c[1] - r + 1).max(0)..=(c[1] + r - 1).min(n - 1) {
                        visit([x, y, 0]);
                    }
                }
            }
        } else {
            for x in range(c[0]) {
                for y in range(c[1]) {
                    let edge = (x - c[0]).abs() == r || (y - c[1]).abs() == r;
                    if edge {
                        for w in range(c[2]) {
                            visit([x, y, w]);
                        }
                    } else {
                        for w in [c[2] - r, c[2] + r] {
                            if (0..n).contains(&w) {
                                visit([x, y, w]);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn grid_and_brute_force_agree() {
        let mut rng = Rng::seed_from_u64(17);
        for case in 0..40 {
            let m = 2 + case % 2;
            let n = 50 + rng.index(400);
            let pts: Vec<Vec<f64>> = (0..n)
                .map(|_| {
                    // Points near a simplex, with duplicates and coarse values now and then.
                    let mut p: Vec<f64> = (0..m).map(|_| rng.next_f64()).collect();
                    let s: f64 = p.iter().sum();
                    for x in &mut p {
                        *x /= s;
                        if case % 5 == 0 {
                            *x = (*x * 8.0).round();
                        }
                    }
                    p
                })
                .collect();
            let refs: Vec<&[f64]> = pts.iter().map(|p| p.as_slice()).collect();
            let keep = 1 + rng.index(n - 1);
            assert_eq!(
                nearest_neighbour_keep_with(&refs, keep, true),
                nearest_neighbour_keep_with(&refs, keep, false),
                "case {case}"
            );
        }
    }

    #[test]
    fn extremes_survive_and_duplicates_go_first() {
        let pts = [[0.0, 1.0], [0.5, 0.5], [0.5, 0.5], [0.25, 0.75], [1.0, 0.0]];
        let refs: Vec<&[f64]> = pts.iter().map(|p| p.as_slice()).collect();
        assert_eq!(nearest_neighbour_keep(&refs, 4), vec![0, 1, 3, 4]);
        assert_eq!(nearest_neighbour_keep(&refs, 2), vec![0, 4]);
    }
}
