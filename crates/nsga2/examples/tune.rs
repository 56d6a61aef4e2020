//! Ablation of the default preset's components (median hypervolume over seeds 1..=10).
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

fn main() {
    let seeds: u64 = std::env::var("SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let base = Algorithm::recommended();
    let mut variants: Vec<(String, Algorithm)> = vec![
        ("paper".into(), Algorithm::paper()),
        ("default".into(), base.clone()),
        (
            "one-shot crowding".into(),
            Algorithm {
                truncation: Truncation::Crowding,
                ..base.clone()
            },
        ),
        (
            "no dedup".into(),
            Algorithm {
                eliminate_duplicates: false,
                ..base.clone()
            },
        ),
        (
            "random mating".into(),
            Algorithm {
                mating: Mating::Random,
                ..base.clone()
            },
        ),
    ];
    for (eta, gp, cx) in [
        (15.0, 1.0, 0.9),
        (20.0, 0.5, 0.9),
        (10.0, 0.5, 0.9),
        (15.0, 0.5, 1.0),
        (5.0, 0.5, 0.9),
    ] {
        variants.push((
            format!("sbx eta {eta} gene_prob {gp} cx {cx}"),
            Algorithm {
                crossover: Crossover::Sbx { eta, gene_prob: gp },
                variation: Variation::And { crossover_prob: cx },
                ..base.clone()
            },
        ));
    }
    for eta in [10.0, 30.0] {
        variants.push((
            format!("pm eta {eta}"),
            Algorithm {
                mutation: Mutation::Polynomial {
                    eta,
                    gene_prob: None,
                },
                ..base.clone()
            },
        ));
    }
    let names: Vec<String> = std::env::args().skip(1).collect();
    let problems: Vec<&str> = if names.is_empty() {
        vec![
            "zdt1", "dtlz2", "zdt2", "zdt3", "zdt4", "zdt6", "dtlz1", "dtlz7",
        ]
    } else {
        names.iter().map(|s| s.as_str()).collect()
    };
    print!("{:<36}", "variant");
    for p in &problems {
        print!("{p:>9}");
    }
    println!();
    for (label, alg) in &variants {
        print!("{label:<36}");
        for p in &problems {
            let m = median((1..=seeds).map(|s| run(p, alg, s)).collect());
            print!("{m:>9.4}");
        }
        println!();
    }
}
