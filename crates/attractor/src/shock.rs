//! Minimal critical shock, after Attractors.jl's `minimal_fatal_shock` (Datseris et al. 2023)
//! but on a stated grid instead of a random search: the smallest impulse on one node that
//! moves the closed loop from a trained attractor into another (the paper's Fig. 6 switch as a
//! measured threshold).
//!
//! **The grid** ([`ShockGrid`]): rays `(node, azimuth)`, every node in `nodes` pushed
//! horizontally along `directions` evenly spaced azimuths from `+x` (8: every 45 degrees, the
//! directions of the search that found Fig. 6's push), at closed-loop step `shock_step` from
//! `s_X^I`. Horizontal, because a push into the ground is taken up by the contact and the
//! paper's switch rolls the robot sideways.
//!
//! **The search** ([`ShockSearch`]), level by level, each level one `shock` study
//! (`crate::study_shock`): level 0 pushes every ray with `max_impulse`; a ray that stays on
//! the source attractor there has no threshold up to the maximum and is done. Each of the
//! `bisections` further levels pushes every ray still open with the middle of its bracket
//! `(stays, leaves]`: the largest magnitude seen to stay and the smallest seen to leave. After
//! `b` bisections a bracket is `max_impulse / 2^b` wide; its magnitudes are binary fractions
//! of the maximum, exact in floating point, so the levels' specs (and a resumed search) are
//! the same bits every time.
//!
//! **Leaving** ([`shock_outcome`]): a pushed loop has left when its attractor's features
//! (`crate::catalog::AttractorFeatures`: class, final face, output means and ranges, speed)
//! do not match the unperturbed loop's under the catalogue's tolerance, or when it diverged. A
//! job with no result ends its ray's search (recorded, not guessed). Bisection assumes one
//! crossing along a ray: a ray that leaves at the maximum but returns at some smaller
//! magnitude is bracketed at one of its crossings, not necessarily the smallest.

use serde::{Deserialize, Serialize};

use crate::catalog::{AttractorFeatures, CatalogTolerance};
use crate::closed_loop_result::{ClosedLoopResult, attractor_label};
use crate::closed_loop_spec::Push;
use mfprc_tensegrity::NODE_COUNT;

/// Most bisection levels (a bracket of `max_impulse / 2^40`).
pub const MAX_BISECTIONS: usize = 40;

/// Most azimuths per node.
pub const MAX_DIRECTIONS: usize = 360;

/// The rays and magnitudes of a shock search. Defaults in brackets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShockGrid {
    /// The nodes pushed (all 12).
    pub nodes: Vec<u8>,
    /// Horizontal directions per node, evenly spaced azimuths from `+x` (8).
    pub directions: usize,
    /// The largest impulse, N s (24: twice the 12 N s of the paper-style switch in
    /// docs/studies.md).
    pub max_impulse: f64,
    /// Bisection levels after the first (6: brackets of `max_impulse / 64`, 0.375 N s).
    pub bisections: usize,
    /// The closed-loop step before which the push acts (1000, as the switch of Fig. 6).
    pub shock_step: usize,
}

impl Default for ShockGrid {
    fn default() -> Self {
        ShockGrid {
            nodes: (0..NODE_COUNT as u8).collect(),
            directions: 8,
            max_impulse: 24.0,
            bisections: 6,
            shock_step: 1000,
        }
    }
}

/// A shock grid that cannot be searched; `field` is the grid's field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`{field}` {reason}")]
pub struct ShockError {
    /// The field (`nodes`, `directions`, `max_impulse`, `bisections`, `shock_step`).
    pub field: &'static str,
    /// What is wrong.
    pub reason: String,
}

fn bad(field: &'static str, reason: impl Into<String>) -> ShockError {
    ShockError {
        field,
        reason: reason.into(),
    }
}

impl ShockGrid {
    /// Checks every field against the closed loops' `steps` (the push must come before the
    /// end).
    pub fn validate(&self, steps: usize) -> Result<(), ShockError> {
        if self.nodes.is_empty() {
            return Err(bad("nodes", "must name at least one node"));
        }
        if let Some(n) = self.nodes.iter().find(|&&n| usize::from(n) >= NODE_COUNT) {
            return Err(bad(
                "nodes",
                format!("must be nodes 0..{NODE_COUNT}, got {n}"),
            ));
        }
        let mut sorted = self.nodes.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() != self.nodes.len() {
            return Err(bad("nodes", "names a node twice"));
        }
        if !(1..=MAX_DIRECTIONS).contains(&self.directions) {
            return Err(bad(
                "directions",
                format!("must be in 1..={MAX_DIRECTIONS}, got {}", self.directions),
            ));
        }
        if !(self.max_impulse.is_finite() && self.max_impulse > 0.0 && self.max_impulse <= 1e3) {
            return Err(bad(
                "max_impulse",
                format!("must be in (0, 1000] N s, got {}", self.max_impulse),
            ));
        }
        if self.bisections > MAX_BISECTIONS {
            return Err(bad(
                "bisections",
                format!("must be at most {MAX_BISECTIONS}, got {}", self.bisections),
            ));
        }
        if self.shock_step >= steps {
            return Err(bad(
                "shock_step",
                format!(
                    "must be below the closed loops' steps ({steps}), got {}",
                    self.shock_step
                ),
            ));
        }
        Ok(())
    }

    /// The rays, nodes outer (in `nodes` order), azimuths inner.
    pub fn rays(&self) -> Vec<ShockRay> {
        let mut out = Vec::with_capacity(self.nodes.len() * self.directions);
        for &node in &self.nodes {
            for k in 0..self.directions {
                let azimuth = 360.0 * k as f64 / self.directions as f64;
                let radians = azimuth.to_radians();
                // cos 90 degrees is 6e-17, not 0: keep the grid's axes exact.
                let snap = |x: f64| if x.abs() < 1e-12 { 0.0 } else { x };
                out.push(ShockRay {
                    node,
                    azimuth,
                    direction: [snap(radians.cos()), snap(radians.sin()), 0.0],
                });
            }
        }
        out
    }
}

/// One ray of the grid: a node and a unit horizontal direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShockRay {
    /// The node pushed (0..12).
    pub node: u8,
    /// The direction's azimuth from `+x`, degrees.
    pub azimuth: f64,
    /// The unit direction, world frame.
    pub direction: [f64; 3],
}

/// What one pushed loop did.
#[derive(Clone, Debug, PartialEq)]
pub enum ShockOutcome {
    /// Its attractor matches the unperturbed loop's.
    Stayed,
    /// It reached another attractor (its features, None when it diverged) with this label.
    Left {
        /// The attractor reached (None: the loop diverged).
        features: Option<AttractorFeatures>,
        /// `attractor_label` of the loop.
        label: String,
    },
    /// No result, or one without features to compare (no tail): the ray's search ends.
    Failed,
}

/// Whether `pushed` left the attractor of the unperturbed loop, whose features are `source`
/// (module docs).
pub fn shock_outcome(
    source: &AttractorFeatures,
    pushed: Option<&ClosedLoopResult>,
    tolerance: &CatalogTolerance,
) -> ShockOutcome {
    let Some(r) = pushed else {
        return ShockOutcome::Failed;
    };
    if r.diverged.is_some() {
        return ShockOutcome::Left {
            features: None,
            label: attractor_label(r),
        };
    }
    match AttractorFeatures::of(r) {
        None => ShockOutcome::Failed,
        Some(f) if source.matches(&f, tolerance) => ShockOutcome::Stayed,
        Some(f) => ShockOutcome::Left {
            features: Some(f),
            label: attractor_label(r),
        },
    }
}

/// Where a ray's threshold lies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShockBracket {
    /// The ray.
    pub ray: ShockRay,
    /// The largest magnitude seen to stay on the source attractor, N s (0: none tried).
    pub stays: f64,
    /// The smallest magnitude seen to leave it, N s (None: not even `max_impulse`).
    pub leaves: Option<f64>,
    /// The attractor the push of `leaves` reached (None: it diverged, or nothing left).
    pub destination: Option<AttractorFeatures>,
    /// `attractor_label` of that loop (`diverged` for a divergence).
    pub destination_label: Option<String>,
    /// The level and job of that loop.
    pub destination_job: Option<(usize, u64)>,
    /// A job of this ray had no result: its search stopped there.
    pub failed: bool,
}

impl ShockBracket {
    /// Whether the next level tries this ray.
    fn open(&self) -> bool {
        self.leaves.is_some() && !self.failed
    }
}

/// The search's state between levels (module docs). Rebuilt from the levels' results alone,
/// so a resumed search takes the same path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShockSearch {
    /// The grid.
    pub grid: ShockGrid,
    /// Catalogue tolerance of "the same attractor".
    pub tolerance: CatalogTolerance,
    /// The unperturbed loop's attractor (set by level 0).
    pub source: Option<AttractorFeatures>,
    /// Its `attractor_label`.
    pub source_label: Option<String>,
    /// One bracket per ray, in ray order.
    pub brackets: Vec<ShockBracket>,
    /// Levels recorded so far.
    pub levels: usize,
}

/// A level whose results cannot be read as the search's.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ShockSearchError {
    /// The unperturbed loop has no attractor to leave.
    #[error(
        "the unperturbed closed loop ({0}) has no attractor to leave: no shock can be measured from it"
    )]
    NoSource(String),
    /// The level's results are not one per job.
    #[error("level {level} has {got} results, the search expects {expected}")]
    Count {
        /// The level.
        level: usize,
        /// Results given.
        got: usize,
        /// Jobs of the level.
        expected: usize,
    },
}

impl ShockSearch {
    /// A search of `grid` (validated by the caller) under `tolerance`.
    pub fn new(grid: ShockGrid, tolerance: CatalogTolerance) -> ShockSearch {
        let brackets = grid
            .rays()
            .into_iter()
            .map(|ray| ShockBracket {
                ray,
                stays: 0.0,
                leaves: None,
                destination: None,
                destination_label: None,
                destination_job: None,
                failed: false,
            })
            .collect();
        ShockSearch {
            grid,
            tolerance,
            source: None,
            source_label: None,
            brackets,
            levels: 0,
        }
    }

    /// The next level's tests, `(ray index, magnitude)` in ray order: every ray at the
    /// maximum first, then each open ray at its bracket's middle; empty when the search is
    /// done.
    pub fn tests(&self) -> Vec<(usize, f64)> {
        if self.levels == 0 {
            return (0..self.brackets.len())
                .map(|i| (i, self.grid.max_impulse))
                .collect();
        }
        if self.levels > self.grid.bisections {
            return Vec::new();
        }
        self.brackets
            .iter()
            .enumerate()
            .filter(|(_, b)| b.open())
            .map(|(i, b)| {
                (
                    i,
                    0.5 * (b.stays + b.leaves.unwrap_or(self.grid.max_impulse)),
                )
            })
            .collect()
    }

    /// The push of a test.
    pub fn push(&self, (ray, magnitude): (usize, f64)) -> Push {
        let r = self.brackets[ray].ray;
        Push {
            step: self.grid.shock_step,
            node: r.node,
            impulse: r.direction.map(|d| d * magnitude),
        }
    }

    /// Whether no level is left to run.
    pub fn is_done(&self) -> bool {
        self.tests().is_empty()
    }

    /// Records the level run with `tests` (from [`ShockSearch::tests`]): `results[0]` is its
    /// unperturbed loop (job 0), `results[1 + i]` the loop of `tests[i]`.
    pub fn record(
        &mut self,
        tests: &[(usize, f64)],
        results: &[Option<&ClosedLoopResult>],
    ) -> Result<(), ShockSearchError> {
        let level = self.levels;
        if results.len() != tests.len() + 1 {
            return Err(ShockSearchError::Count {
                level,
                got: results.len(),
                expected: tests.len() + 1,
            });
        }
        if self.source.is_none() {
            let unperturbed = results[0];
            let label = unperturbed.map_or_else(|| "no result".to_string(), attractor_label);
            let features = unperturbed
                .filter(|r| r.diverged.is_none())
                .and_then(AttractorFeatures::of)
                .ok_or_else(|| ShockSearchError::NoSource(label.clone()))?;
            self.source = Some(features);
            self.source_label = Some(label);
        }
        let source = self.source.clone().expect("set above");
        for (i, &(ray, magnitude)) in tests.iter().enumerate() {
            let job = 1 + i as u64;
            let b = &mut self.brackets[ray];
            match shock_outcome(&source, results[1 + i], &self.tolerance) {
                ShockOutcome::Stayed => b.stays = b.stays.max(magnitude),
                ShockOutcome::Left { features, label } => {
                    b.leaves = Some(magnitude);
                    b.destination = features;
                    b.destination_label = Some(label);
                    b.destination_job = Some((level, job));
                }
                ShockOutcome::Failed => b.failed = true,
            }
        }
        self.levels += 1;
        Ok(())
    }

    /// The ray of the smallest shock seen to leave (an index into `brackets`), ties to the
    /// first ray.
    pub fn minimal(&self) -> Option<usize> {
        self.brackets
            .iter()
            .enumerate()
            .filter(|(_, b)| b.leaves.is_some())
            .min_by(|(_, a), (_, b)| a.leaves.partial_cmp(&b.leaves).expect("finite magnitudes"))
            .map(|(i, _)| i)
    }
}
