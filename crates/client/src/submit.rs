//! Asking a coordinator: submitting a run (retried with its idempotency key), its health,
//! and what a watched run's end means for the program's exit code.

use anyhow::Context;
use mfprc_proto::pb;
use mfprc_runs::{RunState, RunSummary};

use crate::connect::ConnectArgs;
use crate::exit::{EXIT_DISCONNECTED, EXIT_RUN_CANCELLED, EXIT_RUN_FAILED, exit, status_error};

/// Ok when the watched run finished; otherwise an error with the run's exit code.
pub fn ended_ok(end: &RunSummary) -> anyhow::Result<()> {
    let why = end
        .error
        .as_deref()
        .map_or(String::new(), |e| format!(": {e}"));
    match end.state {
        RunState::Finished => Ok(()),
        RunState::Failed => Err(exit(
            EXIT_RUN_FAILED,
            format!("run {} failed{why}", end.run_id),
        )),
        RunState::Cancelled => Err(exit(
            EXIT_RUN_CANCELLED,
            format!("run {} was cancelled", end.run_id),
        )),
        RunState::Running => Err(exit(
            EXIT_DISCONNECTED,
            format!("run {} is still running", end.run_id),
        )),
    }
}

/// A fresh idempotency key: 128 bits from the process's randomly keyed hasher, the time
/// and the process id (no global state; unique per invocation).
pub fn new_request_id() -> String {
    use std::hash::{BuildHasher, Hasher};
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mut halves = [0u64; 2];
    for (i, h) in halves.iter_mut().enumerate() {
        let mut hasher = std::collections::hash_map::RandomState::new().build_hasher();
        hasher.write_u128(nanos);
        hasher.write_u32(std::process::id());
        hasher.write_usize(i);
        *h = hasher.finish();
    }
    format!("mfprc-{:016x}{:016x}", halves[0], halves[1])
}

/// Submits `request`; a lost reply is retried with the same key, so the coordinator answers
/// the run the first attempt created instead of starting a second one.
pub async fn submit(
    client: &mut mfprc_proto::CoordinatorClient,
    request: pb::SubmitRunRequest,
) -> anyhow::Result<pb::Run> {
    let mut attempt = 0;
    loop {
        match client.submit_run(request.clone()).await {
            Ok(r) => {
                return r
                    .into_inner()
                    .run
                    .context("the coordinator answered without a run");
            }
            Err(s) if s.code() == tonic::Code::Unavailable && attempt < 3 => {
                attempt += 1;
                tokio::time::sleep(std::time::Duration::from_millis(500 << attempt)).await;
            }
            Err(s) => return Err(status_error(s)),
        }
    }
}

/// What the coordinator's grpc.health.v1 service answers for `service` (empty: the server).
/// It answers without the token, so the connection carries none.
pub async fn health(
    connect: &ConnectArgs,
    service: String,
) -> anyhow::Result<tonic_health::pb::health_check_response::ServingStatus> {
    let tls = connect.tls();
    let channel = mfprc_proto::client::endpoint(&connect.coordinator, tls.as_ref())?
        .connect()
        .await
        .with_context(|| format!("connecting to {}", connect.coordinator))?;
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    Ok(health
        .check(tonic_health::pb::HealthCheckRequest { service })
        .await
        .map_err(status_error)?
        .into_inner()
        .status())
}
