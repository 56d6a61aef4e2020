//! The ask/tell engine.

use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, DefaultHasher};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::config::{Algorithm, ConfigError, EngineConfig, Mating, Variation};
use crate::hypervolume::hypervolume_with_directions;
use crate::rng::Rng;
use crate::serde_float;
use crate::sort;
use crate::stats::{GenerationStats, ObjectiveStats};
use crate::variation;

/// Identifier of a candidate: a running counter, unique within a run (the initial population
/// is `0..population_size`, each generation's offspring the next `population_size` numbers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct CandidateId(pub u64);

impl fmt::Display for CandidateId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A decision vector waiting to be evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    pub id: CandidateId,
    pub genes: Vec<f64>,
}

/// The result of evaluating a candidate.
///
/// `Failed`, and objective vectors containing NaN or an infinity, rank behind every finite
/// objective vector (in one last front, crowding distance 0) and are never compared.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Objectives(#[serde(with = "serde_float::vec")] Vec<f64>),
    Failed,
}

impl Outcome {
    /// The objective vector, if the evaluation produced one (it may still be non-finite).
    pub fn objectives(&self) -> Option<&[f64]> {
        match self {
            Outcome::Objectives(v) => Some(v),
            Outcome::Failed => None,
        }
    }

    /// `true` for an objective vector whose values are all finite.
    pub fn is_valid(&self) -> bool {
        self.objectives().is_some_and(sort::is_valid)
    }
}

/// An evaluated member of the population.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    pub id: CandidateId,
    pub genes: Vec<f64>,
    pub outcome: Outcome,
    /// Non-domination rank in the pool it survived from (0 = non-dominated). Invalid members
    /// have one rank more than the worst valid front.
    pub rank: usize,
    /// Crowding distance within its front in that pool (DEAP's definition); 0 for invalid.
    #[serde(with = "serde_float::scalar")]
    pub crowding: f64,
}

impl Individual {
    /// The objective vector if valid (all finite), else `None`.
    pub fn objectives(&self) -> Option<&[f64]> {
        self.outcome.objectives().filter(|v| sort::is_valid(v))
    }

    /// `true` when the outcome is a finite objective vector.
    pub fn is_valid(&self) -> bool {
        self.outcome.is_valid()
    }
}

/// What a successful [`Engine::tell`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TellProgress {
    /// The generation still waits for `remaining` outcomes.
    Waiting { remaining: usize },
    /// Generation `completed` was selected and the next generation's candidates are pending.
    Advanced { completed: u32 },
    /// The last generation was selected; the run is over.
    Finished,
}

impl TellProgress {
    /// `true` when this tell completed a generation (including the last).
    pub fn advanced(&self) -> bool {
        !matches!(self, TellProgress::Waiting { .. })
    }
}

/// Why a [`Engine::tell`] was refused; the engine's state is unchanged.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum TellError {
    #[error("candidate {0} is not pending in the current generation")]
    UnknownId(CandidateId),
    #[error("candidate {0} was already told")]
    AlreadyTold(CandidateId),
    #[error("candidate {id} got {got} objectives, expected {expected}")]
    WrongLength {
        id: CandidateId,
        expected: usize,
        got: usize,
    },
    #[error("the run is finished")]
    Finished,
}

/// Why a deserialised engine state was refused.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum StateError {
    #[error("invalid configuration: {0}")]
    Config(#[from] ConfigError),
    #[error("inconsistent engine state: {0}")]
    Inconsistent(&'static str),
}

/// This generation's untold candidates in id order: `items[start..]`. Removing one moves the
/// shorter side, so telling in (or against) id order costs O(1) per tell.
#[derive(Clone, Debug, Default)]
struct PendingList {
    items: Vec<Candidate>,
    start: usize,
}

impl PendingList {
    fn new(items: Vec<Candidate>) -> PendingList {
        PendingList { items, start: 0 }
    }

    fn as_slice(&self) -> &[Candidate] {
        &self.items[self.start..]
    }

    fn len(&self) -> usize {
        self.items.len() - self.start
    }

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn remove(&mut self, pos: usize) -> Candidate {
        if pos < self.len() / 2 {
            let abs = self.start + pos;
            let placeholder = Candidate {
                id: self.items[abs].id,
                genes: Vec::new(),
            };
            let taken = std::mem::replace(&mut self.items[abs], placeholder);
            self.items[self.start..=abs].rotate_right(1);
            self.start += 1;
            taken
        } else {
            self.items.remove(self.start + pos)
        }
    }
}

impl Serialize for PendingList {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.as_slice().serialize(s)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Told {
    candidate: Candidate,
    outcome: Outcome,
}

/// A seeded, checkpointable NSGA-II run driven by ask/tell.
///
/// The engine never evaluates anything: [`Engine::pending`] lists the current generation's
/// candidates, [`Engine::tell`] takes their outcomes in any order, and when the last one is
/// told the generation is selected (in candidate-id order, so arrival order never matters)
/// and the next generation's candidates are created. The whole state, RNG included,
/// serialises; a restored engine continues bit-identically.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "EngineState")]
pub struct Engine {
    config: EngineConfig,
    rng: Rng,
    generation: u32,
    next_id: u64,
    batch_start: u64,
    evaluations: u64,
    population: Vec<Individual>,
    pending: PendingList,
    told: Vec<Option<Told>>,
    history: Vec<GenerationStats>,
}

/// The serialised form of [`Engine`], checked on the way in.
#[derive(Deserialize)]
struct EngineState {
    config: EngineConfig,
    rng: Rng,
    generation: u32,
    next_id: u64,
    batch_start: u64,
    evaluations: u64,
    population: Vec<Individual>,
    pending: Vec<Candidate>,
    told: Vec<Option<Told>>,
    history: Vec<GenerationStats>,
}

impl TryFrom<EngineState> for Engine {
    type Error = StateError;
    fn try_from(s: EngineState) -> Result<Engine, StateError> {
        use StateError::Inconsistent;
        s.config.validate()?;
        let n = s.config.bounds.len();
        let m = s.config.n_objectives();
        if s.generation > s.config.generations {
            return Err(Inconsistent("generation beyond the configured generations"));
        }
        if s.batch_start + s.told.len() as u64 != s.next_id && !s.told.is_empty() {
            return Err(Inconsistent("batch does not end at the next id"));
        }
        if !s.pending.windows(2).all(|w| w[0].id < w[1].id) {
            return Err(Inconsistent("pending candidates not in id order"));
        }
        let mut n_pending_slots = 0;
        for c in &s.pending {
            let idx = c.id.0.checked_sub(s.batch_start).map(|i| i as usize);
            match idx.and_then(|i| s.told.get(i)) {
                Some(None) => n_pending_slots += 1,
                _ => {
                    return Err(Inconsistent(
                        "pending candidate outside the batch or already told",
                    ));
                }
            }
            if c.genes.len() != n {
                return Err(Inconsistent("candidate with the wrong number of genes"));
            }
        }
        if n_pending_slots != s.told.iter().filter(|t| t.is_none()).count() {
            return Err(Inconsistent("a batch slot is neither pending nor told"));
        }
        for t in s.told.iter().flatten() {
            if t.candidate.genes.len() != n || t.outcome.objectives().is_some_and(|o| o.len() != m)
            {
                return Err(Inconsistent("told candidate with wrong lengths"));
            }
        }
        for ind in &s.population {
            if ind.genes.len() != n || ind.outcome.objectives().is_some_and(|o| o.len() != m) {
                return Err(Inconsistent("population member with wrong lengths"));
            }
        }
        if s.generation > 0 && s.population.len() != s.config.population_size {
            return Err(Inconsistent(
                "population size differs from the configuration",
            ));
        }
        Ok(Engine {
            config: s.config,
            rng: s.rng,
            generation: s.generation,
            next_id: s.next_id,
            batch_start: s.batch_start,
            evaluations: s.evaluations,
            population: s.population,
            pending: PendingList::new(s.pending),
            told: s.told,
            history: s.history,
        })
    }
}

impl Engine {
    /// A new run: validates `config` and samples the initial population uniformly in bounds
    /// (ids `0..population_size`), which is then pending.
    pub fn new(config: EngineConfig) -> Result<Engine, ConfigError> {
        config.validate()?;
        let mut rng = Rng::seed_from_u64(config.seed);
        let mu = config.population_size;
        let pending: Vec<Candidate> = (0..mu as u64)
            .map(|i| Candidate {
                id: CandidateId(i),
                genes: variation::sample(&config.bounds, &mut rng),
            })
            .collect();
        Ok(Engine {
            rng,
            generation: 0,
            next_id: mu as u64,
            batch_start: 0,
            evaluations: 0,
            population: Vec::new(),
            told: vec![None; mu],
            pending: PendingList::new(pending),
            history: Vec::new(),
            config,
        })
    }

    /// The configuration the run was created with.
    pub fn config(&self) -> &EngineConfig {
        &self.config
    }

    /// This generation's candidates not yet told, in candidate-id order.
    pub fn pending(&self) -> &[Candidate] {
        self.pending.as_slice()
    }

    /// `pending().to_vec()`.
    pub fn ask(&self) -> Vec<Candidate> {
        self.pending.as_slice().to_vec()
    }

    /// The generation being evaluated: 0 for the initial population, then `1..=generations`.
    pub fn generation(&self) -> u32 {
        self.generation
    }

    /// Evaluations told so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations + self.told.iter().filter(|t| t.is_some()).count() as u64
    }

    /// `true` once the last generation is told and selected.
    pub fn is_finished(&self) -> bool {
        self.pending.is_empty() && self.told.is_empty()
    }

    /// The current parents (after the last completed generation's selection; empty while the
    /// initial population is being evaluated).
    pub fn population(&self) -> &[Individual] {
        &self.population
    }

    /// The population's valid rank-0 members (the current non-dominated set).
    pub fn pareto_front(&self) -> Vec<Individual> {
        self.population
            .iter()
            .filter(|i| i.rank == 0 && i.is_valid())
            .cloned()
            .collect()
    }

    /// Statistics of every completed generation, generation 0 (the initial population)
    /// first; `generations + 1` entries once finished.
    pub fn history(&self) -> &[GenerationStats] {
        &self.history
    }

    /// The RNG's raw state (for inspection; it is part of the serialised state).
    pub fn rng_state(&self) -> [u64; 4] {
        self.rng.state()
    }

    /// Records the outcome of candidate `id`. When it is the generation's last, selection runs
    /// and the next generation's candidates become pending.
    pub fn tell(&mut self, id: CandidateId, outcome: Outcome) -> Result<TellProgress, TellError> {
        if self.is_finished() {
            return Err(TellError::Finished);
        }
        let pos = match self.pending.as_slice().binary_search_by_key(&id, |c| c.id) {
            Ok(pos) => pos,
            Err(_) => {
                let in_batch =
                    id.0 >= self.batch_start && id.0 < self.batch_start + self.told.len() as u64;
                return Err(if in_batch {
                    TellError::AlreadyTold(id)
                } else {
                    TellError::UnknownId(id)
                });
            }
        };
        if let Outcome::Objectives(v) = &outcome {
            let expected = self.config.n_objectives();
            if v.len() != expected {
                return Err(TellError::WrongLength {
                    id,
                    expected,
                    got: v.len(),
                });
            }
        }
        let candidate = self.pending.remove(pos);
        let slot = (id.0 - self.batch_start) as usize;
        self.told[slot] = Some(Told { candidate, outcome });
        if !self.pending.is_empty() {
            return Ok(TellProgress::Waiting {
                remaining: self.pending.len(),
            });
        }
        let completed = self.generation;
        self.complete_generation();
        Ok(if self.is_finished() {
            TellProgress::Finished
        } else {
            TellProgress::Advanced { completed }
        })
    }

    /// Selection over the fully told generation, statistics, and the next generation.
    fn complete_generation(&mut self) {
        let algorithm = self.config.preset.algorithm();
        let evaluated: Vec<Individual> = self
            .told
            .drain(..)
            .map(|t| {
                let t = t.expect("every slot is told when the generation completes");
                Individual {
                    id: t.candidate.id,
                    genes: t.candidate.genes,
                    outcome: t.outcome,
                    rank: 0,
                    crowding: 0.0,
                }
            })
            .collect();
        let failed = evaluated.iter().filter(|i| !i.is_valid()).count();
        self.evaluations += evaluated.len() as u64;
        let mut pool = std::mem::take(&mut self.population);
        pool.extend(evaluated);
        let keep = if self.generation == 0 {
            pool.len()
        } else {
            self.config.population_size
        };
        self.population = self.survive(pool, keep, &algorithm);
        if self.generation == 0 {
            // As DEAP's eaMuPlusLambda, the initial population is not reordered by a
            // selection: it stays in creation (id) order, ranks and crowding assigned.
            self.population.sort_by_key(|i| i.id);
        }
        let stats = self.statistics(failed);
        self.history.push(stats);
        if self.generation < self.config.generations {
            self.generation += 1;
            self.spawn(&algorithm);
        }
    }

    fn survive(
        &self,
        pool: Vec<Individual>,
        keep: usize,
        algorithm: &Algorithm,
    ) -> Vec<Individual> {
        let m = self.config.n_objectives();
        let dirs = &self.config.directions;
        let nan = vec![f64::NAN; m];
        let raw: Vec<&[f64]> = pool
            .iter()
            .map(|i| i.objectives().unwrap_or(&nan))
            .collect();
        let flat: Vec<f64> = raw
            .iter()
            .flat_map(|o| o.iter().zip(dirs).map(|(&x, d)| d.to_min(x)))
            .collect();
        let min: Vec<&[f64]> = flat.chunks_exact(m).collect();
        let selected = sort::select_with(
            &min,
            &raw,
            keep,
            algorithm.truncation,
            algorithm.front_order,
        );
        let mut pool: Vec<Option<Individual>> = pool.into_iter().map(Some).collect();
        selected
            .into_iter()
            .map(|s| {
                let mut ind = pool[s.index]
                    .take()
                    .expect("each pool member is selected once");
                ind.rank = s.rank;
                ind.crowding = if ind.is_valid() { s.crowding } else { 0.0 };
                ind
            })
            .collect()
    }

    fn statistics(&self, failed: usize) -> GenerationStats {
        let m = self.config.n_objectives();
        let valid: Vec<&[f64]> = self
            .population
            .iter()
            .filter_map(|i| i.objectives())
            .collect();
        let objectives = if valid.is_empty() {
            Vec::new()
        } else {
            (0..m)
                .map(|j| ObjectiveStats::of(valid.iter().map(|o| o[j])).expect("non-empty"))
                .collect()
        };
        let front: Vec<&[f64]> = self
            .population
            .iter()
            .filter(|i| i.rank == 0)
            .filter_map(|i| i.objectives())
            .collect();
        let hypervolume = self
            .config
            .reference_point
            .as_ref()
            .map(|r| hypervolume_with_directions(&front, r, &self.config.directions));
        GenerationStats {
            generation: self.generation,
            evaluations: self.evaluations,
            failed,
            objectives,
            front_size: front.len(),
            hypervolume,
        }
    }

    /// Creates the next generation's offspring from the current population.
    fn spawn(&mut self, algorithm: &Algorithm) {
        let lambda = self.config.population_size;
        let bounds = &self.config.bounds;
        let parents = &self.population;
        let rng = &mut self.rng;
        let mu = parents.len();
        let mut children: Vec<Vec<f64>> = Vec::with_capacity(lambda);
        // Duplicate detection by a 64-bit fingerprint of the genes' bits, confirmed by an exact
        // comparison with the first vector seen with that fingerprint. The map uses a
        // fixed-key hasher (no OS randomness) and is only queried, never iterated.
        let mut seen: HashMap<u64, usize, BuildHasherDefault<DefaultHasher>> = HashMap::default();
        if algorithm.eliminate_duplicates {
            seen.reserve(mu + lambda);
            for (i, p) in parents.iter().enumerate() {
                seen.entry(fingerprint(&p.genes)).or_insert(i);
            }
        }
        let mut rejections = 0usize;
        let max_rejections = 100 * lambda;
        let mut accept = |child: Vec<f64>, children: &mut Vec<Vec<f64>>| {
            if algorithm.eliminate_duplicates {
                let f = fingerprint(&child);
                match seen.get(&f) {
                    Some(&at) => {
                        let other = if at < mu {
                            &parents[at].genes
                        } else {
                            &children[at - mu]
                        };
                        if same_genes(other, &child) && rejections < max_rejections {
                            rejections += 1;
                            return;
                        }
                    }
                    None => {
                        seen.insert(f, mu + children.len());
                    }
                }
            }
            children.push(child);
        };
        let tournament = |rng: &mut Rng| -> usize {
            let (a, b) = rng.two_distinct(mu);
            let (pa, pb) = (&parents[a], &parents[b]);
            if pa.rank != pb.rank {
                return if pa.rank < pb.rank { a } else { b };
            }
            if pa.crowding != pb.crowding {
                return if pa.crowding > pb.crowding { a } else { b };
            }
            if rng.next_f64() < 0.5 { a } else { b }
        };
        let pick_two = |rng: &mut Rng| -> (usize, usize) {
            match algorithm.mating {
                Mating::Random => rng.two_distinct(mu),
                Mating::Tournament => (tournament(rng), tournament(rng)),
            }
        };
        let pick_one = |rng: &mut Rng| -> usize {
            match algorithm.mating {
                Mating::Random => rng.index(mu),
                Mating::Tournament => tournament(rng),
            }
        };
        match algorithm.variation {
            Variation::Or { crossover_prob } => {
                while children.len() < lambda {
                    let child = if rng.next_f64() < crossover_prob {
                        let (i, j) = pick_two(rng);
                        let mut c1 = parents[i].genes.clone();
                        let mut c2 = parents[j].genes.clone();
                        variation::crossover(&algorithm.crossover, &mut c1, &mut c2, bounds, rng);
                        c1
                    } else {
                        let k = pick_one(rng);
                        let mut c = parents[k].genes.clone();
                        variation::mutate(&algorithm.mutation, &mut c, bounds, rng);
                        c
                    };
                    accept(child, &mut children);
                }
            }
            Variation::And { crossover_prob } => {
                while children.len() < lambda {
                    let (i, j) = pick_two(rng);
                    let mut c1 = parents[i].genes.clone();
                    let mut c2 = parents[j].genes.clone();
                    if rng.next_f64() < crossover_prob {
                        variation::crossover(&algorithm.crossover, &mut c1, &mut c2, bounds, rng);
                    }
                    variation::mutate(&algorithm.mutation, &mut c1, bounds, rng);
                    variation::mutate(&algorithm.mutation, &mut c2, bounds, rng);
                    accept(c1, &mut children);
                    if children.len() < lambda {
                        accept(c2, &mut children);
                    }
                }
            }
        }
        self.batch_start = self.next_id;
        self.pending = PendingList::new(
            children
                .into_iter()
                .enumerate()
                .map(|(i, genes)| Candidate {
                    id: CandidateId(self.batch_start + i as u64),
                    genes,
                })
                .collect(),
        );
        self.next_id = self.batch_start + lambda as u64;
        self.told = vec![None; lambda];
    }
}

/// FNV-1a over the genes' bit patterns (`-0.0` counts as `0.0`).
fn fingerprint(genes: &[f64]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &g in genes {
        h = (h ^ (g + 0.0).to_bits()).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Bitwise equality of two gene vectors (`-0.0` equals `0.0`).
fn same_genes(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(&x, &y)| (x + 0.0).to_bits() == (y + 0.0).to_bits())
}

/// Drives `engine` to the end, evaluating each pending candidate with `evaluate` in id
/// order: the serial reference loop (a coordinator does the same with remote evaluations).
/// Fails only when `evaluate` returns an objective vector of the wrong length.
pub fn run_serial<F: FnMut(&[f64]) -> Outcome>(
    engine: &mut Engine,
    mut evaluate: F,
) -> Result<(), TellError> {
    while !engine.is_finished() {
        for c in engine.ask() {
            let outcome = evaluate(&c.genes);
            engine.tell(c.id, outcome)?;
        }
    }
    Ok(())
}
