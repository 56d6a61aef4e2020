//! The gRPC services (`mfprc.v1.Coordinator` for clients, `mfprc.v1.WorkerHub` for
//! workers): a thin shell that converts messages through `mfprc_proto`, forwards them to the
//! driver, and maps every error to a `tonic::Status` in one place ([`to_status`]).

use std::pin::Pin;
use std::time::Duration;

use mfprc_proto::convert::{event_to_pb, job_to_pb_by_reference, parse_sha256, snapshot_to_pb};
use mfprc_proto::pb;
use mfprc_runs::{JobResult, RunEvent, RunPlan, SpecError};
use tokio::sync::broadcast::error::RecvError;
use tokio_stream::Stream;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Request, Response, Status};

use crate::driver::{DriverError, Handle};
use mfprc_scheduler::CoreError;

/// Longest long poll a worker may ask for.
const MAX_WAIT: Duration = Duration::from_secs(30);
/// Largest run spec accepted, bytes.
const MAX_SPEC_BYTES: usize = 1 << 20;

/// Every error a handler can meet.
#[derive(Debug)]
pub enum ServiceError {
    Spec(SpecError),
    Driver(DriverError),
    BadRequest(String),
    Precondition(String),
    NotFound(String),
}

impl From<DriverError> for ServiceError {
    fn from(e: DriverError) -> ServiceError {
        ServiceError::Driver(e)
    }
}

impl From<SpecError> for ServiceError {
    fn from(e: SpecError) -> ServiceError {
        ServiceError::Spec(e)
    }
}

/// The one mapping from errors to gRPC statuses.
pub fn to_status(e: ServiceError) -> Status {
    match e {
        ServiceError::Spec(e) => Status::invalid_argument(e.to_string()),
        ServiceError::BadRequest(m) => Status::invalid_argument(m),
        ServiceError::Precondition(m) => Status::failed_precondition(m),
        ServiceError::NotFound(m) => Status::not_found(m),
        ServiceError::Driver(DriverError::Core(e)) => {
            let m = e.to_string();
            match e {
                CoreError::UnknownRun(_) | CoreError::UnknownWorker(_) => Status::not_found(m),
                CoreError::RunEnded(_) => Status::failed_precondition(m),
                CoreError::Engine(_) | CoreError::InvalidResult { .. } => {
                    Status::invalid_argument(m)
                }
                CoreError::NotYourLease { .. } => Status::permission_denied(m),
                CoreError::RequestIdReused { .. } => Status::already_exists(m),
                CoreError::RunNotEnded(_) => Status::failed_precondition(m),
            }
        }
        ServiceError::Driver(DriverError::Store(e)) => Status::internal(e.to_string()),
        ServiceError::Driver(DriverError::Stopped) => {
            Status::unavailable("the coordinator is shutting down")
        }
    }
}

type Result<T> = std::result::Result<Response<T>, Status>;

fn ok<T>(r: std::result::Result<T, ServiceError>) -> Result<T> {
    r.map(Response::new).map_err(to_status)
}

/// The client-facing service.
#[derive(Clone, Debug)]
pub struct ClientService {
    handle: Handle,
}

impl ClientService {
    pub fn new(handle: Handle) -> ClientService {
        ClientService { handle }
    }
}

/// The worker-facing service.
#[derive(Clone, Debug)]
pub struct WorkerService {
    handle: Handle,
}

impl WorkerService {
    pub fn new(handle: Handle) -> WorkerService {
        WorkerService { handle }
    }
}

type EventStream = Pin<Box<dyn Stream<Item = std::result::Result<pb::RunEvent, Status>> + Send>>;

#[tonic::async_trait]
impl pb::coordinator_server::Coordinator for ClientService {
    async fn submit_run(
        &self,
        request: Request<pb::SubmitRunRequest>,
    ) -> Result<pb::SubmitRunResponse> {
        let request = request.into_inner();
        let (text, subject) = (request.spec_toml, request.subject);
        let request_id = Some(request.request_id).filter(|k| !k.is_empty());
        ok(async {
            if text.len() > MAX_SPEC_BYTES {
                return Err(ServiceError::BadRequest(format!(
                    "run spec is larger than {MAX_SPEC_BYTES} bytes"
                )));
            }
            if request_id.as_ref().is_some_and(|k| k.chars().count() > 200) {
                return Err(ServiceError::BadRequest(
                    "`request_id` is longer than 200 characters".into(),
                ));
            }
            let spec = RunPlan::from_submission(&text, &subject).inspect_err(|e| {
                tracing::info!(field = %e.field, reason = %e.reason, "run spec refused");
            })?;
            let summary = self.handle.submit_keyed(spec, text, request_id).await?;
            Ok(pb::SubmitRunResponse {
                run: Some((&summary).into()),
            })
        }
        .await)
    }

    async fn get_run(&self, request: Request<pb::GetRunRequest>) -> Result<pb::Run> {
        let run_id = request.into_inner().run_id;
        ok(async { Ok((&self.handle.get_run(run_id).await?).into()) }.await)
    }

    async fn list_runs(&self, _: Request<pb::ListRunsRequest>) -> Result<pb::ListRunsResponse> {
        ok(async {
            let runs = self.handle.list_runs().await?;
            Ok(pb::ListRunsResponse {
                runs: runs.iter().map(Into::into).collect(),
            })
        }
        .await)
    }

    type WatchRunStream = EventStream;

    async fn watch_run(&self, request: Request<pb::WatchRunRequest>) -> Result<EventStream> {
        let run_id = request.into_inner().run_id;
        let sub = self
            .handle
            .watch(run_id)
            .await
            .map_err(|e| to_status(e.into()))?;
        let (tx, rx) = tokio::sync::mpsc::channel(64);
        tokio::spawn(async move {
            if tx.send(Ok(snapshot_to_pb(&sub.snapshot))).await.is_err() {
                return;
            }
            let Some(mut events) = sub.events else {
                if sub.snapshot.state.is_terminal() {
                    let end = RunEvent::Ended(Box::new(sub.snapshot.clone()));
                    let _ = tx.send(Ok(event_to_pb(run_id, &end))).await;
                }
                return;
            };
            loop {
                match events.recv().await {
                    Ok(event) => {
                        let ended = matches!(event, RunEvent::Ended(_));
                        if tx.send(Ok(event_to_pb(run_id, &event))).await.is_err() || ended {
                            return;
                        }
                    }
                    Err(RecvError::Lagged(n)) => {
                        tracing::debug!(run_id, skipped = n, "slow watcher skipped events");
                    }
                    Err(RecvError::Closed) => return,
                }
            }
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }

    async fn cancel_run(&self, request: Request<pb::CancelRunRequest>) -> Result<pb::Run> {
        let run_id = request.into_inner().run_id;
        ok(async { Ok((&self.handle.cancel(run_id).await?).into()) }.await)
    }

    async fn delete_run(
        &self,
        request: Request<pb::DeleteRunRequest>,
    ) -> Result<pb::DeleteRunResponse> {
        let run_id = request.into_inner().run_id;
        ok(async {
            self.handle.delete(run_id).await?;
            Ok(pb::DeleteRunResponse {})
        }
        .await)
    }

    async fn get_results(&self, request: Request<pb::GetResultsRequest>) -> Result<pb::RunResults> {
        let r = request.into_inner();
        ok(async {
            let results = self.handle.results(r.run_id, r.include_evaluations).await?;
            Ok((&results).into())
        }
        .await)
    }
}

#[tonic::async_trait]
impl pb::worker_hub_server::WorkerHub for WorkerService {
    async fn register(
        &self,
        request: Request<pb::RegisterRequest>,
    ) -> Result<pb::RegisterResponse> {
        let r = request.into_inner();
        ok(async {
            if r.capacity == 0 || r.capacity > 4096 {
                return Err(ServiceError::BadRequest(format!(
                    "capacity must be in 1..=4096, got {}",
                    r.capacity
                )));
            }
            if r.evaluator_id.is_empty() {
                return Err(ServiceError::Precondition(
                    "the worker sent no evaluator id: run an mfprc-worker of the coordinator's build".into(),
                ));
            }
            if r.evaluator_id != mfprc_runs::EVALUATOR_ID {
                tracing::warn!(name = %r.name, worker_evaluator = %r.evaluator_id, evaluator = mfprc_runs::EVALUATOR_ID, "worker with other evaluation code refused");
                return Err(ServiceError::Precondition(format!(
                    "the worker's evaluation code ({}) differs from the coordinator's ({}): run the same build",
                    r.evaluator_id,
                    mfprc_runs::EVALUATOR_ID
                )));
            }
            let name: String = r.name.chars().take(200).collect();
            let reg = self.handle.register(name, r.capacity).await?;
            tracing::info!(worker_id = %reg.worker_id, version = %r.version, "worker version");
            Ok(pb::RegisterResponse {
                worker_id: reg.worker_id,
                heartbeat_interval_ms: reg.heartbeat_interval.as_millis() as u32,
                lease_timeout_ms: reg.lease_timeout.as_millis() as u32,
            })
        }
        .await)
    }

    async fn acquire_work(
        &self,
        request: Request<pb::AcquireWorkRequest>,
    ) -> Result<pb::AcquireWorkResponse> {
        let r = request.into_inner();
        ok(async {
            let wait = Duration::from_millis(r.wait_ms as u64).min(MAX_WAIT);
            let items = self.handle.acquire(r.worker_id, r.max_jobs, wait).await?;
            Ok(pb::AcquireWorkResponse {
                items: items
                    .iter()
                    .map(|a| pb::WorkItem {
                        lease_id: a.lease_id,
                        run_id: a.run_id,
                        candidate_id: a.candidate_id.0,
                        job: Some(job_to_pb_by_reference(&a.job)),
                    })
                    .collect(),
            })
        }
        .await)
    }

    async fn heartbeat(
        &self,
        request: Request<pb::HeartbeatRequest>,
    ) -> Result<pb::HeartbeatResponse> {
        let r = request.into_inner();
        ok(async {
            let revoked = self.handle.heartbeat(r.worker_id, r.lease_ids).await?;
            Ok(pb::HeartbeatResponse {
                revoked_lease_ids: revoked,
            })
        }
        .await)
    }

    async fn report_result(
        &self,
        request: Request<pb::ReportResultRequest>,
    ) -> Result<pb::ReportResultResponse> {
        let r = request.into_inner();
        ok(async {
            let result: JobResult = r
                .result
                .ok_or_else(|| ServiceError::BadRequest("missing field `result`".into()))?
                .into();
            let ack = self.handle.report(r.worker_id, r.lease_id, result).await?;
            Ok(pb::ReportResultResponse {
                accepted: ack.accepted,
                reason: ack.reason,
            })
        }
        .await)
    }

    async fn release_work(
        &self,
        request: Request<pb::ReleaseWorkRequest>,
    ) -> Result<pb::ReleaseWorkResponse> {
        let r = request.into_inner();
        ok(async {
            self.handle.release(r.worker_id, r.lease_ids).await?;
            Ok(pb::ReleaseWorkResponse {})
        }
        .await)
    }

    async fn deregister(
        &self,
        request: Request<pb::DeregisterRequest>,
    ) -> Result<pb::DeregisterResponse> {
        let r = request.into_inner();
        ok(async {
            self.handle.deregister(r.worker_id).await?;
            Ok(pb::DeregisterResponse {})
        }
        .await)
    }

    async fn get_subject(
        &self,
        request: Request<pb::GetSubjectRequest>,
    ) -> Result<pb::GetSubjectResponse> {
        let r = request.into_inner();
        ok(async {
            let id = parse_sha256(&r.subject_sha256, "subject_sha256")
                .map_err(|e| ServiceError::BadRequest(e.to_string()))?;
            let subject = self.handle.subject(id).await?.ok_or_else(|| {
                ServiceError::NotFound(format!("no run holds the subject {}", id.to_hex()))
            })?;
            Ok(pb::GetSubjectResponse {
                subject: subject.bytes.clone(),
            })
        }
        .await)
    }
}
