//! `mfprc-worker`: the worker daemon's command line over `mfprc_worker`.
//!
//! Settings come from the TOML file (`--config`), then `MFPRC_*` environment variables, then
//! flags. On SIGTERM it stops taking work, finishes what it runs (up to the drain timeout)
//! or hands it back, and exits 0. It exits 1 with the reason when the coordinator refuses
//! it (token, certificate, another build): restarting would not help.

use std::path::PathBuf;

use clap::Parser;
use mfprc_worker::{WorkerConfig, WorkerTls};

use crate::cli_error;
use crate::daemon::{self, Started};

/// Pulls leased MF-PRC evaluations from a coordinator and runs them.
#[derive(Debug, Parser)]
#[command(
    name = "mfprc-worker",
    version,
    about = "The mfprc worker daemon: takes evaluations and closed loops from a coordinator, simulates them, returns the results"
)]
pub struct Args {
    /// TOML configuration file (unknown keys are refused).
    #[arg(long, env = "MFPRC_WORKER_CONFIG")]
    config: Option<PathBuf>,
    /// Coordinator address (http://host:port, https://host:port or host:port).
    #[arg(long)]
    coordinator: Option<String>,
    /// Shared token (prefer MFPRC_TOKEN or a token file: flags show in `ps`).
    #[arg(long)]
    token: Option<String>,
    /// File whose first line is the shared token.
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// Evaluations at once (default: one per core).
    #[arg(long)]
    capacity: Option<u32>,
    /// Name shown in the coordinator's logs.
    #[arg(long)]
    name: Option<String>,
    /// Seconds to finish running evaluations after SIGTERM before handing them back.
    #[arg(long)]
    drain_timeout_s: Option<f64>,
    /// Log format: human or json.
    #[arg(long)]
    log_format: Option<String>,
    /// CA certificate (PEM) of the coordinator's TLS certificate.
    #[arg(long)]
    tls_ca: Option<PathBuf>,
    /// Name to check in the coordinator's certificate.
    #[arg(long, requires = "tls_ca")]
    tls_domain: Option<String>,
    /// Client certificate (PEM) for a coordinator that requires one (mutual TLS).
    #[arg(long, requires_all = ["tls_key", "tls_ca"])]
    tls_cert: Option<PathBuf>,
    /// The client certificate's private key (PEM).
    #[arg(long, requires = "tls_cert")]
    tls_key: Option<PathBuf>,
    /// Serve Prometheus metrics at http://ADDR/metrics (and /healthz); off by default.
    #[arg(long)]
    metrics_listen: Option<std::net::SocketAddr>,
}

fn config(args: &Args) -> anyhow::Result<WorkerConfig> {
    let mut c = match &args.config {
        Some(path) => WorkerConfig::from_file(path)?,
        None => WorkerConfig::default(),
    };
    c.apply_env(|k| std::env::var(k).ok())?;
    if let Some(v) = &args.coordinator {
        c.coordinator = v.clone();
    }
    if let Some(v) = &args.token {
        c.token = Some(v.clone());
    }
    if let Some(v) = &args.token_file {
        c.token_file = Some(v.clone());
    }
    if let Some(v) = args.capacity {
        c.capacity = Some(v);
    }
    if let Some(v) = &args.name {
        c.name = Some(v.clone());
    }
    if let Some(v) = args.drain_timeout_s {
        c.drain_timeout_s = v;
    }
    if let Some(v) = &args.log_format {
        c.log_format = v.clone();
    }
    if let Some(ca) = &args.tls_ca {
        c.tls = Some(WorkerTls {
            ca_cert: ca.clone(),
            domain: args.tls_domain.clone(),
            cert: args.tls_cert.clone(),
            key: args.tls_key.clone(),
        });
    }
    if let Some(v) = args.metrics_listen {
        c.metrics_listen = Some(v);
    }
    Ok(c.finish()?)
}

/// Parses the command line and runs the daemon; the process's exit code.
pub fn main() -> std::process::ExitCode {
    cli_error::finish(run(Args::parse()))
}

/// Runs the daemon until SIGTERM or Ctrl-C (then drains) or until the coordinator refuses it.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = config(&args)?;
    // Two async threads are plenty: the evaluations run on blocking threads.
    let Started { notifier, runtime } = daemon::start(config.log_format == "json", Some(2))?;
    let stats = runtime.block_on(mfprc_worker::run_notifying(
        config,
        daemon::shutdown_signal(),
        notifier,
    ));
    // Evaluations handed back may still be running on blocking threads: do not wait for them.
    runtime.shutdown_background();
    let stats = stats?;
    tracing::info!(
        sessions = stats.sessions,
        evaluated = stats.evaluated,
        accepted = stats.accepted,
        handed_back = stats.handed_back,
        "worker exits"
    );
    Ok(())
}
