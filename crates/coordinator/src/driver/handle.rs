//! The async side of the driver: the [`Handle`] services hold, what it answers
//! ([`DriverError`], [`Registration`], [`Subscription`], [`DriverStats`]), and the
//! [`Command`]s it sends the driver thread, each with the channel its answer comes back on.

use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use mfprc_runs::{
    EncodedSubject, JobResult, RunEvent, RunId, RunPlan, RunResults, RunSummary, SubjectId,
};
use tokio::sync::oneshot;

use thiserror::Error;
use tokio::sync::broadcast;

use crate::metrics::CoordinatorMetrics;
use crate::store::{StoreError, StoreReader};
use mfprc_scheduler::{Assignment, CoreError, CoreStats, LeaseId, ReportAck, WorkerId};

/// Why a command failed.
#[derive(Debug, Error)]
pub enum DriverError {
    #[error(transparent)]
    Core(#[from] CoreError),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("the coordinator is shutting down")]
    Stopped,
}

/// What [`Handle::register`] tells a worker.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Registration {
    pub worker_id: WorkerId,
    pub heartbeat_interval: Duration,
    pub lease_timeout: Duration,
}

/// A watch subscription: the run now, and its future events (none once it has ended).
#[derive(Debug)]
pub struct Subscription {
    pub snapshot: RunSummary,
    pub events: Option<broadcast::Receiver<RunEvent>>,
}

/// The core's counters and gauges, for metrics and the health check.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DriverStats {
    pub core: CoreStats,
    /// Runs by state name (`running`, `finished`, `failed`, `cancelled`).
    pub runs: Vec<(&'static str, u64)>,
    pub queued: usize,
    pub leases: usize,
    pub workers: usize,
    pub cached: usize,
    /// Every registered worker.
    pub worker_views: Vec<mfprc_scheduler::WorkerView>,
}

pub(super) type Reply<T> = oneshot::Sender<Result<T, DriverError>>;

pub(super) enum Command {
    Submit {
        spec: Box<RunPlan>,
        spec_toml: String,
        request_id: Option<String>,
        reply: Reply<RunSummary>,
    },
    Delete {
        run_id: RunId,
        reply: Reply<()>,
    },
    GetRun {
        run_id: RunId,
        reply: Reply<RunSummary>,
    },
    ListRuns {
        reply: Reply<Vec<RunSummary>>,
    },
    Watch {
        run_id: RunId,
        reply: Reply<Subscription>,
    },
    Cancel {
        run_id: RunId,
        reply: Reply<RunSummary>,
    },
    Results {
        run_id: RunId,
        /// Read the evaluations here (no reader connection); implies `flush`.
        on_driver: bool,
        /// Commit what is pending before answering (the evaluations are wanted).
        flush: bool,
        reply: Reply<RunResults>,
    },
    Register {
        name: String,
        capacity: u32,
        reply: Reply<Registration>,
    },
    Acquire {
        worker: WorkerId,
        max: u32,
        wait: Duration,
        /// When the handle sent it (the lease latency metrics start here).
        asked: Instant,
        reply: Reply<Vec<Assignment>>,
    },
    Heartbeat {
        worker: WorkerId,
        leases: Vec<LeaseId>,
        reply: Reply<Vec<LeaseId>>,
    },
    Report {
        worker: WorkerId,
        lease_id: LeaseId,
        result: Box<JobResult>,
        reply: Reply<ReportAck>,
    },
    Release {
        worker: WorkerId,
        leases: Vec<LeaseId>,
        reply: Reply<()>,
    },
    Deregister {
        worker: WorkerId,
        reply: Reply<()>,
    },
    Stats {
        reply: Reply<DriverStats>,
    },
    Subject {
        id: SubjectId,
        reply: Reply<Option<Arc<EncodedSubject>>>,
    },
    /// Ends every watch stream and long poll, and refuses new leases (graceful shutdown).
    Drain {
        reply: Reply<()>,
    },
    Stop,
}

/// The async side's handle on the driver (cheap to clone).
#[derive(Clone, Debug)]
pub struct Handle {
    pub(super) tx: mpsc::Sender<Command>,
    pub(super) reader: Option<Arc<Mutex<StoreReader>>>,
    pub(super) metrics: Arc<CoordinatorMetrics>,
}

impl std::fmt::Debug for Command {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Command")
    }
}

macro_rules! call {
    ($self:ident, $variant:ident { $($field:ident),* }) => {{
        let (reply, rx) = oneshot::channel();
        $self
            .tx
            .send(Command::$variant { $($field,)* reply })
            .map_err(|_| DriverError::Stopped)?;
        rx.await.map_err(|_| DriverError::Stopped)?
    }};
}

impl Handle {
    pub async fn submit(
        &self,
        spec: RunPlan,
        spec_toml: String,
    ) -> Result<RunSummary, DriverError> {
        self.submit_keyed(spec, spec_toml, None).await
    }
    /// Submits with an idempotency key: a retry with the same key and text answers the
    /// same run.
    pub async fn submit_keyed(
        &self,
        spec: RunPlan,
        spec_toml: String,
        request_id: Option<String>,
    ) -> Result<RunSummary, DriverError> {
        let spec = Box::new(spec);
        call!(
            self,
            Submit {
                spec,
                spec_toml,
                request_id
            }
        )
    }
    /// Deletes an ended run and its stored rows.
    pub async fn delete(&self, run_id: RunId) -> Result<(), DriverError> {
        call!(self, Delete { run_id })
    }
    /// The metrics the driver keeps.
    pub fn metrics(&self) -> &Arc<CoordinatorMetrics> {
        &self.metrics
    }
    pub async fn get_run(&self, run_id: RunId) -> Result<RunSummary, DriverError> {
        call!(self, GetRun { run_id })
    }
    pub async fn list_runs(&self) -> Result<Vec<RunSummary>, DriverError> {
        call!(self, ListRuns {})
    }
    pub async fn watch(&self, run_id: RunId) -> Result<Subscription, DriverError> {
        call!(self, Watch { run_id })
    }
    pub async fn cancel(&self, run_id: RunId) -> Result<RunSummary, DriverError> {
        call!(self, Cancel { run_id })
    }
    /// The run's results; its evaluations (possibly many rows) are read on a blocking
    /// thread through the read-only connection, not on the driver thread.
    pub async fn results(
        &self,
        run_id: RunId,
        include_evaluations: bool,
    ) -> Result<RunResults, DriverError> {
        let reader = self.reader.clone().filter(|_| include_evaluations);
        let on_driver = include_evaluations && reader.is_none();
        // The driver commits what is pending first, so the reader sees every accepted row.
        let flush = include_evaluations;
        let mut results = call!(
            self,
            Results {
                run_id,
                on_driver,
                flush
            }
        )?;
        if let Some(reader) = reader {
            results.evaluations = tokio::task::spawn_blocking(move || {
                reader.lock().expect("the reader lock").evaluations(run_id)
            })
            .await
            .map_err(|_| DriverError::Stopped)??;
        }
        Ok(results)
    }
    pub async fn register(&self, name: String, capacity: u32) -> Result<Registration, DriverError> {
        call!(self, Register { name, capacity })
    }
    pub async fn acquire(
        &self,
        worker: WorkerId,
        max: u32,
        wait: Duration,
    ) -> Result<Vec<Assignment>, DriverError> {
        let asked = Instant::now();
        call!(
            self,
            Acquire {
                worker,
                max,
                wait,
                asked
            }
        )
    }
    pub async fn heartbeat(
        &self,
        worker: WorkerId,
        leases: Vec<LeaseId>,
    ) -> Result<Vec<LeaseId>, DriverError> {
        call!(self, Heartbeat { worker, leases })
    }
    pub async fn report(
        &self,
        worker: WorkerId,
        lease_id: LeaseId,
        result: JobResult,
    ) -> Result<ReportAck, DriverError> {
        let result = Box::new(result);
        call!(
            self,
            Report {
                worker,
                lease_id,
                result
            }
        )
    }
    pub async fn release(&self, worker: WorkerId, leases: Vec<LeaseId>) -> Result<(), DriverError> {
        call!(self, Release { worker, leases })
    }
    pub async fn deregister(&self, worker: WorkerId) -> Result<(), DriverError> {
        call!(self, Deregister { worker })
    }
    /// The subject a study of this coordinator holds, by its SHA-256.
    pub async fn subject(&self, id: SubjectId) -> Result<Option<Arc<EncodedSubject>>, DriverError> {
        call!(self, Subject { id })
    }

    pub async fn stats(&self) -> Result<DriverStats, DriverError> {
        call!(self, Stats {})
    }
    /// Ends watch streams and long polls; new leases are refused from now on.
    pub async fn drain(&self) -> Result<(), DriverError> {
        call!(self, Drain {})
    }
}
