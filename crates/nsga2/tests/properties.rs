//! Property tests of the sorting, crowding and hypervolume building blocks.

use mfprc_nsga2::hypervolume;
use mfprc_nsga2::sort::{
    FrontOrder, Truncation, crowding_distances, deap_fronts, dominates, non_dominated_fronts,
    non_dominated_ranks, select,
};
use proptest::prelude::*;

/// Point sets with few distinct values per objective (so ties and duplicates are common),
/// 1 to 5 objectives.
fn point_sets() -> impl Strategy<Value = Vec<Vec<f64>>> {
    (
        1usize..=5,
        0usize..=40,
        prop_oneof![Just(3u32), Just(6), Just(1000)],
    )
        .prop_flat_map(|(m, n, v)| {
            proptest::collection::vec(proptest::collection::vec((0..v).prop_map(f64::from), m), n)
        })
}

/// Like [`point_sets`] but some points get a NaN or infinite coordinate.
fn point_sets_with_invalid() -> impl Strategy<Value = Vec<Vec<f64>>> {
    (point_sets(), proptest::collection::vec(0usize..8, 40)).prop_map(|(mut pts, tags)| {
        for (p, t) in pts.iter_mut().zip(tags) {
            match t {
                0 => p[0] = f64::NAN,
                1 => {
                    let last = p.len() - 1;
                    p[last] = f64::INFINITY;
                }
                2 => p[0] = f64::NEG_INFINITY,
                _ => {}
            }
        }
        pts
    })
}

/// Reference ranks by peeling: rank k = non-dominated among what is left after ranks < k.
fn naive_ranks(points: &[Vec<f64>]) -> Vec<usize> {
    let n = points.len();
    let valid: Vec<bool> = points
        .iter()
        .map(|p| p.iter().all(|x| x.is_finite()))
        .collect();
    let mut rank = vec![usize::MAX; n];
    let mut r = 0;
    while (0..n).any(|i| valid[i] && rank[i] == usize::MAX) {
        let current: Vec<usize> = (0..n)
            .filter(|&i| valid[i] && rank[i] == usize::MAX)
            .filter(|&i| {
                !(0..n)
                    .any(|j| valid[j] && rank[j] == usize::MAX && dominates(&points[j], &points[i]))
            })
            .collect();
        for i in current {
            rank[i] = r;
        }
        r += 1;
    }
    for x in &mut rank {
        if *x == usize::MAX {
            *x = r;
        }
    }
    rank
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn fronts_are_mutually_non_dominated_and_layered(points in point_sets_with_invalid()) {
        let fronts = non_dominated_fronts(&points);
        let n_valid = points.iter().filter(|p| p.iter().all(|x| x.is_finite())).count();
        let valid_fronts = if n_valid < points.len() { fronts.len() - 1 } else { fronts.len() };
        prop_assert_eq!(fronts.iter().map(Vec::len).sum::<usize>(), points.len());
        for (k, front) in fronts.iter().enumerate().take(valid_fronts) {
            // No member of a front dominates another.
            for &a in front {
                for &b in front {
                    prop_assert!(!dominates(&points[a], &points[b]));
                }
            }
            // Every member of front k + 1 is dominated by some member of front k.
            if k > 0 {
                for &b in front {
                    prop_assert!(fronts[k - 1].iter().any(|&a| dominates(&points[a], &points[b])));
                }
            }
            // Within a front, index order.
            prop_assert!(front.windows(2).all(|w| w[0] < w[1]));
        }
        // Invalid points form the last front.
        if valid_fronts < fronts.len() {
            prop_assert_eq!(fronts.last().unwrap().len(), points.len() - n_valid);
        }
    }

    #[test]
    fn ranks_match_naive_peeling(points in point_sets_with_invalid()) {
        prop_assert_eq!(non_dominated_ranks(&points), naive_ranks(&points));
    }

    #[test]
    fn deap_fronts_hold_the_same_members(points in point_sets_with_invalid(), k in 0usize..50) {
        let ranks = non_dominated_ranks(&points);
        let by_index = non_dominated_fronts(&points);
        let deap = deap_fronts(&points, &ranks, k);
        let mut reached = 0;
        for (a, b) in deap.iter().zip(&by_index) {
            let mut a = a.clone();
            a.sort_unstable();
            prop_assert_eq!(&a, b);
            reached += a.len();
        }
        // DEAP stops at the front that reaches k (or when everything is sorted).
        prop_assert!(reached >= k.min(points.len()));
    }

    #[test]
    fn crowding_distance_properties(points in point_sets()) {
        prop_assume!(!points.is_empty());
        let d = crowding_distances(&points);
        let m = points[0].len();
        prop_assert_eq!(d.len(), points.len());
        for &x in &d {
            prop_assert!(x >= 0.0);
        }
        for obj in 0..m {
            // Some point with the smallest and some point with the largest value is infinite.
            let lo = points.iter().map(|p| p[obj]).fold(f64::INFINITY, f64::min);
            let hi = points.iter().map(|p| p[obj]).fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(points.iter().zip(&d).any(|(p, &x)| p[obj] == lo && x.is_infinite()));
            prop_assert!(points.iter().zip(&d).any(|(p, &x)| p[obj] == hi && x.is_infinite()));
        }
        // Finite distances are bounded by 2: each objective adds at most 2 / M... summed (next -
        // prev) over a sorted list telescopes to at most 2 * range.
        for &x in &d {
            prop_assert!(x.is_infinite() || x <= 2.0 + 1e-12);
        }
    }

    #[test]
    fn crowding_matches_formula_for_distinct_values(
        m in 1usize..4,
        raw in proptest::collection::vec(0.0f64..1.0, 3..60),
    ) {
        // Distinct values per objective: one point per chunk of m values.
        let n = raw.len() / m;
        prop_assume!(n >= 3);
        let points: Vec<Vec<f64>> = (0..n).map(|i| raw[i * m..(i + 1) * m].to_vec()).collect();
        for obj in 0..m {
            let mut v: Vec<f64> = points.iter().map(|p| p[obj]).collect();
            v.sort_by(f64::total_cmp);
            prop_assume!(v.windows(2).all(|w| w[0] < w[1]));
        }
        let d = crowding_distances(&points);
        for i in 0..n {
            let mut expected = 0.0;
            for obj in 0..m {
                let x = points[i][obj];
                let lo = points.iter().map(|p| p[obj]).fold(f64::INFINITY, f64::min);
                let hi = points.iter().map(|p| p[obj]).fold(f64::NEG_INFINITY, f64::max);
                if x == lo || x == hi {
                    expected = f64::INFINITY;
                    continue;
                }
                let prev = points.iter().map(|p| p[obj]).filter(|&y| y < x).fold(f64::NEG_INFINITY, f64::max);
                let next = points.iter().map(|p| p[obj]).filter(|&y| y > x).fold(f64::INFINITY, f64::min);
                expected += (next - prev) / (m as f64 * (hi - lo));
            }
            if expected.is_infinite() {
                prop_assert!(d[i].is_infinite());
            } else {
                prop_assert!((d[i] - expected).abs() < 1e-12, "{} vs {}", d[i], expected);
            }
            // Permuting the input permutes the output (no ties here).
        }
        let mut rev = points.clone();
        rev.reverse();
        let dr = crowding_distances(&rev);
        for i in 0..n {
            prop_assert!((d[i] - dr[n - 1 - i]).abs() < 1e-12 || (d[i].is_infinite() && dr[n - 1 - i].is_infinite()));
        }
    }

    #[test]
    fn selection_keeps_better_fronts_whole(points in point_sets_with_invalid(), k in 0usize..45, iterative: bool, deap: bool) {
        let truncation = if iterative { Truncation::IterativeCrowding } else { Truncation::Crowding };
        let order = if deap { FrontOrder::Deap } else { FrontOrder::Index };
        let sel = select(&points, k, truncation, order);
        prop_assert_eq!(sel.len(), k.min(points.len()));
        let mut idx: Vec<usize> = sel.iter().map(|s| s.index).collect();
        idx.sort_unstable();
        idx.dedup();
        prop_assert_eq!(idx.len(), sel.len());
        let ranks = non_dominated_ranks(&points);
        let worst = sel.iter().map(|s| s.rank).max();
        if let Some(worst) = worst {
            for (i, &r) in ranks.iter().enumerate() {
                if r < worst {
                    prop_assert!(idx.binary_search(&i).is_ok(), "a better-ranked point was dropped");
                }
            }
        }
        for s in &sel {
            prop_assert_eq!(s.rank, ranks[s.index]);
        }
    }

    #[test]
    fn hypervolume_is_monotone(points in point_sets(), extra in proptest::collection::vec(0u32..6, 1..6)) {
        prop_assume!(!points.is_empty() && points[0].len() <= 4);
        let m = points[0].len();
        let reference = vec![6.0; m];
        let scaled: Vec<Vec<f64>> = points.iter().map(|p| p.iter().map(|x| x % 6.0).collect()).collect();
        let hv = hypervolume(&scaled, &reference);
        prop_assert!(hv >= 0.0 && hv <= 6f64.powi(m as i32));
        let mut more = scaled.clone();
        more.push(extra.iter().cycle().take(m).map(|&x| f64::from(x)).collect());
        prop_assert!(hypervolume(&more, &reference) >= hv);
        // Dominated points and duplicates add nothing.
        let mut dup = scaled.clone();
        dup.push(scaled[0].iter().map(|x| (x + 1.0).min(5.5)).collect());
        dup.push(scaled[0].clone());
        prop_assert_eq!(hypervolume(&dup, &reference), hv);
    }
}
