//! The driver: one dedicated OS thread that owns the [`Core`] and the [`Store`], takes
//! commands from the async services over a channel, persists what each batch of commands
//! produced in one transaction, and only then answers them (persist before acknowledge) and
//! publishes the runs' events. Nothing here runs on the async runtime.
//!
//! Time that the process did not run is not held against workers: each batch handles every
//! queued command (heartbeats included) before leases are checked, and a wake-up later than
//! the loop asked for (the process was stopped, swapped out or starved) is measured and
//! forgiven ([`Core::forgive`]), so a pause never evicts healthy workers.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use mfprc_runs::{RunEvent, RunId};
use tokio::sync::broadcast;

mod handle;

use handle::{Command, Reply};
pub use handle::{DriverError, DriverStats, Handle, Registration, Subscription};

use crate::metrics::CoordinatorMetrics;
use crate::store::{Store, StoreError};
use mfprc_scheduler::{Action, Assignment, Core, CoreError, WorkerId};

/// Events buffered per watched run before slow watchers skip some.
const EVENT_BUFFER: usize = 4096;
/// Most commands handled (and committed) together.
const MAX_BATCH: usize = 512;
/// Longest the loop sleeps without a command (bounds how much a pause is over-forgiven).
const MAX_SLEEP: Duration = Duration::from_millis(250);
/// A wake-up this much later than asked counts as a stall.
const STALL_SLACK: Duration = Duration::from_millis(100);

/// The driver thread.
#[derive(Debug)]
pub struct Driver {
    thread: Option<JoinHandle<Result<(), StoreError>>>,
    tx: mpsc::Sender<Command>,
    /// Set when stopping, so a commit waiting for disk space gives up.
    stopping: Arc<AtomicBool>,
}

impl Driver {
    /// Starts the thread with a restored core and its store.
    pub fn start(core: Core, store: Store) -> (Driver, Handle) {
        let (tx, rx) = mpsc::channel();
        let reader = match store.reader() {
            Ok(r) => r.map(|r| Arc::new(Mutex::new(r))),
            Err(e) => {
                tracing::warn!(error = %e, "no read-only connection; results are read on the driver thread");
                None
            }
        };
        let metrics = Arc::new(CoordinatorMetrics::default());
        let loop_metrics = metrics.clone();
        let stopping = Arc::new(AtomicBool::new(false));
        let loop_stopping = stopping.clone();
        let thread = std::thread::Builder::new()
            .name("mfprc-driver".into())
            .spawn(move || DriverLoop::new(core, store, loop_metrics, loop_stopping).run(rx))
            .expect("the driver thread starts");
        (
            Driver {
                thread: Some(thread),
                tx: tx.clone(),
                stopping,
            },
            Handle {
                tx,
                reader,
                metrics,
            },
        )
    }

    /// Stops the thread after the commands already sent, and waits for it (blocking).
    pub fn stop(mut self) -> Result<(), StoreError> {
        self.stopping.store(true, Ordering::Relaxed);
        let _ = self.tx.send(Command::Stop);
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => {
                tracing::error!("the driver thread panicked");
                Ok(())
            }
            None => Ok(()),
        }
    }

    /// `true` once the thread has ended (a store failure ends it).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        self.stopping.store(true, Ordering::Relaxed);
        let _ = self.tx.send(Command::Stop);
    }
}

struct Parked {
    worker: WorkerId,
    max: u32,
    deadline: Instant,
    asked: Instant,
    reply: Reply<Vec<Assignment>>,
}

/// Answers are sent after the batch is persisted.
type Deferred = Box<dyn FnOnce() + Send>;

fn defer<T: Send + 'static>(reply: Reply<T>, value: Result<T, DriverError>) -> Deferred {
    Box::new(move || {
        let _ = reply.send(value);
    })
}

/// Like [`defer`] for a lease request; one answered with jobs is timed from `asked` to its
/// answer (after the batch is persisted) into `lease_seconds`, or `lease_wait_seconds` when it
/// waited for work in a long poll.
fn defer_lease(
    metrics: &Arc<CoordinatorMetrics>,
    waited: bool,
    asked: Instant,
    reply: Reply<Vec<Assignment>>,
    value: Result<Vec<Assignment>, DriverError>,
) -> Deferred {
    let metrics = metrics.clone();
    Box::new(move || {
        if matches!(&value, Ok(items) if !items.is_empty()) {
            let histogram = if waited {
                &metrics.lease_wait_seconds
            } else {
                &metrics.lease_seconds
            };
            histogram.observe(asked.elapsed().as_secs_f64());
        }
        let _ = reply.send(value);
    })
}

struct DriverLoop {
    core: Core,
    store: Store,
    parked: VecDeque<Parked>,
    watchers: HashMap<RunId, broadcast::Sender<RunEvent>>,
    draining: bool,
    /// Actions already committed within the current batch whose events are unpublished.
    committed: Vec<Action>,
    metrics: Arc<CoordinatorMetrics>,
    /// A commit failed mid-batch: the loop stops without answering the batch.
    poisoned: Option<String>,
    /// The driver is stopping (ends a wait for disk space).
    stopping: Arc<AtomicBool>,
}

fn unix_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

impl DriverLoop {
    fn new(
        core: Core,
        store: Store,
        metrics: Arc<CoordinatorMetrics>,
        stopping: Arc<AtomicBool>,
    ) -> DriverLoop {
        DriverLoop {
            core,
            store,
            parked: VecDeque::new(),
            watchers: HashMap::new(),
            draining: false,
            committed: Vec::new(),
            metrics,
            poisoned: None,
            stopping,
        }
    }

    fn run(mut self, rx: mpsc::Receiver<Command>) -> Result<(), StoreError> {
        // Actions of the restore (runs failed or finished while restoring) go first.
        let restored = self.core.drain_actions();
        self.store
            .apply_waiting_for_space(&restored, &self.stopping)?;
        // When the loop last finished a batch, and how long it then meant to sleep at most.
        let mut mark = Instant::now();
        loop {
            let next = [
                self.core.next_deadline(),
                self.parked.iter().map(|p| p.deadline).min(),
            ]
            .into_iter()
            .flatten()
            .min()
            .map_or(MAX_SLEEP, |d| d.saturating_duration_since(mark))
            .min(MAX_SLEEP);
            let mut batch = Vec::new();
            match rx.recv_timeout(next) {
                Ok(c) => batch.push(c),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => return Ok(()),
            }
            let woke = Instant::now();
            // Later than asked for: nothing ran meanwhile, so no heartbeat could be heard.
            // The whole gap is forgiven (over-forgiving by at most MAX_SLEEP is harmless).
            let gap = woke.saturating_duration_since(mark);
            if gap > next + STALL_SLACK {
                tracing::warn!(
                    stall_ms = gap.as_millis() as u64,
                    "the coordinator did not run for a while (paused?); lease deadlines move on by that time"
                );
                self.core.forgive(gap);
            }
            let mut drained = false;
            while batch.len() < MAX_BATCH {
                match rx.try_recv() {
                    Ok(c) => batch.push(c),
                    Err(_) => {
                        drained = true;
                        break;
                    }
                }
            }
            let now = Instant::now();
            let now_ms = unix_ms();
            let mut replies: Vec<Deferred> = Vec::new();
            let mut watches = Vec::new();
            let mut stop = false;
            for command in batch {
                match command {
                    Command::Watch { run_id, reply } => watches.push((run_id, reply)),
                    Command::Stop => stop = true,
                    c => self.handle(c, now, now_ms, &mut replies),
                }
            }
            // Leases are checked only once every queued heartbeat has been handled.
            if drained {
                self.core.tick(now, now_ms);
            }
            self.serve_parked(now, &mut replies);
            let actions = self.core.drain_actions();
            if let Some(e) = self.poisoned.take() {
                tracing::error!(error = %e, "a commit failed; the coordinator stops without acknowledging this batch (a restart resumes from the database)");
                return Err(StoreError::CommitFailed(e));
            }
            if let Err(e) = self.store.apply_waiting_for_space(&actions, &self.stopping) {
                tracing::error!(error = %e, "cannot persist; the coordinator stops (a restart resumes from the database)");
                return Err(e);
            }
            for reply in replies {
                reply();
            }
            let early = std::mem::take(&mut self.committed);
            self.publish(early);
            self.publish(actions);
            for (run_id, reply) in watches {
                let r = self.subscribe(run_id);
                let _ = reply.send(r);
            }
            let busy = woke.elapsed();
            self.metrics.batch_seconds.observe(busy.as_secs_f64());
            // A batch this long was either real work (its queued heartbeats are handled
            // before the next check anyway) or a pause mid-batch (after which heartbeats
            // have yet to arrive): either way that time was deaf, and is forgiven.
            if busy > STALL_SLACK {
                tracing::debug!(
                    busy_ms = busy.as_millis() as u64,
                    "a long batch; its time is forgiven"
                );
                self.core.forgive(busy);
            }
            mark = Instant::now();
            if stop {
                for p in self.parked.drain(..) {
                    let _ = p.reply.send(Ok(Vec::new()));
                }
                return Ok(());
            }
        }
    }

    fn handle(&mut self, command: Command, now: Instant, now_ms: i64, replies: &mut Vec<Deferred>) {
        let core = &mut self.core;
        match command {
            Command::Submit {
                spec,
                spec_toml,
                request_id,
                reply,
            } => {
                let r = core
                    .submit_keyed(now_ms, *spec, spec_toml, request_id)
                    .map(|(id, _)| core.summary(id).expect("just submitted"))
                    .map_err(DriverError::from);
                replies.push(defer(reply, r));
            }
            Command::Delete { run_id, reply } => {
                let r = core.delete(run_id).map_err(DriverError::from);
                self.watchers.remove(&run_id);
                replies.push(defer(reply, r));
            }
            Command::GetRun { run_id, reply } => {
                let r = core
                    .summary(run_id)
                    .ok_or(DriverError::Core(CoreError::UnknownRun(run_id)));
                replies.push(defer(reply, r));
            }
            Command::ListRuns { reply } => replies.push(defer(reply, Ok(core.summaries()))),
            Command::Cancel { run_id, reply } => {
                let r = core.cancel(run_id, now_ms).map_err(DriverError::from);
                replies.push(defer(reply, r));
            }
            Command::Results {
                run_id,
                on_driver,
                flush,
                reply,
            } => {
                let r = match core.results(run_id) {
                    None => Err(DriverError::Core(CoreError::UnknownRun(run_id))),
                    Some(mut results) => {
                        if flush {
                            // Rows of this batch are not committed yet: commit what the
                            // batch has produced so far first, so the answer is current.
                            let pending = core.drain_actions();
                            match self.store.apply_waiting_for_space(&pending, &self.stopping) {
                                Ok(()) => {
                                    self.committed.extend(pending);
                                    if on_driver {
                                        self.store
                                            .evaluations(run_id)
                                            .map(|e| {
                                                results.evaluations = e;
                                                results
                                            })
                                            .map_err(DriverError::from)
                                    } else {
                                        Ok(results)
                                    }
                                }
                                Err(e) => {
                                    // What failed to commit is gone from the core: nothing
                                    // of this batch may be acknowledged now.
                                    tracing::error!(error = %e, "cannot persist");
                                    self.poisoned = Some(e.to_string());
                                    Err(DriverError::from(e))
                                }
                            }
                        } else {
                            Ok(results)
                        }
                    }
                };
                replies.push(defer(reply, r));
            }
            Command::Register {
                name,
                capacity,
                reply,
            } => {
                let worker_id = core.register(now, &name, capacity);
                let r = Registration {
                    worker_id,
                    heartbeat_interval: core.config().heartbeat_interval,
                    lease_timeout: core.config().lease_timeout,
                };
                replies.push(defer(reply, Ok(r)));
            }
            Command::Acquire {
                worker,
                max,
                wait,
                asked,
                reply,
            } => {
                if self.draining {
                    replies.push(defer(reply, Ok(Vec::new())));
                    return;
                }
                match core.acquire(now, &worker, max) {
                    Ok(items) if items.is_empty() && !wait.is_zero() => {
                        self.parked.push_back(Parked {
                            worker,
                            max,
                            deadline: now + wait,
                            asked,
                            reply,
                        });
                    }
                    r => {
                        let r = r.map_err(DriverError::from);
                        replies.push(defer_lease(&self.metrics, false, asked, reply, r));
                    }
                }
            }
            Command::Heartbeat {
                worker,
                leases,
                reply,
            } => {
                let r = core
                    .heartbeat(now, &worker, &leases)
                    .map_err(DriverError::from);
                replies.push(defer(reply, r));
            }
            Command::Report {
                worker,
                lease_id,
                result,
                reply,
            } => {
                let duration_s = result.duration_s;
                let r = core
                    .report(now, now_ms, &worker, lease_id, *result)
                    .map_err(DriverError::from);
                if matches!(&r, Ok(ack) if ack.accepted) {
                    self.metrics.evaluation_seconds.observe(duration_s);
                }
                replies.push(defer(reply, r));
            }
            Command::Release {
                worker,
                leases,
                reply,
            } => {
                let r = core.release(&worker, &leases).map_err(DriverError::from);
                replies.push(defer(reply, r));
            }
            Command::Deregister { worker, reply } => {
                let r = core.deregister(&worker).map_err(DriverError::from);
                replies.push(defer(reply, r));
            }
            Command::Stats { reply } => {
                let (queued, leases) = core.queue_len();
                let stats = DriverStats {
                    core: core.stats(),
                    runs: core.run_counts(),
                    queued,
                    leases,
                    workers: core.worker_count(),
                    cached: core.cache_len(),
                    worker_views: core.worker_views(Instant::now()),
                };
                replies.push(defer(reply, Ok(stats)));
            }
            Command::Subject { id, reply } => {
                replies.push(defer(reply, Ok(core.subject(&id))));
            }
            Command::Drain { reply } => {
                self.draining = true;
                self.watchers.clear();
                for p in self.parked.drain(..) {
                    replies.push(defer(p.reply, Ok(Vec::new())));
                }
                replies.push(defer(reply, Ok(())));
            }
            Command::Watch { .. } | Command::Stop => unreachable!("handled by the loop"),
        }
    }

    /// Answers parked long polls that now have work, or whose wait is over.
    fn serve_parked(&mut self, now: Instant, replies: &mut Vec<Deferred>) {
        let mut still = VecDeque::new();
        while let Some(p) = self.parked.pop_front() {
            if p.reply.is_closed() {
                continue;
            }
            if self.core.has_queued_work() {
                match self.core.acquire(now, &p.worker, p.max) {
                    Ok(items) if items.is_empty() && p.deadline > now => still.push_back(p),
                    r => {
                        let r = r.map_err(DriverError::from);
                        replies.push(defer_lease(&self.metrics, true, p.asked, p.reply, r));
                    }
                }
            } else if p.deadline <= now {
                replies.push(defer(p.reply, Ok(Vec::new())));
            } else {
                still.push_back(p);
            }
        }
        self.parked = still;
    }

    fn publish(&mut self, actions: Vec<Action>) {
        for action in actions {
            if let Action::Event { run_id, event } = action {
                let ended = matches!(event, RunEvent::Ended(_));
                if let Some(tx) = self.watchers.get(&run_id) {
                    let _ = tx.send(event);
                }
                if ended {
                    self.watchers.remove(&run_id);
                }
            }
        }
    }

    fn subscribe(&mut self, run_id: RunId) -> Result<Subscription, DriverError> {
        let snapshot = self
            .core
            .summary(run_id)
            .ok_or(DriverError::Core(CoreError::UnknownRun(run_id)))?;
        if snapshot.state.is_terminal() || self.draining {
            return Ok(Subscription {
                snapshot,
                events: None,
            });
        }
        let tx = self
            .watchers
            .entry(run_id)
            .or_insert_with(|| broadcast::channel(EVENT_BUFFER).0);
        Ok(Subscription {
            snapshot,
            events: Some(tx.subscribe()),
        })
    }
}
