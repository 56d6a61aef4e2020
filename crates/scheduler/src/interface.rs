//! What the core takes and gives: its settings, the actions the shell must carry out, the
//! assignments and acknowledgements of workers, stored runs to restore, errors and counters.

use std::time::Duration;

use mfprc_nsga2::CandidateId;
use mfprc_runs::{EvaluationRecord, Job, RunEvent, RunId, RunState};
use thiserror::Error;

/// A lease's id: a bijective 64-bit mix of the coordinator process's epoch plus a 64-bit
/// counter, so ids never repeat within a process and ids from before a restart do not
/// match (barring a 2^-64 coincidence).
pub type LeaseId = u64;

/// A worker's id as handed out by [`Core::register`].
pub type WorkerId = String;

/// Timing and policy settings of the core.
#[derive(Clone, Debug, PartialEq)]
pub struct CoreConfig {
    /// A lease not extended for this long is revoked; a worker silent this long is gone.
    pub lease_timeout: Duration,
    /// How often workers are asked to heartbeat.
    pub heartbeat_interval: Duration,
    /// Leases of one entry that may expire before its candidates are recorded failed.
    pub max_attempts: u32,
    /// Answer identical phenotypes under identical configs from earlier results.
    pub result_cache: bool,
    /// Most results the cache holds (least recently used evicted first).
    pub cache_entries: usize,
}

impl Default for CoreConfig {
    fn default() -> CoreConfig {
        CoreConfig {
            lease_timeout: Duration::from_secs(30),
            heartbeat_interval: Duration::from_secs(5),
            max_attempts: 5,
            result_cache: true,
            cache_entries: 20_000,
        }
    }
}

/// What the shell must do after a call.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Store a new run.
    InsertRun {
        run_id: RunId,
        name: String,
        spec_toml: String,
        spec_json: String,
        created_unix_ms: i64,
        /// The client's idempotency key, if it sent one.
        request_id: Option<String>,
    },
    /// Remove an ended run and everything stored of it.
    DeleteRun { run_id: RunId },
    /// A run changed state.
    UpdateRun {
        run_id: RunId,
        state: RunState,
        finished_unix_ms: Option<i64>,
        error: Option<String>,
    },
    /// Store an evaluation (before acknowledging the report that produced it).
    StoreEvaluation(Box<EvaluationRecord>),
    /// Forget a stored evaluation that no longer matches its candidate (it was computed by
    /// other evaluation code): the candidate is evaluated again, and its new result must
    /// take the row's place rather than be ignored as a duplicate.
    DiscardEvaluation {
        run_id: RunId,
        candidate_id: CandidateId,
    },
    /// Store the engine at the start of `generation` (bincode 2 of `mfprc_nsga2::Engine`).
    StoreCheckpoint {
        run_id: RunId,
        generation: u32,
        engine: Vec<u8>,
    },
    /// Publish an event to the run's watchers.
    Event { run_id: RunId, event: RunEvent },
}

/// A leased job handed to a worker.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub lease_id: LeaseId,
    pub run_id: RunId,
    pub candidate_id: CandidateId,
    pub job: Job,
}

/// The answer to a well-formed report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReportAck {
    pub accepted: bool,
    pub reason: String,
}

/// A run as stored, for [`Core::restore_run`].
#[derive(Clone, Debug)]
pub struct StoredRun {
    pub run_id: RunId,
    pub spec_json: String,
    pub spec_toml: String,
    pub state: RunState,
    pub created_unix_ms: i64,
    pub finished_unix_ms: Option<i64>,
    pub error: Option<String>,
    /// The idempotency key it was submitted with.
    pub request_id: Option<String>,
    /// Its stored evaluations answered from the cache.
    pub cache_hits: u64,
    /// The latest engine checkpoint (None: the run's initial engine).
    pub checkpoint: Option<Vec<u8>>,
    /// Every stored evaluation of the run.
    pub evaluations: Vec<EvaluationRecord>,
}

/// Why a call was refused; the state is unchanged unless the variant says otherwise.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum CoreError {
    #[error("run {0} does not exist")]
    UnknownRun(RunId),
    #[error("worker {0} is not registered")]
    UnknownWorker(WorkerId),
    #[error("run {0} has already ended")]
    RunEnded(RunId),
    #[error("invalid engine configuration: {0}")]
    Engine(String),
    /// A malformed result; its lease was revoked and the job re-queued for another worker.
    #[error("result for lease {lease_id} refused: {reason}")]
    InvalidResult { lease_id: LeaseId, reason: String },
    #[error("lease {lease_id} belongs to another worker")]
    NotYourLease { lease_id: LeaseId },
    #[error("request id `{request_id}` was used for run {run_id} with a different spec")]
    RequestIdReused { request_id: String, run_id: RunId },
    #[error("run {0} is still running: cancel it first")]
    RunNotEnded(RunId),
}

/// A registered worker as the dashboard and operators see it ([`Core::worker_views`]).
#[derive(Clone, Debug, PartialEq)]
pub struct WorkerView {
    pub id: WorkerId,
    pub name: String,
    /// Jobs it runs at once.
    pub capacity: u32,
    /// Leases it holds.
    pub leases: usize,
    /// Results accepted from it since it registered.
    pub accepted: u64,
    /// Seconds since it was last heard from, and since it registered.
    pub seen_s_ago: f64,
    pub registered_s_ago: f64,
}

/// Counters over the core's lifetime (this process).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CoreStats {
    pub dispatched: u64,
    pub accepted: u64,
    pub stale_reports: u64,
    pub refused_reports: u64,
    pub expired_leases: u64,
    pub cache_hits: u64,
    /// Times the driver forgave time it could not hear heartbeats (a late wake-up: the
    /// process paused; or a batch longer than 100 ms).
    pub stalls: u64,
}
