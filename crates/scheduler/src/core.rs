//! The [`Core`] itself and the half of it that runs runs: submission, restore, scheduling of
//! a run's jobs, telling results to its plan, cancel and delete. The half that talks to workers
//! is [`workers`].

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::sync::Arc;
use std::time::Instant;

use mfprc_nsga2::{CandidateId, Engine, TellProgress};
use mfprc_runs::{
    CacheKey, EncodedSubject, EvaluationRecord, Job, RunEvent, RunId, RunPlan, RunResults,
    RunState, RunSummary, SubjectId,
};

use crate::cache::{Cached, ResultCache};
use crate::interface::{Action, CoreConfig, CoreError, CoreStats, LeaseId, StoredRun, WorkerId};
use crate::plan::Plan;

mod workers;

#[derive(Debug)]
struct Run {
    plan: Plan,
    spec_toml: String,
    request_id: Option<String>,
    state: RunState,
    created_unix_ms: i64,
    finished_unix_ms: Option<i64>,
    error: Option<String>,
    cache_hits: u64,
    dispatched: u64,
    /// Candidates of the current generation waiting in a work entry.
    tracked: HashSet<CandidateId>,
    /// Evaluations found in the store on restart, not yet told.
    stored: HashMap<CandidateId, EvaluationRecord>,
}

#[derive(Debug)]
struct WorkEntry {
    job: Job,
    n_objectives: usize,
    /// Candidates waiting for this result, in the order they asked.
    waiters: Vec<(RunId, CandidateId)>,
    lease: Option<LeaseId>,
    seq: u64,
    /// Leases that expired (the worker went silent or died).
    attempts: u32,
    /// Results refused (malformed or `unsupported`), and the last reason.
    refusals: u32,
    refusal: Option<String>,
    /// Workers that must not get this entry again (they sent a refused result).
    excluded: HashSet<WorkerId>,
    /// Since when every registered worker is excluded (the entry cannot be served).
    stuck_since: Option<Instant>,
}

#[derive(Debug)]
struct Lease {
    key: CacheKey,
    worker: WorkerId,
    deadline: Instant,
}

#[derive(Debug)]
struct Worker {
    name: String,
    capacity: u32,
    last_seen: Instant,
    leases: BTreeSet<LeaseId>,
    /// When it registered, and the results accepted from it since (its throughput).
    registered: Instant,
    accepted: u64,
}

/// The coordinator's state machine (module docs).
#[derive(Debug)]
pub struct Core {
    config: CoreConfig,
    epoch: u64,
    runs: BTreeMap<RunId, Run>,
    work: HashMap<CacheKey, WorkEntry>,
    queue: BTreeSet<(u64, CacheKey)>,
    next_seq: u64,
    leases: HashMap<LeaseId, Lease>,
    workers: BTreeMap<WorkerId, Worker>,
    cache: ResultCache,
    /// Idempotency keys of submitted runs.
    request_ids: HashMap<String, RunId>,
    next_run_id: RunId,
    next_lease: u64,
    next_worker: u64,
    actions: Vec<Action>,
    stats: CoreStats,
}

impl Core {
    /// An empty core. `epoch` tells this process's lease and worker ids apart from those of
    /// earlier processes (the shell picks it at random).
    pub fn new(config: CoreConfig, epoch: u64) -> Core {
        let cache_entries = if config.result_cache {
            config.cache_entries
        } else {
            0
        };
        Core {
            config,
            epoch,
            runs: BTreeMap::new(),
            work: HashMap::new(),
            queue: BTreeSet::new(),
            next_seq: 0,
            leases: HashMap::new(),
            workers: BTreeMap::new(),
            cache: ResultCache::new(cache_entries),
            request_ids: HashMap::new(),
            next_run_id: 1,
            next_lease: 0,
            next_worker: 0,
            actions: Vec::new(),
            stats: CoreStats::default(),
        }
    }

    /// The settings.
    pub fn config(&self) -> &CoreConfig {
        &self.config
    }

    /// Lifetime counters.
    pub fn stats(&self) -> CoreStats {
        self.stats
    }

    /// The actions queued since the last call, in order.
    pub fn drain_actions(&mut self) -> Vec<Action> {
        std::mem::take(&mut self.actions)
    }

    /// `true` when some entry waits for a lease.
    pub fn has_queued_work(&self) -> bool {
        !self.queue.is_empty()
    }

    /// Entries waiting for a lease and leases out.
    pub fn queue_len(&self) -> (usize, usize) {
        (self.queue.len(), self.leases.len())
    }

    /// Runs by state, every state listed.
    pub fn run_counts(&self) -> Vec<(&'static str, u64)> {
        [
            RunState::Running,
            RunState::Finished,
            RunState::Failed,
            RunState::Cancelled,
        ]
        .into_iter()
        .map(|state| {
            let n = self.runs.values().filter(|r| r.state == state).count();
            (state.as_str(), n as u64)
        })
        .collect()
    }

    /// Results held in the cache.
    pub fn cache_len(&self) -> usize {
        self.cache.len()
    }

    /// Registered workers.
    pub fn worker_count(&self) -> usize {
        self.workers.len()
    }

    /// When [`Core::tick`] has something to do next.
    pub fn next_deadline(&self) -> Option<Instant> {
        let lease = self.leases.values().map(|l| l.deadline).min();
        let worker = self
            .workers
            .values()
            .map(|w| w.last_seen + self.config.lease_timeout)
            .min();
        let stuck = self
            .work
            .values()
            .filter_map(|e| e.stuck_since)
            .map(|t| t + self.config.lease_timeout)
            .min();
        lease.into_iter().chain(worker).chain(stuck).min()
    }

    // ----- runs -----

    /// Starts a new run from a validated spec; `spec_toml` is stored as given.
    pub fn submit(
        &mut self,
        now_unix_ms: i64,
        spec: impl Into<RunPlan>,
        spec_toml: String,
    ) -> Result<RunId, CoreError> {
        self.submit_keyed(now_unix_ms, spec, spec_toml, None)
            .map(|(id, _)| id)
    }

    /// Like [`Core::submit`] with the client's idempotency key: a key seen before with the
    /// same spec text answers the run it created (`false`: not new); with another text it
    /// is refused.
    pub fn submit_keyed(
        &mut self,
        now_unix_ms: i64,
        spec: impl Into<RunPlan>,
        spec_toml: String,
        request_id: Option<String>,
    ) -> Result<(RunId, bool), CoreError> {
        if let Some(key) = &request_id
            && let Some(&run_id) = self.request_ids.get(key)
        {
            return match self.runs.get(&run_id) {
                Some(run) if run.spec_toml == spec_toml => Ok((run_id, false)),
                _ => Err(CoreError::RequestIdReused {
                    request_id: key.clone(),
                    run_id,
                }),
            };
        }
        let spec: RunPlan = spec.into();
        let spec_json = spec.to_json();
        let plan = Plan::new(spec, None).map_err(CoreError::Engine)?;
        let run_id = self.next_run_id;
        self.next_run_id += 1;
        self.actions.push(Action::InsertRun {
            run_id,
            name: plan.name().to_string(),
            spec_toml: spec_toml.clone(),
            spec_json,
            created_unix_ms: now_unix_ms,
            request_id: request_id.clone(),
        });
        if let Some(engine) = plan.checkpoint() {
            self.actions.push(Action::StoreCheckpoint {
                run_id,
                generation: 0,
                engine,
            });
        }
        tracing::info!(run_id, name = %plan.name(), kind = plan.kind(), evaluations = plan.total_evaluations(), "run submitted");
        if let Some(key) = &request_id {
            self.request_ids.insert(key.clone(), run_id);
        }
        self.runs.insert(
            run_id,
            Run {
                plan,
                spec_toml,
                request_id,
                state: RunState::Running,
                created_unix_ms: now_unix_ms,
                finished_unix_ms: None,
                error: None,
                cache_hits: 0,
                dispatched: 0,
                tracked: HashSet::new(),
                stored: HashMap::new(),
            },
        );
        self.schedule(run_id, now_unix_ms);
        Ok((run_id, true))
    }

    /// Restores every stored run (at start-up): first the result cache from all of them,
    /// then each run in id order (see [`Core::restore_run`]).
    pub fn restore_all(&mut self, runs: Vec<StoredRun>, now_unix_ms: i64) {
        self.warm_cache(runs.iter().rev().flat_map(|r| r.evaluations.iter().rev()));
        for run in runs {
            self.restore_run(run, now_unix_ms);
        }
    }

    /// Fills the result cache from stored evaluations, newest first, up to its capacity.
    pub fn warm_cache<'a>(&mut self, newest_first: impl IntoIterator<Item = &'a EvaluationRecord>) {
        for record in newest_first {
            if record.outcome.is_valid() {
                self.cache
                    .insert_if_absent(record.cache_key, || Cached::of(record));
            }
        }
    }

    /// Restores a stored run (at start-up, in run-id order): its latest checkpoint, then
    /// every stored evaluation of the current generation is told again, so nothing stored
    /// is evaluated twice. Unfinished runs continue; a run that cannot be restored is
    /// marked failed.
    pub fn restore_run(&mut self, stored: StoredRun, now_unix_ms: i64) -> RunId {
        let run_id = stored.run_id;
        self.next_run_id = self.next_run_id.max(run_id + 1);
        let plan = RunPlan::from_json(&stored.spec_json)
            .map_err(|e| format!("stored spec: {e}"))
            .and_then(|spec| Plan::new(spec, stored.checkpoint.as_deref()));
        let plan = match plan {
            Ok(plan) => plan,
            Err(e) => {
                // Keep a placeholder so the run is listed; it cannot continue.
                self.insert_failed(run_id, &stored, e);
                return run_id;
            }
        };
        if let Some(key) = &stored.request_id {
            self.request_ids.insert(key.clone(), run_id);
        }
        let mut run = Run {
            plan,
            spec_toml: stored.spec_toml,
            request_id: stored.request_id,
            state: stored.state,
            created_unix_ms: stored.created_unix_ms,
            finished_unix_ms: stored.finished_unix_ms,
            error: stored.error,
            cache_hits: stored.cache_hits,
            dispatched: 0,
            tracked: HashSet::new(),
            stored: HashMap::new(),
        };
        for record in stored.evaluations {
            run.stored.insert(record.candidate_id, record);
        }
        let running = run.state == RunState::Running;
        if !running {
            // An evolution's checkpoint holds its final state; a study's state is its told
            // results, so an ended study is rebuilt from what is stored.
            if run.plan.engine().is_none() {
                let mut stored: Vec<_> = run.stored.drain().collect();
                stored.sort_by_key(|(id, _)| id.0);
                for (id, record) in stored {
                    if let Err(e) = run.plan.tell(id, &record) {
                        tracing::warn!(run_id, candidate = id.0, error = %e, "stored result not restored");
                    }
                }
            }
            run.stored.clear();
        }
        tracing::info!(
            run_id,
            state = run.state.as_str(),
            generation = run.plan.generation(),
            stored = run.stored.len(),
            "run restored"
        );
        self.runs.insert(run_id, run);
        if running {
            if self.runs[&run_id].plan.is_finished() {
                self.finish(run_id, now_unix_ms);
            } else {
                self.schedule(run_id, now_unix_ms);
            }
            if let Some(run) = self.runs.get_mut(&run_id) {
                run.stored.clear();
            }
        }
        run_id
    }

    fn insert_failed(&mut self, run_id: RunId, stored: &StoredRun, error: String) {
        tracing::error!(run_id, %error, "run cannot be restored");
        if stored.state == RunState::Running {
            self.actions.push(Action::UpdateRun {
                run_id,
                state: RunState::Failed,
                finished_unix_ms: stored.finished_unix_ms,
                error: Some(error.clone()),
            });
        }
        let state = if stored.state == RunState::Running {
            RunState::Failed
        } else {
            stored.state
        };
        self.runs.insert(
            run_id,
            Run {
                plan: Plan::placeholder(),
                spec_toml: stored.spec_toml.clone(),
                request_id: stored.request_id.clone(),
                state,
                created_unix_ms: stored.created_unix_ms,
                finished_unix_ms: stored.finished_unix_ms,
                error: Some(error),
                cache_hits: 0,
                dispatched: 0,
                tracked: HashSet::new(),
                stored: HashMap::new(),
            },
        );
    }

    /// Cancels a running run: its queued work is dropped and its leases revoked.
    pub fn cancel(&mut self, run_id: RunId, now_unix_ms: i64) -> Result<RunSummary, CoreError> {
        let run = self
            .runs
            .get_mut(&run_id)
            .ok_or(CoreError::UnknownRun(run_id))?;
        if run.state.is_terminal() {
            return Err(CoreError::RunEnded(run_id));
        }
        run.state = RunState::Cancelled;
        run.finished_unix_ms = Some(now_unix_ms);
        self.drop_work_of(run_id);
        self.actions.push(Action::UpdateRun {
            run_id,
            state: RunState::Cancelled,
            finished_unix_ms: Some(now_unix_ms),
            error: None,
        });
        let summary = self.summary(run_id).expect("the run exists");
        self.actions.push(Action::Event {
            run_id,
            event: RunEvent::Ended(Box::new(summary.clone())),
        });
        tracing::info!(run_id, "run cancelled");
        Ok(summary)
    }

    /// Deletes an ended run: it is forgotten and its rows removed from the store.
    pub fn delete(&mut self, run_id: RunId) -> Result<(), CoreError> {
        let run = self
            .runs
            .get(&run_id)
            .ok_or(CoreError::UnknownRun(run_id))?;
        if !run.state.is_terminal() {
            return Err(CoreError::RunNotEnded(run_id));
        }
        if let Some(key) = &run.request_id {
            self.request_ids.remove(key);
        }
        self.runs.remove(&run_id);
        self.actions.push(Action::DeleteRun { run_id });
        tracing::info!(run_id, "run deleted");
        Ok(())
    }

    /// Drops the run's queued and leased work (entries others wait for stay).
    fn drop_work_of(&mut self, run_id: RunId) {
        if let Some(run) = self.runs.get_mut(&run_id) {
            run.tracked.clear();
        }
        let orphaned: Vec<CacheKey> = self
            .work
            .iter_mut()
            .filter_map(|(key, entry)| {
                entry.waiters.retain(|(r, _)| *r != run_id);
                entry.waiters.is_empty().then_some(*key)
            })
            .collect();
        for key in orphaned {
            self.drop_entry(key);
        }
    }

    /// Removes an entry nobody waits for, revoking its lease.
    fn drop_entry(&mut self, key: CacheKey) {
        if let Some(entry) = self.work.remove(&key) {
            self.queue.remove(&(entry.seq, key));
            if let Some(lease_id) = entry.lease
                && let Some(lease) = self.leases.remove(&lease_id)
                && let Some(w) = self.workers.get_mut(&lease.worker)
            {
                w.leases.remove(&lease_id);
            }
        }
    }

    /// Summary of one run.
    pub fn summary(&self, run_id: RunId) -> Option<RunSummary> {
        let run = self.runs.get(&run_id)?;
        let p = &run.plan;
        Some(RunSummary {
            run_id,
            name: p.name().to_string(),
            state: run.state,
            generation: p.generation(),
            generations: p.generations(),
            population_size: p.population_size(),
            evaluations: p.evaluations(),
            evaluations_total: p.total_evaluations(),
            cache_hits: run.cache_hits,
            spec_toml: run.spec_toml.clone(),
            created_unix_ms: run.created_unix_ms,
            finished_unix_ms: run.finished_unix_ms,
            error: run.error.clone(),
            objective_names: p.objective_names(),
            history: p.history().to_vec(),
            population_digest: p.digest(),
            dispatched: run.dispatched,
        })
    }

    /// The subject whose SHA-256 is `id`, from any study this core holds (workers fetch
    /// the subject a leased job names by reference).
    pub fn subject(&self, id: &SubjectId) -> Option<Arc<EncodedSubject>> {
        self.runs
            .values()
            .filter_map(|run| run.plan.subject())
            .find(|s| s.id == *id)
            .cloned()
    }

    /// Summaries of every run, in id order.
    pub fn summaries(&self) -> Vec<RunSummary> {
        self.runs
            .keys()
            .filter_map(|&id| self.summary(id))
            .collect()
    }

    /// The run's population and front (evaluations are the store's to add).
    pub fn results(&self, run_id: RunId) -> Option<RunResults> {
        let run = self.runs.get(&run_id)?;
        Some(RunResults {
            summary: self.summary(run_id)?,
            population: run.plan.population(),
            pareto_front: run.plan.pareto_front(),
            evaluations: Vec::new(),
        })
    }

    /// The run's engine (None for a study).
    pub fn engine(&self, run_id: RunId) -> Option<&Engine> {
        self.runs.get(&run_id).and_then(|r| r.plan.engine())
    }

    /// Ids of every run.
    pub fn run_ids(&self) -> Vec<RunId> {
        self.runs.keys().copied().collect()
    }

    /// Turns the current generation's untracked candidates into work, answering from the
    /// store or the cache what it can (which may complete generations, and the run).
    fn schedule(&mut self, run_id: RunId, now_unix_ms: i64) {
        loop {
            let Some(run) = self.runs.get_mut(&run_id) else {
                return;
            };
            if run.state != RunState::Running {
                return;
            }
            let pending: Vec<(CandidateId, Vec<f64>)> = run
                .plan
                .pending()
                .into_iter()
                .filter(|(id, _)| !run.tracked.contains(id))
                .collect();
            let mut answers: Vec<(CandidateId, EvaluationRecord, bool)> = Vec::new();
            let mut misses: Vec<((CandidateId, Vec<f64>), CacheKey)> = Vec::new();
            for (id, genes) in pending {
                let key = run.plan.cache_key(id, &genes);
                if let Some(record) = run.stored.remove(&id) {
                    if record.cache_key == key && bits_equal(&record.genes, &genes) {
                        answers.push((id, record, false));
                        continue;
                    }
                    tracing::warn!(
                        run_id,
                        candidate = id.0,
                        "stored evaluation does not match the candidate; evaluating again"
                    );
                    self.actions.push(Action::DiscardEvaluation {
                        run_id,
                        candidate_id: id,
                    });
                }
                if let Some(hit) = self.cache.get(&key) {
                    let hit = &hit;
                    let record = EvaluationRecord {
                        run_id,
                        candidate_id: id,
                        generation: run.plan.generation(),
                        genes: genes.clone(),
                        outcome: hit.outcome.clone(),
                        failure: hit.failure.clone(),
                        worker_id: String::new(),
                        lease_id: 0,
                        duration_s: 0.0,
                        cached: true,
                        diagnostics_json: hit.diagnostics.to_string(),
                        cache_key: key,
                    };
                    answers.push((id, record, true));
                } else {
                    misses.push(((id, genes), key));
                }
            }
            for ((id, genes), key) in misses {
                run.tracked.insert(id);
                match self.work.get_mut(&key) {
                    Some(entry) => entry.waiters.push((run_id, id)),
                    None => {
                        let seq = self.next_seq;
                        self.next_seq += 1;
                        self.work.insert(
                            key,
                            WorkEntry {
                                job: run.plan.job(id, &genes),
                                n_objectives: run.plan.n_objectives(),
                                waiters: vec![(run_id, id)],
                                lease: None,
                                seq,
                                attempts: 0,
                                refusals: 0,
                                refusal: None,
                                excluded: HashSet::new(),
                                stuck_since: None,
                            },
                        );
                        self.queue.insert((seq, key));
                    }
                }
            }
            if answers.is_empty() {
                return;
            }
            let mut advanced = false;
            for (id, record, store) in answers {
                if store {
                    self.stats.cache_hits += 1;
                    if let Some(run) = self.runs.get_mut(&run_id) {
                        run.cache_hits += 1;
                    }
                }
                advanced |= self.tell(run_id, id, record, store, now_unix_ms);
            }
            if !advanced {
                return;
            }
        }
    }

    /// Tells one outcome; returns `true` when it completed a generation.
    fn tell(
        &mut self,
        run_id: RunId,
        id: CandidateId,
        record: EvaluationRecord,
        store: bool,
        now_unix_ms: i64,
    ) -> bool {
        let Some(run) = self.runs.get_mut(&run_id) else {
            return false;
        };
        if run.state != RunState::Running {
            return false;
        }
        let generation = run.plan.generation();
        let progress = run.plan.tell(id, &record);
        if store {
            self.actions.push(Action::StoreEvaluation(Box::new(record)));
        }
        run.tracked.remove(&id);
        match progress {
            Ok(TellProgress::Waiting { remaining }) => {
                let total = run.plan.population_size();
                self.actions.push(Action::Event {
                    run_id,
                    event: RunEvent::Progress {
                        generation,
                        done: total - remaining as u32,
                        total,
                    },
                });
                false
            }
            Ok(TellProgress::Advanced { completed }) => {
                let stats = run.plan.history().last().cloned();
                tracing::info!(
                    run_id,
                    generation = completed,
                    hypervolume = stats.as_ref().and_then(|s| s.hypervolume),
                    "generation completed"
                );
                if let Some(engine) = run.plan.checkpoint() {
                    self.actions.push(Action::StoreCheckpoint {
                        run_id,
                        generation: run.plan.generation(),
                        engine,
                    });
                }
                if let Some(stats) = stats {
                    self.actions.push(Action::Event {
                        run_id,
                        event: RunEvent::GenerationCompleted(stats),
                    });
                }
                true
            }
            Ok(TellProgress::Finished) => {
                if let Some(stats) = run.plan.history().last().cloned() {
                    self.actions.push(Action::Event {
                        run_id,
                        event: RunEvent::GenerationCompleted(stats),
                    });
                }
                self.finish(run_id, now_unix_ms);
                true
            }
            Err(e) => {
                // Only a bug can get here (the core validates lengths before telling).
                tracing::error!(run_id, candidate = id.0, error = %e, "engine refused an outcome");
                self.fail(
                    run_id,
                    now_unix_ms,
                    format!("engine refused an outcome: {e}"),
                );
                false
            }
        }
    }

    fn finish(&mut self, run_id: RunId, now_unix_ms: i64) {
        let Some(run) = self.runs.get_mut(&run_id) else {
            return;
        };
        run.state = RunState::Finished;
        run.finished_unix_ms = Some(now_unix_ms);
        if let Some(engine) = run.plan.checkpoint() {
            self.actions.push(Action::StoreCheckpoint {
                run_id,
                generation: run.plan.generation() + 1,
                engine,
            });
        }
        self.actions.push(Action::UpdateRun {
            run_id,
            state: RunState::Finished,
            finished_unix_ms: Some(now_unix_ms),
            error: None,
        });
        let summary = self.summary(run_id).expect("the run exists");
        tracing::info!(run_id, digest = %summary.population_digest, "run finished");
        self.actions.push(Action::Event {
            run_id,
            event: RunEvent::Ended(Box::new(summary)),
        });
    }

    fn fail(&mut self, run_id: RunId, now_unix_ms: i64, error: String) {
        let Some(run) = self.runs.get_mut(&run_id) else {
            return;
        };
        run.state = RunState::Failed;
        run.finished_unix_ms = Some(now_unix_ms);
        run.error = Some(error.clone());
        tracing::error!(run_id, %error, "run failed");
        self.drop_work_of(run_id);
        self.actions.push(Action::UpdateRun {
            run_id,
            state: RunState::Failed,
            finished_unix_ms: Some(now_unix_ms),
            error: Some(error),
        });
        let summary = self.summary(run_id).expect("the run exists");
        self.actions.push(Action::Event {
            run_id,
            event: RunEvent::Ended(Box::new(summary)),
        });
    }
}

fn bits_equal(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
