//! The scheduler core's own cost per evaluation: lease, report, tell (and selection every
//! generation), with the result rows persisted to SQLite as the driver does, for a cheap
//! test problem whose evaluation is done up front.

use std::time::Instant;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use mfprc_coordinator::store::{Store, StoreOptions};
use mfprc_runs::{Job, JobResult, RunSpec};
use mfprc_scheduler::{Core, CoreConfig};

fn spec(pop: usize, generations: u32) -> RunSpec {
    RunSpec::from_toml_str(&format!(
        "[evolution]\npopulation_size = {pop}\ngenerations = {generations}\npreset = \"default\"\n\
         [evaluation]\nkind = \"test_problem\"\nproblem = \"zdt1\"\n"
    ))
    .unwrap()
}

fn result(job: &Job) -> JobResult {
    let Job::TestProblem { genes, .. } = job else {
        unreachable!()
    };
    JobResult {
        objectives: mfprc_nsga2::problems::problem("zdt1", None)
            .unwrap()
            .evaluate(genes),
        failure: None,
        duration_s: 0.0,
        diagnostics_json: String::new(),
        unsupported: false,
    }
}

/// One whole run through the core; `store` persists every batch of actions.
fn run(pop: usize, generations: u32, mut store: Option<&mut Store>) -> u64 {
    let mut core = Core::new(CoreConfig::default(), 1);
    let now = Instant::now();
    core.submit(0, spec(pop, generations), String::new())
        .unwrap();
    let w = core.register(now, "bench", 8);
    let mut n = 0;
    loop {
        let items = core.acquire(now, &w, 8).unwrap();
        if items.is_empty() {
            break;
        }
        for a in items {
            let r = result(&a.job);
            core.report(now, 0, &w, a.lease_id, r).unwrap();
            n += 1;
            let actions = core.drain_actions();
            if let Some(s) = store.as_deref_mut() {
                s.apply(&actions).unwrap();
            }
        }
    }
    n
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("core");
    g.sample_size(10);
    // 64 x 20 generations = 1344 evaluations per iteration.
    g.bench_function("run_64x20_no_store", |b| b.iter(|| run(64, 20, None)));
    g.bench_function("run_64x20_sqlite_file", |b| {
        b.iter_batched(
            || {
                let dir = tempfile::tempdir().unwrap();
                let store =
                    Store::open(&dir.path().join("b.sqlite"), StoreOptions::default()).unwrap();
                (dir, store)
            },
            |(_dir, mut store)| run(64, 20, Some(&mut store)),
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
