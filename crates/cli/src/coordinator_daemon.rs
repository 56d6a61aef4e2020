//! `mfprc-coordinator`: the coordinator daemon's command line over `mfprc_coordinator` (and
//! `mfprc_dashboard` with `--http`).
//!
//! Settings come from the TOML file (`--config`), then `MFPRC_*` environment variables, then
//! flags. `--addr-file` writes the bound address once listening (useful with port 0).

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use mfprc_coordinator::{Coordinator, CoordinatorConfig, LogFormat, TlsConfig};

use crate::cli_error;
use crate::daemon::{self, Started};

/// Runs NSGA-II for submitted runs and dispatches evaluations to workers over gRPC.
#[derive(Debug, Parser)]
#[command(
    name = "mfprc-coordinator",
    version,
    about = "The mfprc coordinator daemon: runs NSGA-II evolutions and studies, leases their evaluations to workers over gRPC"
)]
pub struct Args {
    /// TOML configuration file (unknown keys are refused).
    #[arg(long, env = "MFPRC_COORDINATOR_CONFIG")]
    config: Option<PathBuf>,
    /// Address to listen on (default 127.0.0.1:50051; port 0 picks a free one).
    #[arg(long)]
    listen: Option<SocketAddr>,
    /// SQLite database path.
    #[arg(long)]
    database: Option<PathBuf>,
    /// Shared token (prefer MFPRC_TOKEN or a token file: flags show in `ps`).
    #[arg(long)]
    token: Option<String>,
    /// File whose first line is the shared token.
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// Seconds without heartbeat before a lease is revoked.
    #[arg(long)]
    lease_timeout_s: Option<f64>,
    /// Seconds between worker heartbeats.
    #[arg(long)]
    heartbeat_interval_s: Option<f64>,
    /// Disable the result cache.
    #[arg(long)]
    no_cache: bool,
    /// Log format: human or json.
    #[arg(long)]
    log_format: Option<LogFormat>,
    /// TLS certificate chain (PEM); needs --tls-key.
    #[arg(long, requires = "tls_key")]
    tls_cert: Option<PathBuf>,
    /// TLS private key (PEM).
    #[arg(long, requires = "tls_cert")]
    tls_key: Option<PathBuf>,
    /// CA whose client certificates are required (mutual TLS).
    #[arg(long, requires = "tls_cert")]
    tls_client_ca: Option<PathBuf>,
    /// Write the bound address (host:port) to this file once listening.
    #[arg(long)]
    addr_file: Option<PathBuf>,
    /// Serve Prometheus metrics at http://ADDR/metrics (and /healthz); off by default.
    #[arg(long)]
    metrics_listen: Option<SocketAddr>,
    /// Serve the read-only web dashboard at http://ADDR/, or https://ADDR/ with --tls-cert
    /// (behind the token when there is one); off by default.
    #[arg(long, value_name = "ADDR")]
    http: Option<SocketAddr>,
    /// Write the dashboard's bound address (host:port) to this file once listening.
    #[arg(long, requires = "http")]
    http_addr_file: Option<PathBuf>,
}

fn config(args: &Args) -> anyhow::Result<CoordinatorConfig> {
    let mut c = match &args.config {
        Some(path) => CoordinatorConfig::from_file(path)?,
        None => CoordinatorConfig::default(),
    };
    c.apply_env(|k| std::env::var(k).ok())?;
    if let Some(v) = args.listen {
        c.listen = v;
    }
    if let Some(v) = &args.database {
        c.database = v.clone();
    }
    if let Some(v) = &args.token {
        c.token = Some(v.clone());
    }
    if let Some(v) = &args.token_file {
        c.token_file = Some(v.clone());
    }
    if let Some(v) = args.lease_timeout_s {
        c.lease_timeout_s = v;
    }
    if let Some(v) = args.heartbeat_interval_s {
        c.heartbeat_interval_s = v;
    }
    if args.no_cache {
        c.result_cache = false;
    }
    if let Some(v) = args.log_format {
        c.log_format = v;
    }
    if let Some(v) = args.metrics_listen {
        c.metrics_listen = Some(v);
    }
    if let (Some(cert), Some(key)) = (&args.tls_cert, &args.tls_key) {
        c.tls = Some(TlsConfig {
            cert: cert.clone(),
            key: key.clone(),
            client_ca: args.tls_client_ca.clone(),
        });
    }
    Ok(c.finish()?)
}

/// Parses the command line and runs the daemon; the process's exit code.
pub fn main() -> std::process::ExitCode {
    cli_error::finish(run(Args::parse()))
}

/// Runs the daemon until SIGTERM or Ctrl-C.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = config(&args)?;
    let Started { notifier, runtime } = daemon::start(config.log_format == LogFormat::Json, None)?;
    let token = config.token.clone();
    // The dashboard serves HTTPS with the gRPC side's certificate when TLS is configured.
    let dashboard_tls = config.tls.as_ref().map(|t| (t.cert.clone(), t.key.clone()));
    runtime.block_on(async {
        let coordinator = Coordinator::start_with(config, notifier).await?;
        let _dashboard = match args.http {
            Some(addr) => {
                let tls = dashboard_tls
                    .as_ref()
                    .map(|(c, k)| (c.as_path(), k.as_path()));
                let d = mfprc_dashboard::serve(addr, coordinator.handle().clone(), token, tls)
                    .await
                    .with_context(|| format!("serving the dashboard on {addr}"))?;
                if let Some(path) = &args.http_addr_file {
                    daemon::write_addr(path, &d.local_addr().to_string())?;
                }
                Some(d)
            }
            None => None,
        };
        if let Some(path) = &args.addr_file {
            daemon::write_addr(path, &coordinator.local_addr().to_string())?;
        }
        coordinator.run_until(daemon::shutdown_signal()).await?;
        Ok(())
    })
}
