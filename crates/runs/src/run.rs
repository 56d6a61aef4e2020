//! Runs as the cluster sees them: states, summaries, events, evaluation records, and the
//! digest that proves two runs ended with the same population.

use mfprc_nsga2::{CandidateId, GenerationStats, Individual, Outcome};
use sha2::{Digest, Sha256};

use crate::job::CacheKey;

/// A run's id: a counter, unique within one coordinator database.
pub type RunId = u64;

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RunState {
    Running,
    Finished,
    Cancelled,
    Failed,
}

impl RunState {
    /// The name stored in the database.
    pub fn as_str(self) -> &'static str {
        match self {
            RunState::Running => "running",
            RunState::Finished => "finished",
            RunState::Cancelled => "cancelled",
            RunState::Failed => "failed",
        }
    }

    /// The state a stored name stands for.
    pub fn parse(s: &str) -> Option<RunState> {
        Some(match s {
            "running" => RunState::Running,
            "finished" => RunState::Finished,
            "cancelled" => RunState::Cancelled,
            "failed" => RunState::Failed,
            _ => return None,
        })
    }

    /// `true` once the run will not change any more.
    pub fn is_terminal(self) -> bool {
        self != RunState::Running
    }
}

/// A run's state and progress.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    pub run_id: RunId,
    pub name: String,
    pub state: RunState,
    pub generation: u32,
    pub generations: u32,
    pub population_size: u32,
    pub evaluations: u64,
    pub evaluations_total: u64,
    pub cache_hits: u64,
    pub spec_toml: String,
    pub created_unix_ms: i64,
    pub finished_unix_ms: Option<i64>,
    pub error: Option<String>,
    pub objective_names: Vec<String>,
    pub history: Vec<GenerationStats>,
    pub population_digest: String,
    pub dispatched: u64,
}

impl RunSummary {
    /// Whether the run is a study (its objectives are a closed loop's).
    pub fn is_study(&self) -> bool {
        self.objective_names == crate::study_run::StudyRun::objective_names()
    }

    /// Whether the run evolves MF-PRC phenotypes (its objectives are F1, F2, F3).
    pub fn is_mfprc(&self) -> bool {
        self.objective_names == crate::spec::MFPRC_OBJECTIVES
    }

    /// Whether each objective is maximised or minimised, from the run's spec (empty for a
    /// study or a spec that does not parse).
    pub fn directions(&self) -> Vec<mfprc_nsga2::Direction> {
        crate::spec::RunSpec::from_toml_str(&self.spec_toml)
            .map(|s| s.engine_config().directions)
            .unwrap_or_default()
    }

    /// A study's kind, read from its spec (`None` for an evolution).
    pub fn study_kind(&self) -> Option<mfprc_attractor::StudyKind> {
        let table: toml::Table = toml::from_str(&self.spec_toml).ok()?;
        table.get("study")?.get("kind")?.clone().try_into().ok()
    }

    /// What a study's jobs are, for people: "open-loop drives" (`touch`) or "closed loops".
    pub fn job_noun(&self) -> &'static str {
        self.study_kind()
            .map_or("closed loops", mfprc_attractor::StudyKind::job_noun)
    }
}

/// Something that happened to a run.
#[derive(Clone, Debug, PartialEq)]
pub enum RunEvent {
    /// One more evaluation of the current generation was told.
    Progress {
        generation: u32,
        done: u32,
        total: u32,
    },
    /// A generation was selected.
    GenerationCompleted(GenerationStats),
    /// The run ended.
    Ended(Box<RunSummary>),
}

/// One stored evaluation of a candidate.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluationRecord {
    pub run_id: RunId,
    pub candidate_id: CandidateId,
    pub generation: u32,
    pub genes: Vec<f64>,
    pub outcome: Outcome,
    pub failure: Option<String>,
    pub worker_id: String,
    pub lease_id: u64,
    pub duration_s: f64,
    /// Answered from the result cache (or an identical candidate's evaluation).
    pub cached: bool,
    pub diagnostics_json: String,
    pub cache_key: CacheKey,
}

/// Everything a client may fetch about a run's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResults {
    pub summary: RunSummary,
    pub population: Vec<Individual>,
    pub pareto_front: Vec<Individual>,
    pub evaluations: Vec<EvaluationRecord>,
}

/// SHA-256 (hex) over a population bit for bit: ids, genes, outcomes, ranks, crowding.
pub fn population_digest(population: &[Individual]) -> String {
    let mut h = Sha256::new();
    h.update((population.len() as u64).to_le_bytes());
    for ind in population {
        h.update(ind.id.0.to_le_bytes());
        h.update((ind.genes.len() as u64).to_le_bytes());
        for g in &ind.genes {
            h.update(g.to_bits().to_le_bytes());
        }
        match &ind.outcome {
            Outcome::Objectives(v) => {
                h.update([1]);
                h.update((v.len() as u64).to_le_bytes());
                for x in v {
                    h.update(x.to_bits().to_le_bytes());
                }
            }
            Outcome::Failed => h.update([0]),
        }
        h.update((ind.rank as u64).to_le_bytes());
        h.update(ind.crowding.to_bits().to_le_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}
