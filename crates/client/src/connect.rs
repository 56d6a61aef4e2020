//! How a command reaches a coordinator: the connection flags ([`ConnectArgs`]: address,
//! token, TLS), the async runtime the client commands run on, and fetching a run's results.

use std::path::PathBuf;

use anyhow::{Context, bail};
use mfprc_proto::client::{ClientTls, connect};
use mfprc_proto::{CoordinatorClient, pb};
use mfprc_runs::RunResults;

use crate::exit::status_error;

/// How to reach the coordinator.
#[derive(Debug, Clone, clap::Args)]
pub struct ConnectArgs {
    /// Coordinator address (http://host:port, https://host:port or host:port).
    #[arg(
        long,
        env = "MFPRC_COORDINATOR",
        default_value = "http://127.0.0.1:50051"
    )]
    pub coordinator: String,
    /// Shared token, if the coordinator requires one.
    #[arg(long, env = "MFPRC_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// CA certificate (PEM) of the coordinator's TLS certificate.
    #[arg(long, env = "MFPRC_TLS_CA")]
    pub tls_ca: Option<PathBuf>,
    /// Name to check in the coordinator's certificate.
    #[arg(long, requires = "tls_ca")]
    pub tls_domain: Option<String>,
    /// Client certificate (PEM) for a coordinator that requires one (mutual TLS).
    #[arg(long, env = "MFPRC_TLS_CERT", requires_all = ["tls_key", "tls_ca"])]
    pub tls_cert: Option<PathBuf>,
    /// The client certificate's private key (PEM).
    #[arg(long, env = "MFPRC_TLS_KEY", requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
    /// File whose first line is the shared token (instead of --token).
    #[arg(long, env = "MFPRC_TOKEN_FILE", conflicts_with = "token")]
    pub token_file: Option<PathBuf>,
}

impl ConnectArgs {
    /// The TLS settings the flags ask for.
    pub fn tls(&self) -> Option<ClientTls> {
        self.tls_ca.as_ref().map(|ca| ClientTls {
            ca_cert: ca.clone(),
            domain: self.tls_domain.clone(),
            cert: self.tls_cert.clone(),
            key: self.tls_key.clone(),
        })
    }

    /// The token from --token or --token-file.
    pub fn token(&self) -> anyhow::Result<Option<String>> {
        if let Some(path) = &self.token_file {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading the token file {}", path.display()))?;
            let token = text.lines().next().unwrap_or("").trim().to_string();
            if token.is_empty() {
                bail!("the token file {} is empty", path.display());
            }
            return Ok(Some(token));
        }
        Ok(self.token.clone())
    }

    pub async fn client(&self) -> anyhow::Result<CoordinatorClient> {
        let channel = connect(
            &self.coordinator,
            self.token()?.as_deref(),
            self.tls().as_ref(),
        )
        .await?;
        Ok(mfprc_proto::client::coordinator_client(channel))
    }
}

pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// The run's results (with every evaluation if asked).
pub async fn fetch_results(
    client: &mut CoordinatorClient,
    run_id: u64,
    include_evaluations: bool,
) -> anyhow::Result<RunResults> {
    let r = client
        .get_results(pb::GetResultsRequest {
            run_id,
            include_evaluations,
        })
        .await
        .map_err(status_error)?
        .into_inner();
    // The conversion carries the evaluations too.
    Ok(RunResults::try_from(&r)?)
}
