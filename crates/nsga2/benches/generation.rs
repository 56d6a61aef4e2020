//! One generation's bookkeeping: telling a whole generation's outcomes, which runs survival
//! selection, creates the next generation's offspring and computes the statistics (with a
//! 3-D hypervolume). The outcomes are precomputed, so no evaluation is timed.
//!
//! `cargo bench -p mfprc-nsga2` (DTLZ2, 12 genes, 3 objectives). `early`: the 6th generation
//! (several fronts); `late`: the 101st (everything non-dominated, so the last front is cut
//! from twice the population: the most work for the truncation).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use mfprc_nsga2::problems::problem;
use mfprc_nsga2::{CandidateId, Engine, EngineConfig, Outcome, Preset};
use std::hint::black_box;
use std::time::Duration;

fn prepared(
    pop: usize,
    preset: Preset,
    generations: usize,
) -> (Engine, Vec<(CandidateId, Outcome)>) {
    let p = problem("dtlz2", None).unwrap();
    let config = EngineConfig::paper(p.bounds().clone(), p.directions(), 1)
        .with_preset(preset)
        .with_population_size(pop)
        .with_generations(1000)
        .with_reference_point(p.reference_point());
    let mut e = Engine::new(config).unwrap();
    for _ in 0..generations {
        for c in e.ask() {
            e.tell(c.id, Outcome::Objectives(p.evaluate(&c.genes)))
                .unwrap();
        }
    }
    let outcomes = e
        .pending()
        .iter()
        .map(|c| (c.id, Outcome::Objectives(p.evaluate(&c.genes))))
        .collect();
    (e, outcomes)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("generation");
    for (pop, samples, secs) in [(64usize, 100usize, 3u64), (10_000, 10, 10)] {
        group
            .sample_size(samples)
            .measurement_time(Duration::from_secs(secs));
        for (phase, generations) in [("early", 6), ("late", 101)] {
            for (name, preset) in [("paper", Preset::Paper), ("default", Preset::Default)] {
                let (engine, outcomes) = prepared(pop, preset, generations);
                group.bench_function(format!("{name}/pop{pop}/3obj/{phase}"), |b| {
                    b.iter_batched(
                        || (engine.clone(), outcomes.clone()),
                        |(mut e, outs)| {
                            for (id, o) in outs {
                                e.tell(id, o).unwrap();
                            }
                            black_box(e)
                        },
                        BatchSize::LargeInput,
                    )
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
