//! An embedded cluster for one command (`mfprc evolve`, `mfprc study`): a coordinator on
//! 127.0.0.1 with a random token and its SQLite database where the caller says, and one
//! in-process worker with a job per core: the same code paths as the cluster, no daemons.

use std::path::PathBuf;

use anyhow::Context;
use mfprc_coordinator::{Coordinator, CoordinatorConfig};
use mfprc_proto::client::connect;
use mfprc_proto::{CoordinatorClient, pb};
use mfprc_runs::{RunState, RunSummary};
use mfprc_worker::WorkerConfig;

/// A running embedded coordinator and worker, and a client of them.
pub struct Embedded {
    coordinator: Coordinator,
    worker: tokio::task::JoinHandle<anyhow::Result<()>>,
    stop_worker: tokio::sync::oneshot::Sender<()>,
    /// A client of the coordinator.
    pub client: CoordinatorClient,
    /// Jobs the worker runs at once.
    pub capacity: u32,
    token: String,
}

impl std::fmt::Debug for Embedded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Embedded")
            .field("capacity", &self.capacity)
            .finish_non_exhaustive()
    }
}

/// A token nobody else knows (the embedded coordinator listens on loopback only, but other
/// local users must not submit to it).
pub fn random_token() -> String {
    use std::hash::{BuildHasher, Hasher};
    let mut s = String::new();
    for _ in 0..2 {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u128(
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos()),
        );
        s.push_str(&format!("{:016x}", h.finish()));
    }
    s
}

impl Embedded {
    /// Starts a coordinator on `database` and a worker running `workers` jobs at once
    /// (default one per core).
    pub async fn start(database: PathBuf, workers: Option<u32>) -> anyhow::Result<Embedded> {
        let token = random_token();
        let config = CoordinatorConfig {
            listen: "127.0.0.1:0".parse().expect("valid address"),
            database,
            token: Some(token.clone()),
            ..CoordinatorConfig::default()
        }
        .finish()?;
        let coordinator = Coordinator::start(config).await?;
        let address = format!("http://{}", coordinator.local_addr());
        let worker_config = WorkerConfig {
            coordinator: address.clone(),
            token: Some(token.clone()),
            capacity: workers,
            name: Some("embedded".into()),
            drain_timeout_s: 0.0,
            ..WorkerConfig::default()
        }
        .finish()?;
        let capacity = worker_config.capacity();
        let (stop_worker, worker_stopped) = tokio::sync::oneshot::channel::<()>();
        let worker = tokio::spawn(async move {
            mfprc_worker::run(worker_config, async {
                let _ = worker_stopped.await;
            })
            .await
            .map(|_| ())
            .map_err(anyhow::Error::from)
        });
        let client =
            mfprc_proto::client::coordinator_client(connect(&address, Some(&token), None).await?);
        Ok(Embedded {
            coordinator,
            worker,
            stop_worker,
            client,
            capacity,
            token,
        })
    }

    /// Serves the web dashboard of this coordinator on `addr` (behind its random token) and
    /// prints the address to open, token included.
    pub async fn dashboard(
        &self,
        addr: std::net::SocketAddr,
    ) -> anyhow::Result<mfprc_dashboard::Dashboard> {
        let d = mfprc_dashboard::serve(
            addr,
            self.coordinator.handle().clone(),
            Some(self.token.clone()),
            None,
        )
        .await
        .map_err(|e| anyhow::anyhow!("serving the dashboard on {addr}: {e}"))?;
        eprintln!("dashboard: http://{}/?token={}", d.local_addr(), self.token);
        Ok(d)
    }

    /// Stops the worker (handing back what it holds) and the coordinator.
    pub async fn shutdown(self) -> anyhow::Result<()> {
        let _ = self.stop_worker.send(());
        let _ = self.worker.await;
        self.coordinator.shutdown().await?;
        Ok(())
    }
}

/// The newest unfinished or finished run for which `same` holds (a command run again resumes
/// it, or re-exports it), else a newly submitted one: `(run id, the summary if resumed)`.
pub async fn find_or_submit(
    client: &mut CoordinatorClient,
    same: impl Fn(&RunSummary) -> bool,
    request: pb::SubmitRunRequest,
) -> anyhow::Result<(u64, Option<RunSummary>)> {
    let runs = client
        .list_runs(pb::ListRunsRequest {})
        .await
        .map_err(|s| anyhow::anyhow!("{}", s.message()))?
        .into_inner()
        .runs;
    for r in runs.iter().rev() {
        let summary = RunSummary::try_from(r)?;
        if matches!(summary.state, RunState::Running | RunState::Finished) && same(&summary) {
            return Ok((summary.run_id, Some(summary)));
        }
    }
    let run = client
        .submit_run(request)
        .await
        .map_err(|s| anyhow::anyhow!("the coordinator refused the run: {}", s.message()))?
        .into_inner()
        .run
        .context("the coordinator answered without a run")?;
    Ok((run.run_id, None))
}
