//! The full quality table: median hypervolume of the final non-dominated set over seeds
//! 1..=10 (pop 64, 100 generations, 6 464 evaluations) for both presets, next to DEAP 1.4.4
//! (the paper's setup) and pymoo 0.6.2 (NSGA2 defaults, pop 64, 101 generations) measured with
//! the scripts in `crates/nsga2/reference/` on the same seeds, problems and reference points.
//!
//! `cargo run --release -p mfprc-nsga2 --example quality_table [-- --seeds N]`

use mfprc_nsga2::problems::problem;
use mfprc_nsga2::{Engine, EngineConfig, Outcome, Preset, hypervolume, run_serial};

/// (problem, DEAP paper median, pymoo median), seeds 1..=10, measured with crates/nsga2/reference.
const REFERENCE: &[(&str, f64, f64)] = &[
    ("zdt1", 0.5752, 0.8109),
    ("dtlz2", 0.6729, 0.6711),
    ("zdt2", 0.0732, 0.4249),
    ("zdt3", 1.0122, 1.2416),
    ("zdt4", 0.0012, 0.0000),
    ("zdt6", 0.0000, 0.1239),
    ("dtlz1", 0.0000, 0.0000),
    ("dtlz7", 1.0796, 2.0421),
    ("dtlz3", 0.0000, 0.0000),
    ("dtlz4", 0.6712, 0.6788),
    ("dtlz5", 0.4301, 0.4337),
    ("dtlz6", 0.0000, 0.0000),
];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Final hypervolume of one run.
fn final_hv(name: &str, preset: &Preset, seed: u64) -> f64 {
    let p = problem(name, None).unwrap();
    let config =
        EngineConfig::paper(p.bounds().clone(), p.directions(), seed).with_preset(preset.clone());
    let mut engine = Engine::new(config).unwrap();
    run_serial(&mut engine, |x| Outcome::Objectives(p.evaluate(x))).unwrap();
    let front: Vec<Vec<f64>> = engine
        .pareto_front()
        .iter()
        .filter_map(|i| i.objectives().map(<[f64]>::to_vec))
        .collect();
    hypervolume(&front, &p.reference_point())
}

fn main() {
    let mut seeds = 10u64;
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--seeds") {
        seeds = args
            .get(i + 1)
            .and_then(|s| s.parse().ok())
            .expect("--seeds N");
    }
    println!(
        "median final hypervolume, seeds 1..={seeds}, pop 64, 100 generations (6 464 evaluations)\n"
    );
    println!(
        "| problem | n | reference point | paper | DEAP paper | default | pymoo | true front |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for &(name, deap, pymoo) in REFERENCE {
        let p = problem(name, None).unwrap();
        let paper = median(
            (1..=seeds)
                .map(|s| final_hv(name, &Preset::Paper, s))
                .collect(),
        );
        let default = median(
            (1..=seeds)
                .map(|s| final_hv(name, &Preset::Default, s))
                .collect(),
        );
        let r: Vec<String> = p.reference_point().iter().map(|x| format!("{x}")).collect();
        let truth = p
            .true_front_hypervolume()
            .map_or("-".to_string(), |t| format!("{t:.3}"));
        println!(
            "| {name} | {} | ({}) | {paper:.3} | {deap:.3} | {default:.3} | {pymoo:.3} | {truth} |",
            p.n_var(),
            r.join(", ")
        );
    }
}
