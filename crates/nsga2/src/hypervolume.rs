//! Exact hypervolume (minimisation) relative to a reference point.
//!
//! The hypervolume of a set is the Lebesgue measure of the region that its points dominate
//! and that dominates the reference point. Points that do not strictly dominate the
//! reference point in every objective, and points with a NaN or infinite coordinate,
//! contribute nothing. For maximised objectives negate both points and reference (or use
//! [`hypervolume_with_directions`]).
//!
//! * 1-D: `ref - min`.
//! * 2-D: sort and sweep, `O(N log N)`.
//! * 3-D: the dimension sweep of Beume et al. (2009) with an ordered staircase, `O(N log N)`.
//! * more: slicing along the last objective down to the 3-D case (`O(N^(M-2) log N)`): exact
//!   but only practical for small sets.

use crate::config::Direction;
use std::collections::BTreeMap;

/// Exact hypervolume of `points` (minimisation) relative to `reference`.
///
/// # Panics
/// If a point's length differs from the reference's.
pub fn hypervolume<P: AsRef<[f64]>>(points: &[P], reference: &[f64]) -> f64 {
    let m = reference.len();
    let mut kept: Vec<Vec<f64>> = Vec::with_capacity(points.len());
    for p in points {
        let p = p.as_ref();
        assert_eq!(
            p.len(),
            m,
            "point and reference point have different lengths"
        );
        if p.iter()
            .zip(reference)
            .all(|(&x, &r)| x.is_finite() && x < r)
        {
            kept.push(p.to_vec());
        }
    }
    if kept.is_empty() || m == 0 {
        return 0.0;
    }
    hv_rec(&mut kept, reference)
}

/// [`hypervolume`] for objectives with the given directions (maximised objectives and their
/// reference values are negated first).
///
/// # Panics
/// If lengths differ.
pub fn hypervolume_with_directions<P: AsRef<[f64]>>(
    points: &[P],
    reference: &[f64],
    directions: &[Direction],
) -> f64 {
    assert_eq!(
        reference.len(),
        directions.len(),
        "reference point and directions differ in length"
    );
    let to_min = |p: &[f64]| -> Vec<f64> {
        p.iter()
            .zip(directions)
            .map(|(&x, d)| d.to_min(x))
            .collect()
    };
    let pts: Vec<Vec<f64>> = points.iter().map(|p| to_min(p.as_ref())).collect();
    hypervolume(&pts, &to_min(reference))
}

fn hv_rec(points: &mut [Vec<f64>], r: &[f64]) -> f64 {
    match r.len() {
        1 => r[0] - points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
        2 => hv2(points, r),
        3 => hv3(points, r),
        m => {
            // Slice along the last objective.
            points.sort_by(|a, b| a[m - 1].total_cmp(&b[m - 1]));
            let mut total = 0.0;
            let sub_r = &r[..m - 1];
            let mut prefix: Vec<Vec<f64>> = Vec::with_capacity(points.len());
            for i in 0..points.len() {
                prefix.push(points[i][..m - 1].to_vec());
                let upper = if i + 1 < points.len() {
                    points[i + 1][m - 1]
                } else {
                    r[m - 1]
                };
                let depth = upper - points[i][m - 1];
                if depth > 0.0 {
                    let mut slice = prefix.clone();
                    total += depth * hv_rec(&mut slice, sub_r);
                }
            }
            total
        }
    }
}

fn hv2(points: &mut [Vec<f64>], r: &[f64]) -> f64 {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut area = 0.0;
    let mut best_y = r[1];
    for i in 0..points.len() {
        let y = points[i][1];
        if y < best_y {
            // Strip from this x to the next point's x (or the reference) is covered down to y,
            // but stripes are summed as (next_x - x) * (r_y - min y so far).
            best_y = y;
        }
        let next_x = if i + 1 < points.len() {
            points[i + 1][0]
        } else {
            r[0]
        };
        area += (next_x - points[i][0]) * (r[1] - best_y);
    }
    area
}

/// Ordered key for finite `f64` (used in the staircase map).
#[inline]
fn key(x: f64) -> u64 {
    let bits = (x + 0.0).to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

fn hv3(points: &mut [Vec<f64>], r: &[f64]) -> f64 {
    points.sort_by(|a, b| a[2].total_cmp(&b[2]));
    // Staircase of (x, y): keyed by x ascending, y strictly descending; values (x, y).
    let mut stairs: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
    let mut area = 0.0;
    let mut volume = 0.0;
    for i in 0..points.len() {
        let (px, py) = (points[i][0], points[i][1]);
        let kx = key(px);
        // Height of the staircase just left of / at px: the last point with x <= px.
        let left = stairs.range(..=kx).next_back().map(|(_, &v)| v);
        let dominated = left.is_some_and(|(_, ly)| ly <= py);
        if !dominated {
            // Walk the points with x >= px: those with y >= py are removed.
            let mut h = left.map_or(r[1], |(_, ly)| ly);
            let mut x = px;
            let mut gained = 0.0;
            let mut removed: Vec<u64> = Vec::new();
            let mut right_x = r[0];
            for (&k, &(qx, qy)) in stairs.range(kx..) {
                if qy < py {
                    right_x = qx;
                    break;
                }
                gained += (qx - x) * (h - py);
                x = qx;
                h = qy;
                removed.push(k);
            }
            gained += (right_x - x) * (h - py);
            for k in removed {
                stairs.remove(&k);
            }
            stairs.insert(kx, (px, py));
            area += gained;
        }
        let next_z = if i + 1 < points.len() {
            points[i + 1][2]
        } else {
            r[2]
        };
        volume += area * (next_z - points[i][2]);
    }
    volume
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Monte-Carlo-free brute force: inclusion of grid cells for small integer sets.
    fn grid_hv(points: &[Vec<f64>], r: &[f64]) -> f64 {
        let m = r.len();
        let n_cells = r.iter().map(|&x| x as usize).product::<usize>();
        let mut count = 0;
        for c in 0..n_cells {
            let mut rem = c;
            let mut cell = vec![0.0; m];
            for (j, v) in cell.iter_mut().enumerate() {
                let side = r[j] as usize;
                *v = (rem % side) as f64;
                rem /= side;
            }
            if points
                .iter()
                .any(|p| p.iter().zip(&cell).all(|(&a, &b)| a <= b))
            {
                count += 1;
            }
        }
        count as f64
    }

    #[test]
    fn small_cases() {
        assert_eq!(hypervolume(&[[1.0, 2.0], [2.0, 1.0]], &[3.0, 3.0]), 3.0);
        assert_eq!(hypervolume(&[[1.0, 1.0, 1.0]], &[2.0, 3.0, 4.0]), 6.0);
        assert_eq!(hypervolume(&[[3.0, 1.0]], &[3.0, 3.0]), 0.0);
        assert_eq!(hypervolume(&[[f64::NAN, 1.0]], &[3.0, 3.0]), 0.0);
        assert_eq!(hypervolume::<[f64; 2]>(&[], &[3.0, 3.0]), 0.0);
    }

    #[test]
    fn matches_grid_count() {
        let mut rng = crate::rng::Rng::seed_from_u64(5);
        for m in 2..=5 {
            for _ in 0..40 {
                let n = 1 + rng.index(8);
                let r = vec![6.0; m];
                let pts: Vec<Vec<f64>> = (0..n)
                    .map(|_| (0..m).map(|_| rng.index(6) as f64).collect())
                    .collect();
                assert_eq!(hypervolume(&pts, &r), grid_hv(&pts, &r), "{pts:?}");
            }
        }
    }
}
