//! Run configuration: bounds, directions, presets and operator settings.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Box bounds of the decision vector, one `[lower, upper]` interval per gene.
///
/// Valid bounds have the same, non-zero length, are finite and satisfy `lower <= upper`;
/// `lower == upper` fixes a gene (sampling returns `lower`, operators leave it alone).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Bounds {
    /// Validated bounds.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Bounds, ConfigError> {
        let b = Bounds { lower, upper };
        b.validate()?;
        Ok(b)
    }

    /// `n` genes, each in `[lower, upper]`.
    pub fn uniform(n: usize, lower: f64, upper: f64) -> Result<Bounds, ConfigError> {
        Bounds::new(vec![lower; n], vec![upper; n])
    }

    /// Number of genes.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// `true` when there are no genes (never for validated bounds).
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// Checks length, finiteness and order.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.lower.len() != self.upper.len() {
            return Err(ConfigError::BoundsLength {
                lower: self.lower.len(),
                upper: self.upper.len(),
            });
        }
        if self.lower.is_empty() {
            return Err(ConfigError::NoGenes);
        }
        for (index, (&lower, &upper)) in self.lower.iter().zip(&self.upper).enumerate() {
            if !lower.is_finite() || !upper.is_finite() {
                return Err(ConfigError::NonFiniteBound { index });
            }
            if lower > upper {
                return Err(ConfigError::InvertedBound {
                    index,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }

    /// `true` when `genes` has the right length and every gene is within its bounds.
    pub fn contains(&self, genes: &[f64]) -> bool {
        genes.len() == self.len()
            && genes
                .iter()
                .zip(self.lower.iter().zip(&self.upper))
                .all(|(&x, (&lo, &hi))| lo <= x && x <= hi)
    }
}

/// Whether an objective is to be minimised or maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    Minimize,
    Maximize,
}

impl Direction {
    /// The value as a quantity to minimise: `x` or `-x`.
    #[inline]
    pub fn to_min(self, x: f64) -> f64 {
        match self {
            Direction::Minimize => x,
            Direction::Maximize => -x,
        }
    }
}

/// A named set of operator settings, or a custom one.
///
/// * [`Preset::Paper`]: the paper's DEAP setup (as DEAP 1.4.4 runs it), see [`Algorithm::paper`].
/// * [`Preset::Default`]: this crate's stronger default, see [`Algorithm::recommended`].
/// * [`Preset::Custom`]: any [`Algorithm`] (e.g. the paper's loop with uniform crossover).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    Paper,
    Default,
    Custom(Algorithm),
}

impl Preset {
    /// The operator settings this preset stands for.
    pub fn algorithm(&self) -> Algorithm {
        match self {
            Preset::Paper => Algorithm::paper(),
            Preset::Default => Algorithm::recommended(),
            Preset::Custom(a) => a.clone(),
        }
    }
}

/// How parents are picked for each offspring.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mating {
    /// Uniformly at random, as DEAP's `varOr` (`random.sample(population, 2)` for
    /// crossover, `random.choice(population)` for mutation).
    Random,
    /// Binary tournament: of two uniformly drawn parents the lower rank wins, then the larger
    /// crowding distance, then a fair coin.
    Tournament,
}

/// How crossover and mutation combine into one generation's offspring.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variation {
    /// DEAP's `varOr` with `cxpb = crossover_prob`, `mutpb = 1 - crossover_prob`: for each
    /// child draw `r`; `r < crossover_prob`: cross two distinct parents and keep only the
    /// first child; otherwise mutate a copy of one parent. Every child is new.
    Or { crossover_prob: f64 },
    /// Pairs of parents are crossed with probability `crossover_prob` (else copied), both
    /// children are mutated and both are kept (the last pair's second child is dropped when
    /// the offspring count is odd).
    And { crossover_prob: f64 },
}

/// Crossover operator.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Crossover {
    /// Bounded simulated binary crossover exactly as DEAP's `cxSimulatedBinaryBounded`
    /// (Deb's C code): each gene is crossed with probability `gene_prob` (DEAP: 0.5) unless
    /// the parents differ by at most 1e-14, children clamped to the bounds and swapped with
    /// probability one half.
    Sbx { eta: f64, gene_prob: f64 },
    /// DEAP's `cxUniform`: each gene is swapped with probability `swap_prob`.
    Uniform { swap_prob: f64 },
    /// DEAP's `cxBlend` (BLX-alpha), then clamped to the bounds (DEAP does not clamp).
    Blend { alpha: f64 },
}

/// Mutation operator. `gene_prob: None` means `1 / n` for `n` genes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mutation {
    /// Each gene is resampled uniformly within its bounds with probability `gene_prob`
    /// (the paper's mutation).
    Resample { gene_prob: Option<f64> },
    /// Deb's bounded polynomial mutation as DEAP's `mutPolynomialBounded`.
    Polynomial { eta: f64, gene_prob: Option<f64> },
}

/// How the front that does not fit into the next population is cut.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Truncation {
    /// NSGA-II / DEAP `selNSGA2`: sort the front once by descending crowding distance
    /// (stable, so earlier pool members, i.e. parents, win ties) and keep the head.
    Crowding,
    /// Remove the least crowded member one at a time, updating its neighbours' crowding
    /// distances after each removal (normalisation ranges fixed by the whole front; ties:
    /// the latest pool member goes first).
    IterativeCrowding,
    /// Nearest-neighbour pruning (Kukkonen & Deb 2006): remove, one at a time, the member whose
    /// `M` nearest neighbours (objectives normalised by the front's ranges) are closest (by the
    /// product of the distances), keeping every objective's extremes. `O(N^2 M)`.
    NearestNeighbour,
}

/// How members are ordered within a front; it only decides ties (equal crowding distances,
/// equal objective values at a front's ends).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrontOrder {
    /// Pool order: parents first, then offspring, each in id order.
    #[default]
    Index,
    /// The order DEAP 1.4.4's `sortNondominated` produces (see [`crate::sort::deap_fronts`]);
    /// costs up to `O(M N^2)` for large pools.
    Deap,
}

/// The full operator settings of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Algorithm {
    pub mating: Mating,
    pub variation: Variation,
    pub crossover: Crossover,
    pub mutation: Mutation,
    /// Regenerate an offspring whose genes equal (bit for bit) a parent's or an earlier
    /// sibling's, up to `100 * population_size` rejections per generation.
    pub eliminate_duplicates: bool,
    pub truncation: Truncation,
    #[serde(default)]
    pub front_order: FrontOrder,
}

impl Algorithm {
    /// The paper's setup (Appendix B; the paper names no DEAP version) in DEAP 1.4.4 semantics: uniform random mating, `varOr`
    /// with crossover probability 0.7 and mutation probability 0.3, bounded SBX with
    /// `eta = 20` (DEAP's per-gene probability 0.5), uniform resampling of each gene with
    /// probability `1 / n`, no duplicate elimination, `selNSGA2` survival.
    pub fn paper() -> Algorithm {
        Algorithm {
            mating: Mating::Random,
            variation: Variation::Or {
                crossover_prob: 0.7,
            },
            crossover: Crossover::Sbx {
                eta: 20.0,
                gene_prob: 0.5,
            },
            mutation: Mutation::Resample { gene_prob: None },
            eliminate_duplicates: false,
            truncation: Truncation::Crowding,
            front_order: FrontOrder::Deap,
        }
    }

    /// The stronger default (see the crate README for the measurements behind it): binary
    /// tournament on rank then crowding distance for mating, SBX (`eta = 20`, crossover
    /// probability 0.9, per-gene probability 0.5) followed by polynomial mutation (`eta = 5`,
    /// per-gene probability `1 / n`) with both children kept, elimination of duplicate
    /// offspring, and nearest-neighbour pruning of the last front.
    pub fn recommended() -> Algorithm {
        Algorithm {
            mating: Mating::Tournament,
            variation: Variation::And {
                crossover_prob: 0.9,
            },
            crossover: Crossover::Sbx {
                eta: 20.0,
                gene_prob: 0.5,
            },
            mutation: Mutation::Polynomial {
                eta: 5.0,
                gene_prob: None,
            },
            eliminate_duplicates: true,
            truncation: Truncation::NearestNeighbour,
            front_order: FrontOrder::Index,
        }
    }

    /// Checks every probability is in `[0, 1]` and every distribution index is positive.
    pub fn validate(&self) -> Result<(), ConfigError> {
        fn prob(name: &'static str, value: f64) -> Result<(), ConfigError> {
            if (0.0..=1.0).contains(&value) {
                Ok(())
            } else {
                Err(ConfigError::Probability { name, value })
            }
        }
        fn positive(name: &'static str, value: f64) -> Result<(), ConfigError> {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(ConfigError::Parameter { name, value })
            }
        }
        match self.variation {
            Variation::Or { crossover_prob } | Variation::And { crossover_prob } => {
                prob("crossover_prob", crossover_prob)?
            }
        }
        match self.crossover {
            Crossover::Sbx { eta, gene_prob } => {
                positive("sbx eta", eta)?;
                prob("sbx gene_prob", gene_prob)?;
            }
            Crossover::Uniform { swap_prob } => prob("uniform swap_prob", swap_prob)?,
            Crossover::Blend { alpha } => positive("blend alpha", alpha)?,
        }
        match self.mutation {
            Mutation::Resample { gene_prob } => {
                if let Some(p) = gene_prob {
                    prob("mutation gene_prob", p)?;
                }
            }
            Mutation::Polynomial { eta, gene_prob } => {
                positive("polynomial eta", eta)?;
                if let Some(p) = gene_prob {
                    prob("mutation gene_prob", p)?;
                }
            }
        }
        Ok(())
    }
}

impl Default for Algorithm {
    /// [`Algorithm::recommended`].
    fn default() -> Algorithm {
        Algorithm::recommended()
    }
}

/// Everything that defines a run. Serialisable, so a coordinator can store it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EngineConfig {
    pub bounds: Bounds,
    /// One direction per objective; its length is the number of objectives.
    pub directions: Vec<Direction>,
    /// Parents kept per generation (mu) and offspring made per generation (lambda).
    pub population_size: usize,
    /// Generations after the initial population: `population_size * (generations + 1)`
    /// evaluations in all.
    pub generations: u32,
    pub preset: Preset,
    pub seed: u64,
    /// Reference point for the hypervolume in the statistics, in the objectives' own
    /// directions (a maximised objective's reference is a lower bound). `None`: no
    /// hypervolume.
    #[serde(default)]
    pub reference_point: Option<Vec<f64>>,
}

impl EngineConfig {
    /// The paper's run: 64 parents, 64 offspring, 100 generations, [`Preset::Paper`].
    pub fn paper(bounds: Bounds, directions: Vec<Direction>, seed: u64) -> EngineConfig {
        EngineConfig {
            bounds,
            directions,
            population_size: 64,
            generations: 100,
            preset: Preset::Paper,
            seed,
            reference_point: None,
        }
    }

    /// Like [`EngineConfig::paper`] with [`Preset::Default`].
    pub fn recommended(bounds: Bounds, directions: Vec<Direction>, seed: u64) -> EngineConfig {
        EngineConfig {
            preset: Preset::Default,
            ..EngineConfig::paper(bounds, directions, seed)
        }
    }

    /// Sets the population size.
    pub fn with_population_size(mut self, population_size: usize) -> EngineConfig {
        self.population_size = population_size;
        self
    }

    /// Sets the number of generations.
    pub fn with_generations(mut self, generations: u32) -> EngineConfig {
        self.generations = generations;
        self
    }

    /// Sets the preset.
    pub fn with_preset(mut self, preset: Preset) -> EngineConfig {
        self.preset = preset;
        self
    }

    /// Sets the hypervolume reference point.
    pub fn with_reference_point(mut self, reference: Vec<f64>) -> EngineConfig {
        self.reference_point = Some(reference);
        self
    }

    /// Number of objectives.
    pub fn n_objectives(&self) -> usize {
        self.directions.len()
    }

    /// Checks the whole configuration.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.bounds.validate()?;
        if self.directions.is_empty() {
            return Err(ConfigError::NoObjectives);
        }
        if self.population_size < 2 {
            return Err(ConfigError::PopulationSize(self.population_size));
        }
        if let Some(r) = &self.reference_point {
            if r.len() != self.directions.len() {
                return Err(ConfigError::ReferenceLength {
                    expected: self.directions.len(),
                    got: r.len(),
                });
            }
            if r.iter().any(|x| !x.is_finite()) {
                return Err(ConfigError::NonFiniteReference);
            }
        }
        self.preset.algorithm().validate()
    }
}

/// Why a configuration was refused.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ConfigError {
    #[error("lower bounds have {lower} genes but upper bounds have {upper}")]
    BoundsLength { lower: usize, upper: usize },
    #[error("there are no genes")]
    NoGenes,
    #[error("bound of gene {index} is not finite")]
    NonFiniteBound { index: usize },
    #[error("gene {index} has lower bound {lower} above upper bound {upper}")]
    InvertedBound {
        index: usize,
        lower: f64,
        upper: f64,
    },
    #[error("there are no objectives")]
    NoObjectives,
    #[error("population size must be at least 2, got {0}")]
    PopulationSize(usize),
    #[error("reference point has {got} values but there are {expected} objectives")]
    ReferenceLength { expected: usize, got: usize },
    #[error("reference point is not finite")]
    NonFiniteReference,
    #[error("{name} must be a probability in [0, 1], got {value}")]
    Probability { name: &'static str, value: f64 },
    #[error("{name} must be finite and non-negative, got {value}")]
    Parameter { name: &'static str, value: f64 },
}
