//! The mfprc cluster's contract: the gRPC code generated from `proto/mfprc/v1` (package
//! `mfprc.v1`), the domain types that cross the wire (run spec, jobs, results, run
//! summaries and events), and every conversion between the two. The domain crates
//! (`nsga2`, `reservoir`, `tensegrity`) never see a generated type; the coordinator and the
//! worker convert through this crate only.

pub mod client;
pub mod convert;
pub mod daemon_config;
pub mod job;
pub mod run;
pub mod spec;
pub mod study_run;

/// Generated messages, clients and servers of `mfprc.v1`.
#[allow(missing_docs, missing_debug_implementations, clippy::all)]
pub mod pb {
    tonic::include_proto!("mfprc.v1");
}

/// The encoded file descriptor set of `mfprc.v1`, for server reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/mfprc_v1_descriptor.bin"));

pub use client::{ClientAuth, ClientTls, ConnectError, CoordinatorClient, WorkerHubClient};
pub use convert::ConvertError;
pub use job::{CacheKey, EVALUATOR_ID, Job, JobResult, JobTemplate};
pub use run::{
    EvaluationRecord, RunEvent, RunId, RunResults, RunState, RunSummary, population_digest,
};
pub use spec::{EvaluationSpec, EvolutionSpec, RunSpec, SpecError, TestProblemSpec};
pub use study_run::{EncodedSubject, MAX_STUDY_JOBS, RunPlan, StudyRun};
