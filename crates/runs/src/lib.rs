//! The run model of mfprc: what a client submits (an evolution's [`RunSpec`] or a study's
//! [`StudyRun`], together a [`RunPlan`]), the [`Job`]s a run is split into and their
//! [`JobResult`]s, the result-cache key ([`CacheKey`], from [`EVALUATOR_ID`]), and what a run
//! reports ([`RunSummary`], [`RunEvent`], [`RunResults`]).
//!
//! Plain data and validation, no I/O: the coordinator's core plans and schedules these, the
//! worker executes the jobs, `mfprc-proto` converts them to and from the wire. It depends on
//! no RPC or async crate (tested in `tests/architecture.rs`).

pub mod encoded_subject;
pub mod job;
pub mod run;
pub mod run_plan;
pub mod spec;
pub mod study_run;

pub use encoded_subject::EncodedSubject;
pub use job::{CacheKey, EVALUATOR_ID, Job, JobResult, JobTemplate};
pub use mfprc_attractor::SubjectId;
pub use run::{
    EvaluationRecord, RunEvent, RunId, RunResults, RunState, RunSummary, population_digest,
};
pub use run_plan::RunPlan;
pub use spec::{
    EvaluationSpec, EvolutionSpec, MFPRC_OBJECTIVES, RunSpec, SpecError, TestProblemSpec,
};
pub use study_run::{MAX_STUDY_JOBS, StudyRun};
