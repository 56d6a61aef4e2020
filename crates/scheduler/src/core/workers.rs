//! Workers, leases, reports and expiry: the half of the core that talks to workers.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mfprc_nsga2::Outcome;
use mfprc_runs::{CacheKey, EvaluationRecord, JobResult};

use super::{Core, Lease, WorkEntry, Worker};
use crate::cache::Cached;
use crate::interface::{Assignment, CoreError, LeaseId, ReportAck, WorkerId, WorkerView};

impl Core {
    /// Registers a worker that evaluates `capacity` jobs at once.
    pub fn register(&mut self, now: Instant, name: &str, capacity: u32) -> WorkerId {
        self.next_worker += 1;
        let id = format!("w{}-{:016x}", self.next_worker, self.epoch);
        tracing::info!(worker_id = %id, name, capacity, "worker registered");
        self.workers.insert(
            id.clone(),
            Worker {
                name: name.to_string(),
                capacity: capacity.max(1),
                last_seen: now,
                leases: BTreeSet::new(),
                registered: now,
                accepted: 0,
            },
        );
        id
    }

    /// What each registered worker is doing at `now`, in id order.
    pub fn worker_views(&self, now: Instant) -> Vec<WorkerView> {
        self.workers
            .iter()
            .map(|(id, w)| WorkerView {
                id: id.clone(),
                name: w.name.clone(),
                capacity: w.capacity,
                leases: w.leases.len(),
                accepted: w.accepted,
                seen_s_ago: now.saturating_duration_since(w.last_seen).as_secs_f64(),
                registered_s_ago: now.saturating_duration_since(w.registered).as_secs_f64(),
            })
            .collect()
    }

    /// Removes a worker; its leases are re-queued.
    pub fn deregister(&mut self, worker: &str) -> Result<(), CoreError> {
        let w = self
            .workers
            .remove(worker)
            .ok_or_else(|| CoreError::UnknownWorker(worker.to_string()))?;
        tracing::info!(worker_id = %worker, name = %w.name, leases = w.leases.len(), "worker left");
        for lease_id in w.leases {
            self.revoke(lease_id, false);
        }
        Ok(())
    }

    /// Leases up to `max` jobs (bounded by the worker's free capacity), oldest first.
    pub fn acquire(
        &mut self,
        now: Instant,
        worker: &str,
        max: u32,
    ) -> Result<Vec<Assignment>, CoreError> {
        let w = self
            .workers
            .get_mut(worker)
            .ok_or_else(|| CoreError::UnknownWorker(worker.to_string()))?;
        w.last_seen = now;
        let free = (w.capacity as usize).saturating_sub(w.leases.len());
        let want = free.min(max as usize);
        let mut out = Vec::new();
        if want == 0 {
            return Ok(out);
        }
        let mut chosen = Vec::new();
        for &(seq, key) in &self.queue {
            if chosen.len() == want {
                break;
            }
            if self.work[&key].excluded.contains(worker) {
                continue;
            }
            chosen.push((seq, key));
        }
        let deadline = now + self.config.lease_timeout;
        for (seq, key) in chosen {
            self.queue.remove(&(seq, key));
            let lease_id = self.new_lease_id();
            let entry = self.work.get_mut(&key).expect("queued entries exist");
            entry.lease = Some(lease_id);
            let (run_id, candidate_id) = entry.waiters[0];
            self.leases.insert(
                lease_id,
                Lease {
                    key,
                    worker: worker.to_string(),
                    deadline,
                },
            );
            if let Some(run) = self.runs.get_mut(&run_id) {
                run.dispatched += 1;
            }
            self.stats.dispatched += 1;
            out.push(Assignment {
                lease_id,
                run_id,
                candidate_id,
                job: entry.job.clone(),
            });
        }
        let w = self.workers.get_mut(worker).expect("checked above");
        for a in &out {
            w.leases.insert(a.lease_id);
        }
        Ok(out)
    }

    /// A lease id never handed out by this core before (0 is kept for "no lease").
    fn new_lease_id(&mut self) -> LeaseId {
        loop {
            self.next_lease = self.next_lease.wrapping_add(1);
            let id = mix64(self.epoch.wrapping_add(self.next_lease));
            if id != 0 {
                return id;
            }
        }
    }

    /// Extends the listed leases the worker holds; returns those it no longer holds.
    pub fn heartbeat(
        &mut self,
        now: Instant,
        worker: &str,
        leases: &[LeaseId],
    ) -> Result<Vec<LeaseId>, CoreError> {
        let w = self
            .workers
            .get_mut(worker)
            .ok_or_else(|| CoreError::UnknownWorker(worker.to_string()))?;
        w.last_seen = now;
        let deadline = now + self.config.lease_timeout;
        let mut revoked = Vec::new();
        for id in leases {
            match self.leases.get_mut(id) {
                Some(l) if l.worker == worker => l.deadline = deadline,
                _ => revoked.push(*id),
            }
        }
        Ok(revoked)
    }

    /// Hands leases back (a worker shutting down): their entries are re-queued at once.
    pub fn release(&mut self, worker: &str, leases: &[LeaseId]) -> Result<(), CoreError> {
        if !self.workers.contains_key(worker) {
            return Err(CoreError::UnknownWorker(worker.to_string()));
        }
        for id in leases {
            if self.leases.get(id).is_some_and(|l| l.worker == worker) {
                self.revoke(*id, false);
            }
        }
        Ok(())
    }

    /// Revokes a lease and re-queues its entry; `expired` counts an attempt.
    fn revoke(&mut self, lease_id: LeaseId, expired: bool) -> Option<CacheKey> {
        let lease = self.leases.remove(&lease_id)?;
        if let Some(w) = self.workers.get_mut(&lease.worker) {
            w.leases.remove(&lease_id);
        }
        let entry = self.work.get_mut(&lease.key)?;
        if entry.lease == Some(lease_id) {
            entry.lease = None;
            if expired {
                entry.attempts += 1;
            }
            self.queue.insert((entry.seq, lease.key));
        }
        Some(lease.key)
    }

    /// Takes a worker's result for a lease (see the module docs for the rules).
    pub fn report(
        &mut self,
        now: Instant,
        now_unix_ms: i64,
        worker: &str,
        lease_id: LeaseId,
        result: JobResult,
    ) -> Result<ReportAck, CoreError> {
        if let Some(w) = self.workers.get_mut(worker) {
            w.last_seen = now;
        }
        let Some(lease) = self.leases.get(&lease_id) else {
            self.stats.stale_reports += 1;
            tracing::debug!(worker_id = %worker, lease_id, "report for an unknown lease ignored");
            return Ok(ReportAck {
                accepted: false,
                reason: "unknown lease (expired, released, revoked or already reported)".into(),
            });
        };
        if lease.worker != worker {
            self.stats.refused_reports += 1;
            tracing::warn!(worker_id = %worker, lease_id, owner = %lease.worker, "report for another worker's lease refused");
            return Err(CoreError::NotYourLease { lease_id });
        }
        let key = lease.key;
        let Some(entry) = self.work.get(&key) else {
            self.leases.remove(&lease_id);
            return Ok(ReportAck {
                accepted: false,
                reason: "nobody waits for this result any more".into(),
            });
        };
        let problem = if result.unsupported {
            Some("the worker cannot run this job kind".to_string())
        } else if result.objectives.len() != entry.n_objectives {
            Some(format!(
                "{} objectives, expected {}",
                result.objectives.len(),
                entry.n_objectives
            ))
        } else if let Some(i) = result.objectives.iter().position(|x| !x.is_finite()) {
            Some(format!(
                "objective {i} is not finite ({})",
                result.objectives[i]
            ))
        } else if !(result.duration_s.is_finite() && result.duration_s >= 0.0) {
            Some(format!("duration {} is not a time", result.duration_s))
        } else {
            None
        };
        if let Some(reason) = problem {
            self.stats.refused_reports += 1;
            tracing::warn!(worker_id = %worker, lease_id, %reason, "result refused; job re-queued for other workers");
            self.revoke(lease_id, false);
            let mut refusals = 0;
            if let Some(entry) = self.work.get_mut(&key) {
                entry.excluded.insert(worker.to_string());
                entry.refusals += 1;
                entry.refusal = Some(reason.clone());
                refusals = entry.refusals;
            }
            if refusals >= self.config.max_attempts {
                self.abandon_refused(key, now_unix_ms);
            } else {
                self.note_stuck(now);
            }
            return Err(CoreError::InvalidResult { lease_id, reason });
        }
        // Accept.
        self.stats.accepted += 1;
        self.leases.remove(&lease_id);
        if let Some(w) = self.workers.get_mut(worker) {
            w.leases.remove(&lease_id);
            w.accepted += 1;
        }
        let entry = self.work.remove(&key).expect("checked above");
        self.queue.remove(&(entry.seq, key));
        let outcome = Outcome::Objectives(result.objectives);
        if self.config.result_cache {
            self.cache.insert(
                key,
                Cached {
                    outcome: outcome.clone(),
                    failure: result.failure.clone(),
                    diagnostics: Arc::from(result.diagnostics_json.as_str()),
                },
            );
        }
        self.resolve(
            entry,
            key,
            outcome,
            result.failure,
            worker,
            lease_id,
            result.duration_s,
            result.diagnostics_json,
            now_unix_ms,
        );
        Ok(ReportAck {
            accepted: true,
            reason: String::new(),
        })
    }

    /// Tells an entry's outcome to every candidate waiting for it.
    #[allow(clippy::too_many_arguments)]
    fn resolve(
        &mut self,
        entry: WorkEntry,
        key: CacheKey,
        outcome: Outcome,
        failure: Option<String>,
        worker: &str,
        lease_id: LeaseId,
        duration_s: f64,
        diagnostics_json: String,
        now_unix_ms: i64,
    ) {
        let mut advanced_runs = Vec::new();
        for (i, &(run_id, candidate_id)) in entry.waiters.iter().enumerate() {
            let Some(run) = self.runs.get_mut(&run_id) else {
                continue;
            };
            let first = i == 0;
            if !first {
                run.cache_hits += 1;
                self.stats.cache_hits += 1;
            }
            let record = EvaluationRecord {
                run_id,
                candidate_id,
                generation: run.plan.generation(),
                genes: entry.job.genes().to_vec(),
                outcome: outcome.clone(),
                failure: failure.clone(),
                worker_id: worker.to_string(),
                lease_id,
                duration_s,
                cached: !first,
                // Every candidate answered by this evaluation shows its diagnostics.
                diagnostics_json: diagnostics_json.clone(),
                cache_key: key,
            };
            if self.tell(run_id, candidate_id, record, true, now_unix_ms) {
                advanced_runs.push(run_id);
            }
        }
        for run_id in advanced_runs {
            self.schedule(run_id, now_unix_ms);
        }
    }

    /// Revokes expired leases and forgets silent workers; entries leased too often are
    /// recorded failed.
    pub fn tick(&mut self, now: Instant, now_unix_ms: i64) {
        self.note_stuck(now);
        let stuck: Vec<CacheKey> = self
            .work
            .iter()
            .filter(|(_, e)| {
                e.stuck_since
                    .is_some_and(|t| t + self.config.lease_timeout <= now)
            })
            .map(|(k, _)| *k)
            .collect();
        for key in stuck {
            self.abandon_refused(key, now_unix_ms);
        }
        let gone: Vec<WorkerId> = self
            .workers
            .iter()
            .filter(|(_, w)| w.last_seen + self.config.lease_timeout <= now)
            .map(|(id, _)| id.clone())
            .collect();
        for id in gone {
            tracing::warn!(worker_id = %id, "worker stopped heartbeating; its leases are re-queued");
            if let Some(w) = self.workers.remove(&id) {
                for lease_id in w.leases {
                    self.stats.expired_leases += 1;
                    self.expire(lease_id, now_unix_ms);
                }
            }
        }
        let expired: Vec<LeaseId> = self
            .leases
            .iter()
            .filter(|(_, l)| l.deadline <= now)
            .map(|(id, _)| *id)
            .collect();
        for lease_id in expired {
            tracing::warn!(lease_id, "lease expired; job re-queued");
            self.stats.expired_leases += 1;
            self.expire(lease_id, now_unix_ms);
        }
    }

    fn expire(&mut self, lease_id: LeaseId, now_unix_ms: i64) {
        let Some(key) = self.revoke(lease_id, true) else {
            return;
        };
        let attempts = self.work.get(&key).map_or(0, |e| e.attempts);
        if attempts >= self.config.max_attempts {
            let entry = self.work.remove(&key).expect("revoke found it");
            self.queue.remove(&(entry.seq, key));
            tracing::error!(
                lease_id,
                attempts,
                "job abandoned after repeated lease expiry; its candidates are recorded failed"
            );
            let failure = Some(format!("abandoned after {attempts} expired leases"));
            self.resolve(
                entry,
                key,
                Outcome::Failed,
                failure,
                "",
                lease_id,
                0.0,
                String::new(),
                now_unix_ms,
            );
        }
    }

    /// Marks queued entries that no registered worker may take (every one sent a refused
    /// result) as stuck from `now`, and clears the mark where some worker may. With no
    /// worker at all, an entry just waits: that is not its fault.
    pub(super) fn note_stuck(&mut self, now: Instant) {
        let workers = &self.workers;
        for (_, key) in &self.queue {
            let Some(entry) = self.work.get_mut(key) else {
                continue;
            };
            if entry.excluded.is_empty() {
                continue;
            }
            let servable =
                workers.is_empty() || workers.keys().any(|w| !entry.excluded.contains(w));
            if servable {
                entry.stuck_since = None;
            } else {
                entry.stuck_since.get_or_insert(now);
            }
        }
    }

    /// A job whose results keep being refused is not the workers' fault: the runs waiting
    /// for it end failed with the reason, instead of waiting forever.
    fn abandon_refused(&mut self, key: CacheKey, now_unix_ms: i64) {
        let Some(entry) = self.work.get(&key) else {
            return;
        };
        let reason = entry.refusal.clone().unwrap_or_default();
        let error = format!(
            "the job of candidate {} was refused {} time(s) by {} worker(s), last: {reason}",
            entry.waiters.first().map_or(0, |w| w.1.0),
            entry.refusals,
            entry.excluded.len(),
        );
        let runs: Vec<_> = entry.waiters.iter().map(|w| w.0).collect();
        tracing::error!(%error, "job abandoned; its runs fail");
        for run_id in runs {
            self.fail(run_id, now_unix_ms, error.clone());
        }
        self.drop_entry(key);
    }

    /// The driver did not run for `stall` (the process was paused, or starved): no
    /// heartbeat could be heard meanwhile, so that time does not count towards any lease,
    /// worker silence or stuck entry.
    pub fn forgive(&mut self, stall: Duration) {
        self.stats.stalls += 1;
        for lease in self.leases.values_mut() {
            lease.deadline += stall;
        }
        for worker in self.workers.values_mut() {
            worker.last_seen += stall;
        }
        for entry in self.work.values_mut() {
            if let Some(t) = &mut entry.stuck_since {
                *t += stall;
            }
        }
    }
}

/// SplitMix64's finaliser: a bijection on u64 that scatters consecutive inputs.
fn mix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
