//! The coordinator's sans-io core: every run's NSGA-II engine, the work queue, workers,
//! leases and the result cache, as one deterministic state machine.
//!
//! Nothing here does I/O, reads a clock or spawns anything. Each method takes the current
//! time (`now`) where it matters and mutates the state; what must happen outside (rows to
//! persist, events to publish) is queued as [`Action`]s that the shell drains with
//! [`Core::drain_actions`] and must carry out (persisting before it acknowledges the call
//! that caused them). The shell also calls [`Core::tick`] by [`Core::next_deadline`].
//!
//! Scheduling rules:
//! * A generation's candidates become work entries keyed by their cache key (a hash of
//!   the evaluation config and the genes): identical phenotypes under the same config, in
//!   one run or several, are evaluated once. A key already in the result cache (or, after a
//!   restart, a candidate already stored) is answered at once without any dispatch.
//! * Entries are leased oldest first, one lease per entry at a time. A lease has a
//!   deadline; heartbeats extend it. Expired leases, leases of workers that stopped
//!   heartbeating and released leases put their entry back in the queue at its old place.
//! * A result is accepted at most once per lease: reports for unknown, expired or already
//!   reported leases are answered "not accepted" and change nothing. A malformed result
//!   (wrong objective count, a non-finite value) is refused, its lease revoked and its entry
//!   re-queued for another worker; the sender is never given that entry again.
//! * Outcomes are told to the engine as they come; the engine selects in candidate-id
//!   order, so the final population does not depend on arrival order, on which worker
//!   evaluated what, or on restarts.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::time::{Duration, Instant};

use std::sync::Arc;

use mfprc_nsga2::{CandidateId, Engine, Outcome, TellProgress};
use mfprc_proto::{
    CacheKey, EvaluationRecord, Job, JobResult, RunEvent, RunId, RunPlan, RunResults, RunState,
    RunSummary,
};

use crate::plan::Plan;
pub use crate::plan::{decode_engine, encode_engine};
use thiserror::Error;

/// A lease's id: the coordinator process's epoch in the high 32 bits, a counter below, so
/// ids from before a restart never match.
pub type LeaseId = u64;

/// A worker's id as handed out by [`Core::register`].
pub type WorkerId = String;

/// Timing and policy settings of the core.
#[derive(Clone, Debug, PartialEq)]
pub struct CoreConfig {
    /// A lease not extended for this long is revoked; a worker silent this long is gone.
    pub lease_timeout: Duration,
    /// How often workers are asked to heartbeat.
    pub heartbeat_interval: Duration,
    /// Leases of one entry that may expire before its candidates are recorded failed.
    pub max_attempts: u32,
    /// Answer identical phenotypes under identical configs from earlier results.
    pub result_cache: bool,
}

impl Default for CoreConfig {
    fn default() -> CoreConfig {
        CoreConfig {
            lease_timeout: Duration::from_secs(30),
            heartbeat_interval: Duration::from_secs(5),
            max_attempts: 5,
            result_cache: true,
        }
    }
}

/// What the shell must do after a call.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Store a new run.
    InsertRun {
        run_id: RunId,
        name: String,
        spec_toml: String,
        spec_json: String,
        created_unix_ms: i64,
    },
    /// A run changed state.
    UpdateRun {
        run_id: RunId,
        state: RunState,
        finished_unix_ms: Option<i64>,
        error: Option<String>,
    },
    /// Store an evaluation (before acknowledging the report that produced it).
    StoreEvaluation(Box<EvaluationRecord>),
    /// Store the engine at the start of `generation` (bincode 2 of `mfprc_nsga2::Engine`).
    StoreCheckpoint {
        run_id: RunId,
        generation: u32,
        engine: Vec<u8>,
    },
    /// Publish an event to the run's watchers.
    Event { run_id: RunId, event: RunEvent },
}

/// A leased job handed to a worker.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub lease_id: LeaseId,
    pub run_id: RunId,
    pub candidate_id: CandidateId,
    pub job: Job,
}

/// The answer to a well-formed report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReportAck {
    pub accepted: bool,
    pub reason: String,
}

/// A run as stored, for [`Core::restore_run`].
#[derive(Clone, Debug)]
pub struct StoredRun {
    pub run_id: RunId,
    pub spec_json: String,
    pub spec_toml: String,
    pub state: RunState,
    pub created_unix_ms: i64,
    pub finished_unix_ms: Option<i64>,
    pub error: Option<String>,
    /// The latest engine checkpoint (None: the run's initial engine).
    pub checkpoint: Option<Vec<u8>>,
    /// Every stored evaluation of the run.
    pub evaluations: Vec<EvaluationRecord>,
}

/// Why a call was refused; the state is unchanged unless the variant says otherwise.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum CoreError {
    #[error("run {0} does not exist")]
    UnknownRun(RunId),
    #[error("worker {0} is not registered")]
    UnknownWorker(WorkerId),
    #[error("run {0} has already ended")]
    RunEnded(RunId),
    #[error("invalid engine configuration: {0}")]
    Engine(String),
    /// A malformed result; its lease was revoked and the job re-queued for another worker.
    #[error("result for lease {lease_id} refused: {reason}")]
    InvalidResult { lease_id: LeaseId, reason: String },
    #[error("lease {lease_id} belongs to another worker")]
    NotYourLease { lease_id: LeaseId },
}

#[derive(Debug)]
struct Run {
    plan: Plan,
    spec_toml: String,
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
    attempts: u32,
    excluded: HashSet<WorkerId>,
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
}

#[derive(Clone, Debug)]
struct Cached {
    outcome: Outcome,
    failure: Option<String>,
    /// The evaluation's diagnostics, so that a cached answer shows what the evaluation showed.
    diagnostics: Arc<str>,
}

impl Cached {
    fn of(record: &EvaluationRecord) -> Cached {
        Cached {
            outcome: record.outcome.clone(),
            failure: record.failure.clone(),
            diagnostics: Arc::from(record.diagnostics_json.as_str()),
        }
    }
}

/// Counters over the core's lifetime (this process).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CoreStats {
    pub dispatched: u64,
    pub accepted: u64,
    pub stale_reports: u64,
    pub refused_reports: u64,
    pub expired_leases: u64,
    pub cache_hits: u64,
}

/// The coordinator's state machine (module docs).
#[derive(Debug)]
pub struct Core {
    config: CoreConfig,
    epoch: u32,
    runs: BTreeMap<RunId, Run>,
    work: HashMap<CacheKey, WorkEntry>,
    queue: BTreeSet<(u64, CacheKey)>,
    next_seq: u64,
    leases: HashMap<LeaseId, Lease>,
    workers: BTreeMap<WorkerId, Worker>,
    cache: HashMap<CacheKey, Cached>,
    next_run_id: RunId,
    next_lease: u32,
    next_worker: u64,
    actions: Vec<Action>,
    stats: CoreStats,
}

impl Core {
    /// An empty core. `epoch` tells this process's lease and worker ids apart from those of
    /// earlier processes (the shell picks it at random).
    pub fn new(config: CoreConfig, epoch: u32) -> Core {
        Core {
            config,
            epoch,
            runs: BTreeMap::new(),
            work: HashMap::new(),
            queue: BTreeSet::new(),
            next_seq: 0,
            leases: HashMap::new(),
            workers: BTreeMap::new(),
            cache: HashMap::new(),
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
        lease.into_iter().chain(worker).min()
    }

    // ----- runs -----

    /// Starts a new run from a validated spec; `spec_toml` is stored as given.
    pub fn submit(
        &mut self,
        now_unix_ms: i64,
        spec: impl Into<RunPlan>,
        spec_toml: String,
    ) -> Result<RunId, CoreError> {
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
        });
        if let Some(engine) = plan.checkpoint() {
            self.actions.push(Action::StoreCheckpoint {
                run_id,
                generation: 0,
                engine,
            });
        }
        tracing::info!(run_id, name = %plan.name(), kind = plan.kind(), evaluations = plan.total_evaluations(), "run submitted");
        self.runs.insert(
            run_id,
            Run {
                plan,
                spec_toml,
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
        Ok(run_id)
    }

    /// Restores every stored run (at start-up): first the result cache from all of them,
    /// then each run in id order (see [`Core::restore_run`]).
    pub fn restore_all(&mut self, runs: Vec<StoredRun>, now_unix_ms: i64) {
        if self.config.result_cache {
            for record in runs.iter().flat_map(|r| &r.evaluations) {
                if record.outcome.is_valid() {
                    self.cache
                        .entry(record.cache_key)
                        .or_insert_with(|| Cached::of(record));
                }
            }
        }
        for run in runs {
            self.restore_run(run, now_unix_ms);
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
        let mut run = Run {
            plan,
            spec_toml: stored.spec_toml,
            state: stored.state,
            created_unix_ms: stored.created_unix_ms,
            finished_unix_ms: stored.finished_unix_ms,
            error: stored.error,
            cache_hits: 0,
            dispatched: 0,
            tracked: HashSet::new(),
            stored: HashMap::new(),
        };
        for record in stored.evaluations {
            if record.cached {
                run.cache_hits += 1;
            }
            if self.config.result_cache && record.outcome.is_valid() {
                self.cache
                    .entry(record.cache_key)
                    .or_insert_with(|| Cached::of(&record));
            }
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
        run.tracked.clear();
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
                }
                if let Some(hit) = self.cache.get(&key) {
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
                                excluded: HashSet::new(),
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

    // ----- workers -----

    /// Registers a worker that evaluates `capacity` jobs at once.
    pub fn register(&mut self, now: Instant, name: &str, capacity: u32) -> WorkerId {
        self.next_worker += 1;
        let id = format!("w{}-{:08x}", self.next_worker, self.epoch);
        tracing::info!(worker_id = %id, name, capacity, "worker registered");
        self.workers.insert(
            id.clone(),
            Worker {
                name: name.to_string(),
                capacity: capacity.max(1),
                last_seen: now,
                leases: BTreeSet::new(),
            },
        );
        id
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
            self.next_lease = self.next_lease.wrapping_add(1);
            let lease_id = ((self.epoch as u64) << 32) | self.next_lease as u64;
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
            tracing::warn!(worker_id = %worker, lease_id, %reason, "malformed result refused; job re-queued");
            self.revoke(lease_id, false);
            if let Some(entry) = self.work.get_mut(&key) {
                entry.excluded.insert(worker.to_string());
            }
            return Err(CoreError::InvalidResult { lease_id, reason });
        }
        // Accept.
        self.stats.accepted += 1;
        self.leases.remove(&lease_id);
        if let Some(w) = self.workers.get_mut(worker) {
            w.leases.remove(&lease_id);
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
}

fn bits_equal(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
