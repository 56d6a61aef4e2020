//! Benchmarks of the per-evaluation maths at the paper's sizes: the ridge fit on 48 x 40 000
//! samples, the shifted NRMSE (5000 samples, 501 shifts), the ACF (10 000 samples, lags
//! 51..=5000), `F2` (5000 x 48, 501 shifts), a full classification and one readout step.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use mfprc_reservoir::metrics::{
    BehaviorDifferenceConfig, acf_peak, behavior_difference, shifted_nrmse,
};
use mfprc_reservoir::ridge::{RidgeAccumulator, RidgeConfig};
use mfprc_reservoir::{
    ClassifierConfig, MetricScratch, Phenotype, RESERVOIR_DIM, ReservoirSample, Target, classify,
};

/// Reservoir-like records: each dimension a mix of two sinusoids plus a little deterministic
/// hash noise, different per record.
fn record(len: usize, seed: f64) -> Vec<ReservoirSample> {
    (0..len)
        .map(|t| {
            let t = t as f64;
            std::array::from_fn(|j| {
                let j = j as f64;
                0.55 + 0.05 * (0.43 * t * (1.0 + 0.01 * j) + seed * j).sin()
                    + 0.02 * (0.051 * t + j).cos()
                    + 1e-3 * ((t * 12.9898 + j * 78.233 + seed).sin() * 43758.5453).fract()
            })
        })
        .collect()
}

fn outputs(target: &Target, first_step: i64, len: usize) -> Vec<[f64; 2]> {
    (0..len as i64)
        .map(|k| {
            let d = target.at_step(first_step + k - 200);
            [
                0.95 * d[0] + 0.01 * (0.7 * k as f64).sin(),
                d[1] + 0.003 * (0.3 * k as f64).cos(),
            ]
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let [target_a, target_b] = Target::pair(&Phenotype::table2());
    let r_a = record(20_000, 0.3);
    let r_b = record(20_000, 1.7);
    let d_a: Vec<[f64; 2]> = (1..=20_000).map(|t| target_a.at_step(t)).collect();
    let d_b: Vec<[f64; 2]> = (1..=20_000).map(|t| target_b.at_step(t)).collect();

    let mut acc = RidgeAccumulator::new(RidgeConfig::default());
    c.bench_function("ridge fit 48 x 40000 (two segments)", |b| {
        b.iter(|| {
            acc.clear();
            acc.add(black_box(&r_a), black_box(&d_a)).unwrap();
            acc.add(black_box(&r_b), black_box(&d_b)).unwrap();
            black_box(acc.fit().unwrap())
        })
    });

    let mut scratch = MetricScratch::default();
    let y = outputs(&target_a, 35_000, 5000);
    c.bench_function("shifted nrmse 5000 samples, 501 shifts", |b| {
        b.iter(|| {
            black_box(shifted_nrmse(black_box(&y), 35_000, &target_a, 500, &mut scratch).unwrap())
        })
    });

    let y = outputs(&target_a, 30_000, 10_000);
    c.bench_function("acf 10000 samples, lags 51..=5000", |b| {
        b.iter(|| black_box(acf_peak(black_box(&y), 51, 5000, &mut scratch).unwrap()))
    });

    let config = BehaviorDifferenceConfig::default();
    let (w_a, w_b) = (&r_a[15_000..], &r_b[15_000..]);
    c.bench_function("F2 5000 x 48, 501 shifts", |b| {
        b.iter(|| {
            black_box(
                behavior_difference(black_box(w_a), black_box(w_b), &config, &mut scratch).unwrap(),
            )
        })
    });

    let y = outputs(&target_a, 20_000, 20_000);
    let classifier = ClassifierConfig::default();
    c.bench_function("classify 20000 closed-loop outputs", |b| {
        b.iter(|| {
            black_box(
                classify(
                    black_box(&y),
                    20_000,
                    &target_a,
                    &target_b,
                    &classifier,
                    &mut scratch,
                )
                .unwrap(),
            )
        })
    });

    acc.clear();
    acc.add(&r_a, &d_a).unwrap();
    let readout = acc.fit().unwrap().readout;
    let r: ReservoirSample = r_a[123];
    assert_eq!(r.len(), RESERVOIR_DIM);
    c.bench_function("readout apply (one step)", |b| {
        b.iter(|| black_box(readout.apply(black_box(&r))))
    });
}

/// Baselines the fast paths replace, written out as the reference computes them.
fn baselines(c: &mut Criterion) {
    let [target_a, _] = Target::pair(&Phenotype::table2());
    let y = outputs(&target_a, 35_000, 5000);
    c.bench_function(
        "baseline: direct shifted nrmse (sine per sample and shift)",
        |b| {
            b.iter(|| {
                let mut best = f64::INFINITY;
                for s in 0..=500i64 {
                    let mut e = 0.0;
                    for ch in 0..2 {
                        let (mut sq, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
                        for (k, yk) in y.iter().enumerate() {
                            let d = target_a.channels[ch].at_step(35_000 + k as i64 - s);
                            sq += (yk[ch] - d) * (yk[ch] - d);
                            lo = lo.min(d);
                            hi = hi.max(d);
                        }
                        e += 0.5 * (sq / y.len() as f64).sqrt() / (hi - lo);
                    }
                    best = best.min(e);
                }
                black_box(best)
            })
        },
    );
    let y = outputs(&target_a, 30_000, 10_000);
    c.bench_function("baseline: direct acf double loop, lags 51..=5000", |b| {
        b.iter(|| {
            let t = y.len();
            let mut acf = vec![0.0; 5001];
            for ch in 0..2 {
                let mean = y.iter().map(|v| v[ch]).sum::<f64>() / t as f64;
                let z: Vec<f64> = y.iter().map(|v| v[ch] - mean).collect();
                let var = z.iter().map(|x| x * x).sum::<f64>() / t as f64;
                for (lag, a) in acf.iter_mut().enumerate().skip(51) {
                    let s: f64 = z[..t - lag].iter().zip(&z[lag..]).map(|(p, q)| p * q).sum();
                    *a += 0.5 * s / ((t - lag) as f64 * var);
                }
            }
            black_box(
                acf.iter()
                    .skip(51)
                    .cloned()
                    .fold(f64::NEG_INFINITY, f64::max),
            )
        })
    });
}

criterion_group! {
    name = metrics;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_group! {
    name = reference_baselines;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = baselines
}
criterion_main!(metrics, reference_baselines);
