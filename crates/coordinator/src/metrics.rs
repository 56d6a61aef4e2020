//! What the coordinator's driver measures as it goes (batch latency, evaluation times,
//! whether it answers), for its Prometheus metrics (`metrics_source`).

use std::sync::atomic::AtomicBool;

use mfprc_ops::Histogram;
use mfprc_ops::metrics::{EVALUATION_BUCKETS, LATENCY_BUCKETS, LEASE_BUCKETS};

/// Metrics the driver thread records.
#[derive(Debug)]
pub struct CoordinatorMetrics {
    /// Seconds per driver batch (handling, persisting, answering).
    pub batch_seconds: Histogram,
    /// Seconds per accepted evaluation, as the worker measured it.
    pub evaluation_seconds: Histogram,
    /// Seconds from a worker's lease request to its answer (sent once the batch is
    /// persisted), for requests that found jobs queued.
    pub lease_seconds: Histogram,
    /// The same for long polls that waited for work before they got jobs.
    pub lease_wait_seconds: Histogram,
    /// Whether the driver answered the last health probe in time.
    pub driver_responsive: AtomicBool,
}

impl Default for CoordinatorMetrics {
    fn default() -> CoordinatorMetrics {
        CoordinatorMetrics {
            batch_seconds: Histogram::new(LATENCY_BUCKETS),
            evaluation_seconds: Histogram::new(EVALUATION_BUCKETS),
            lease_seconds: Histogram::new(LEASE_BUCKETS),
            lease_wait_seconds: Histogram::new(LEASE_BUCKETS),
            driver_responsive: AtomicBool::new(true),
        }
    }
}
