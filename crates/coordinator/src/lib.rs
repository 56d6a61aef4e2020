//! The mfprc coordinator: runs NSGA-II for every submitted run and dispatches candidate
//! evaluations to workers under leases.
//!
//! * [`core`]: the sans-io state machine (engines, work queue, leases, result cache): the
//!   `mfprc-scheduler` crate, which builds without tokio, tonic or SQLite.
//! * [`store`]: the embedded SQLite store (runs, evaluations, checkpoints).
//! * [`driver`]: the thread that owns both and persists before it acknowledges.
//! * [`service`]: the gRPC services and the one error-to-status mapping.
//! * [`server`]: start-up (restore), health, reflection, TLS, token, graceful shutdown.
//! * [`config`]: the daemon's configuration (TOML + environment).
//! * [`metrics`]: what the driver measures; [`metrics_source`]: the Prometheus metrics
//!   (served by `mfprc_ops` when enabled).

pub mod config;
pub mod driver;
pub mod metrics;
pub mod metrics_source;
pub mod server;
pub mod service;
pub mod store;

/// The sans-io scheduling core (the `mfprc-scheduler` crate).
pub use mfprc_scheduler as core;

pub use config::{ConfigError, CoordinatorConfig, LogFormat, TlsConfig};
pub use core::{
    Action, Assignment, Core, CoreConfig, CoreError, CoreStats, LeaseId, WorkerId, WorkerView,
};
pub use driver::{DriverError, Handle};
pub use server::{Coordinator, CoordinatorError};
pub use store::{Durability, Store, StoreError, StoreOptions};
