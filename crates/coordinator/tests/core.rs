//! The sans-io core without tokio: determinism under any arrival order, leases, at-most-once
//! acceptance, malformed results, the result cache, cancellation and restore from the store.

use std::time::{Duration, Instant};

use mfprc_coordinator::store::Store;
use mfprc_nsga2::{Engine, Outcome, run_serial};
use mfprc_runs::{Job, JobResult, RunSpec, RunState, population_digest};
use mfprc_scheduler::{Action, Assignment, Core, CoreConfig, CoreError};

fn spec(problem: &str, pop: usize, generations: u32, seed: u64) -> RunSpec {
    RunSpec::from_toml_str(&format!(
        "seed = {seed}\n[evolution]\npopulation_size = {pop}\ngenerations = {generations}\npreset = \"default\"\n\
         [evaluation]\nkind = \"test_problem\"\nproblem = \"{problem}\"\n"
    ))
    .unwrap()
}

fn reference_digest(spec: &RunSpec) -> String {
    let mut engine = Engine::new(spec.engine_config()).unwrap();
    let p = match &spec.evaluation {
        mfprc_runs::EvaluationSpec::TestProblem(tp) => tp.problem().unwrap(),
        _ => unreachable!(),
    };
    run_serial(&mut engine, |x| Outcome::Objectives(p.evaluate(x))).unwrap();
    population_digest(engine.population())
}

fn evaluate(job: &Job) -> JobResult {
    match job {
        Job::TestProblem {
            problem,
            n_obj,
            genes,
            ..
        } => JobResult {
            objectives: mfprc_nsga2::problems::problem(problem, *n_obj)
                .unwrap()
                .evaluate(genes),
            failure: None,
            duration_s: 0.001,
            diagnostics_json: String::new(),
            unsupported: false,
        },
        // The core does not look inside a result: a deterministic stand-in of the job's
        // outcome is enough to test scheduling (the physics is tested in mfprc-attractor).
        Job::ClosedLoop { spec_json, .. } => JobResult {
            objectives: vec![spec_json.len() as f64, 0.5, 0.25, 0.0],
            failure: None,
            duration_s: 0.001,
            diagnostics_json: spec_json.to_string(),
            unsupported: false,
        },
        Job::Mfprc { .. } => unreachable!("no MF-PRC here"),
    }
}

/// A tiny portable RNG for shuffles.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn config() -> CoreConfig {
    CoreConfig {
        lease_timeout: Duration::from_secs(10),
        heartbeat_interval: Duration::from_secs(2),
        max_attempts: 5,
        result_cache: true,
        cache_entries: 100_000,
    }
}

/// Drives the core with `workers` workers answering in a shuffled order until no run is
/// running; returns every action.
fn drive(core: &mut Core, workers: usize, seed: u64, t0: Instant) -> Vec<Action> {
    let mut rng = Lcg(seed);
    let ids: Vec<String> = (0..workers)
        .map(|i| core.register(t0, &format!("w{i}"), 3))
        .collect();
    let mut held: Vec<(String, Assignment)> = Vec::new();
    let mut actions = core.drain_actions();
    let mut now = t0;
    for _ in 0..100_000 {
        now += Duration::from_millis(1);
        let w = &ids[rng.below(ids.len())];
        for a in core.acquire(now, w, 1 + rng.below(3) as u32).unwrap() {
            held.push((w.clone(), a));
        }
        if held.is_empty() {
            if core
                .run_ids()
                .iter()
                .all(|&r| core.summary(r).unwrap().state != RunState::Running)
            {
                break;
            }
            continue;
        }
        let (w, a) = held.swap_remove(rng.below(held.len()));
        let ack = core
            .report(now, 0, &w, a.lease_id, evaluate(&a.job))
            .unwrap();
        assert!(ack.accepted);
        // A duplicate report changes nothing.
        let again = core
            .report(now, 0, &w, a.lease_id, evaluate(&a.job))
            .unwrap();
        assert!(!again.accepted);
        actions.extend(core.drain_actions());
    }
    actions
}

#[test]
fn arrival_order_and_worker_count_do_not_change_the_outcome() {
    let s = spec("zdt1", 12, 5, 3);
    let expected = reference_digest(&s);
    for (workers, seed) in [(1, 1), (2, 7), (5, 99)] {
        let mut core = Core::new(config(), 1);
        let run = core.submit(0, s.clone(), String::new()).unwrap();
        drive(&mut core, workers, seed, Instant::now());
        let summary = core.summary(run).unwrap();
        assert_eq!(summary.state, RunState::Finished);
        assert_eq!(summary.population_digest, expected, "{workers} workers");
        assert_eq!(summary.evaluations, 12 * 6);
    }
}

#[test]
fn expired_leases_are_requeued_and_late_results_refused() {
    let mut core = Core::new(config(), 2);
    let t0 = Instant::now();
    let run = core
        .submit(0, spec("zdt1", 4, 1, 1), String::new())
        .unwrap();
    let a = core.register(t0, "a", 4);
    let b = core.register(t0, "b", 4);
    let leased = core.acquire(t0, &a, 4).unwrap();
    assert_eq!(leased.len(), 4);
    assert!(core.acquire(t0, &b, 4).unwrap().is_empty());
    // b keeps heartbeating; a goes silent.
    let t1 = t0 + Duration::from_secs(6);
    core.heartbeat(t1, &b, &[]).unwrap();
    let t2 = t0 + Duration::from_secs(11);
    core.heartbeat(t2, &b, &[]).unwrap();
    core.tick(t2, 0);
    assert_eq!(core.worker_count(), 1, "a is gone");
    let again = core.acquire(t2, &b, 4).unwrap();
    assert_eq!(again.len(), 4, "a's work is re-queued for b");
    // a's late result is harmless.
    let late = core
        .report(t2, 0, &a, leased[0].lease_id, evaluate(&leased[0].job))
        .unwrap();
    assert!(!late.accepted);
    for x in &again {
        assert!(
            core.report(t2, 0, &b, x.lease_id, evaluate(&x.job))
                .unwrap()
                .accepted
        );
    }
    assert_eq!(core.summary(run).unwrap().evaluations, 4);
}

#[test]
fn heartbeats_keep_leases_alive() {
    let mut core = Core::new(config(), 3);
    let t0 = Instant::now();
    core.submit(0, spec("zdt1", 4, 1, 1), String::new())
        .unwrap();
    let a = core.register(t0, "a", 1);
    let l = core.acquire(t0, &a, 1).unwrap().remove(0);
    for s in 1..=10 {
        let t = t0 + Duration::from_secs(5 * s);
        assert!(core.heartbeat(t, &a, &[l.lease_id]).unwrap().is_empty());
        core.tick(t, 0);
    }
    let t = t0 + Duration::from_secs(50);
    assert!(
        core.report(t, 0, &a, l.lease_id, evaluate(&l.job))
            .unwrap()
            .accepted
    );
}

#[test]
fn worker_views_count_leases_and_accepted_results() {
    let mut core = Core::new(config(), 3);
    let t0 = Instant::now();
    core.submit(0, spec("zdt1", 4, 1, 1), String::new())
        .unwrap();
    let a = core.register(t0, "alpha", 2);
    let b = core.register(t0, "beta", 1);
    let leased = core.acquire(t0, &a, 2).unwrap();
    let t1 = t0 + Duration::from_secs(3);
    assert!(
        core.report(t1, 0, &a, leased[0].lease_id, evaluate(&leased[0].job))
            .unwrap()
            .accepted
    );
    let views = core.worker_views(t0 + Duration::from_secs(4));
    assert_eq!(views.len(), 2);
    let alpha = views.iter().find(|v| v.id == a).unwrap();
    assert_eq!((alpha.name.as_str(), alpha.capacity), ("alpha", 2));
    assert_eq!((alpha.leases, alpha.accepted), (1, 1));
    assert!(
        (alpha.seen_s_ago - 1.0).abs() < 1e-9,
        "heard from at the report"
    );
    assert!((alpha.registered_s_ago - 4.0).abs() < 1e-9);
    let beta = views.iter().find(|v| v.id == b).unwrap();
    assert_eq!((beta.leases, beta.accepted), (0, 0));
    core.deregister(&b).unwrap();
    assert_eq!(core.worker_views(t1).len(), 1);
}

#[test]
fn malformed_results_are_refused_and_requeued_for_others() {
    let mut core = Core::new(config(), 4);
    let t0 = Instant::now();
    let s = spec("zdt1", 4, 2, 5);
    let run = core.submit(0, s.clone(), String::new()).unwrap();
    let bad = core.register(t0, "bad", 1);
    let good = core.register(t0, "good", 1);
    let l = core.acquire(t0, &bad, 1).unwrap().remove(0);
    let mut r = evaluate(&l.job);
    r.objectives[0] = f64::NAN;
    assert!(matches!(
        core.report(t0, 0, &bad, l.lease_id, r),
        Err(CoreError::InvalidResult { .. })
    ));
    // Another worker's lease cannot be reported.
    let g = core.acquire(t0, &good, 1).unwrap().remove(0);
    assert_eq!(
        g.candidate_id, l.candidate_id,
        "the refused job goes to the next worker"
    );
    assert!(matches!(
        core.report(t0, 0, &bad, g.lease_id, evaluate(&g.job)),
        Err(CoreError::NotYourLease { .. })
    ));
    // Wrong length.
    let l2 = core.acquire(t0, &bad, 1).unwrap().remove(0);
    assert_ne!(
        l2.candidate_id, l.candidate_id,
        "the bad worker never gets that job again"
    );
    let mut r2 = evaluate(&l2.job);
    r2.objectives.push(1.0);
    assert!(core.report(t0, 0, &bad, l2.lease_id, r2).is_err());
    assert!(
        core.report(t0, 0, &good, g.lease_id, evaluate(&g.job))
            .unwrap()
            .accepted
    );
    // Finish with the good worker only.
    loop {
        let items = core.acquire(t0, &good, 1).unwrap();
        if items.is_empty() {
            break;
        }
        for a in items {
            core.report(t0, 0, &good, a.lease_id, evaluate(&a.job))
                .unwrap();
        }
    }
    let summary = core.summary(run).unwrap();
    assert_eq!(summary.state, RunState::Finished);
    assert_eq!(summary.population_digest, reference_digest(&s));
}

#[test]
fn identical_phenotypes_are_evaluated_once() {
    let mut core = Core::new(config(), 5);
    let s = spec("dtlz2", 8, 3, 11);
    let first = core.submit(0, s.clone(), String::new()).unwrap();
    drive(&mut core, 2, 5, Instant::now());
    let dispatched = core.stats().dispatched;
    // The same run again (another seed would differ): every evaluation comes from the cache.
    let second = core.submit(0, s.clone(), String::new()).unwrap();
    let a = core.summary(first).unwrap();
    let b = core.summary(second).unwrap();
    assert_eq!(b.state, RunState::Finished);
    assert_eq!(b.cache_hits, 32);
    assert_eq!(core.stats().dispatched, dispatched);
    assert_eq!(a.population_digest, b.population_digest);
}

#[test]
fn cancel_drops_queued_work() {
    let mut core = Core::new(config(), 6);
    let t0 = Instant::now();
    let run = core
        .submit(0, spec("zdt2", 6, 3, 1), String::new())
        .unwrap();
    let w = core.register(t0, "w", 2);
    let held = core.acquire(t0, &w, 2).unwrap();
    core.cancel(run, 1).unwrap();
    assert!(!core.has_queued_work());
    assert!(matches!(core.cancel(run, 1), Err(CoreError::RunEnded(_))));
    assert!(
        !core
            .report(t0, 0, &w, held[0].lease_id, evaluate(&held[0].job))
            .unwrap()
            .accepted
    );
    assert_eq!(
        core.heartbeat(t0, &w, &[held[1].lease_id]).unwrap(),
        vec![held[1].lease_id]
    );
}

#[test]
fn restart_from_the_store_resumes_without_recomputing() {
    let s = spec("zdt1", 10, 4, 21);
    let expected = reference_digest(&s);
    let mut store = Store::open_in_memory().unwrap();
    let t0 = Instant::now();
    let mut core = Core::new(config(), 7);
    let run = core.submit(0, s.clone(), String::new()).unwrap();
    store.apply(&core.drain_actions()).unwrap();
    let w = core.register(t0, "w", 3);
    // Evaluate 23 candidates (generation 2 partly), persisting after each report.
    let mut done = 0;
    while done < 23 {
        for a in core.acquire(t0, &w, 1).unwrap() {
            core.report(t0, 0, &w, a.lease_id, evaluate(&a.job))
                .unwrap();
            store.apply(&core.drain_actions()).unwrap();
            done += 1;
        }
    }
    // Leases out at the "crash" are simply lost.
    let _lost = core.acquire(t0, &w, 3).unwrap();
    drop(core);

    let mut restored = Core::new(config(), 8);
    restored.restore_all(store.load_runs().unwrap(), 0);
    store.apply(&restored.drain_actions()).unwrap();
    let summary = restored.summary(run).unwrap();
    assert_eq!(
        summary.evaluations, 23,
        "every stored evaluation is told again"
    );
    let w = restored.register(t0, "w", 3);
    let mut dispatched = 0;
    loop {
        let items = restored.acquire(t0, &w, 3).unwrap();
        if items.is_empty() {
            break;
        }
        for a in items {
            dispatched += 1;
            restored
                .report(t0, 0, &w, a.lease_id, evaluate(&a.job))
                .unwrap();
            store.apply(&restored.drain_actions()).unwrap();
        }
    }
    let summary = restored.summary(run).unwrap();
    assert_eq!(summary.state, RunState::Finished);
    assert_eq!(summary.population_digest, expected);
    assert!(dispatched <= 50 - 23, "dispatched {dispatched}");
    let cached = store
        .evaluations(run)
        .unwrap()
        .iter()
        .filter(|e| e.cached)
        .count() as u64;
    assert_eq!(dispatched + 23 + cached, 50);
    // A finished run restores finished.
    let mut again = Core::new(config(), 9);
    again.restore_all(store.load_runs().unwrap(), 0);
    let s2 = again.summary(run).unwrap();
    assert_eq!(s2.state, RunState::Finished);
    assert_eq!(s2.population_digest, expected);
    assert!(!again.has_queued_work());
}

fn study(faces: &str) -> mfprc_runs::StudyRun {
    let bytes = mfprc_attractor::Subject::train(
        "table2",
        &mfprc_reservoir::Phenotype::table2(),
        &mfprc_reservoir::EvalConfig::quick(50),
        &mut mfprc_reservoir::Evaluator::new(),
        &mut (),
    )
    .unwrap()
    .encode();
    let id = mfprc_attractor::SubjectId::of(&bytes).to_hex();
    let text = format!("subject = \"{id}\"\n[study]\nkind = \"faces\"\nfaces = [{faces}]\n");
    match mfprc_runs::RunPlan::from_submission(&text, &bytes).unwrap() {
        mfprc_runs::RunPlan::Study(s) => s,
        _ => unreachable!(),
    }
}

/// A study of five jobs on a store: two results reported and stored (each stored action
/// passed through `tamper` first), a third leased, then the core is gone.
fn two_stored_then_a_crash(
    s: mfprc_runs::StudyRun,
    seed: u64,
    t0: Instant,
    mut tamper: impl FnMut(&mut Action),
) -> (Store, mfprc_runs::RunId) {
    let mut store = Store::open_in_memory().unwrap();
    let mut core = Core::new(config(), seed);
    let run = core.submit(0, s, String::new()).unwrap();
    store.apply(&core.drain_actions()).unwrap();
    let w = core.register(t0, "w", 2);
    for a in core.acquire(t0, &w, 2).unwrap() {
        core.report(t0, 0, &w, a.lease_id, evaluate(&a.job))
            .unwrap();
        let mut actions = core.drain_actions();
        actions.iter_mut().for_each(&mut tamper);
        store.apply(&actions).unwrap();
    }
    let _lost = core.acquire(t0, &w, 1).unwrap();
    (store, run)
}

#[test]
fn studies_are_independent_of_order_survive_restarts_and_hit_the_cache() {
    let s = study("1, 5, 9, 13, 17");
    let mut digests = Vec::new();
    for (workers, seed) in [(1, 1), (3, 5)] {
        let mut core = Core::new(config(), 1);
        let run = core.submit(0, s.clone(), String::new()).unwrap();
        drive(&mut core, workers, seed, Instant::now());
        let summary = core.summary(run).unwrap();
        assert_eq!(summary.state, RunState::Finished);
        assert_eq!((summary.evaluations, summary.evaluations_total), (5, 5));
        digests.push(summary.population_digest);
    }
    assert_eq!(digests[0], digests[1]);

    // Two of five stored, then a crash: the restored core dispatches only the other three.
    let t0 = Instant::now();
    let (mut store, run) = two_stored_then_a_crash(s.clone(), 7, t0, |_| {});
    let mut restored = Core::new(config(), 8);
    restored.restore_all(store.load_runs().unwrap(), 0);
    store.apply(&restored.drain_actions()).unwrap();
    assert_eq!(restored.summary(run).unwrap().evaluations, 2);
    let w = restored.register(t0, "w", 5);
    let items = restored.acquire(t0, &w, 5).unwrap();
    assert_eq!(items.len(), 3, "only the jobs not stored are dispatched");
    for a in items {
        restored
            .report(t0, 0, &w, a.lease_id, evaluate(&a.job))
            .unwrap();
    }
    store.apply(&restored.drain_actions()).unwrap();
    let summary = restored.summary(run).unwrap();
    assert_eq!(summary.state, RunState::Finished);
    assert_eq!(summary.population_digest, digests[0]);

    // A finished study restores finished, with every result (its digest is over them).
    let mut again = Core::new(config(), 9);
    again.restore_all(store.load_runs().unwrap(), 0);
    let s2 = again.summary(run).unwrap();
    assert_eq!(s2.state, RunState::Finished);
    assert_eq!(s2.evaluations, 5);
    assert_eq!(s2.population_digest, digests[0]);

    // The same study again is answered from the cache, diagnostics included.
    let again = restored.submit(0, s, String::new()).unwrap();
    assert!(!restored.has_queued_work());
    let summary = restored.summary(again).unwrap();
    assert_eq!(summary.state, RunState::Finished);
    assert_eq!(summary.cache_hits, 5);
    assert_eq!(summary.population_digest, digests[0]);
}

#[test]
fn a_stored_result_of_other_code_is_replaced_not_kept() {
    // A study stopped with two of five results stored, the first of them computed by other
    // evaluation code (its cache key differs, as after a change to the attractor sources).
    let t0 = Instant::now();
    let mut first = true;
    let (mut store, run) = two_stored_then_a_crash(study("2, 6, 10, 14, 18"), 3, t0, |a| {
        if let Action::StoreEvaluation(e) = a
            && std::mem::take(&mut first)
        {
            e.cache_key = mfprc_runs::CacheKey([7; 32]);
        }
    });

    // The restored core evaluates the stale candidate again with the three never stored.
    let mut restored = Core::new(config(), 4);
    restored.restore_all(store.load_runs().unwrap(), 0);
    store.apply(&restored.drain_actions()).unwrap();
    let w = restored.register(t0, "w", 5);
    let items = restored.acquire(t0, &w, 5).unwrap();
    assert_eq!(items.len(), 4, "the three never stored and the stale one");
    for a in items {
        restored
            .report(t0, 0, &w, a.lease_id, evaluate(&a.job))
            .unwrap();
    }
    store.apply(&restored.drain_actions()).unwrap();
    assert_eq!(restored.summary(run).unwrap().state, RunState::Finished);

    // Its new result took the stale row's place: every stored row matches, so the next
    // restore has nothing to evaluate (with the stale row kept it would evaluate it again).
    let stored = store.load_runs().unwrap();
    assert_eq!(stored[0].evaluations.len(), 5);
    assert!(
        stored[0]
            .evaluations
            .iter()
            .all(|e| e.cache_key.0 != [7; 32])
    );
    let mut again = Core::new(config(), 5);
    again.restore_all(stored, 0);
    assert!(!again.has_queued_work());
    assert_eq!(again.summary(run).unwrap().state, RunState::Finished);
}
