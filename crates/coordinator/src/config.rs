//! The coordinator's configuration: a TOML file (unknown keys refused), then environment
//! variables, then command-line flags (the binary applies those), over the defaults.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::store::{Durability, StoreOptions};
use mfprc_scheduler::CoreConfig;

/// Every setting of a coordinator daemon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoordinatorConfig {
    /// Address to listen on (default `127.0.0.1:50051`; port 0 picks a free port).
    pub listen: SocketAddr,
    /// The SQLite database (created if missing).
    pub database: PathBuf,
    /// `normal` (survives the process being killed) or `full` (also power loss).
    pub durability: Durability,
    /// Shared token every call must carry (`authorization: Bearer <token>`); none: open.
    pub token: Option<String>,
    /// File holding the token (first line), instead of `token`.
    pub token_file: Option<PathBuf>,
    /// Seconds without a heartbeat after which a lease is revoked and its job re-queued.
    pub lease_timeout_s: f64,
    /// Seconds between worker heartbeats.
    pub heartbeat_interval_s: f64,
    /// Expired leases of one job before its candidates are recorded failed.
    pub max_attempts: u32,
    /// Answer identical phenotypes under identical evaluation configs from earlier results.
    pub result_cache: bool,
    /// Most results held in the cache (least recently used evicted; each holds its
    /// diagnostics, ~1-2 KB for an MF-PRC evaluation).
    pub cache_entries: usize,
    /// Engine checkpoints kept per run (the newest; older ones are deleted).
    pub checkpoints_kept: u32,
    /// Serve Prometheus metrics (`/metrics`) and `/healthz` over HTTP here; none: off.
    pub metrics_listen: Option<SocketAddr>,
    /// `human` or `json` log lines.
    pub log_format: LogFormat,
    /// TLS (rustls); absent: plain HTTP/2.
    pub tls: Option<TlsConfig>,
}

/// Log line format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    #[default]
    Human,
    Json,
}

impl std::str::FromStr for LogFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<LogFormat, String> {
        match s {
            "human" => Ok(LogFormat::Human),
            "json" => Ok(LogFormat::Json),
            _ => Err(format!("log format must be human or json, got `{s}`")),
        }
    }
}

/// Certificate files of the server.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TlsConfig {
    /// PEM certificate chain.
    pub cert: PathBuf,
    /// PEM private key.
    pub key: PathBuf,
    /// PEM CA bundle: when set, clients must present a certificate it signed (mutual TLS).
    #[serde(default)]
    pub client_ca: Option<PathBuf>,
}

impl Default for CoordinatorConfig {
    fn default() -> CoordinatorConfig {
        CoordinatorConfig {
            listen: SocketAddr::from(([127, 0, 0, 1], 50051)),
            database: PathBuf::from("mfprc-coordinator.sqlite"),
            durability: Durability::Normal,
            token: None,
            token_file: None,
            lease_timeout_s: 30.0,
            heartbeat_interval_s: 5.0,
            max_attempts: 5,
            result_cache: true,
            cache_entries: 20_000,
            checkpoints_kept: 2,
            metrics_listen: None,
            log_format: LogFormat::Human,
            tls: None,
        }
    }
}

pub use mfprc_ops::daemon_config::ConfigError;

/// Environment variables the coordinator reads (names and what they set).
pub const ENV_VARS: &[(&str, &str)] = &[
    ("MFPRC_LISTEN", "listen"),
    ("MFPRC_DATABASE", "database"),
    ("MFPRC_TOKEN", "token"),
    ("MFPRC_TOKEN_FILE", "token_file"),
    ("MFPRC_LEASE_TIMEOUT_S", "lease_timeout_s"),
    ("MFPRC_LOG_FORMAT", "log_format"),
    ("MFPRC_METRICS_LISTEN", "metrics_listen"),
];

impl CoordinatorConfig {
    /// The defaults overlaid with the TOML file at `path`.
    pub fn from_file(path: &Path) -> Result<CoordinatorConfig, ConfigError> {
        mfprc_ops::daemon_config::read_toml(path)
    }

    /// Applies the [`ENV_VARS`] found by `var` (e.g. `|k| std::env::var(k).ok()`).
    pub fn apply_env(&mut self, var: impl Fn(&str) -> Option<String>) -> Result<(), ConfigError> {
        let bad = |name: &str, message: String| ConfigError::Env {
            name: name.to_string(),
            message,
        };
        if let Some(v) = var("MFPRC_LISTEN") {
            self.listen = v.parse().map_err(|e| bad("MFPRC_LISTEN", format!("{e}")))?;
        }
        if let Some(v) = var("MFPRC_DATABASE") {
            self.database = PathBuf::from(v);
        }
        if let Some(v) = var("MFPRC_TOKEN") {
            self.token = Some(v);
        }
        if let Some(v) = var("MFPRC_TOKEN_FILE") {
            self.token_file = Some(PathBuf::from(v));
        }
        if let Some(v) = var("MFPRC_LEASE_TIMEOUT_S") {
            self.lease_timeout_s = v
                .parse()
                .map_err(|e| bad("MFPRC_LEASE_TIMEOUT_S", format!("{e}")))?;
        }
        if let Some(v) = var("MFPRC_LOG_FORMAT") {
            self.log_format = v.parse().map_err(|e: String| bad("MFPRC_LOG_FORMAT", e))?;
        }
        if let Some(v) = var("MFPRC_METRICS_LISTEN") {
            self.metrics_listen = Some(
                v.parse()
                    .map_err(|e| bad("MFPRC_METRICS_LISTEN", format!("{e}")))?,
            );
        }
        Ok(())
    }

    /// Checks the values and resolves `token_file` into `token`.
    pub fn finish(mut self) -> Result<CoordinatorConfig, ConfigError> {
        let secs = |field: &'static str, v: f64| {
            if v.is_finite() && (0.05..=86_400.0).contains(&v) {
                Ok(())
            } else {
                Err(ConfigError::Invalid {
                    field,
                    reason: format!("must be between 0.05 and 86400 seconds, got {v}"),
                })
            }
        };
        secs("lease_timeout_s", self.lease_timeout_s)?;
        secs("heartbeat_interval_s", self.heartbeat_interval_s)?;
        if self.heartbeat_interval_s * 2.0 > self.lease_timeout_s {
            return Err(ConfigError::Invalid {
                field: "heartbeat_interval_s",
                reason: "must be at most half of lease_timeout_s".into(),
            });
        }
        if self.checkpoints_kept == 0 {
            return Err(ConfigError::Invalid {
                field: "checkpoints_kept",
                reason: "must be at least 1 (a run resumes from its newest checkpoint)".into(),
            });
        }
        if self.max_attempts == 0 {
            return Err(ConfigError::Invalid {
                field: "max_attempts",
                reason: "must be at least 1".into(),
            });
        }
        mfprc_ops::daemon_config::resolve_token(&mut self.token, &mut self.token_file)?;
        Ok(self)
    }

    /// The store's settings.
    pub fn store(&self) -> StoreOptions {
        StoreOptions {
            durability: self.durability,
            checkpoints_kept: self.checkpoints_kept,
        }
    }

    /// The core's settings.
    pub fn core(&self) -> CoreConfig {
        CoreConfig {
            lease_timeout: Duration::from_secs_f64(self.lease_timeout_s),
            heartbeat_interval: Duration::from_secs_f64(self.heartbeat_interval_s),
            max_attempts: self.max_attempts,
            result_cache: self.result_cache,
            cache_entries: self.cache_entries,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_are_refused() {
        let e = toml::from_str::<CoordinatorConfig>("listn = \"127.0.0.1:1\"").unwrap_err();
        assert!(e.to_string().contains("listn"), "{e}");
    }

    #[test]
    fn the_deploy_example_parses() {
        let c: CoordinatorConfig =
            toml::from_str(include_str!("../../../deploy/config/coordinator.toml")).unwrap();
        assert_eq!(c.lease_timeout_s, 30.0);
        assert_eq!(c.listen, CoordinatorConfig::default().listen);
    }

    #[test]
    fn env_overrides_file() {
        let mut c: CoordinatorConfig = toml::from_str("database = \"a.sqlite\"").unwrap();
        c.apply_env(|k| (k == "MFPRC_DATABASE").then(|| "b.sqlite".to_string()))
            .unwrap();
        assert_eq!(c.database, PathBuf::from("b.sqlite"));
        assert!(c.finish().is_ok());
    }
}
