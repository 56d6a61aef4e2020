//! What decides a run's candidates: an NSGA-II engine (evolution) or a fixed list of
//! closed-loop jobs (study). The core drives both through this one interface, so leases,
//! the result cache, persistence, restarts and events work the same for either.

use std::sync::Arc;

use mfprc_nsga2::{CandidateId, Engine, GenerationStats, Individual, Outcome, TellProgress};
use mfprc_runs::{
    CacheKey, EncodedSubject, EvaluationRecord, Job, JobTemplate, RunPlan, RunSpec, StudyRun,
};
use sha2::{Digest, Sha256};

/// A run's candidate source.
#[derive(Debug)]
pub(crate) enum Plan {
    Evolution {
        spec: Box<RunSpec>,
        template: JobTemplate,
        engine: Box<Engine>,
    },
    Study(Box<StudyPlan>),
}

/// A study: job `i` is candidate `i`; it is finished when every job is told.
#[derive(Debug)]
pub(crate) struct StudyPlan {
    run: StudyRun,
    jobs: Vec<Job>,
    keys: Vec<CacheKey>,
    /// Per candidate once told: SHA-256 of its objective bits and diagnostics.
    told: Vec<Option<[u8; 32]>>,
    told_count: usize,
}

/// Encodes an engine as a checkpoint.
pub fn encode_engine(engine: &Engine) -> Vec<u8> {
    bincode::serde::encode_to_vec(engine, bincode::config::standard())
        .expect("an engine always encodes")
}

/// Decodes a checkpoint.
pub fn decode_engine(bytes: &[u8]) -> Result<Engine, String> {
    bincode::serde::decode_from_slice(bytes, bincode::config::standard())
        .map(|(e, _)| e)
        .map_err(|e| e.to_string())
}

impl Plan {
    /// A fresh plan; `checkpoint` continues an evolution's engine (ignored by studies, which
    /// are rebuilt from their stored evaluations).
    pub(crate) fn new(plan: RunPlan, checkpoint: Option<&[u8]>) -> Result<Plan, String> {
        match plan {
            RunPlan::Evolution(spec) => {
                let engine = match checkpoint {
                    Some(bytes) => {
                        let e = decode_engine(bytes).map_err(|e| format!("checkpoint: {e}"))?;
                        if *e.config() != spec.engine_config() {
                            return Err("checkpoint does not match the spec".into());
                        }
                        e
                    }
                    None => Engine::new(spec.engine_config()).map_err(|e| e.to_string())?,
                };
                Ok(Plan::Evolution {
                    template: JobTemplate::new(&spec),
                    spec: Box::new(spec),
                    engine: Box::new(engine),
                })
            }
            RunPlan::Study(run) => {
                let jobs = run.jobs();
                let keys = jobs
                    .iter()
                    .map(|j| match j {
                        Job::ClosedLoop { subject, spec_json } => {
                            Job::closed_loop_key(subject, spec_json)
                        }
                        _ => unreachable!("a study holds closed loops only"),
                    })
                    .collect();
                let n = jobs.len();
                Ok(Plan::Study(Box::new(StudyPlan {
                    run,
                    jobs,
                    keys,
                    told: vec![None; n],
                    told_count: 0,
                })))
            }
        }
    }

    /// The plan of a run that cannot be restored (listed, never continued).
    pub(crate) fn placeholder() -> Plan {
        Plan::new(RunPlan::Evolution(RunSpec::default()), None).expect("the default spec is valid")
    }

    pub(crate) fn name(&self) -> &str {
        match self {
            Plan::Evolution { spec, .. } => &spec.name,
            Plan::Study(s) => &s.run.name,
        }
    }

    pub(crate) fn kind(&self) -> &'static str {
        match self {
            Plan::Evolution { .. } => "evolution",
            Plan::Study(_) => "study",
        }
    }

    /// The subject, for a study.
    pub(crate) fn subject(&self) -> Option<&Arc<EncodedSubject>> {
        match self {
            Plan::Evolution { .. } => None,
            Plan::Study(s) => Some(&s.run.subject),
        }
    }

    /// The engine, for an evolution.
    pub(crate) fn engine(&self) -> Option<&Engine> {
        match self {
            Plan::Evolution { engine, .. } => Some(engine),
            Plan::Study(_) => None,
        }
    }

    /// The current generation (a study is one generation, 0).
    pub(crate) fn generation(&self) -> u32 {
        match self {
            Plan::Evolution { engine, .. } => engine.generation(),
            Plan::Study(_) => 0,
        }
    }

    pub(crate) fn generations(&self) -> u32 {
        match self {
            Plan::Evolution { engine, .. } => engine.config().generations,
            Plan::Study(_) => 1,
        }
    }

    /// Candidates per generation (a study's: all its jobs).
    pub(crate) fn population_size(&self) -> u32 {
        match self {
            Plan::Evolution { engine, .. } => engine.config().population_size as u32,
            Plan::Study(s) => s.jobs.len() as u32,
        }
    }

    pub(crate) fn evaluations(&self) -> u64 {
        match self {
            Plan::Evolution { engine, .. } => engine.evaluations(),
            Plan::Study(s) => s.told_count as u64,
        }
    }

    pub(crate) fn total_evaluations(&self) -> u64 {
        match self {
            Plan::Evolution { spec, .. } => spec.total_evaluations(),
            Plan::Study(s) => s.jobs.len() as u64,
        }
    }

    pub(crate) fn objective_names(&self) -> Vec<String> {
        match self {
            Plan::Evolution { spec, .. } => spec.objective_names(),
            Plan::Study(_) => StudyRun::objective_names(),
        }
    }

    pub(crate) fn history(&self) -> &[GenerationStats] {
        match self {
            Plan::Evolution { engine, .. } => engine.history(),
            Plan::Study(_) => &[],
        }
    }

    pub(crate) fn is_finished(&self) -> bool {
        match self {
            Plan::Evolution { engine, .. } => engine.is_finished(),
            Plan::Study(s) => s.told_count == s.jobs.len(),
        }
    }

    /// The evolution's population (a study has none).
    pub(crate) fn population(&self) -> Vec<Individual> {
        match self {
            Plan::Evolution { engine, .. } => engine.population().to_vec(),
            Plan::Study(_) => Vec::new(),
        }
    }

    pub(crate) fn pareto_front(&self) -> Vec<Individual> {
        match self {
            Plan::Evolution { engine, .. } => engine.pareto_front(),
            Plan::Study(_) => Vec::new(),
        }
    }

    /// SHA-256 (hex) of the result: an evolution's population, bit for bit; a study's told
    /// results (candidate ids, objective bits and diagnostics) in candidate order.
    pub(crate) fn digest(&self) -> String {
        match self {
            Plan::Evolution { engine, .. } => mfprc_runs::population_digest(engine.population()),
            Plan::Study(s) => {
                let mut h = Sha256::new();
                for (i, part) in s.told.iter().enumerate() {
                    if let Some(part) = part {
                        h.update((i as u64).to_le_bytes());
                        h.update(part);
                    }
                }
                h.finalize().iter().map(|b| format!("{b:02x}")).collect()
            }
        }
    }

    /// Candidates of the current generation not told yet, with their genes (empty for a
    /// study's jobs).
    pub(crate) fn pending(&self) -> Vec<(CandidateId, Vec<f64>)> {
        match self {
            Plan::Evolution { engine, .. } => engine
                .pending()
                .iter()
                .map(|c| (c.id, c.genes.clone()))
                .collect(),
            Plan::Study(s) => s
                .told
                .iter()
                .enumerate()
                .filter(|(_, t)| t.is_none())
                .map(|(i, _)| (CandidateId(i as u64), Vec::new()))
                .collect(),
        }
    }

    pub(crate) fn cache_key(&self, id: CandidateId, genes: &[f64]) -> CacheKey {
        match self {
            Plan::Evolution { template, .. } => template.cache_key(genes),
            Plan::Study(s) => s.keys[id.0 as usize],
        }
    }

    pub(crate) fn job(&self, id: CandidateId, genes: &[f64]) -> Job {
        match self {
            Plan::Evolution { template, .. } => template.job(genes),
            Plan::Study(s) => s.jobs[id.0 as usize].clone(),
        }
    }

    pub(crate) fn n_objectives(&self) -> usize {
        match self {
            Plan::Evolution { template, .. } => template.n_objectives(),
            Plan::Study(_) => StudyRun::objective_names().len(),
        }
    }

    /// Tells a candidate's outcome.
    pub(crate) fn tell(
        &mut self,
        id: CandidateId,
        record: &EvaluationRecord,
    ) -> Result<TellProgress, String> {
        match self {
            Plan::Evolution { engine, .. } => engine
                .tell(id, record.outcome.clone())
                .map_err(|e| e.to_string()),
            Plan::Study(s) => {
                let slot = s
                    .told
                    .get_mut(id.0 as usize)
                    .ok_or_else(|| format!("candidate {} is not a job of this study", id.0))?;
                if slot.is_some() {
                    return Err(format!("candidate {} was already told", id.0));
                }
                let mut h = Sha256::new();
                match &record.outcome {
                    Outcome::Objectives(v) => {
                        h.update([1]);
                        for x in v {
                            h.update(x.to_bits().to_le_bytes());
                        }
                    }
                    Outcome::Failed => h.update([0]),
                }
                h.update(record.diagnostics_json.as_bytes());
                *slot = Some(h.finalize().into());
                s.told_count += 1;
                let remaining = s.jobs.len() - s.told_count;
                Ok(if remaining == 0 {
                    TellProgress::Finished
                } else {
                    TellProgress::Waiting { remaining }
                })
            }
        }
    }

    /// The engine as a checkpoint (None for a study).
    pub(crate) fn checkpoint(&self) -> Option<Vec<u8>> {
        self.engine().map(encode_engine)
    }
}
