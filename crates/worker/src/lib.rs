//! The mfprc worker: connects to a coordinator, registers its capacity, pulls leased jobs,
//! evaluates them on blocking threads (never on the async runtime) and reports the results.
//!
//! * [`execute`]: one job, blocking and deterministic: where every job kind of
//!   `mfprc_runs::Job` is executed (an MF-PRC evaluation, `mfprc_reservoir::evaluate`; a
//!   closed loop of a study, `mfprc_attractor::run_closed_loop`, which also covers drive-only
//!   and pre-learning jobs; a test problem of `mfprc_nsga2::problems`).
//! * [`daemon`]: the connection, lease, heartbeat and shutdown loop.
//! * [`subjects`]: the subjects a study's jobs name by SHA-256, fetched once and kept.
//! * [`config`]: the daemon's configuration (TOML + environment).

pub mod config;
pub mod daemon;
pub mod execute;
pub mod subjects;

pub use config::{ConfigError, WorkerConfig, WorkerTls};
pub use daemon::{WorkerError, WorkerMetrics, WorkerStats, run, run_notifying};
pub use execute::execute;
