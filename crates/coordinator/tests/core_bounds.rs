//! The core's failure bounds and storage bounds without tokio: a pause is forgiven, refused
//! jobs end their runs instead of hanging, idempotent submits, deletion, checkpoint
//! retention and the bounded result cache.

use std::time::{Duration, Instant};

use mfprc_coordinator::store::{Store, StoreOptions};
use mfprc_runs::{Job, JobResult, RunSpec, RunState};
use mfprc_scheduler::{Action, Core, CoreConfig, CoreError};

fn spec(problem: &str, pop: usize, generations: u32, seed: u64) -> RunSpec {
    RunSpec::from_toml_str(&format!(
        "seed = {seed}\n[evolution]\npopulation_size = {pop}\ngenerations = {generations}\n\
         [evaluation]\nkind = \"test_problem\"\nproblem = \"{problem}\"\n"
    ))
    .unwrap()
}

fn evaluate(job: &Job) -> JobResult {
    let Job::TestProblem {
        problem,
        n_obj,
        genes,
        ..
    } = job
    else {
        unreachable!("test problems only")
    };
    JobResult {
        objectives: mfprc_nsga2::problems::problem(problem, *n_obj)
            .unwrap()
            .evaluate(genes),
        failure: None,
        duration_s: 0.001,
        diagnostics_json: String::new(),
        unsupported: false,
    }
}

fn unsupported() -> JobResult {
    JobResult {
        objectives: Vec::new(),
        failure: Some("no such job kind here".into()),
        duration_s: 0.0,
        diagnostics_json: String::new(),
        unsupported: true,
    }
}

fn config() -> CoreConfig {
    CoreConfig {
        lease_timeout: Duration::from_secs(10),
        heartbeat_interval: Duration::from_secs(2),
        max_attempts: 3,
        result_cache: true,
        cache_entries: 100_000,
    }
}

/// Evaluates everything with one worker until the run ends.
fn finish(core: &mut Core, worker: &str, now: Instant) {
    loop {
        let items = core.acquire(now, worker, 8).unwrap();
        if items.is_empty() {
            return;
        }
        for a in items {
            core.report(now, 0, worker, a.lease_id, evaluate(&a.job))
                .unwrap();
        }
    }
}

#[test]
fn a_forgiven_pause_keeps_leases_and_workers() {
    let mut core = Core::new(config(), 1);
    let t0 = Instant::now();
    let run = core
        .submit(0, spec("zdt1", 4, 1, 1), String::new())
        .unwrap();
    let w = core.register(t0, "w", 4);
    let leased = core.acquire(t0, &w, 4).unwrap();
    assert_eq!(leased.len(), 4);
    // The process is stopped for 60 s (six lease timeouts); the driver forgives the gap.
    let t1 = t0 + Duration::from_secs(60);
    core.forgive(Duration::from_secs(60));
    core.tick(t1, 0);
    assert_eq!(core.worker_count(), 1, "the worker is still there");
    assert_eq!(core.queue_len(), (0, 4), "no lease expired");
    for a in &leased {
        assert!(
            core.report(t1, 0, &w, a.lease_id, evaluate(&a.job))
                .unwrap()
                .accepted
        );
    }
    finish(&mut core, &w, t1);
    assert_eq!(core.summary(run).unwrap().state, RunState::Finished);
    assert_eq!(core.stats().expired_leases, 0);
    // Without forgiveness the same gap evicts the worker.
    let mut other = Core::new(config(), 2);
    other
        .submit(0, spec("zdt1", 4, 1, 1), String::new())
        .unwrap();
    let w = other.register(t0, "w", 4);
    other.acquire(t0, &w, 4).unwrap();
    other.tick(t1, 0);
    assert_eq!(other.worker_count(), 0);
    assert_eq!(other.stats().expired_leases, 4);
}

#[test]
fn a_job_every_worker_refuses_fails_its_run_with_the_reason() {
    let mut core = Core::new(config(), 3);
    let t0 = Instant::now();
    let run = core
        .submit(0, spec("zdt1", 4, 1, 1), String::new())
        .unwrap();
    let w = core.register(t0, "only", 4);
    let items = core.acquire(t0, &w, 1).unwrap();
    let e = core
        .report(t0, 0, &w, items[0].lease_id, unsupported())
        .unwrap_err();
    assert!(matches!(e, CoreError::InvalidResult { .. }), "{e}");
    // The only worker is excluded from that job: it is stuck, and after a lease timeout
    // of being stuck the run fails instead of waiting for ever.
    let t1 = t0 + Duration::from_secs(5);
    core.heartbeat(t1, &w, &[]).unwrap();
    core.tick(t1, 0);
    assert_eq!(core.summary(run).unwrap().state, RunState::Running);
    let t2 = t0 + Duration::from_secs(10);
    core.heartbeat(t2, &w, &[]).unwrap();
    assert!(core.next_deadline().is_some_and(|d| d <= t2));
    core.tick(t2, 0);
    let summary = core.summary(run).unwrap();
    assert_eq!(summary.state, RunState::Failed);
    let error = summary.error.unwrap();
    assert!(
        error.contains("refused") && error.contains("cannot run this job kind"),
        "{error}"
    );
    assert_eq!(core.queue_len(), (0, 0), "the failed run's work is dropped");
}

#[test]
fn refusals_are_bounded_even_when_new_workers_keep_coming() {
    let mut core = Core::new(config(), 4);
    let t0 = Instant::now();
    let run = core
        .submit(0, spec("zdt1", 4, 1, 1), String::new())
        .unwrap();
    let mut target = None;
    for i in 0..10 {
        let w = core.register(t0, &format!("w{i}"), 8);
        let items = core.acquire(t0, &w, 8).unwrap();
        let Some(a) = items
            .iter()
            .find(|a| target.is_none_or(|t| t == a.candidate_id))
        else {
            break;
        };
        target = Some(a.candidate_id);
        let _ = core.report(t0, 0, &w, a.lease_id, unsupported());
        if core.summary(run).unwrap().state != RunState::Running {
            break;
        }
        let leased: Vec<_> = items.iter().map(|a| a.lease_id).collect();
        core.release(&w, &leased).unwrap();
    }
    let summary = core.summary(run).unwrap();
    assert_eq!(
        summary.state,
        RunState::Failed,
        "after max_attempts refusals"
    );
    assert!(summary.error.unwrap().contains("3 time(s)"));
}

#[test]
fn a_retried_submit_answers_the_same_run() {
    let mut core = Core::new(config(), 5);
    let s = spec("zdt1", 4, 1, 1);
    let (a, new_a) = core
        .submit_keyed(0, s.clone(), "text".into(), Some("k1".into()))
        .unwrap();
    let (b, new_b) = core
        .submit_keyed(0, s.clone(), "text".into(), Some("k1".into()))
        .unwrap();
    assert!(new_a && !new_b);
    assert_eq!(a, b);
    assert_eq!(core.run_ids().len(), 1);
    let e = core
        .submit_keyed(0, s.clone(), "other".into(), Some("k1".into()))
        .unwrap_err();
    assert!(matches!(e, CoreError::RequestIdReused { .. }), "{e}");
    // The key survives a restart.
    let mut store = Store::open_in_memory().unwrap();
    store.apply(&core.drain_actions()).unwrap();
    let mut again = Core::new(config(), 6);
    again.restore_all(store.load_runs().unwrap(), 0);
    let (c, new_c) = again
        .submit_keyed(0, s, "text".into(), Some("k1".into()))
        .unwrap();
    assert_eq!((c, new_c), (a, false));
}

#[test]
fn deleting_a_run_removes_its_rows_and_checkpoints_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("db.sqlite");
    let options = StoreOptions {
        checkpoints_kept: 2,
        ..StoreOptions::default()
    };
    let mut store = Store::open(&path, options).unwrap();
    let mut core = Core::new(config(), 7);
    let t0 = Instant::now();
    let run = core
        .submit(0, spec("zdt1", 8, 6, 1), String::new())
        .unwrap();
    let w = core.register(t0, "w", 8);
    loop {
        let items = core.acquire(t0, &w, 8).unwrap();
        if items.is_empty() {
            break;
        }
        for a in items {
            core.report(t0, 0, &w, a.lease_id, evaluate(&a.job))
                .unwrap();
        }
        store.apply(&core.drain_actions()).unwrap();
    }
    assert_eq!(core.summary(run).unwrap().state, RunState::Finished);
    assert_eq!(
        store.checkpoint_count(run).unwrap(),
        2,
        "8 checkpoints written, the newest 2 kept"
    );
    // An ended evolution restores from its checkpoint without reading its evaluations.
    let stored = store.load_runs().unwrap();
    assert!(stored[0].evaluations.is_empty());
    let mut restored = Core::new(config(), 8);
    restored.restore_all(stored, 0);
    let before = core.summary(run).unwrap();
    let after = restored.summary(run).unwrap();
    assert_eq!(after.population_digest, before.population_digest);
    assert_eq!(after.evaluations, before.evaluations);
    assert_eq!(store.evaluations(run).unwrap().len(), 8 * 7);
    // Deleting: refused while running, then everything goes.
    let running = core
        .submit(0, spec("zdt2", 4, 1, 1), String::new())
        .unwrap();
    assert!(matches!(
        core.delete(running),
        Err(CoreError::RunNotEnded(_))
    ));
    core.delete(run).unwrap();
    let actions = core.drain_actions();
    assert!(actions.contains(&Action::DeleteRun { run_id: run }));
    store.apply(&actions).unwrap();
    assert!(core.summary(run).is_none());
    assert!(store.evaluations(run).unwrap().is_empty());
    assert_eq!(store.checkpoint_count(run).unwrap(), 0);
    assert_eq!(
        store.load_runs().unwrap().len(),
        1,
        "only the other run is left"
    );
    assert!(matches!(core.delete(run), Err(CoreError::UnknownRun(_))));
}

#[test]
fn the_result_cache_is_bounded() {
    let mut small = config();
    small.cache_entries = 5;
    let mut core = Core::new(small, 9);
    let t0 = Instant::now();
    core.submit(0, spec("zdt1", 8, 2, 1), String::new())
        .unwrap();
    let w = core.register(t0, "w", 8);
    finish(&mut core, &w, t0);
    assert_eq!(core.cache_len(), 5);
}

#[test]
fn lease_ids_do_not_repeat() {
    let mut core = Core::new(config(), u64::MAX - 2);
    let t0 = Instant::now();
    core.submit(0, spec("zdt1", 100, 30, 1), String::new())
        .unwrap();
    let w = core.register(t0, "w", 1000);
    let mut seen = std::collections::HashSet::new();
    loop {
        let items = core.acquire(t0, &w, 1000).unwrap();
        if items.is_empty() {
            break;
        }
        for a in items {
            assert!(a.lease_id != 0 && seen.insert(a.lease_id));
            core.report(t0, 0, &w, a.lease_id, evaluate(&a.job))
                .unwrap();
        }
    }
    assert_eq!(seen.len() as u64, core.stats().dispatched);
    assert!(seen.len() > 1000);
}
