//! The worker loop: connect (with backoff), register, pull leased jobs up to capacity, run
//! them on blocking threads, report results, heartbeat; on shutdown stop pulling, finish or
//! hand back what is held, and deregister.
//!
//! It gives up (returns an error, so the binary exits non-zero) only when retrying cannot
//! help: the token or certificate is refused, or the coordinator refuses this worker's
//! build; an unreachable or restarting coordinator is waited out.

use std::collections::BTreeSet;
use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mfprc_ops::{Counter, Exposition, Gauge, Histogram, MetricsSource, Notifier};
use mfprc_proto::client::connect;
use mfprc_proto::convert::job_from_pb;
use mfprc_proto::{WorkerHubClient, pb};
use mfprc_runs::{Job, JobResult};
use thiserror::Error;
use tokio::sync::watch;
use tokio::task::JoinSet;
use tonic::{Code, Status};

use crate::config::WorkerConfig;
use crate::execute::execute;
use crate::subjects::SubjectCache;

/// Why a worker gave up.
#[derive(Debug, Error)]
pub enum WorkerError {
    #[error("the coordinator refused the token")]
    Unauthenticated,
    #[error("invalid setup: {0}")]
    Setup(String),
    #[error("the coordinator refused this worker: {0}")]
    Refused(String),
    #[error("cannot serve metrics on {addr}: {source}")]
    Metrics {
        addr: std::net::SocketAddr,
        source: std::io::Error,
    },
}

/// What a worker exposes while it runs (its `/metrics` when enabled).
#[derive(Debug)]
pub struct WorkerMetrics {
    pub capacity: Gauge,
    pub busy_slots: Gauge,
    pub evaluations: Counter,
    pub accepted: Counter,
    pub evaluation_seconds: Histogram,
    pub connected: Gauge,
    /// Subjects fetched from the coordinator (once per study and worker, unless evicted).
    pub subject_fetches: Counter,
}

impl Default for WorkerMetrics {
    fn default() -> WorkerMetrics {
        WorkerMetrics {
            capacity: Gauge::default(),
            busy_slots: Gauge::default(),
            evaluations: Counter::default(),
            accepted: Counter::default(),
            evaluation_seconds: Histogram::new(mfprc_ops::metrics::EVALUATION_BUCKETS),
            connected: Gauge::default(),
            subject_fetches: Counter::default(),
        }
    }
}

impl MetricsSource for WorkerMetrics {
    fn render(&self) -> Pin<Box<dyn Future<Output = String> + Send + '_>> {
        Box::pin(async move {
            Exposition::default()
                .gauge(
                    "mfprc_worker_capacity",
                    "Evaluations this worker runs at once.",
                    self.capacity.get() as f64,
                )
                .gauge(
                    "mfprc_worker_busy_slots",
                    "Evaluations running now.",
                    self.busy_slots.get() as f64,
                )
                .gauge(
                    "mfprc_worker_connected",
                    "1 while registered with a coordinator.",
                    self.connected.get() as f64,
                )
                .counter(
                    "mfprc_worker_evaluations_total",
                    "Evaluations finished.",
                    self.evaluations.get(),
                )
                .counter(
                    "mfprc_worker_accepted_total",
                    "Results the coordinator accepted.",
                    self.accepted.get(),
                )
                .counter(
                    "mfprc_worker_subject_fetches_total",
                    "Subjects fetched from the coordinator.",
                    self.subject_fetches.get(),
                )
                .histogram(
                    "mfprc_worker_evaluation_seconds",
                    "Seconds per evaluation.",
                    &self.evaluation_seconds,
                )
                .finish()
        })
    }

    fn healthy(&self) -> bool {
        true
    }
}

/// Counters of a worker's life, returned when it stops.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WorkerStats {
    pub sessions: u64,
    pub evaluated: u64,
    pub accepted: u64,
    pub handed_back: u64,
}

enum SessionEnd {
    Stopped,
    Lost(String),
}

/// Exponential backoff with jitter between `min` and `max`.
struct Backoff {
    min: Duration,
    max: Duration,
    current: Duration,
    seed: u64,
}

impl Backoff {
    fn new(min: Duration, max: Duration) -> Backoff {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let seed = ((std::process::id() as u64) << 32) ^ nanos;
        Backoff {
            min,
            max,
            current: min,
            seed: seed | 1,
        }
    }

    fn next(&mut self) -> Duration {
        // xorshift for jitter in [0.5, 1.0) of the current step.
        self.seed ^= self.seed << 13;
        self.seed ^= self.seed >> 7;
        self.seed ^= self.seed << 17;
        let jitter = 0.5 + (self.seed >> 11) as f64 / (1u64 << 53) as f64 * 0.5;
        let d = self.current.mul_f64(jitter);
        self.current = (self.current * 2).min(self.max);
        d
    }

    fn reset(&mut self) {
        self.current = self.min;
    }
}

/// Runs a worker until `shutdown` resolves (then drains and returns) or the coordinator
/// refuses its token. Coordinator outages are waited out with backoff.
pub async fn run(
    config: WorkerConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<WorkerStats, WorkerError> {
    run_notifying(config, shutdown, Notifier::default()).await
}

/// Like [`run`], telling systemd through `notifier` once first registered and feeding its
/// watchdog while the worker loop runs.
pub async fn run_notifying(
    config: WorkerConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
    notifier: Notifier,
) -> Result<WorkerStats, WorkerError> {
    let metrics = Arc::new(WorkerMetrics::default());
    metrics.capacity.set(config.capacity() as u64);
    let _metrics_server = match config.metrics_listen {
        None => None,
        Some(addr) => Some(
            mfprc_ops::serve_metrics(addr, metrics.clone())
                .await
                .map_err(|source| WorkerError::Metrics { addr, source })?,
        ),
    };
    let _watchdog = notifier.watchdog_interval().map(|every| {
        let notifier = notifier.clone();
        tokio::spawn(async move {
            loop {
                tokio::time::sleep(every).await;
                notifier.watchdog();
            }
        })
    });
    let result = run_loop(config, shutdown, &notifier, &metrics).await;
    notifier.stopping();
    if let Some(w) = _watchdog {
        w.abort();
    }
    result
}

async fn run_loop(
    config: WorkerConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
    notifier: &Notifier,
    metrics: &Arc<WorkerMetrics>,
) -> Result<WorkerStats, WorkerError> {
    let mut ready = false;
    let subjects = Arc::new(SubjectCache::default());
    let (stop_tx, stop_rx) = watch::channel(false);
    tokio::spawn(async move {
        shutdown.await;
        let _ = stop_tx.send(true);
    });
    let mut stats = WorkerStats::default();
    let mut backoff = Backoff::new(
        Duration::from_millis(50),
        Duration::from_secs_f64(config.reconnect_max_s),
    );
    let tls = config.client_tls();
    let name = config.name.clone().unwrap_or_else(|| "worker".into());
    loop {
        if *stop_rx.borrow() {
            return Ok(stats);
        }
        let channel = match connect(&config.coordinator, config.token.as_deref(), tls.as_ref())
            .await
        {
            Ok(c) => c,
            Err(mfprc_proto::ConnectError::Connect { reason, .. }) => {
                tracing::warn!(coordinator = %config.coordinator, %reason, "coordinator unreachable; retrying");
                if wait_or_stop(backoff.next(), &stop_rx).await {
                    return Ok(stats);
                }
                continue;
            }
            Err(e) => return Err(WorkerError::Setup(e.to_string())),
        };
        // A fetched subject may be as large as `MAX_SUBJECT_BYTES`, tonic's default limit.
        let mut client = WorkerHubClient::new(channel)
            .max_decoding_message_size(2 * mfprc_attractor::subject::MAX_SUBJECT_BYTES);
        let registration = client
            .register(pb::RegisterRequest {
                name: name.clone(),
                capacity: config.capacity(),
                version: concat!("mfprc-worker ", env!("CARGO_PKG_VERSION")).into(),
                evaluator_id: mfprc_runs::EVALUATOR_ID.into(),
            })
            .await;
        let reg = match registration {
            Ok(r) => r.into_inner(),
            Err(s) if s.code() == Code::Unauthenticated => {
                return Err(WorkerError::Unauthenticated);
            }
            // Another build, or a malformed registration: retrying cannot help.
            Err(s)
                if matches!(
                    s.code(),
                    Code::FailedPrecondition | Code::InvalidArgument | Code::PermissionDenied
                ) =>
            {
                tracing::error!(message = s.message(), "the coordinator refused this worker");
                return Err(WorkerError::Refused(s.message().to_string()));
            }
            Err(s) => {
                tracing::warn!(code = ?s.code(), message = s.message(), "registration failed; retrying");
                if wait_or_stop(backoff.next(), &stop_rx).await {
                    return Ok(stats);
                }
                continue;
            }
        };
        backoff.reset();
        stats.sessions += 1;
        if !ready {
            ready = true;
            notifier.ready("registered");
        }
        metrics.connected.set(1);
        tracing::info!(worker_id = %reg.worker_id, coordinator = %config.coordinator, capacity = config.capacity(), "registered");
        let session = Session {
            client,
            worker_id: reg.worker_id,
            heartbeat_interval: Duration::from_millis(reg.heartbeat_interval_ms.max(10) as u64),
            lease_timeout: Duration::from_millis(reg.lease_timeout_ms.max(20) as u64),
            capacity: config.capacity() as usize,
            poll_wait_ms: config.poll_wait_ms,
            drain_timeout: config.drain_timeout(),
            metrics: metrics.clone(),
            subjects: subjects.clone(),
        };
        let end = session.run(stop_rx.clone(), &mut stats).await;
        metrics.connected.set(0);
        match end {
            SessionEnd::Stopped => return Ok(stats),
            SessionEnd::Lost(reason) => {
                tracing::warn!(%reason, "lost the coordinator; reconnecting");
                if wait_or_stop(backoff.next(), &stop_rx).await {
                    return Ok(stats);
                }
            }
        }
    }
}

/// Sleeps `d`; `true` when shutdown was asked for meanwhile.
async fn wait_or_stop(d: Duration, stop: &watch::Receiver<bool>) -> bool {
    let mut stop = stop.clone();
    if *stop.borrow() {
        return true;
    }
    tokio::select! {
        _ = tokio::time::sleep(d) => *stop.borrow(),
        _ = stop.changed() => true,
    }
}

struct Session {
    client: WorkerHubClient,
    worker_id: String,
    heartbeat_interval: Duration,
    lease_timeout: Duration,
    capacity: usize,
    poll_wait_ms: u32,
    drain_timeout: Duration,
    metrics: Arc<WorkerMetrics>,
    subjects: Arc<SubjectCache>,
}

type Acquire =
    Pin<Box<dyn Future<Output = Result<tonic::Response<pb::AcquireWorkResponse>, Status>> + Send>>;

fn is_connection_error(s: &Status) -> bool {
    matches!(
        s.code(),
        Code::Unavailable | Code::Unknown | Code::Cancelled | Code::DeadlineExceeded
    )
}

impl Session {
    async fn run(self, mut stop: watch::Receiver<bool>, stats: &mut WorkerStats) -> SessionEnd {
        let held: Arc<Mutex<BTreeSet<u64>>> = Arc::default();
        let (lost_tx, mut lost_rx) = watch::channel::<Option<String>>(None);
        let heartbeat = tokio::spawn(heartbeat_loop(
            self.client.clone(),
            self.worker_id.clone(),
            held.clone(),
            self.heartbeat_interval,
            self.lease_timeout,
            lost_tx,
        ));
        let mut jobs: JoinSet<(u64, Option<JobResult>)> = JoinSet::new();
        let mut acquiring: Option<Acquire> = None;
        let mut draining = *stop.borrow();
        let mut drain_deadline: Option<tokio::time::Instant> =
            draining.then(|| tokio::time::Instant::now() + self.drain_timeout);
        let mut lost: Option<String> = None;
        let mut handed_back = false;
        loop {
            if !draining && lost.is_none() && acquiring.is_none() && jobs.len() < self.capacity {
                let mut client = self.client.clone();
                let request = pb::AcquireWorkRequest {
                    worker_id: self.worker_id.clone(),
                    max_jobs: (self.capacity - jobs.len()) as u32,
                    wait_ms: self.poll_wait_ms,
                };
                acquiring = Some(Box::pin(async move { client.acquire_work(request).await }));
            }
            if (draining || lost.is_some()) && jobs.is_empty() {
                break;
            }
            tokio::select! {
                r = async { acquiring.as_mut().expect("guarded").await }, if acquiring.is_some() => {
                    acquiring = None;
                    match r {
                        Ok(response) => {
                            for item in response.into_inner().items {
                                self.start_job(item, &held, &mut jobs).await;
                            }
                        }
                        Err(s) if s.code() == Code::NotFound => {
                            lost = Some("the coordinator does not know this worker".into());
                        }
                        Err(s) if is_connection_error(&s) => {
                            lost = Some(format!("acquire: {}", s.message()));
                        }
                        Err(s) => {
                            tracing::warn!(worker_id = %self.worker_id, code = ?s.code(), message = s.message(), "acquire refused");
                            tokio::time::sleep(Duration::from_millis(200)).await;
                        }
                    }
                }
                Some(done) = jobs.join_next(), if !jobs.is_empty() => {
                    let Ok((lease_id, result)) = done else {
                        tracing::error!(worker_id = %self.worker_id, "an evaluation task failed");
                        continue;
                    };
                    self.metrics.busy_slots.dec();
                    let Some(result) = result else {
                        // The evaluation panicked: keep no claim on the lease; it expires.
                        held.lock().expect("lock").remove(&lease_id);
                        continue;
                    };
                    stats.evaluated += 1;
                    self.metrics.evaluations.inc();
                    self.metrics.evaluation_seconds.observe(result.duration_s);
                    if self.report(lease_id, &result).await {
                        stats.accepted += 1;
                        self.metrics.accepted.inc();
                    }
                    held.lock().expect("lock").remove(&lease_id);
                }
                _ = stop.changed(), if !draining => {
                    draining = true;
                    acquiring = None;
                    drain_deadline = Some(tokio::time::Instant::now() + self.drain_timeout);
                    tracing::info!(worker_id = %self.worker_id, running = jobs.len(), "stopping: finishing running evaluations");
                }
                _ = async { tokio::time::sleep_until(drain_deadline.expect("guarded")).await }, if draining && drain_deadline.is_some() => {
                    let leases: Vec<u64> = held.lock().expect("lock").iter().copied().collect();
                    tracing::info!(worker_id = %self.worker_id, leases = leases.len(), "drain timeout: handing back running evaluations");
                    stats.handed_back += leases.len() as u64;
                    let mut client = self.client.clone();
                    let _ = client
                        .release_work(pb::ReleaseWorkRequest { worker_id: self.worker_id.clone(), lease_ids: leases })
                        .await;
                    jobs.detach_all();
                    handed_back = true;
                    break;
                }
                _ = lost_rx.changed() => {
                    if let Some(reason) = lost_rx.borrow().clone() {
                        acquiring = None;
                        lost.get_or_insert(reason);
                    }
                }
            }
        }
        heartbeat.abort();
        if draining {
            let mut client = self.client.clone();
            let _ = client
                .deregister(pb::DeregisterRequest {
                    worker_id: self.worker_id.clone(),
                })
                .await;
            tracing::info!(worker_id = %self.worker_id, handed_back, "worker stopped");
            SessionEnd::Stopped
        } else {
            SessionEnd::Lost(lost.unwrap_or_else(|| "session ended".into()))
        }
    }

    /// Starts a leased job on a blocking thread, first fetching the subject it names by
    /// reference unless this worker holds it.
    async fn start_job(
        &self,
        item: pb::WorkItem,
        held: &Arc<Mutex<BTreeSet<u64>>>,
        jobs: &mut JoinSet<(u64, Option<JobResult>)>,
    ) {
        let lease_id = item.lease_id;
        held.lock().expect("lock").insert(lease_id);
        self.metrics.busy_slots.inc();
        let job: Result<Job, String> = match item.job {
            None => Err(mfprc_proto::ConvertError::Missing("job").to_string()),
            Some(job) => {
                let fetched = || self.metrics.subject_fetches.inc();
                match self
                    .subjects
                    .resolve(&job, &self.client, &self.worker_id, fetched)
                    .await
                {
                    Ok(subject) => job_from_pb(job, subject).map_err(|e| e.to_string()),
                    Err(e) => Err(e),
                }
            }
        };
        tracing::debug!(worker_id = %self.worker_id, lease_id, run_id = item.run_id, candidate = item.candidate_id, "job leased");
        jobs.spawn_blocking(move || {
            let result = match job {
                Ok(job) => {
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(&job))).ok()
                }
                Err(e) => Some(JobResult {
                    objectives: Vec::new(),
                    failure: Some(e),
                    duration_s: 0.0,
                    diagnostics_json: String::new(),
                    unsupported: true,
                }),
            };
            (lease_id, result)
        });
    }

    /// Reports a result (retrying connection errors a few times); `true` when accepted.
    async fn report(&self, lease_id: u64, result: &JobResult) -> bool {
        let mut client = self.client.clone();
        let request = pb::ReportResultRequest {
            worker_id: self.worker_id.clone(),
            lease_id,
            result: Some(result.into()),
        };
        for attempt in 0..4u32 {
            match client.report_result(request.clone()).await {
                Ok(r) => {
                    let r = r.into_inner();
                    if !r.accepted {
                        tracing::info!(worker_id = %self.worker_id, lease_id, reason = %r.reason, "result not accepted");
                    }
                    return r.accepted;
                }
                Err(s) if is_connection_error(&s) && attempt < 3 => {
                    tokio::time::sleep(Duration::from_millis(100 << attempt)).await;
                }
                Err(s) => {
                    tracing::warn!(worker_id = %self.worker_id, lease_id, code = ?s.code(), message = s.message(), "result refused");
                    return false;
                }
            }
        }
        false
    }
}

async fn heartbeat_loop(
    mut client: WorkerHubClient,
    worker_id: String,
    held: Arc<Mutex<BTreeSet<u64>>>,
    interval: Duration,
    lease_timeout: Duration,
    lost: watch::Sender<Option<String>>,
) {
    let mut last_ok = Instant::now();
    loop {
        tokio::time::sleep(interval).await;
        let lease_ids: Vec<u64> = held.lock().expect("lock").iter().copied().collect();
        match client
            .heartbeat(pb::HeartbeatRequest {
                worker_id: worker_id.clone(),
                lease_ids,
            })
            .await
        {
            Ok(r) => {
                last_ok = Instant::now();
                let revoked = r.into_inner().revoked_lease_ids;
                if !revoked.is_empty() {
                    tracing::debug!(worker_id = %worker_id, ?revoked, "leases revoked by the coordinator");
                }
            }
            Err(s) if s.code() == Code::NotFound => {
                let _ = lost.send(Some("the coordinator forgot this worker".into()));
                return;
            }
            Err(s) => {
                if last_ok.elapsed() > lease_timeout {
                    let _ = lost.send(Some(format!("heartbeat: {}", s.message())));
                    return;
                }
            }
        }
    }
}
