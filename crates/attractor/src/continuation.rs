//! A `continuation` study's attractors as branches across its parameter (after Attractors.jl's
//! `global_continuation` with basin-overlap matching, Datseris et al. 2023), and its
//! hysteresis: where the sweeps up and down from the same trained state disagree.
//!
//! **At each value** the loops are grouped into distinct attractors: a loop joins the first
//! group whose representative (its first loop) has the same final face and output means,
//! ranges and speed within [`CONTINUATION_TOLERANCE`]; a diverged loop joins the value's
//! `diverged` group. Unlike the catalogue (`crate::catalog`) the class is not compared: one
//! crawl is `A`, `periodic` or `other` as its errors cross the classifier's threshold (Table
//! 1's face-3 crawl is all three at 375 N/m), and its speed over a 1 000-step window varies by
//! 0.05 m/s with the phase it ends at, hence the looser speed. A group's basin fraction is its
//! share of the value's draws, with the 95 % Wilson interval.
//!
//! **Between consecutive values** a group continues a group at the value before only if the
//! two are near: the same final face (or both diverged), and output means, ranges and speed
//! within [`NEAR`] tolerances of each other (the class may change on the way, as an orbit
//! crosses the classifier's thresholds; a jump, such as an orbit born with a finite amplitude
//! where a fixed point was, ends one branch and starts another). Of the near groups it
//! continues the one that shares the most starts with it: the same draw `i`, the same trained
//! state, or the same chain (whose loop at one value starts from its loop at the other); ties
//! go to the nearer, then the first. A group with no near group before it is **born**. Of the
//! groups continuing one group, the one sharing most starts keeps its branch and each other one
//! starts a branch **split** from it; a branch nothing continues **ends** there. So the value
//! step must be small enough for a branch to move less than [`NEAR`] tolerances per step.
//!
//! **Hysteresis**: a value where the up and the down chain from the same trained state sit on
//! different branches more than [`NEAR`] tolerances apart has two attractors reachable by
//! following one of them: a bistable window. (Near branches are not counted: the windowed
//! features of an irregular attractor fragment it into many near branches.)

use mfprc_reservoir::TargetId;
use serde::{Deserialize, Serialize};

use crate::catalog::{AttractorFeatures, CatalogTolerance};
use crate::closed_loop_result::{ClosedLoopResult, attractor_label};
use crate::study::StudySpec;
use crate::study_continuation::{CHAINS, Direction};
use crate::study_stability::wilson_interval;

/// Where a loop of a continuation study started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ContinuationStart {
    /// Chain `index` of [`CHAINS`], at this value from its loop at the value before.
    Chain {
        /// Position in [`CHAINS`].
        index: usize,
    },
    /// `s_A^I` or `s_B^I` with the value set.
    Trained {
        /// Which.
        target: TargetId,
    },
    /// Draw `index` of the stability sampler.
    Draw {
        /// The draw.
        index: usize,
    },
}

impl ContinuationStart {
    /// `up from s_B^I`, `s_A^I`, `draw 3`.
    pub fn describe(self) -> String {
        match self {
            ContinuationStart::Chain { index } => {
                let (target, direction) = CHAINS[index];
                format!("{} from s_{target}^I", direction.as_str())
            }
            ContinuationStart::Trained { target } => format!("s_{target}^I"),
            ContinuationStart::Draw { index } => format!("draw {index}"),
        }
    }
}

/// One loop of a continuation study at one value.
#[derive(Clone, Debug, PartialEq)]
pub struct ContinuationLoop<'a> {
    /// Index of the value.
    pub value: usize,
    /// Where it started.
    pub start: ContinuationStart,
    /// Its result (None: the job failed, or its chain ended before this value).
    pub result: Option<&'a ClosedLoopResult>,
}

/// The loops of a continuation study's results (`results[i]`: job `i`'s, None when it has
/// none), in job order, each chain expanded to one loop per value.
pub fn continuation_loops<'a>(
    spec: &StudySpec,
    results: &[Option<&'a ClosedLoopResult>],
) -> Vec<ContinuationLoop<'a>> {
    let n = spec.sweep_values().len();
    let mut out = Vec::new();
    for (index, (_, direction)) in CHAINS.iter().enumerate() {
        let head = results.get(index).copied().flatten();
        for k in 0..n {
            let value = match direction {
                Direction::Up => k,
                Direction::Down => n - 1 - k,
            };
            let result = head.and_then(|r| {
                if k == 0 {
                    Some(r)
                } else {
                    r.continued.get(k - 1)
                }
            });
            out.push(ContinuationLoop {
                value,
                start: ContinuationStart::Chain { index },
                result,
            });
        }
    }
    let per_value = 2 + spec.samples;
    for value in 0..n {
        for k in 0..per_value {
            let start = match k {
                0 => ContinuationStart::Trained {
                    target: TargetId::A,
                },
                1 => ContinuationStart::Trained {
                    target: TargetId::B,
                },
                i => ContinuationStart::Draw { index: i - 2 },
            };
            let job = CHAINS.len() + value * per_value + k;
            out.push(ContinuationLoop {
                value,
                start,
                result: results.get(job).copied().flatten(),
            });
        }
    }
    out
}

/// One distinct attractor at one value, on its branch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BranchPoint {
    /// The branch, 1 onwards.
    pub branch: usize,
    /// Index of the value.
    pub value_index: usize,
    /// The value.
    pub value: f64,
    /// Its representative's `attractor_label` (a branch may change class along the way).
    pub label: String,
    /// Its representative's features (None: the `diverged` group).
    pub features: Option<AttractorFeatures>,
    /// Draws that reached it.
    pub draws: usize,
    /// `draws` over the value's draws (0 without draws).
    pub fraction: f64,
    /// The 95 % Wilson interval of `fraction`.
    pub low: f64,
    /// See `low`.
    pub high: f64,
    /// Every start that reached it.
    pub starts: Vec<ContinuationStart>,
}

/// A branch: born at one value, continued through consecutive values, ended at one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// Its number, 1 onwards, in order of birth (then of first start at that value).
    pub id: usize,
    /// The branch it split from (None: born on its own, or at the first value).
    pub parent: Option<usize>,
    /// First and last value index.
    pub first: usize,
    /// See `first`.
    pub last: usize,
    /// The label at its first value.
    pub label: String,
}

/// A range of values where the up and down chains from one trained state disagree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HysteresisWindow {
    /// The trained state both chains start from.
    pub target: TargetId,
    /// The first and last value of the window.
    pub values: [f64; 2],
    /// Branch and label of the up chain at the window's first value.
    pub up: (usize, String),
    /// Branch and label of the down chain there.
    pub down: (usize, String),
}

/// A continuation study's branches (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Continued {
    /// The parameter's values.
    pub values: Vec<f64>,
    /// Draws per value.
    pub samples: usize,
    /// The branches, by id.
    pub branches: Vec<Branch>,
    /// Every branch at every value, by value then branch.
    pub points: Vec<BranchPoint>,
    /// Each chain's branch at each value index (None: no result there), chains in
    /// [`CHAINS`] order.
    pub chains: Vec<Vec<Option<usize>>>,
    /// The bistable windows the chains show.
    pub hysteresis: Vec<HysteresisWindow>,
}

/// How far a branch may move between consecutive values, in tolerances of each feature.
pub const NEAR: f64 = 3.0;

/// The tolerances of a continuation's groups (module docs): the catalogue's, with speed to
/// 0.05 m/s.
pub const CONTINUATION_TOLERANCE: CatalogTolerance = CatalogTolerance {
    mean: 0.05,
    range: 0.1,
    speed: 0.05,
};

/// How far apart two groups' features are, in tolerances (infinite across faces, and between
/// a diverged group and any other); the class is not compared (module docs).
fn distance(
    a: &Option<AttractorFeatures>,
    b: &Option<AttractorFeatures>,
    t: &CatalogTolerance,
) -> f64 {
    match (a, b) {
        (None, None) => 0.0,
        (Some(a), Some(b)) if a.face == b.face => {
            let mut d: f64 = ((a.speed - b.speed) / t.speed).abs();
            for i in 0..2 {
                d = d.max(((a.mean[i] - b.mean[i]) / t.mean).abs());
                for e in 0..2 {
                    d = d.max(((a.range[i][e] - b.range[i][e]) / t.range).abs());
                }
            }
            d
        }
        _ => f64::INFINITY,
    }
}

/// A group of loops at one value.
struct Group {
    features: Option<AttractorFeatures>,
    label: String,
    starts: Vec<ContinuationStart>,
}

/// The branches of a continuation study (module docs) from its loops
/// ([`continuation_loops`]).
pub fn continuation_branches(
    spec: &StudySpec,
    loops: &[ContinuationLoop<'_>],
    tolerance: &CatalogTolerance,
) -> Continued {
    let values = spec.sweep_values();
    let n = values.len();
    // The groups at each value, in order of first start.
    let mut groups: Vec<Vec<Group>> = (0..n).map(|_| Vec::new()).collect();
    for l in loops {
        let Some(r) = l.result else { continue };
        let features = AttractorFeatures::of(r);
        let at = &mut groups[l.value];
        let found = match &features {
            None => at.iter().position(|g| g.features.is_none()),
            Some(_) => at.iter().position(|g| {
                g.features.is_some() && distance(&g.features, &features, tolerance) <= 1.0
            }),
        };
        match found {
            Some(i) => at[i].starts.push(l.start),
            None => at.push(Group {
                features,
                label: attractor_label(r),
                starts: vec![l.start],
            }),
        }
    }
    let mut branches: Vec<Branch> = Vec::new();
    // The branch of each group at the previous value.
    let mut previous: Vec<usize> = Vec::new();
    let mut points = Vec::new();
    for (j, at) in groups.iter().enumerate() {
        let mut ids = vec![0; at.len()];
        if j == 0 || groups[j - 1].is_empty() {
            for id in &mut ids {
                *id = new_branch(&mut branches, None, j);
            }
        } else {
            let before = &groups[j - 1];
            // Each group's predecessor and the starts they share.
            let links: Vec<Option<(usize, usize)>> = at
                .iter()
                .map(|g| predecessor(g, before, tolerance))
                .collect();
            let mut order: Vec<usize> = (0..at.len()).collect();
            // The successor sharing most starts first, then in group order.
            order.sort_by_key(|&i| (std::cmp::Reverse(links[i].map_or(0, |l| l.1)), i));
            let mut continued = vec![false; before.len()];
            let mut born: Vec<(usize, Option<usize>)> = Vec::new();
            for &i in &order {
                match links[i] {
                    Some((a, _)) if !continued[a] => {
                        continued[a] = true;
                        ids[i] = previous[a];
                    }
                    Some((a, _)) => born.push((i, Some(previous[a]))),
                    None => born.push((i, None)),
                }
            }
            born.sort_unstable();
            for (i, parent) in born {
                ids[i] = new_branch(&mut branches, parent, j);
            }
        }
        for (g, &id) in at.iter().zip(&ids) {
            branches[id - 1].last = j;
            let draws = g
                .starts
                .iter()
                .filter(|s| matches!(s, ContinuationStart::Draw { .. }))
                .count();
            let (low, high) = wilson_interval(draws, spec.samples);
            points.push(BranchPoint {
                branch: id,
                value_index: j,
                value: values[j],
                label: g.label.clone(),
                features: g.features.clone(),
                draws,
                fraction: if spec.samples == 0 {
                    0.0
                } else {
                    draws as f64 / spec.samples as f64
                },
                low,
                high,
                starts: g.starts.clone(),
            });
        }
        previous = ids;
    }
    for b in &mut branches {
        b.label = points
            .iter()
            .find(|p| p.branch == b.id)
            .map(|p| p.label.clone())
            .unwrap_or_default();
    }
    points.sort_by_key(|p| (p.value_index, p.branch));
    let chains: Vec<Vec<Option<usize>>> = (0..CHAINS.len())
        .map(|index| {
            (0..n)
                .map(|j| {
                    points
                        .iter()
                        .find(|p| {
                            p.value_index == j
                                && p.starts.contains(&ContinuationStart::Chain { index })
                        })
                        .map(|p| p.branch)
                })
                .collect()
        })
        .collect();
    let hysteresis = hysteresis_windows(&values, &chains, &points, tolerance);
    Continued {
        values,
        samples: spec.samples,
        branches,
        points,
        chains,
        hysteresis,
    }
}

fn new_branch(branches: &mut Vec<Branch>, parent: Option<usize>, at: usize) -> usize {
    let id = branches.len() + 1;
    branches.push(Branch {
        id,
        parent,
        first: at,
        last: at,
        label: String::new(),
    });
    id
}

/// The group at the value before that `g` continues, and how many starts they share (None:
/// none is near, `g` is born).
fn predecessor(
    g: &Group,
    before: &[Group],
    tolerance: &CatalogTolerance,
) -> Option<(usize, usize)> {
    let shared = |b: &Group| g.starts.iter().filter(|s| b.starts.contains(s)).count();
    before
        .iter()
        .enumerate()
        .map(|(i, b)| (i, shared(b), distance(&g.features, &b.features, tolerance)))
        .filter(|&(_, _, d)| d <= NEAR)
        .max_by(|x, y| x.1.cmp(&y.1).then(y.2.total_cmp(&x.2)).then(y.0.cmp(&x.0)))
        .map(|(i, n, _)| (i, n))
}

/// The windows where the up and down chains from one trained state are on different branches.
fn hysteresis_windows(
    values: &[f64],
    chains: &[Vec<Option<usize>>],
    points: &[BranchPoint],
    tolerance: &CatalogTolerance,
) -> Vec<HysteresisWindow> {
    let point = |j: usize, id: usize| points.iter().find(|p| p.value_index == j && p.branch == id);
    let label = |j: usize, id: usize| point(j, id).map(|p| p.label.clone()).unwrap_or_default();
    // Two branches far apart: an irregular attractor's windows fragment it into near branches,
    // which are not two attractors.
    let apart = |j: usize, u: usize, d: usize| match (point(j, u), point(j, d)) {
        (Some(a), Some(b)) => distance(&a.features, &b.features, tolerance) > NEAR,
        _ => false,
    };
    let mut out = Vec::new();
    for target in TargetId::BOTH {
        let chain = |d: Direction| {
            let i = CHAINS
                .iter()
                .position(|&c| c == (target, d))
                .expect("every start goes both ways");
            &chains[i]
        };
        let (up, down) = (chain(Direction::Up), chain(Direction::Down));
        let mut open: Option<HysteresisWindow> = None;
        for j in 0..values.len() {
            let differ = match (up[j], down[j]) {
                (Some(u), Some(d)) => (u != d && apart(j, u, d)).then_some((u, d)),
                _ => None,
            };
            match (differ, &mut open) {
                (Some(_), Some(w)) => w.values[1] = values[j],
                (Some((u, d)), None) => {
                    open = Some(HysteresisWindow {
                        target,
                        values: [values[j], values[j]],
                        up: (u, label(j, u)),
                        down: (d, label(j, d)),
                    })
                }
                (None, _) => out.extend(open.take()),
            }
        }
        out.extend(open);
    }
    out
}
