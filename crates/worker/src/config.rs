//! The worker's configuration: a TOML file (unknown keys refused), then environment
//! variables, then flags (the binary applies those), over the defaults.

use std::path::{Path, PathBuf};
use std::time::Duration;

use mfprc_proto::ClientTls;
use serde::{Deserialize, Serialize};

/// Every setting of a worker daemon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorkerConfig {
    /// The coordinator (`http://host:port`, `https://host:port` or `host:port`).
    pub coordinator: String,
    /// Shared token sent with every call.
    pub token: Option<String>,
    /// File holding the token (first line), instead of `token`.
    pub token_file: Option<PathBuf>,
    /// Evaluations run at once (default: one per core).
    pub capacity: Option<u32>,
    /// Name shown in the coordinator's logs (default: host name and process id).
    pub name: Option<String>,
    /// On SIGTERM, seconds to finish running evaluations before handing them back.
    pub drain_timeout_s: f64,
    /// Longest pause between reconnection attempts, seconds.
    pub reconnect_max_s: f64,
    /// How long one request for work waits at the coordinator, ms.
    pub poll_wait_ms: u32,
    /// `human` or `json` log lines (read by the binary).
    pub log_format: String,
    /// TLS: the CA of the coordinator's certificate (and the name to check), and this
    /// worker's certificate for a coordinator that requires one (mutual TLS).
    pub tls: Option<WorkerTls>,
    /// Serve Prometheus metrics (`/metrics`) and `/healthz` over HTTP here; none: off.
    pub metrics_listen: Option<std::net::SocketAddr>,
}

/// TLS settings of a worker.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkerTls {
    pub ca_cert: PathBuf,
    #[serde(default)]
    pub domain: Option<String>,
    /// PEM client certificate (mutual TLS); needs `key`.
    #[serde(default)]
    pub cert: Option<PathBuf>,
    /// PEM private key of `cert`.
    #[serde(default)]
    pub key: Option<PathBuf>,
}

impl Default for WorkerConfig {
    fn default() -> WorkerConfig {
        WorkerConfig {
            coordinator: "http://127.0.0.1:50051".into(),
            token: None,
            token_file: None,
            capacity: None,
            name: None,
            drain_timeout_s: 60.0,
            reconnect_max_s: 10.0,
            poll_wait_ms: 5000,
            log_format: "human".into(),
            tls: None,
            metrics_listen: None,
        }
    }
}

pub use mfprc_ops::daemon_config::ConfigError;

/// Environment variables the worker reads.
pub const ENV_VARS: &[(&str, &str)] = &[
    ("MFPRC_COORDINATOR", "coordinator"),
    ("MFPRC_TOKEN", "token"),
    ("MFPRC_TOKEN_FILE", "token_file"),
    ("MFPRC_CAPACITY", "capacity"),
    ("MFPRC_WORKER_NAME", "name"),
    ("MFPRC_LOG_FORMAT", "log_format"),
    ("MFPRC_METRICS_LISTEN", "metrics_listen"),
];

impl WorkerConfig {
    /// The defaults overlaid with the TOML file at `path`.
    pub fn from_file(path: &Path) -> Result<WorkerConfig, ConfigError> {
        mfprc_ops::daemon_config::read_toml(path)
    }

    /// Applies the [`ENV_VARS`] found by `var`.
    pub fn apply_env(&mut self, var: impl Fn(&str) -> Option<String>) -> Result<(), ConfigError> {
        if let Some(v) = var("MFPRC_COORDINATOR") {
            self.coordinator = v;
        }
        if let Some(v) = var("MFPRC_TOKEN") {
            self.token = Some(v);
        }
        if let Some(v) = var("MFPRC_TOKEN_FILE") {
            self.token_file = Some(PathBuf::from(v));
        }
        if let Some(v) = var("MFPRC_CAPACITY") {
            self.capacity = Some(v.parse().map_err(|e| ConfigError::Env {
                name: "MFPRC_CAPACITY".into(),
                message: format!("{e}"),
            })?);
        }
        if let Some(v) = var("MFPRC_WORKER_NAME") {
            self.name = Some(v);
        }
        if let Some(v) = var("MFPRC_LOG_FORMAT") {
            self.log_format = v;
        }
        if let Some(v) = var("MFPRC_METRICS_LISTEN") {
            self.metrics_listen = Some(v.parse().map_err(|e| ConfigError::Env {
                name: "MFPRC_METRICS_LISTEN".into(),
                message: format!("{e}"),
            })?);
        }
        Ok(())
    }

    /// Checks the values, resolves `token_file`, the default capacity and name.
    pub fn finish(mut self) -> Result<WorkerConfig, ConfigError> {
        mfprc_ops::daemon_config::resolve_token(&mut self.token, &mut self.token_file)?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get() as u32);
        let capacity = self.capacity.unwrap_or(cores);
        if !(1..=4096).contains(&capacity) {
            return Err(ConfigError::Invalid {
                field: "capacity",
                reason: format!("must be in 1..=4096, got {capacity}"),
            });
        }
        self.capacity = Some(capacity);
        if !(self.drain_timeout_s.is_finite() && self.drain_timeout_s >= 0.0) {
            return Err(ConfigError::Invalid {
                field: "drain_timeout_s",
                reason: "must be a non-negative number of seconds".into(),
            });
        }
        if !(self.reconnect_max_s.is_finite() && self.reconnect_max_s >= 0.01) {
            return Err(ConfigError::Invalid {
                field: "reconnect_max_s",
                reason: "must be at least 0.01 seconds".into(),
            });
        }
        if !matches!(self.log_format.as_str(), "human" | "json") {
            return Err(ConfigError::Invalid {
                field: "log_format",
                reason: format!("must be human or json, got `{}`", self.log_format),
            });
        }
        if let Some(t) = &self.tls
            && t.cert.is_some() != t.key.is_some()
        {
            return Err(ConfigError::Invalid {
                field: "tls.cert",
                reason: "a client certificate needs both `tls.cert` and `tls.key`".into(),
            });
        }
        if self.name.is_none() {
            let host = std::fs::read_to_string("/etc/hostname")
                .ok()
                .map(|h| h.trim().to_string())
                .filter(|h| !h.is_empty())
                .or_else(|| std::env::var("HOSTNAME").ok())
                .unwrap_or_else(|| "worker".into());
            self.name = Some(format!("{host}/{}", std::process::id()));
        }
        Ok(self)
    }

    /// Evaluations at once (after [`WorkerConfig::finish`]).
    pub fn capacity(&self) -> u32 {
        self.capacity.unwrap_or(1)
    }

    /// Drain timeout as a duration.
    pub fn drain_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.drain_timeout_s)
    }

    /// TLS settings for the channel.
    pub fn client_tls(&self) -> Option<ClientTls> {
        self.tls.as_ref().map(|t| ClientTls {
            ca_cert: t.ca_cert.clone(),
            domain: t.domain.clone(),
            cert: t.cert.clone(),
            key: t.key.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_deploy_example_parses() {
        let c: WorkerConfig =
            toml::from_str(include_str!("../../../deploy/config/worker.toml")).unwrap();
        assert_eq!(c.drain_timeout_s, 60.0);
    }

    #[test]
    fn unknown_keys_are_refused_and_env_wins() {
        assert!(toml::from_str::<WorkerConfig>("capacty = 2").is_err());
        let mut c: WorkerConfig = toml::from_str("capacity = 2").unwrap();
        c.apply_env(|k| (k == "MFPRC_CAPACITY").then(|| "3".to_string()))
            .unwrap();
        let c = c.finish().unwrap();
        assert_eq!(c.capacity(), 3);
    }
}
