//! The coordinator's Prometheus metrics at scrape time: what the driver measured
//! ([`CoordinatorMetrics`]) plus the core's counters and gauges read through the driver.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::Ordering;

use mfprc_ops::{Exposition, MetricsSource};

use crate::driver::Handle;
use crate::metrics::CoordinatorMetrics;

/// The `/metrics` source of a coordinator.
#[derive(Debug)]
pub struct CoordinatorMetricsSource {
    pub handle: Handle,
}

impl MetricsSource for CoordinatorMetricsSource {
    fn render(&self) -> Pin<Box<dyn Future<Output = String> + Send + '_>> {
        Box::pin(async move {
            let m: &Arc<CoordinatorMetrics> = self.handle.metrics();
            let mut e = Exposition::default();
            let stats =
                tokio::time::timeout(std::time::Duration::from_secs(2), self.handle.stats()).await;
            let up = matches!(stats, Ok(Ok(_)));
            if let Ok(Ok(s)) = stats {
                let runs: Vec<(&str, f64)> = s.runs.iter().map(|(k, v)| (*k, *v as f64)).collect();
                e.gauge_by("mfprc_runs", "Runs by state.", "state", &runs)
                    .gauge(
                        "mfprc_queue_depth",
                        "Jobs waiting for a worker.",
                        s.queued as f64,
                    )
                    .gauge(
                        "mfprc_leases_active",
                        "Jobs leased to workers now.",
                        s.leases as f64,
                    )
                    .gauge("mfprc_workers", "Registered workers.", s.workers as f64)
                    .gauge(
                        "mfprc_cache_entries",
                        "Results held in the result cache.",
                        s.cached as f64,
                    )
                    .counter(
                        "mfprc_jobs_dispatched_total",
                        "Leases handed out.",
                        s.core.dispatched,
                    )
                    .counter(
                        "mfprc_evaluations_total",
                        "Results accepted from workers.",
                        s.core.accepted,
                    )
                    .counter(
                        "mfprc_cache_hits_total",
                        "Candidates answered from the result cache.",
                        s.core.cache_hits,
                    )
                    .counter(
                        "mfprc_leases_expired_total",
                        "Leases revoked for silence.",
                        s.core.expired_leases,
                    )
                    .counter(
                        "mfprc_reports_refused_total",
                        "Malformed or unsupported results refused.",
                        s.core.refused_reports,
                    )
                    .counter(
                        "mfprc_reports_stale_total",
                        "Reports for leases no longer held.",
                        s.core.stale_reports,
                    )
                    .counter(
                        "mfprc_driver_stalls_total",
                        "Times the driver had not run, or ran one batch, for a while (time forgiven).",
                        s.core.stalls,
                    );
            }
            e.gauge(
                "mfprc_driver_up",
                "1 while the driver thread answers within 2 s.",
                if up { 1.0 } else { 0.0 },
            )
            .histogram(
                "mfprc_driver_batch_seconds",
                "Seconds per driver batch.",
                &m.batch_seconds,
            )
            .histogram(
                "mfprc_evaluation_seconds",
                "Seconds per accepted evaluation (worker-measured).",
                &m.evaluation_seconds,
            )
            .histogram(
                "mfprc_lease_seconds",
                "Seconds from a lease request to its jobs, for requests that found jobs queued.",
                &m.lease_seconds,
            )
            .histogram(
                "mfprc_lease_wait_seconds",
                "Seconds from a lease request to its jobs, for long polls that waited for work.",
                &m.lease_wait_seconds,
            );
            e.finish()
        })
    }

    fn healthy(&self) -> bool {
        self.handle
            .metrics()
            .driver_responsive
            .load(Ordering::Relaxed)
    }
}
