//! Non-dominated sorting, crowding distance and NSGA-II survival selection.
//!
//! All functions here take objective vectors to be *minimised* (the engine negates maximised
//! objectives first). A point with a NaN or infinite coordinate is *invalid*: it ranks behind
//! every valid point, in one last front of its own, and never takes part in a comparison, so
//! the sort cannot panic or be corrupted by it.

use std::collections::{BTreeMap, BinaryHeap};

pub use crate::config::{FrontOrder, Truncation};

/// `true` when `a` Pareto-dominates `b` (minimisation): no worse in every objective and
/// better in at least one.
#[inline]
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut better = false;
    for (&x, &y) in a.iter().zip(b) {
        if x > y {
            return false;
        }
        if x < y {
            better = true;
        }
    }
    better
}

/// `true` when every coordinate is finite.
#[inline]
pub fn is_valid(point: &[f64]) -> bool {
    point.iter().all(|x| x.is_finite())
}

/// An order-preserving map from finite `f64` to `u64` (`-0.0` and `0.0` map alike).
#[inline]
fn ord_key(x: f64) -> u64 {
    let bits = (x + 0.0).to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

/// Non-domination rank of every point: 0 for the non-dominated points, `k + 1` for the points
/// dominated only by points of rank `k` or lower. Equal points share a rank. Invalid points
/// get one rank more than the worst valid point.
///
/// Cost: `O(N log N)` for one and two objectives, `O(N log² N)` for three (a staircase per
/// front), and at most `O(M N²)` for more.
pub fn non_dominated_ranks<P: AsRef<[f64]>>(points: &[P]) -> Vec<usize> {
    let n = points.len();
    let mut ranks = vec![usize::MAX; n];
    if n == 0 {
        return ranks;
    }
    let m = points[0].as_ref().len();
    let mut valid: Vec<usize> = Vec::with_capacity(n);
    let mut keys: Vec<u64> = vec![0; n * m];
    for (i, p) in points.iter().enumerate() {
        let p = p.as_ref();
        assert_eq!(
            p.len(),
            m,
            "all points must have the same number of objectives"
        );
        if is_valid(p) {
            valid.push(i);
            for (k, &x) in keys[i * m..(i + 1) * m].iter_mut().zip(p) {
                *k = ord_key(x);
            }
        }
    }
    let row = |i: usize| &keys[i * m..(i + 1) * m];
    // Lexicographic order; equal rows end up adjacent and share the rank of the first.
    valid.sort_unstable_by(|&a, &b| row(a).cmp(row(b)).then(a.cmp(&b)));

    let mut n_fronts = 0usize;
    match m {
        0 => {
            for &i in &valid {
                ranks[i] = 0;
            }
            n_fronts = usize::from(!valid.is_empty());
        }
        1 => {
            let mut prev: Option<usize> = None;
            for &i in &valid {
                match prev {
                    Some(p) if row(p) == row(i) => ranks[i] = ranks[p],
                    _ => {
                        ranks[i] = n_fronts;
                        n_fronts += 1;
                    }
                }
                prev = Some(i);
            }
        }
        2 => {
            // Each front's smallest second objective so far; p (unique, in lexicographic
            // order) is dominated by front k iff that value is <= p's.
            let mut last_y: Vec<u64> = Vec::new();
            let mut prev: Option<usize> = None;
            for &i in &valid {
                if let Some(p) = prev
                    && row(p) == row(i)
                {
                    ranks[i] = ranks[p];
                    continue;
                }
                prev = Some(i);
                let y = row(i)[1];
                let r = last_y.partition_point(|&ly| ly <= y);
                if r == last_y.len() {
                    last_y.push(y);
                } else {
                    last_y[r] = y;
                }
                ranks[i] = r;
            }
            n_fronts = last_y.len();
        }
        3 => {
            // Each front keeps the staircase of its members' (f2, f3) minima: keys ascending
            // in f2 with values strictly descending in f3.
            let mut fronts: Vec<BTreeMap<u64, u64>> = Vec::new();
            let dominated = |front: &BTreeMap<u64, u64>, y: u64, z: u64| {
                front
                    .range(..=y)
                    .next_back()
                    .is_some_and(|(_, &fz)| fz <= z)
            };
            let mut prev: Option<usize> = None;
            let mut removed: Vec<u64> = Vec::new();
            for &i in &valid {
                if let Some(p) = prev
                    && row(p) == row(i)
                {
                    ranks[i] = ranks[p];
                    continue;
                }
                prev = Some(i);
                let (y, z) = (row(i)[1], row(i)[2]);
                let r = fronts.partition_point(|f| dominated(f, y, z));
                if r == fronts.len() {
                    fronts.push(BTreeMap::new());
                }
                let front = &mut fronts[r];
                removed.clear();
                removed.extend(
                    front
                        .range(y..)
                        .take_while(|&(_, &fz)| fz >= z)
                        .map(|(&fy, _)| fy),
                );
                for fy in &removed {
                    front.remove(fy);
                }
                front.insert(y, z);
                ranks[i] = r;
            }
            n_fronts = fronts.len();
        }
        _ => {
            let mut fronts: Vec<Vec<usize>> = Vec::new();
            let mut prev: Option<usize> = None;
            for &i in &valid {
                if let Some(p) = prev
                    && row(p) == row(i)
                {
                    ranks[i] = ranks[p];
                    continue;
                }
                prev = Some(i);
                let pi = &row(i)[1..];
                let r = fronts.partition_point(|f| {
                    f.iter()
                        .any(|&e| row(e)[1..].iter().zip(pi).all(|(a, b)| a <= b))
                });
                if r == fronts.len() {
                    fronts.push(Vec::new());
                }
                fronts[r].push(i);
                ranks[i] = r;
            }
            n_fronts = fronts.len();
        }
    }
    for r in &mut ranks {
        if *r == usize::MAX {
            *r = n_fronts;
        }
    }
    ranks
}

/// The fronts as lists of indices, best first, each in ascending index order (so with a pool
/// of parents followed by offspring, parents come first within a front). Invalid points
/// form the last front.
pub fn non_dominated_fronts<P: AsRef<[f64]>>(points: &[P]) -> Vec<Vec<usize>> {
    fronts_from_ranks(&non_dominated_ranks(points))
}

fn fronts_from_ranks(ranks: &[usize]) -> Vec<Vec<usize>> {
    let n_fronts = ranks.iter().map(|&r| r + 1).max().unwrap_or(0);
    let mut fronts = vec![Vec::new(); n_fronts];
    for (i, &r) in ranks.iter().enumerate() {
        fronts[r].push(i);
    }
    fronts
}

/// The fronts in the order DEAP 1.4.4's `sortNondominated` builds them, up to the front that
/// brings the count to `k` (invalid points, if reached, last in index order).
///
/// DEAP groups individuals with equal fitness; the groups ("fits") are numbered by first
/// appearance in the pool. Front 0 lists its fits in that order. Front `k + 1` lists a fit
/// when the last of its dominators in front `k` (in front `k`'s order) is processed, and
/// `dominated_fits[p]` is in ascending fit number, so a fit's place is given by
/// (largest front-`k` position of its dominators, fit number). Each fit expands to its
/// individuals in pool order.
pub fn deap_fronts<P: AsRef<[f64]>>(points: &[P], ranks: &[usize], k: usize) -> Vec<Vec<usize>> {
    let n = points.len();
    let row = |i: usize| points[i].as_ref();
    let same = |a: usize, b: usize| row(a).iter().zip(row(b)).all(|(x, y)| x == y);
    let mut invalid = Vec::new();
    let mut order: Vec<usize> = Vec::with_capacity(n);
    for i in 0..n {
        if is_valid(row(i)) {
            order.push(i);
        } else {
            invalid.push(i);
        }
    }
    // Group equal vectors (`-0.0 == 0.0`, as Python): sort by value, then index.
    order.sort_unstable_by(|&a, &b| {
        row(a)
            .iter()
            .zip(row(b))
            .map(|(x, y)| cmp_f64(*x, *y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    // rep[i]: the first index with i's value; a fit is named by its representative.
    let mut rep = vec![usize::MAX; n];
    for w in 0..order.len() {
        let i = order[w];
        rep[i] = if w > 0 && same(order[w - 1], i) {
            rep[order[w - 1]]
        } else {
            i
        };
    }
    // Members of each fit in index order, fits in order of first appearance: sort by
    // (representative, index).
    let mut members: Vec<usize> = order.clone();
    members.sort_unstable_by_key(|&i| (rep[i], i));
    let mut fit_start = vec![usize::MAX; n];
    let mut fit_end = vec![0usize; n];
    for (pos, &i) in members.iter().enumerate() {
        let r = rep[i];
        if fit_start[r] == usize::MAX {
            fit_start[r] = pos;
        }
        fit_end[r] = pos + 1;
    }
    let reps: Vec<usize> = members.iter().copied().filter(|&i| rep[i] == i).collect();
    let n_fronts = reps.iter().map(|&i| ranks[i] + 1).max().unwrap_or(0);
    let mut fits_by_rank: Vec<Vec<usize>> = vec![Vec::new(); n_fronts];
    for &r in &reps {
        fits_by_rank[ranks[r]].push(r);
    }
    let mut fronts: Vec<Vec<usize>> = Vec::new();
    let mut sorted = 0usize;
    let target = k.min(n);
    let mut prev: Vec<usize> = Vec::new();
    for (r, fits) in fits_by_rank.into_iter().enumerate() {
        if r > 0 && sorted >= target {
            break;
        }
        let current = if r == 0 {
            fits
        } else {
            let mut keyed: Vec<(usize, usize)> = fits
                .into_iter()
                .map(|d| {
                    let pos = prev
                        .iter()
                        .rposition(|&p| dominates(row(p), row(d)))
                        .expect("a fit of rank r + 1 has a dominator of rank r");
                    (pos, d)
                })
                .collect();
            keyed.sort_unstable();
            keyed.into_iter().map(|(_, d)| d).collect()
        };
        let front: Vec<usize> = current
            .iter()
            .flat_map(|&f| members[fit_start[f]..fit_end[f]].iter().copied())
            .collect();
        sorted += front.len();
        fronts.push(front);
        prev = current;
    }
    if !invalid.is_empty() && sorted < target {
        fronts.push(invalid);
    }
    fronts
}

fn cmp_f64(a: f64, b: f64) -> std::cmp::Ordering {
    a.partial_cmp(&b).unwrap_or(std::cmp::Ordering::Equal)
}

/// Crowding distances of one front, exactly as DEAP 1.4.4's `assignCrowdingDist`.
///
/// One index permutation is sorted stably by each objective in turn (the sort for objective
/// `i` starts from the order left by objective `i - 1`, as DEAP sorts one list in place);
/// the first and last of each sort get infinity, even when the objective's range is zero;
/// for a non-zero range every interior point adds `(next - prev) / (M * range)`.
/// Values are taken as given (the direction does not matter: distances are symmetric).
pub fn crowding_distances<P: AsRef<[f64]>>(front: &[P]) -> Vec<f64> {
    let mut distances = vec![0.0; front.len()];
    let mut order: Vec<usize> = (0..front.len()).collect();
    crowding_into(front, &mut order, &mut distances, None);
    distances
}

/// Core of [`crowding_distances`]; `sorted` receives each objective's final order when given
/// (flattened, `M` blocks of `front.len()`).
fn crowding_into<P: AsRef<[f64]>>(
    front: &[P],
    order: &mut [usize],
    distances: &mut [f64],
    mut sorted: Option<&mut Vec<usize>>,
) {
    let n = front.len();
    if n == 0 {
        return;
    }
    let m = front[0].as_ref().len();
    let norm_m = m as f64;
    for obj in 0..m {
        let v = |i: usize| front[i].as_ref()[obj];
        order.sort_by(|&a, &b| cmp_f64(v(a), v(b)));
        if let Some(s) = sorted.as_deref_mut() {
            s.extend_from_slice(order);
        }
        distances[order[0]] = f64::INFINITY;
        distances[order[n - 1]] = f64::INFINITY;
        let (lo, hi) = (v(order[0]), v(order[n - 1]));
        if hi == lo {
            continue;
        }
        let norm = norm_m * (hi - lo);
        for w in order.windows(3) {
            distances[w[1]] += (v(w[2]) - v(w[0])) / norm;
        }
    }
}

/// One survivor of [`select`]: its index in the pool, its rank and its crowding distance
/// (computed on its whole front in the pool, as DEAP).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selected {
    pub index: usize,
    pub rank: usize,
    pub crowding: f64,
}

/// NSGA-II survival: keeps `k` of `pool` (minimisation; invalid points last).
///
/// Whole fronts are kept best first while they fit; the front that does not fit is cut as
/// `truncation` says ([`Truncation::Crowding`] is DEAP's `selNSGA2`: stable sort by
/// descending crowding, so ties keep the member earlier in the front's order). `order`
/// says how members are ordered within a front, which decides ties (see [`FrontOrder`]).
/// The survivors come in DEAP's order: the whole fronts before the one that reaches `k` in
/// front order, then that front (even when it fits exactly) in descending crowding
/// (iterative truncation: in front order). Invalid points have crowding 0.
pub fn select<P: AsRef<[f64]>>(
    pool: &[P],
    k: usize,
    truncation: Truncation,
    order: FrontOrder,
) -> Vec<Selected> {
    select_with(pool, pool, k, truncation, order)
}

/// [`select`] ranking on `rank_points` (minimisation) but computing crowding distances on
/// `crowd_points` (the same objectives in their own directions, as DEAP's crowding uses
/// `fitness.values` while dominance uses the weighted values; only ties differ).
///
/// # Panics
/// If the two slices differ in length.
pub fn select_with<P: AsRef<[f64]>, Q: AsRef<[f64]>>(
    rank_points: &[P],
    crowd_points: &[Q],
    k: usize,
    truncation: Truncation,
    order: FrontOrder,
) -> Vec<Selected> {
    assert_eq!(
        rank_points.len(),
        crowd_points.len(),
        "both views of the pool must have the same length"
    );
    let pool = crowd_points;
    let iterative = matches!(
        truncation,
        Truncation::IterativeCrowding | Truncation::NearestNeighbour
    );
    let ranks = non_dominated_ranks(rank_points);
    let fronts = match order {
        FrontOrder::Index => fronts_from_ranks(&ranks),
        FrontOrder::Deap => deap_fronts(rank_points, &ranks, k),
    };
    let mut chosen: Vec<Selected> = Vec::with_capacity(k.min(pool.len()));
    let mut buf_order = Vec::new();
    let mut buf_dist = Vec::new();
    for front in &fronts {
        if chosen.len() >= k {
            break;
        }
        let rank = ranks[front[0]];
        let valid = is_valid(rank_points[front[0]].as_ref());
        buf_dist.clear();
        buf_dist.resize(front.len(), 0.0);
        let points: Vec<&[f64]> = front.iter().map(|&i| pool[i].as_ref()).collect();
        let mut sorted = Vec::new();
        if valid {
            buf_order.clear();
            buf_order.extend(0..front.len());
            crowding_into(
                &points,
                &mut buf_order,
                &mut buf_dist,
                if iterative { Some(&mut sorted) } else { None },
            );
        }
        let need = k - chosen.len();
        // As DEAP, the front that reaches `k` is always sorted by crowding, even if it fits.
        if front.len() < need || (iterative && front.len() == need) {
            chosen.extend(
                front
                    .iter()
                    .zip(&buf_dist)
                    .map(|(&index, &crowding)| Selected {
                        index,
                        rank,
                        crowding,
                    }),
            );
        } else if truncation == Truncation::NearestNeighbour && valid && front.len() > need {
            let keep = crate::prune::nearest_neighbour_keep(&points, need);
            chosen.extend(keep.into_iter().map(|j| Selected {
                index: front[j],
                rank,
                crowding: buf_dist[j],
            }));
        } else if iterative && valid && front.len() > need {
            let keep = iterative_keep(&points, &sorted, &buf_dist, need);
            chosen.extend(keep.into_iter().map(|j| Selected {
                index: front[j],
                rank,
                crowding: buf_dist[j],
            }));
        } else {
            let mut by_crowding: Vec<usize> = (0..front.len()).collect();
            by_crowding.sort_by(|&a, &b| cmp_f64(buf_dist[b], buf_dist[a]));
            chosen.extend(by_crowding[..need].iter().map(|&j| Selected {
                index: front[j],
                rank,
                crowding: buf_dist[j],
            }));
        }
    }
    chosen
}

/// Iterative crowding truncation of one front: returns the kept positions (ascending).
///
/// `sorted` holds each objective's sorted order (from [`crowding_into`]), `initial` the
/// one-shot distances. Each objective's order becomes a doubly linked list; removing a
/// member relinks its neighbours and recomputes their distances with the front's original
/// normalisation. A max-heap on (smallest distance, latest position) with lazy deletion
/// finds the next victim, so the cut costs `O(N M log N)`.
fn iterative_keep(points: &[&[f64]], sorted: &[usize], initial: &[f64], keep: usize) -> Vec<usize> {
    let n = points.len();
    let m = points[0].len();
    let none = usize::MAX;
    // prev/next per (objective, position)
    let mut prev = vec![none; m * n];
    let mut next = vec![none; m * n];
    let mut norm = vec![0.0; m];
    for obj in 0..m {
        let s = &sorted[obj * n..(obj + 1) * n];
        for w in s.windows(2) {
            next[obj * n + w[0]] = w[1];
            prev[obj * n + w[1]] = w[0];
        }
        let range = points[s[n - 1]][obj] - points[s[0]][obj];
        norm[obj] = m as f64 * range;
    }
    let contrib = |prev: &[usize], next: &[usize], obj: usize, j: usize| -> f64 {
        let (p, q) = (prev[obj * n + j], next[obj * n + j]);
        if p == none || q == none {
            f64::INFINITY
        } else if norm[obj] == 0.0 {
            0.0
        } else {
            (points[q][obj] - points[p][obj]) / norm[obj]
        }
    };
    let total = |prev: &[usize], next: &[usize], j: usize| -> f64 {
        let mut d = 0.0;
        for obj in 0..m {
            d += contrib(prev, next, obj, j);
        }
        d
    };
    let mut dist: Vec<f64> = initial.to_vec();
    let mut alive = vec![true; n];
    // (Reverse(distance key), position): pops the smallest distance, latest position first.
    let key = |d: f64| std::cmp::Reverse(ord_key(d));
    let mut heap: BinaryHeap<(std::cmp::Reverse<u64>, usize)> =
        (0..n).map(|j| (key(dist[j]), j)).collect();
    let mut remaining = n;
    while remaining > keep {
        let Some((std::cmp::Reverse(kd), j)) = heap.pop() else {
            break;
        };
        if !alive[j] || kd != ord_key(dist[j]) {
            continue;
        }
        alive[j] = false;
        remaining -= 1;
        let mut touched = [none; 16];
        let mut n_touched = 0;
        let mut extra: Vec<usize> = Vec::new();
        for obj in 0..m {
            let (p, q) = (prev[obj * n + j], next[obj * n + j]);
            if p != none {
                next[obj * n + p] = q;
            }
            if q != none {
                prev[obj * n + q] = p;
            }
            for x in [p, q] {
                if x != none {
                    if n_touched < touched.len() {
                        touched[n_touched] = x;
                        n_touched += 1;
                    } else {
                        extra.push(x);
                    }
                }
            }
        }
        for &x in touched[..n_touched].iter().chain(&extra) {
            let d = total(&prev, &next, x);
            if ord_key(d) != ord_key(dist[x]) {
                dist[x] = d;
                heap.push((key(d), x));
            }
        }
    }
    (0..n).filter(|&j| alive[j]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_two_objectives() {
        let pts = [
            [1.0, 4.0],
            [2.0, 2.0],
            [4.0, 1.0],
            [3.0, 3.0],
            [4.0, 4.0],
            [2.0, 2.0],
        ];
        assert_eq!(non_dominated_ranks(&pts), [0, 0, 0, 1, 2, 0]);
    }

    #[test]
    fn ranks_with_invalid() {
        let pts = [
            [1.0, f64::NAN],
            [2.0, 2.0],
            [f64::INFINITY, 0.0],
            [3.0, 3.0],
        ];
        assert_eq!(non_dominated_ranks(&pts), [2, 0, 2, 1]);
    }

    #[test]
    fn ranks_three_objectives_match_naive() {
        let pts = [
            [1.0, 2.0, 3.0],
            [3.0, 2.0, 1.0],
            [2.0, 2.0, 2.0],
            [2.0, 3.0, 3.0],
            [3.0, 3.0, 3.0],
            [1.0, 2.0, 3.0],
            [0.0, 5.0, 5.0],
        ];
        assert_eq!(non_dominated_ranks(&pts), [0, 0, 0, 1, 2, 0, 0]);
    }

    #[test]
    fn iterative_matches_one_shot_when_removing_one() {
        let pts: Vec<[f64; 2]> = (0..10)
            .map(|i| {
                let x = (i as f64 / 9.0).powi(2);
                [x, 1.0 - x.sqrt()]
            })
            .collect();
        let a = select(&pts, 9, Truncation::Crowding, FrontOrder::Index);
        let b = select(&pts, 9, Truncation::IterativeCrowding, FrontOrder::Index);
        let mut ia: Vec<usize> = a.iter().map(|s| s.index).collect();
        ia.sort();
        let ib: Vec<usize> = b.iter().map(|s| s.index).collect();
        assert_eq!(ia, ib);
    }
}
