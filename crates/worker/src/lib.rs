//! The mfprc worker: connects to a coordinator, registers its capacity, pulls leased jobs,
//! evaluates them on blocking threads (never on the async runtime) and reports the results.
//!
//! * [`execute`]: one job, blocking and deterministic (MF-PRC evaluation or test problem).
//! * [`daemon`]: the connection, lease, heartbeat and shutdown loop.
//! * [`config`]: the daemon's configuration (TOML + environment).

pub mod config;
pub mod daemon;
pub mod execute;

pub use config::{ConfigError, WorkerConfig, WorkerTls};
pub use daemon::{WorkerError, WorkerMetrics, WorkerStats, run, run_notifying};
pub use execute::execute;
