//! Contact gating: collision-group bits that keep out of rapier's broad and narrow phases the
//! bar-bar pairs and bar-floor pairs that cannot have a contact in the coming physics step.
//!
//! Why: most of the 15 bar pairs of a tensegrity overlap in their bounding boxes all the time
//! (the bars are long and cross each other) but are centimetres apart, and the bars on top are
//! far above the floor. rapier computes a contact manifold for every overlapping pair every
//! step and finds no point within its prediction distance; that bookkeeping was about a third
//! of a physics step (docs/physics.md, "Speed").
//!
//! Invariant (what makes this exact): before every physics step, a pair is gated *on* whenever
//! its surface gap, computed from the very poses rapier's narrow phase reads in that step, is
//! at most the prediction distance plus [`ON_MARGIN`]; rapier creates contact points only at
//! gaps up to the prediction distance. So every contact point rapier would have made is made;
//! a gated-off pair would have had an empty manifold. A pair is gated *off* again only beyond
//! [`OFF_MARGIN`] (hysteresis, so pairs near the threshold do not churn).
//!
//! Checking all 15 bar pairs every physics step would cost about 4 % of a step, so a pair is
//! measured again only when it could have crossed its threshold: the distance between two
//! segments changes by at most the sum of the farthest displacements of their end points (a
//! segment point is a convex combination of the ends, and rigid bars carry their segments with
//! their nodes), so each pair keeps a travel budget, the gap to its threshold, that the bars'
//! node displacements use up. The on/off sequence is exactly that of checking every step.
//!
//! Encoding (rapier's `InteractionGroups`, AND test): bit `k` (0..15) is bar pair `k` of
//! [`BAR_PAIRS`], bit `16 + b` is bar `b`'s floor pair. Bar `b` is a member of all its pair
//! bits and its floor bit; its filter holds the bits of the pairs that are on. The floor is a
//! member of, and filters, all floor bits. Two bars then interact exactly when their pair's
//! bit is on, a bar and the floor exactly when its floor bit is on.

use crate::topology::BAR_COUNT;
use rapier3d::prelude::{Group, InteractionGroups, InteractionTestMode};

/// The 15 bar pairs, in the order of their group bits.
pub(crate) const BAR_PAIRS: [[usize; 2]; 15] = [
    [0, 1],
    [0, 2],
    [0, 3],
    [0, 4],
    [0, 5],
    [1, 2],
    [1, 3],
    [1, 4],
    [1, 5],
    [2, 3],
    [2, 4],
    [2, 5],
    [3, 4],
    [3, 5],
    [4, 5],
];

/// A pair is switched on at a gap of at most prediction distance + this, m. It covers the
/// difference between this module's f64 geometry and parry's f32 geometry (about 1e-6 m)
/// with a wide safety factor.
pub(crate) const ON_MARGIN: f64 = 0.005;

/// A pair is switched off at a gap beyond prediction distance + this, m.
pub(crate) const OFF_MARGIN: f64 = 0.015;

const FLOOR_BITS: u32 = 0b11_1111 << 16;

/// Which pairs are switched on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ContactGate {
    /// Bit `k`: bar pair `k` on; bit `16 + b`: bar `b`'s floor pair on.
    bits: u32,
    /// Whether bar-bar pairs may be switched on at all (`simulation.bar_collisions`).
    bar_collisions: bool,
}

/// The travel budgets that let [`ContactGate::update`] skip pairs that cannot have crossed a
/// threshold; not part of the gate's state (dropping it only costs extra checks).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct GateBudgets {
    /// Node positions at the previous update, if any.
    previous: Option<[[f64; 3]; 2 * BAR_COUNT]>,
    /// Per bar pair: how far the two bars' nodes may still travel before the pair is checked.
    budget: [f64; 15],
}

/// Bar segments (capsule axes without the caps) and what is needed to measure gaps.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GateGeometry {
    /// Capsule radius, m.
    pub radius: f64,
    /// rapier's contact prediction distance, m.
    pub prediction: f64,
}

fn pair_mask(bar: usize) -> u32 {
    BAR_PAIRS
        .iter()
        .enumerate()
        .filter(|(_, p)| p.contains(&bar))
        .fold(0, |m, (k, _)| m | (1 << k))
}

impl ContactGate {
    /// Every pair on: the state of an ungated world.
    pub(crate) fn all_on(bar_collisions: bool) -> ContactGate {
        let pairs = if bar_collisions { (1 << 15) - 1 } else { 0 };
        ContactGate {
            bits: pairs | FLOOR_BITS,
            bar_collisions,
        }
    }

    /// The gate encoded in bar colliders' groups, if they carry this encoding.
    pub(crate) fn decode(
        groups: &[InteractionGroups; BAR_COUNT],
        bar_collisions: bool,
    ) -> Option<ContactGate> {
        let mut bits = 0;
        for (b, g) in groups.iter().enumerate() {
            if g.memberships.bits() != pair_mask(b) | (1 << (16 + b)) {
                return None;
            }
            bits |= g.filter.bits();
        }
        // A pair bit is on only if both bars' filters hold it; they are kept equal.
        Some(ContactGate {
            bits,
            bar_collisions,
        })
    }

    /// Bar `bar`'s collision groups.
    pub(crate) fn bar_groups(&self, bar: usize) -> InteractionGroups {
        let member = pair_mask(bar) | (1 << (16 + bar));
        InteractionGroups::new(
            Group::from_bits_retain(member),
            Group::from_bits_retain(self.bits & member),
            InteractionTestMode::And,
        )
    }

    /// The floor's collision groups (constant).
    pub(crate) fn floor_groups() -> InteractionGroups {
        InteractionGroups::new(
            Group::from_bits_retain(FLOOR_BITS),
            Group::from_bits_retain(FLOOR_BITS),
            InteractionTestMode::And,
        )
    }

    /// Bit `b`: bar `b`'s floor pair is on.
    pub(crate) fn floor_mask(&self) -> u32 {
        (self.bits & FLOOR_BITS) >> 16
    }

    /// Switches pairs for the bars whose nodes are at `nodes` and whose capsule segments are
    /// `segments[b] = [end, end]` (world frame, m); returns a mask of the bars whose groups
    /// changed. `budgets` is scratch kept between calls (module docs).
    pub(crate) fn update(
        &mut self,
        nodes: &[[f64; 3]; 2 * BAR_COUNT],
        segments: &[[[f64; 3]; 2]; BAR_COUNT],
        geometry: &GateGeometry,
        budgets: &mut GateBudgets,
    ) -> u32 {
        let on = geometry.prediction + ON_MARGIN;
        let off = geometry.prediction + OFF_MARGIN;
        let mut next = self.bits;
        // Switches `bit` by `gap`; returns the gap left to the threshold that would switch it.
        let mut switch = |bit: u32, gap: f64| {
            let mut is_on = next & (1 << bit) != 0;
            if !is_on && gap <= on {
                next |= 1 << bit;
                is_on = true;
            } else if is_on && gap > off {
                next &= !(1 << bit);
                is_on = false;
            }
            if is_on { off - gap } else { gap - on }
        };
        for (b, [p, q]) in segments.iter().enumerate() {
            switch(16 + b as u32, p[2].min(q[2]) - geometry.radius);
        }
        if self.bar_collisions {
            let mut travel = [f64::INFINITY; BAR_COUNT];
            if let Some(previous) = &budgets.previous {
                for b in 0..BAR_COUNT {
                    let moved = |n: usize| {
                        let d = [0, 1, 2].map(|a| nodes[n][a] - previous[n][a]);
                        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
                    };
                    travel[b] = moved(2 * b).max(moved(2 * b + 1));
                }
            }
            budgets.previous = Some(*nodes);
            for (k, &[i, j]) in BAR_PAIRS.iter().enumerate() {
                budgets.budget[k] -= travel[i] + travel[j];
                // A NaN budget (non-finite state) is checked, too.
                if budgets.budget[k] < 0.0 || budgets.budget[k].is_nan() {
                    let [p1, q1] = segments[i];
                    let [p2, q2] = segments[j];
                    let gap = segment_distance(p1, q1, p2, q2) - 2.0 * geometry.radius;
                    budgets.budget[k] = switch(k as u32, gap);
                }
            }
        }
        let changed = next ^ self.bits;
        self.bits = next;
        let mut bars = 0;
        for b in 0..BAR_COUNT {
            if changed & (pair_mask(b) | (1 << (16 + b))) != 0 {
                bars |= 1 << b;
            }
        }
        bars
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Distance between the segments p1-q1 and p2-q2 (Ericson, *Real-Time Collision Detection*,
/// 5.1.9), m. The segments have nonzero length.
pub(crate) fn segment_distance(p1: [f64; 3], q1: [f64; 3], p2: [f64; 3], q2: [f64; 3]) -> f64 {
    let d1 = sub(q1, p1);
    let d2 = sub(q2, p2);
    let r = sub(p1, p2);
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    let c = dot(d1, r);
    let b = dot(d1, d2);
    let denom = a * e - b * b;
    // Parallel segments (denom 0): any s works; start from p1's end.
    let mut s = if denom > 1e-12 * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    let x1 = [p1[0] + d1[0] * s, p1[1] + d1[1] * s, p1[2] + d1[2] * s];
    let x2 = [p2[0] + d2[0] * t, p2[1] + d2[1] * t, p2[2] + d2[2] * t];
    let d = sub(x1, x2);
    dot(d, d).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_matches_brute_force() {
        let cases = [
            (
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.5, 1.0, 0.0],
                [0.5, 2.0, 0.0],
            ),
            (
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 0.3, 0.0],
                [1.0, 0.3, 0.0],
            ),
            (
                [0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.2],
            ),
            (
                [0.0, 0.0, 0.0],
                [0.2, 0.0, 0.0],
                [2.0, 0.5, -1.0],
                [3.0, 0.5, 1.0],
            ),
        ];
        for (p1, q1, p2, q2) in cases {
            let mut best = f64::INFINITY;
            let n = 400;
            for i in 0..=n {
                for j in 0..=n {
                    let (s, t) = (i as f64 / n as f64, j as f64 / n as f64);
                    let x1 = [0, 1, 2].map(|a| p1[a] + (q1[a] - p1[a]) * s);
                    let x2 = [0, 1, 2].map(|a| p2[a] + (q2[a] - p2[a]) * t);
                    best = best.min(dot(sub(x1, x2), sub(x1, x2)).sqrt());
                }
            }
            let d = segment_distance(p1, q1, p2, q2);
            assert!(d <= best + 1e-12 && d > best - 1e-3, "{d} vs {best}");
        }
    }

    #[test]
    fn groups_let_exactly_the_pairs_that_are_on_interact() {
        let mut gate = ContactGate::all_on(true);
        gate.bits &= !(1 << 3); // pair [0, 4] off
        gate.bits &= !(1 << (16 + 2)); // bar 2's floor pair off
        for (k, &[i, j]) in BAR_PAIRS.iter().enumerate() {
            let expected = k != 3;
            assert_eq!(
                gate.bar_groups(i).test(gate.bar_groups(j)),
                expected,
                "{i}-{j}"
            );
        }
        for b in 0..BAR_COUNT {
            assert_eq!(gate.bar_groups(b).test(ContactGate::floor_groups()), b != 2);
        }
        let groups = std::array::from_fn(|b| gate.bar_groups(b));
        assert_eq!(ContactGate::decode(&groups, true), Some(gate));
    }

    #[test]
    fn hysteresis_switches_off_far_and_on_near() {
        let geometry = GateGeometry {
            radius: 0.025,
            prediction: 0.02,
        };
        let mut gate = ContactGate::all_on(true);
        // Bars parallel along x, stacked 0.1 m apart, all 0.3 m above the floor except bar 0.
        let mut segments = std::array::from_fn(|b| {
            let y = 0.1 * b as f64;
            [[0.0, y, 0.3], [1.0, y, 0.3]]
        });
        segments[0] = [[0.0, 0.0, 0.03], [1.0, 0.0, 0.03]];
        let mut budgets = GateBudgets::default();
        let mut update = |gate: &mut ContactGate, segments: &[[[f64; 3]; 2]; BAR_COUNT]| {
            // Nodes a little beyond the segment ends, as on the robot.
            let nodes = std::array::from_fn(|n| segments[n / 2][n % 2]);
            gate.update(&nodes, segments, &geometry, &mut budgets)
        };
        let changed = update(&mut gate, &segments);
        assert_eq!(changed, 0b11_1111);
        assert_eq!(gate.bits, 1 << 16, "only bar 0's floor pair stays on");
        // Bar 1 comes within prediction + ON_MARGIN of bar 0 (gap 0.024 m).
        segments[1] = [[0.0, 0.074, 0.03], [1.0, 0.074, 0.03]];
        update(&mut gate, &segments);
        assert_ne!(gate.bits & 1, 0, "pair [0, 1] on");
        assert_ne!(gate.bits & (1 << 17), 0, "bar 1's floor pair on");
        // Gap 0.03 m: inside the hysteresis band, stays on.
        segments[1] = [[0.0, 0.08, 0.03], [1.0, 0.08, 0.03]];
        assert_eq!(update(&mut gate, &segments), 0);
        // Bar 5 jumps onto bar 0 in one update: its budget is used up at once.
        segments[5] = [[0.0, 0.0, 0.075], [1.0, 0.0, 0.075]];
        update(&mut gate, &segments);
        assert_ne!(gate.bits & (1 << 4), 0, "pair [0, 5] on");
        let off = ContactGate::all_on(false);
        assert_eq!(off.bits & ((1 << 15) - 1), 0);
    }
}
