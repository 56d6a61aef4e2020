//! What the coordinator's driver measures as it goes (batch latency, evaluation times,
//! whether it answers), for its Prometheus metrics (`metrics_source`).

use std::sync::atomic::AtomicBool;

use mfprc_ops::Histogram;
use mfprc_ops::metrics::{EVALUATION_BUCKETS, LATENCY_BUCKETS};

/// Metrics the driver thread records.
#[derive(Debug)]
pub struct CoordinatorMetrics {
    /// Seconds per driver batch (handling, persisting, answering).
    pub batch_seconds: Histogram,
    /// Seconds per accepted evaluation, as the worker measured it.
    pub evaluation_seconds: Histogram,
    /// Whether the driver answered the last health probe in time.
    pub driver_responsive: AtomicBool,
}

impl Default for CoordinatorMetrics {
    fn default() -> CoordinatorMetrics {
        CoordinatorMetrics {
            batch_seconds: Histogram::new(LATENCY_BUCKETS),
            evaluation_seconds: Histogram::new(EVALUATION_BUCKETS),
            driver_responsive: AtomicBool::new(true),
        }
    }
}
