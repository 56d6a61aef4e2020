//! Every conversion between generated (`pb`) and domain types, in both directions.

use std::sync::Arc;

use mfprc_nsga2::{CandidateId, GenerationStats, Individual, ObjectiveStats, Outcome};
use thiserror::Error;

use mfprc_runs::{
    CacheKey, EncodedSubject, EvaluationRecord, Job, JobResult, RunEvent, RunResults, RunState,
    RunSummary, SubjectId,
};

use crate::pb;

/// A message that does not make a valid domain value.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum ConvertError {
    #[error("missing field `{0}`")]
    Missing(&'static str),
    #[error("field `{field}` is invalid: {reason}")]
    Invalid { field: &'static str, reason: String },
}

impl From<&Job> for pb::Job {
    fn from(job: &Job) -> pb::Job {
        let kind = match job {
            Job::Mfprc { genes, config_json } => pb::job::Kind::Mfprc(pb::MfprcEvaluation {
                genes: genes.clone(),
                eval_config_json: config_json.to_string(),
            }),
            Job::ClosedLoop { subject, spec_json } => {
                pb::job::Kind::ClosedLoop(pb::ClosedLoopJob {
                    subject: subject.bytes.clone(),
                    spec_json: spec_json.to_string(),
                    subject_sha256: Vec::new(),
                })
            }
            Job::TestProblem {
                problem,
                n_obj,
                genes,
                cost_ms,
            } => pb::job::Kind::TestProblem(pb::TestProblemEvaluation {
                problem: problem.clone(),
                n_obj: n_obj.map_or(0, |m| m as u32),
                genes: genes.clone(),
                cost_ms: *cost_ms,
            }),
        };
        pb::Job { kind: Some(kind) }
    }
}

/// A job as a coordinator leases it: like `pb::Job::from`, but a closed loop names its subject
/// by SHA-256 instead of carrying its bytes (a worker fetches them once, [`subject_reference`]).
pub fn job_to_pb_by_reference(job: &Job) -> pb::Job {
    match job {
        Job::ClosedLoop { subject, spec_json } => pb::Job {
            kind: Some(pb::job::Kind::ClosedLoop(pb::ClosedLoopJob {
                subject: Vec::new(),
                spec_json: spec_json.to_string(),
                subject_sha256: subject.id.0.to_vec(),
            })),
        },
        other => other.into(),
    }
}

/// The subject a job names by reference and does not carry: `None` for every other job.
/// A reference that is not 32 bytes is invalid.
pub fn subject_reference(job: &pb::Job) -> Result<Option<SubjectId>, ConvertError> {
    match &job.kind {
        Some(pb::job::Kind::ClosedLoop(c))
            if c.subject.is_empty() && !c.subject_sha256.is_empty() =>
        {
            parse_sha256(&c.subject_sha256, "closed_loop.subject_sha256").map(Some)
        }
        _ => Ok(None),
    }
}

/// A SHA-256 sent as bytes, read as a subject id (`field` names it in the error).
pub fn parse_sha256(bytes: &[u8], field: &'static str) -> Result<SubjectId, ConvertError> {
    let id: [u8; 32] = bytes.try_into().map_err(|_| ConvertError::Invalid {
        field,
        reason: format!("is {} bytes, a SHA-256 is 32", bytes.len()),
    })?;
    Ok(SubjectId(id))
}

/// A leased job as a domain job: a closed loop that names its subject by reference takes it
/// from `subject` (the worker's copy, fetched by [`subject_reference`]'s id), which must be
/// that subject.
pub fn job_from_pb(
    job: pb::Job,
    subject: Option<Arc<EncodedSubject>>,
) -> Result<Job, ConvertError> {
    if let Some(id) = subject_reference(&job)? {
        let Some(pb::job::Kind::ClosedLoop(c)) = job.kind else {
            unreachable!("a reference is a closed loop's")
        };
        let subject = subject
            .filter(|s| s.id == id)
            .ok_or(ConvertError::Missing("closed_loop.subject"))?;
        return Ok(Job::ClosedLoop {
            subject,
            spec_json: Arc::from(c.spec_json),
        });
    }
    Job::try_from(job)
}

impl TryFrom<pb::Job> for Job {
    type Error = ConvertError;
    /// A job that carries all it needs (a closed loop with its subject's bytes).
    fn try_from(job: pb::Job) -> Result<Job, ConvertError> {
        match job.kind.ok_or(ConvertError::Missing("job.kind"))? {
            pb::job::Kind::Mfprc(m) => Ok(Job::Mfprc {
                genes: m.genes,
                config_json: Arc::from(m.eval_config_json),
            }),
            pb::job::Kind::ClosedLoop(c) if c.subject.is_empty() => {
                Err(ConvertError::Missing("closed_loop.subject"))
            }
            pb::job::Kind::ClosedLoop(c) => Ok(Job::ClosedLoop {
                subject: Arc::new(EncodedSubject::new(c.subject)),
                spec_json: Arc::from(c.spec_json),
            }),
            pb::job::Kind::TestProblem(t) => Ok(Job::TestProblem {
                problem: t.problem,
                n_obj: (t.n_obj > 0).then_some(t.n_obj as usize),
                genes: t.genes,
                cost_ms: t.cost_ms,
            }),
        }
    }
}

impl From<&JobResult> for pb::JobResult {
    fn from(r: &JobResult) -> pb::JobResult {
        pb::JobResult {
            objectives: r.objectives.clone(),
            failure: r.failure.clone().unwrap_or_default(),
            duration_s: r.duration_s,
            diagnostics_json: r.diagnostics_json.clone(),
            unsupported: r.unsupported,
        }
    }
}

impl From<pb::JobResult> for JobResult {
    fn from(r: pb::JobResult) -> JobResult {
        JobResult {
            objectives: r.objectives,
            failure: (!r.failure.is_empty()).then_some(r.failure),
            duration_s: r.duration_s,
            diagnostics_json: r.diagnostics_json,
            unsupported: r.unsupported,
        }
    }
}

impl From<RunState> for pb::RunState {
    fn from(s: RunState) -> pb::RunState {
        match s {
            RunState::Running => pb::RunState::Running,
            RunState::Finished => pb::RunState::Finished,
            RunState::Cancelled => pb::RunState::Cancelled,
            RunState::Failed => pb::RunState::Failed,
        }
    }
}

impl TryFrom<pb::RunState> for RunState {
    type Error = ConvertError;
    fn try_from(s: pb::RunState) -> Result<RunState, ConvertError> {
        Ok(match s {
            pb::RunState::Running => RunState::Running,
            pb::RunState::Finished => RunState::Finished,
            pb::RunState::Cancelled => RunState::Cancelled,
            pb::RunState::Failed => RunState::Failed,
            pb::RunState::Unspecified => return Err(ConvertError::Missing("run.state")),
        })
    }
}

impl From<&ObjectiveStats> for pb::ObjectiveStats {
    fn from(s: &ObjectiveStats) -> pb::ObjectiveStats {
        pb::ObjectiveStats {
            min: s.min,
            mean: s.mean,
            max: s.max,
            std: s.std,
        }
    }
}

impl From<&pb::ObjectiveStats> for ObjectiveStats {
    fn from(s: &pb::ObjectiveStats) -> ObjectiveStats {
        ObjectiveStats {
            min: s.min,
            mean: s.mean,
            max: s.max,
            std: s.std,
        }
    }
}

impl From<&GenerationStats> for pb::GenerationStats {
    fn from(s: &GenerationStats) -> pb::GenerationStats {
        pb::GenerationStats {
            generation: s.generation,
            evaluations: s.evaluations,
            failed: s.failed as u32,
            objectives: s.objectives.iter().map(Into::into).collect(),
            front_size: s.front_size as u32,
            hypervolume: s.hypervolume,
        }
    }
}

impl From<&pb::GenerationStats> for GenerationStats {
    fn from(s: &pb::GenerationStats) -> GenerationStats {
        GenerationStats {
            generation: s.generation,
            evaluations: s.evaluations,
            failed: s.failed as usize,
            objectives: s.objectives.iter().map(Into::into).collect(),
            front_size: s.front_size as usize,
            hypervolume: s.hypervolume,
        }
    }
}

impl From<&RunSummary> for pb::Run {
    fn from(r: &RunSummary) -> pb::Run {
        pb::Run {
            run_id: r.run_id,
            name: r.name.clone(),
            state: pb::RunState::from(r.state) as i32,
            generation: r.generation,
            generations: r.generations,
            population_size: r.population_size,
            evaluations: r.evaluations,
            evaluations_total: r.evaluations_total,
            cache_hits: r.cache_hits,
            spec_toml: r.spec_toml.clone(),
            created_unix_ms: r.created_unix_ms,
            finished_unix_ms: r.finished_unix_ms.unwrap_or(0),
            error: r.error.clone().unwrap_or_default(),
            objective_names: r.objective_names.clone(),
            history: r.history.iter().map(Into::into).collect(),
            population_digest: r.population_digest.clone(),
            dispatched: r.dispatched,
        }
    }
}

impl TryFrom<&pb::Run> for RunSummary {
    type Error = ConvertError;
    fn try_from(r: &pb::Run) -> Result<RunSummary, ConvertError> {
        let state = pb::RunState::try_from(r.state).map_err(|_| ConvertError::Invalid {
            field: "run.state",
            reason: format!("unknown value {}", r.state),
        })?;
        Ok(RunSummary {
            run_id: r.run_id,
            name: r.name.clone(),
            state: state.try_into()?,
            generation: r.generation,
            generations: r.generations,
            population_size: r.population_size,
            evaluations: r.evaluations,
            evaluations_total: r.evaluations_total,
            cache_hits: r.cache_hits,
            spec_toml: r.spec_toml.clone(),
            created_unix_ms: r.created_unix_ms,
            finished_unix_ms: (r.finished_unix_ms != 0).then_some(r.finished_unix_ms),
            error: (!r.error.is_empty()).then(|| r.error.clone()),
            objective_names: r.objective_names.clone(),
            history: r.history.iter().map(Into::into).collect(),
            population_digest: r.population_digest.clone(),
            dispatched: r.dispatched,
        })
    }
}

fn outcome_to_pb(outcome: &Outcome) -> Vec<f64> {
    outcome
        .objectives()
        .map(<[f64]>::to_vec)
        .unwrap_or_default()
}

fn outcome_from_pb(objectives: Vec<f64>) -> Outcome {
    if objectives.is_empty() {
        Outcome::Failed
    } else {
        Outcome::Objectives(objectives)
    }
}

impl From<&Individual> for pb::Individual {
    fn from(i: &Individual) -> pb::Individual {
        pb::Individual {
            candidate_id: i.id.0,
            genes: i.genes.clone(),
            objectives: outcome_to_pb(&i.outcome),
            valid: i.is_valid(),
            rank: i.rank as u32,
            crowding: i.crowding,
        }
    }
}

impl From<&pb::Individual> for Individual {
    fn from(i: &pb::Individual) -> Individual {
        Individual {
            id: CandidateId(i.candidate_id),
            genes: i.genes.clone(),
            outcome: outcome_from_pb(i.objectives.clone()),
            rank: i.rank as usize,
            crowding: i.crowding,
        }
    }
}

impl From<&EvaluationRecord> for pb::EvaluationRecord {
    fn from(e: &EvaluationRecord) -> pb::EvaluationRecord {
        pb::EvaluationRecord {
            candidate_id: e.candidate_id.0,
            generation: e.generation,
            genes: e.genes.clone(),
            objectives: outcome_to_pb(&e.outcome),
            failed: !e.outcome.is_valid(),
            failure: e.failure.clone().unwrap_or_default(),
            worker_id: e.worker_id.clone(),
            lease_id: e.lease_id,
            duration_s: e.duration_s,
            cached: e.cached,
            diagnostics_json: e.diagnostics_json.clone(),
            cache_key: e.cache_key.0.to_vec(),
        }
    }
}

/// A record received from a coordinator (its run id is not part of the message).
pub fn evaluation_from_pb(run_id: u64, e: &pb::EvaluationRecord) -> EvaluationRecord {
    let mut key = [0u8; 32];
    if e.cache_key.len() == 32 {
        key.copy_from_slice(&e.cache_key);
    }
    EvaluationRecord {
        run_id,
        candidate_id: CandidateId(e.candidate_id),
        generation: e.generation,
        genes: e.genes.clone(),
        outcome: outcome_from_pb(e.objectives.clone()),
        failure: (!e.failure.is_empty()).then(|| e.failure.clone()),
        worker_id: e.worker_id.clone(),
        lease_id: e.lease_id,
        duration_s: e.duration_s,
        cached: e.cached,
        diagnostics_json: e.diagnostics_json.clone(),
        cache_key: CacheKey(key),
    }
}

impl From<&RunResults> for pb::RunResults {
    fn from(r: &RunResults) -> pb::RunResults {
        pb::RunResults {
            run: Some((&r.summary).into()),
            population: r.population.iter().map(Into::into).collect(),
            pareto_front: r.pareto_front.iter().map(Into::into).collect(),
            evaluations: r.evaluations.iter().map(Into::into).collect(),
        }
    }
}

impl TryFrom<&pb::RunResults> for RunResults {
    type Error = ConvertError;
    fn try_from(r: &pb::RunResults) -> Result<RunResults, ConvertError> {
        let summary: RunSummary = r
            .run
            .as_ref()
            .ok_or(ConvertError::Missing("run"))?
            .try_into()?;
        let run_id = summary.run_id;
        Ok(RunResults {
            summary,
            population: r.population.iter().map(Into::into).collect(),
            pareto_front: r.pareto_front.iter().map(Into::into).collect(),
            evaluations: r
                .evaluations
                .iter()
                .map(|e| evaluation_from_pb(run_id, e))
                .collect(),
        })
    }
}

/// A run event as a stream message.
pub fn event_to_pb(run_id: u64, event: &RunEvent) -> pb::RunEvent {
    let event = match event {
        RunEvent::Progress {
            generation,
            done,
            total,
        } => pb::run_event::Event::Progress(pb::Progress {
            generation: *generation,
            done: *done,
            total: *total,
        }),
        RunEvent::GenerationCompleted(stats) => {
            pb::run_event::Event::GenerationCompleted(stats.into())
        }
        RunEvent::Ended(summary) => pb::run_event::Event::Ended(summary.as_ref().into()),
    };
    pb::RunEvent {
        run_id,
        event: Some(event),
    }
}

/// The snapshot message that opens a watch stream.
pub fn snapshot_to_pb(summary: &RunSummary) -> pb::RunEvent {
    pb::RunEvent {
        run_id: summary.run_id,
        event: Some(pb::run_event::Event::Snapshot(summary.into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_cross_bit_for_bit() {
        use prost::Message;
        let values = vec![
            0.1,
            -0.0,
            f64::MIN_POSITIVE,
            1e-310,
            f64::MAX,
            f64::NAN,
            -f64::INFINITY,
        ];
        let r = JobResult {
            objectives: values.clone(),
            failure: None,
            duration_s: 0.25,
            diagnostics_json: String::new(),
            unsupported: false,
        };
        let bytes = pb::JobResult::from(&r).encode_to_vec();
        let back = JobResult::from(pb::JobResult::decode(bytes.as_slice()).unwrap());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.objectives), bits(&values));
    }

    #[test]
    fn jobs_round_trip() {
        let job = Job::TestProblem {
            problem: "dtlz2".into(),
            n_obj: Some(3),
            genes: vec![0.25; 12],
            cost_ms: 5,
        };
        assert_eq!(Job::try_from(pb::Job::from(&job)).unwrap(), job);
        let job = Job::Mfprc {
            genes: vec![1.0; 16],
            config_json: Arc::from("{}"),
        };
        assert_eq!(Job::try_from(pb::Job::from(&job)).unwrap(), job);
        assert!(Job::try_from(pb::Job { kind: None }).is_err());
    }

    #[test]
    fn a_closed_loop_travels_by_reference_and_takes_only_its_own_subject() {
        let subject = Arc::new(EncodedSubject::new(vec![7; 1000]));
        let job = Job::ClosedLoop {
            subject: subject.clone(),
            spec_json: Arc::from("{}"),
        };
        let leased = job_to_pb_by_reference(&job);
        assert!(
            prost::Message::encoded_len(&leased) < 100,
            "no subject bytes"
        );
        assert_eq!(subject_reference(&leased).unwrap(), Some(subject.id));
        assert_eq!(
            job_from_pb(leased.clone(), None).unwrap_err(),
            ConvertError::Missing("closed_loop.subject")
        );
        let other = Arc::new(EncodedSubject::new(vec![8; 1000]));
        assert!(
            job_from_pb(leased.clone(), Some(other)).is_err(),
            "another subject"
        );
        assert_eq!(job_from_pb(leased, Some(subject)).unwrap(), job);
        // The full form still converts without a fetch.
        assert_eq!(subject_reference(&pb::Job::from(&job)).unwrap(), None);
        assert_eq!(Job::try_from(pb::Job::from(&job)).unwrap(), job);
        let short = pb::Job {
            kind: Some(pb::job::Kind::ClosedLoop(pb::ClosedLoopJob {
                subject_sha256: vec![1; 5],
                ..Default::default()
            })),
        };
        let err = subject_reference(&short).unwrap_err().to_string();
        assert!(
            err.contains("closed_loop.subject_sha256") && err.contains("5 bytes"),
            "{err}"
        );
    }
}
