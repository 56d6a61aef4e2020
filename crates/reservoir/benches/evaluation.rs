//! Wall time of one full phenotype evaluation: 2 x 20 000 open-loop plus 2 x 20 000
//! closed-loop control steps (800 000 physics steps), ridge fit and all metrics, for the paper's Table 1
//! phenotype; on one core, and with targets A and B side by side on two threads
//! (`Evaluator::set_parallel_targets`, what `mfprc reproduce` does on a free second core).
//! Slow by nature: 10 samples of about 2-4 s each.
//! `cargo bench -p mfprc-reservoir --bench evaluation`

use criterion::{Criterion, criterion_group, criterion_main};
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype};
use std::hint::black_box;
use std::time::Duration;

fn bench_evaluation(c: &mut Criterion) {
    let mut group = c.benchmark_group("evaluation");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(45));
    let config = EvalConfig::default();
    let phenotype = Phenotype::table2();
    // The resting state is cached by the evaluator, as in a worker.
    let mut evaluator = Evaluator::new();
    group.bench_function("table2_full_length", |b| {
        b.iter(|| black_box(evaluator.evaluate(&phenotype, &config, &mut ())))
    });
    let mut evaluator = Evaluator::new().with_parallel_targets(true);
    group.bench_function("table2_full_length_side_by_side", |b| {
        b.iter(|| black_box(evaluator.evaluate(&phenotype, &config, &mut ())))
    });
    group.finish();
}

criterion_group!(benches, bench_evaluation);
criterion_main!(benches);
