//! One full-length evaluation of the paper's Table 1 phenotype, printed as JSON with its wall time:
//! `cargo run --release -p mfprc-reservoir --example table2 [steps]`.

use mfprc_reservoir::{EvalConfig, Phenotype, evaluate};
use std::time::Instant;

fn main() {
    let config = match std::env::args().nth(1) {
        Some(steps) => EvalConfig::quick(steps.parse().expect("steps is a number")),
        None => EvalConfig::default(),
    };
    let started = Instant::now();
    let evaluation = evaluate(&Phenotype::table2(), &config);
    let wall = started.elapsed().as_secs_f64();
    let mut json = serde_json::to_value(&evaluation).unwrap();
    if let Some(readout) = json.get_mut("readout") {
        readout["readout"] = serde_json::Value::String("(omitted)".into());
    }
    println!("{}", serde_json::to_string_pretty(&json).unwrap());
    println!(
        "wall {wall:.2} s, {:.0} physics steps/s",
        evaluation.physics_steps as f64 / wall
    );
}
