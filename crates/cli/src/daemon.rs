//! What the two daemons share before and after their work: the systemd notifier, logging, the
//! async runtime, the shutdown signal, and writing a bound address for scripts.

use anyhow::Context;

use crate::logging;

/// A daemon ready to run: its systemd notifier (from `$NOTIFY_SOCKET`) and its runtime.
#[derive(Debug)]
pub struct Started {
    /// Readiness and watchdog notifications (a no-op outside systemd).
    pub notifier: mfprc_ops::Notifier,
    /// The multi-threaded async runtime.
    pub runtime: tokio::runtime::Runtime,
}

/// Reads `$NOTIFY_SOCKET`, installs logging (`json_logs`: one JSON object per line) and starts
/// the runtime (`worker_threads`: default one per core).
pub fn start(json_logs: bool, worker_threads: Option<usize>) -> anyhow::Result<Started> {
    let notifier = mfprc_ops::Notifier::from_env(|k| std::env::var(k).ok());
    logging::init(json_logs);
    let mut builder = tokio::runtime::Builder::new_multi_thread();
    if let Some(n) = worker_threads {
        builder.worker_threads(n);
    }
    let runtime = builder
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    Ok(Started { notifier, runtime })
}

/// Writes `text` to `path` atomically (a temporary file renamed).
pub fn write_addr(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

/// Resolves on SIGTERM or Ctrl-C.
pub async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        let mut term = signal(SignalKind::terminate()).expect("SIGTERM handler installs");
        tokio::select! {
            _ = term.recv() => tracing::info!("SIGTERM received"),
            _ = tokio::signal::ctrl_c() => tracing::info!("interrupt received"),
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}
