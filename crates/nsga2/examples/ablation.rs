//! Ablation behind the default preset: median final hypervolume over seeds 1..=SEEDS
//! (default 10) for operator variants, on the problems given as arguments (default: the
//! quality-table problems).
//!
//! `cargo run --release -p mfprc-nsga2 --example ablation [problem ...]`; environment: `SEEDS=n`,
//! `GRID=1` for the (truncation x SBX eta x PM eta) grid, `PRINT=1` for per-seed values.
use mfprc_nsga2::*;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn run(name: &str, alg: &Algorithm, seed: u64) -> f64 {
    let p = problems::problem(name, None).unwrap();
    let cfg = EngineConfig::paper(p.bounds().clone(), p.directions(), seed)
        .with_preset(Preset::Custom(alg.clone()));
    let mut e = Engine::new(cfg).unwrap();
    run_serial(&mut e, |x| Outcome::Objectives(p.evaluate(x))).unwrap();
    let f: Vec<Vec<f64>> = e
        .pareto_front()
        .iter()
        .map(|i| i.objectives().unwrap().to_vec())
        .collect();
    hypervolume(&f, &p.reference_point())
}

fn with(base: &Algorithm, f: impl FnOnce(&mut Algorithm)) -> Algorithm {
    let mut a = base.clone();
    f(&mut a);
    a
}

fn main() {
    let seeds: u64 = std::env::var("SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let base = Algorithm::recommended();
    let mut variants: Vec<(String, Algorithm)> = vec![
        ("paper".into(), Algorithm::paper()),
        ("default".into(), base.clone()),
    ];
    if std::env::var("FINE").is_ok() {
        for sbx in [15.0, 20.0] {
            for pm in [5.0, 7.5, 10.0] {
                variants.push((
                    format!("nn sbx {sbx} pm {pm}"),
                    with(&base, |a| {
                        a.truncation = Truncation::NearestNeighbour;
                        a.crossover = Crossover::Sbx {
                            eta: sbx,
                            gene_prob: 0.5,
                        };
                        a.mutation = Mutation::Polynomial {
                            eta: pm,
                            gene_prob: None,
                        };
                    }),
                ));
            }
        }
    } else if std::env::var("GRID").is_ok() {
        for (tname, t) in [
            ("iter", Truncation::IterativeCrowding),
            ("nn", Truncation::NearestNeighbour),
            ("once", Truncation::Crowding),
        ] {
            for sbx in [10.0, 15.0, 20.0] {
                for pm in [5.0, 10.0, 20.0] {
                    variants.push((
                        format!("{tname} sbx {sbx} pm {pm}"),
                        with(&base, |a| {
                            a.truncation = t;
                            a.crossover = Crossover::Sbx {
                                eta: sbx,
                                gene_prob: 0.5,
                            };
                            a.mutation = Mutation::Polynomial {
                                eta: pm,
                                gene_prob: None,
                            };
                        }),
                    ));
                }
            }
        }
    } else {
        variants.extend([
            (
                "one-shot crowding".into(),
                with(&base, |a| a.truncation = Truncation::Crowding),
            ),
            (
                "iterative crowding".into(),
                with(&base, |a| a.truncation = Truncation::IterativeCrowding),
            ),
            (
                "no duplicate elimination".into(),
                with(&base, |a| a.eliminate_duplicates = false),
            ),
            (
                "random mating".into(),
                with(&base, |a| a.mating = Mating::Random),
            ),
            (
                "varOr 0.7 (no cx+mut)".into(),
                with(&base, |a| {
                    a.variation = Variation::Or {
                        crossover_prob: 0.7,
                    }
                }),
            ),
            (
                "resample mutation".into(),
                with(&base, |a| {
                    a.mutation = Mutation::Resample { gene_prob: None }
                }),
            ),
        ]);
    }
    if let Ok(filter) = std::env::var("VARIANTS") {
        variants.retain(|(label, _)| filter.split(',').any(|f| label == f));
    }
    let names: Vec<String> = std::env::args().skip(1).collect();
    let problems: Vec<&str> = if names.is_empty() {
        vec![
            "zdt1", "dtlz2", "zdt2", "zdt3", "zdt4", "zdt6", "dtlz1", "dtlz7",
        ]
    } else {
        names.iter().map(|s| s.as_str()).collect()
    };
    print!("{:<28}", "variant");
    for p in &problems {
        print!("{p:>9}");
    }
    println!();
    for (label, alg) in &variants {
        print!("{label:<28}");
        for p in &problems {
            let v: Vec<f64> = (1..=seeds).map(|s| run(p, alg, s)).collect();
            if std::env::var("PRINT").is_ok() {
                eprintln!(
                    "{label} {p} {}",
                    v.iter()
                        .map(|x| format!("{x:.4}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                );
            }
            let m = median(v);
            print!("{m:>9.4}");
        }
        println!();
    }
}
