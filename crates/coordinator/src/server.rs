//! Starting and stopping a coordinator: open and restore the store, start the driver,
//! serve both services with health and reflection (optionally over TLS, optionally behind a
//! token), and shut down gracefully.
//!
//! A probe task asks the driver for its stats every second: while it does not answer within
//! [`DRIVER_PROBE_TIMEOUT`], health says NOT_SERVING, `/healthz` 503 and the systemd
//! watchdog is not fed (so systemd restarts a coordinator whose driver is stuck).

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use mfprc_ops::Notifier;

use mfprc_proto::client::has_token;
use mfprc_proto::pb;
use thiserror::Error;
use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tonic::transport::server::TcpIncoming;
use tonic::transport::{Certificate, Identity, ServerTlsConfig};
use tonic::{Request, Status};
use tonic_health::ServingStatus;

use crate::config::CoordinatorConfig;
use crate::driver::{Driver, Handle};
use crate::metrics_source::CoordinatorMetricsSource;
use crate::service::{ClientService, WorkerService};
use crate::store::{Store, StoreError};
use mfprc_scheduler::Core;

/// How long the driver may take to answer a probe before the coordinator reports itself
/// not serving.
pub const DRIVER_PROBE_TIMEOUT: Duration = Duration::from_secs(2);

/// Why a coordinator could not start or stopped with an error.
#[derive(Debug, Error)]
pub enum CoordinatorError {
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("cannot read {path}: {source}")]
    Read {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("tls: {0}")]
    Tls(String),
    #[error("server: {0}")]
    Transport(String),
    #[error("the store failed; the coordinator stopped")]
    DriverStopped,
    #[error("cannot serve metrics on {addr}: {source}")]
    Metrics {
        addr: SocketAddr,
        source: std::io::Error,
    },
}

/// A running coordinator (its server runs on the current tokio runtime).
#[derive(Debug)]
pub struct Coordinator {
    local_addr: SocketAddr,
    metrics_addr: Option<SocketAddr>,
    handle: Handle,
    stop: Option<oneshot::Sender<()>>,
    task: JoinHandle<Result<(), CoordinatorError>>,
}

fn epoch() -> u64 {
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mixed = (nanos as u64) ^ ((std::process::id() as u64) << 40);
    // SplitMix64 finaliser: nearby start times give unrelated epochs.
    let mut z = mixed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn unix_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

/// Opens the database and restores every stored run into a new core (blocking).
pub fn restore(config: &CoordinatorConfig) -> Result<(Core, Store), StoreError> {
    let store = Store::open(&config.database, config.store())?;
    let runs = store.load_runs()?;
    let mut core = Core::new(config.core(), epoch());
    if config.result_cache {
        let recent = store.recent_evaluations(config.cache_entries)?;
        core.warm_cache(&recent);
    }
    core.restore_all(runs, unix_ms());
    Ok((core, store))
}

fn read(path: &std::path::Path) -> Result<Vec<u8>, CoordinatorError> {
    std::fs::read(path).map_err(|source| CoordinatorError::Read {
        path: path.to_path_buf(),
        source,
    })
}

impl Coordinator {
    /// Binds `config.listen`, restores the database and starts serving.
    pub async fn start(config: CoordinatorConfig) -> Result<Coordinator, CoordinatorError> {
        Coordinator::start_with(config, Notifier::default()).await
    }

    /// Like [`Coordinator::start`], notifying systemd (see [`Coordinator::start_on`]).
    pub async fn start_with(
        config: CoordinatorConfig,
        notifier: Notifier,
    ) -> Result<Coordinator, CoordinatorError> {
        let listener =
            TcpListener::bind(config.listen)
                .await
                .map_err(|source| CoordinatorError::Bind {
                    addr: config.listen,
                    source,
                })?;
        Coordinator::start_on(config, listener, notifier).await
    }

    /// Like [`Coordinator::start`] on an already bound listener, telling systemd through
    /// `notifier` when it serves and feeding its watchdog while the driver answers.
    pub async fn start_on(
        config: CoordinatorConfig,
        listener: TcpListener,
        notifier: Notifier,
    ) -> Result<Coordinator, CoordinatorError> {
        let local_addr = listener
            .local_addr()
            .map_err(|source| CoordinatorError::Bind {
                addr: config.listen,
                source,
            })?;
        let restore_config = config.clone();
        let (core, store) = tokio::task::spawn_blocking(move || restore(&restore_config))
            .await
            .expect("restore does not panic")?;
        let runs = core.run_ids().len();
        let (driver, handle) = Driver::start(core, store);

        let tls = match &config.tls {
            None => None,
            Some(t) => {
                let mut tls = ServerTlsConfig::new()
                    .identity(Identity::from_pem(read(&t.cert)?, read(&t.key)?));
                if let Some(ca) = &t.client_ca {
                    tls = tls.client_ca_root(Certificate::from_pem(read(ca)?));
                }
                Some(tls)
            }
        };

        let (reporter, health) = tonic_health::server::health_reporter();
        for name in ["mfprc.v1.Coordinator", "mfprc.v1.WorkerHub"] {
            reporter
                .set_service_status(name, ServingStatus::Serving)
                .await;
        }
        // Both reflection versions: v1 for grpcurl and current tools, v1alpha for the clients
        // that speak only it (Python's `grpcio-reflection`, older tools).
        let described = || {
            tonic_reflection::server::Builder::configure()
                .register_encoded_file_descriptor_set(mfprc_proto::FILE_DESCRIPTOR_SET)
                .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        };
        let reflection_error =
            |e: tonic_reflection::server::Error| CoordinatorError::Transport(e.to_string());
        let reflection = described().build_v1().map_err(reflection_error)?;
        let reflection_v1alpha = described().build_v1alpha().map_err(reflection_error)?;

        let metrics_server = match config.metrics_listen {
            None => None,
            Some(addr) => Some(
                mfprc_ops::serve_metrics(
                    addr,
                    Arc::new(CoordinatorMetricsSource {
                        handle: handle.clone(),
                    }),
                )
                .await
                .map_err(|source| CoordinatorError::Metrics { addr, source })?,
            ),
        };
        let metrics_addr = metrics_server
            .as_ref()
            .map(mfprc_ops::MetricsServer::local_addr);
        let probe = tokio::spawn(probe_driver(
            handle.clone(),
            reporter.clone(),
            notifier.clone(),
        ));

        let token = config.token.clone();
        let auth = move |request: Request<()>| -> Result<Request<()>, Status> {
            match &token {
                Some(t) if !has_token(&request, t) => {
                    Err(Status::unauthenticated("missing or wrong token"))
                }
                _ => Ok(request),
            }
        };
        let clients = pb::coordinator_server::CoordinatorServer::with_interceptor(
            ClientService::new(handle.clone()),
            auth.clone(),
        );
        let workers = pb::worker_hub_server::WorkerHubServer::with_interceptor(
            WorkerService::new(handle.clone()),
            auth,
        );

        let mut builder = tonic::transport::Server::builder()
            .http2_keepalive_interval(Some(Duration::from_secs(20)))
            .tcp_nodelay(true);
        if let Some(tls) = tls {
            builder = builder
                .tls_config(tls)
                .map_err(|e| CoordinatorError::Tls(e.to_string()))?;
        }
        let router = builder
            .add_service(health)
            .add_service(reflection)
            .add_service(reflection_v1alpha)
            .add_service(clients)
            .add_service(workers);

        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let drain_handle = handle.clone();
        let incoming = TcpIncoming::from(listener).with_nodelay(Some(true));
        tracing::info!(
            addr = %local_addr,
            database = %config.database.display(),
            runs,
            tls = config.tls.is_some(),
            token = config.token.is_some(),
            "coordinator listening"
        );
        notifier.ready("serving");
        let task = tokio::spawn(async move {
            let _metrics_server = metrics_server;
            let mut driver = Some(driver);
            let driver_died = async {
                loop {
                    tokio::time::sleep(Duration::from_millis(250)).await;
                    if driver.as_ref().is_none_or(Driver::is_finished) {
                        return;
                    }
                }
            };
            let mut failed = false;
            let signal = async {
                tokio::select! {
                    _ = stop_rx => {}
                    _ = driver_died => { failed = true; }
                }
                tracing::info!("shutting down: no new leases, closing streams");
                probe.abort();
                notifier.stopping();
                for name in ["", "mfprc.v1.Coordinator", "mfprc.v1.WorkerHub"] {
                    reporter
                        .set_service_status(name, ServingStatus::NotServing)
                        .await;
                }
                let _ = drain_handle.drain().await;
            };
            let served = router.serve_with_incoming_shutdown(incoming, signal).await;
            let driver = driver.take().expect("the driver is still here");
            let stopped = tokio::task::spawn_blocking(move || driver.stop())
                .await
                .expect("stopping the driver does not panic");
            served
                .map_err(|e| CoordinatorError::Transport(mfprc_proto::client::error_chain(&e)))?;
            stopped?;
            if failed {
                return Err(CoordinatorError::DriverStopped);
            }
            tracing::info!("coordinator stopped");
            Ok(())
        });
        Ok(Coordinator {
            local_addr,
            metrics_addr,
            handle,
            stop: Some(stop_tx),
            task,
        })
    }

    /// The address of its metrics endpoint, when it serves one.
    pub fn metrics_addr(&self) -> Option<SocketAddr> {
        self.metrics_addr
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The driver handle (for an embedded coordinator).
    pub fn handle(&self) -> &Handle {
        &self.handle
    }

    /// Stops gracefully: no new leases, streams closed, in-flight calls answered, the store
    /// closed.
    pub async fn shutdown(mut self) -> Result<(), CoordinatorError> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.task
            .await
            .unwrap_or_else(|e| Err(CoordinatorError::Transport(e.to_string())))
    }

    /// Serves until `signal` resolves (then shuts down gracefully) or the server fails.
    pub async fn run_until(
        mut self,
        signal: impl Future<Output = ()>,
    ) -> Result<(), CoordinatorError> {
        tokio::select! {
            _ = signal => self.shutdown().await,
            r = &mut self.task => r.unwrap_or_else(|e| Err(CoordinatorError::Transport(e.to_string()))),
        }
    }
}

/// Asks the driver for its stats every second: health and the systemd watchdog follow
/// whether it answers in time.
async fn probe_driver(
    handle: Handle,
    reporter: tonic_health::server::HealthReporter,
    notifier: Notifier,
) {
    let mut serving = true;
    let mut last_watchdog = tokio::time::Instant::now();
    let watchdog = notifier.watchdog_interval();
    loop {
        tokio::time::sleep(Duration::from_secs(1)).await;
        let answered = matches!(
            tokio::time::timeout(DRIVER_PROBE_TIMEOUT, handle.stats()).await,
            Ok(Ok(_))
        );
        handle
            .metrics()
            .driver_responsive
            .store(answered, Ordering::Relaxed);
        if answered != serving {
            serving = answered;
            let status = if answered {
                tracing::info!("the driver answers again: serving");
                ServingStatus::Serving
            } else {
                tracing::error!(
                    timeout_s = DRIVER_PROBE_TIMEOUT.as_secs_f64(),
                    "the driver does not answer: health says NOT_SERVING"
                );
                ServingStatus::NotServing
            };
            for name in ["", "mfprc.v1.Coordinator", "mfprc.v1.WorkerHub"] {
                reporter.set_service_status(name, status).await;
            }
        }
        if answered
            && let Some(every) = watchdog
            && last_watchdog.elapsed() >= every.saturating_sub(Duration::from_millis(500))
        {
            notifier.watchdog();
            last_watchdog = tokio::time::Instant::now();
        }
    }
}
