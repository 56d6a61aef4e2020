//! Operations plumbing shared by the mfprc daemons: lock-free metric types rendered in the
//! Prometheus text format, a minimal HTTP/1.1 endpoint serving them (`/metrics`, `/healthz`),
//! systemd `sd_notify` messages (readiness, watchdog) over `$NOTIFY_SOCKET`, and what the two
//! daemons' configuration loading shares ([`daemon_config`]: a TOML file over the defaults,
//! a token file, the error type).
//!
//! Nothing here knows about runs or evaluations: the daemons own their metrics and render
//! them with [`Exposition`].

pub mod daemon_config;
pub mod http;
pub mod metrics;
pub mod systemd;

pub use http::MetricsSource;
pub use http::{MetricsServer, serve_metrics};
pub use metrics::{Counter, Exposition, Gauge, Histogram};
pub use systemd::Notifier;
