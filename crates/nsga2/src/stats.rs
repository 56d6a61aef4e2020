//! Per-generation statistics for monitoring a run.

use serde::{Deserialize, Serialize};

/// Summary of one objective over a population's valid members (population standard
/// deviation, `ddof = 0`, as NumPy's default that DEAP's examples use).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveStats {
    pub min: f64,
    pub mean: f64,
    pub max: f64,
    pub std: f64,
}

impl ObjectiveStats {
    /// Statistics of `values` (`None` when empty).
    pub fn of(values: impl Iterator<Item = f64> + Clone) -> Option<ObjectiveStats> {
        let mut n = 0usize;
        let (mut min, mut max, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for v in values.clone() {
            n += 1;
            min = min.min(v);
            max = max.max(v);
            sum += v;
        }
        if n == 0 {
            return None;
        }
        let mean = sum / n as f64;
        let var = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
        Some(ObjectiveStats {
            min,
            mean,
            max,
            std: var.sqrt(),
        })
    }
}

/// Statistics of one completed generation: the population after survival selection (for
/// generation 0, the evaluated initial population).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// 0 for the initial population.
    pub generation: u32,
    /// Evaluations told so far, this generation's included.
    pub evaluations: u64,
    /// Candidates of this generation reported failed or with a NaN or infinite objective.
    pub failed: usize,
    /// Per objective, in the objectives' own units and directions, over the population's
    /// valid members; empty when no member is valid.
    pub objectives: Vec<ObjectiveStats>,
    /// Valid members of rank 0 in the population.
    pub front_size: usize,
    /// Hypervolume of the population's rank-0 members against the configured reference
    /// point; `None` without one.
    pub hypervolume: Option<f64>,
}
