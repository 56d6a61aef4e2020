//! The validation of early identification in evaluations: every phenotype of an evolution's
//! `evaluations.csv` evaluated at `T = Tc = STEPS` without and with `early_stop` (its
//! defaults), compared objective by objective and class by class.
//!
//! `cargo run --release -p mfprc-reservoir --example evaluation_early_stop -- EVALUATIONS.csv
//! STEPS OUT.csv [FROM [COUNT]]` (rows FROM.. of the CSV, COUNT of them) writes one row per phenotype to `OUT.csv` and prints the summary
//! (docs/evolution.md, "Early identification in evaluations"). The full evaluation is checked
//! against the objectives the CSV recorded when `STEPS` is the run's, so the comparison is
//! against the campaign's own bits. Two threads, one phenotype each.

use mfprc_reservoir::{EarlyStop, EvalConfig, Evaluation, Evaluator, GENE_COUNT, Phenotype};
use std::fmt::Write as _;
use std::sync::Mutex;
use std::time::Instant;

const GENES: [&str; GENE_COUNT] = [
    "a1", "a2", "a3", "a4", "omega1", "omega2", "omega3", "omega4", "phi1", "phi2", "phi3", "phi4",
    "b1", "b2", "b3", "b4",
];

/// One row of the input: the candidate, its recorded objectives and its genes.
struct Candidate {
    id: String,
    recorded: Option<[f64; 3]>,
    genes: [f64; GENE_COUNT],
}

/// Splits a CSV line, honouring double quotes (the failure column holds commas).
fn split_csv(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            _ => fields.last_mut().expect("one field").push(c),
        }
    }
    fields
}

fn read_candidates(path: &str) -> Vec<Candidate> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let mut lines = text.lines();
    let header = split_csv(lines.next().expect("a header"));
    let column = |name: &str| header.iter().position(|h| h == name);
    let gene_columns = GENES.map(|g| column(g).unwrap_or_else(|| panic!("no column {g}")));
    let id_column = column("candidate_id");
    let objective_columns = ["locomotion", "behavior_difference", "reconstruction"].map(column);
    lines
        .enumerate()
        .map(|(i, line)| {
            let fields = split_csv(line);
            let number = |c: usize| fields[c].parse::<f64>().expect("a number");
            Candidate {
                id: id_column.map_or(i.to_string(), |c| fields[c].clone()),
                recorded: objective_columns
                    .iter()
                    .map(|c| c.map(number))
                    .collect::<Option<Vec<f64>>>()
                    .map(|v| [v[0], v[1], v[2]]),
                genes: gene_columns.map(number),
            }
        })
        .collect()
}

fn class_of(evaluation: &Evaluation, k: usize) -> String {
    match &evaluation.closed_loop[k] {
        Some(summary) => match &summary.classification {
            Some(c) => c.class.to_string(),
            None => "diverged".into(),
        },
        None => "not run".into(),
    }
}

fn simulated_of(evaluation: &Evaluation, k: usize) -> usize {
    evaluation.closed_loop[k]
        .as_ref()
        .map_or(0, |s| s.simulated_steps())
}

fn kind_of(evaluation: &Evaluation, k: usize) -> &'static str {
    evaluation.closed_loop[k]
        .as_ref()
        .and_then(|s| s.early_stop)
        .map_or("", |e| e.kind.name())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!(
            "usage: evaluation_early_stop EVALUATIONS.csv STEPS OUT.csv [FROM [COUNT]]\n\
             (evaluates each phenotype without and with early identification)"
        );
        std::process::exit(2);
    }
    let mut candidates = read_candidates(&args[0]);
    let steps: usize = args[1].parse().expect("STEPS is a number");
    if let Some(from) = args.get(3) {
        let from: usize = from.parse().expect("FROM is a number");
        candidates.drain(..from.min(candidates.len()));
    }
    if let Some(count) = args.get(4) {
        candidates.truncate(count.parse().expect("COUNT is a number"));
    }
    let full_config = EvalConfig::quick(steps);
    let early_config = EvalConfig {
        early_stop: Some(EarlyStop::default()),
        ..full_config.clone()
    };
    let next = Mutex::new(0usize);
    type Row = (usize, Evaluation, Evaluation, [f64; 2]);
    let rows: Mutex<Vec<Row>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                let mut evaluator = Evaluator::new();
                loop {
                    let i = {
                        let mut n = next.lock().expect("no panic");
                        *n += 1;
                        *n - 1
                    };
                    let Some(c) = candidates.get(i) else { break };
                    let phenotype = Phenotype::from_genes(&c.genes);
                    let started = Instant::now();
                    let full = evaluator.evaluate(&phenotype, &full_config, &mut ());
                    let full_s = started.elapsed().as_secs_f64();
                    let started = Instant::now();
                    let early = evaluator.evaluate(&phenotype, &early_config, &mut ());
                    let early_s = started.elapsed().as_secs_f64();
                    rows.lock()
                        .expect("no panic")
                        .push((i, full, early, [full_s, early_s]));
                    eprint!(".");
                }
            });
        }
    });
    eprintln!();
    let mut rows = rows.into_inner().expect("no panic");
    rows.sort_by_key(|r| r.0);

    let mut csv = String::from(
        "candidate,f1,f2,f3_full,f3_early,df3,class_a_full,class_a_early,class_b_full,\
         class_b_early,stop_a,stop_b,simulated_a,simulated_b,physics_full,physics_early,\
         recorded_match,wall_full_s,wall_early_s\n",
    );
    let (mut classes_equal, mut loops, mut stopped) = (0usize, 0usize, 0usize);
    let (mut physics_full, mut physics_early, mut mismatched) = (0u64, 0u64, 0usize);
    let mut differences: Vec<f64> = Vec::new();
    let mut objectives_differ = 0usize;
    let mut disagreements = String::new();
    let mut wall = [0.0f64; 2];
    for (i, full, early, seconds) in &rows {
        wall[0] += seconds[0];
        wall[1] += seconds[1];
        let c = &candidates[*i];
        let recorded_match = c.recorded.map(|r| {
            let f = full.fitness;
            r == [f.locomotion, f.behavior_difference, f.reconstruction]
        });
        mismatched += usize::from(recorded_match == Some(false));
        let df3 = early.fitness.reconstruction - full.fitness.reconstruction;
        differences.push(df3.abs());
        objectives_differ += usize::from(
            early.fitness.locomotion != full.fitness.locomotion
                || early.fitness.behavior_difference != full.fitness.behavior_difference,
        );
        for k in 0..2 {
            loops += 1;
            let (a, b) = (class_of(full, k), class_of(early, k));
            if a == b {
                classes_equal += 1;
            } else {
                let _ = writeln!(
                    disagreements,
                    "  candidate {} {}: {a} in full, {b} with early identification ({} at {})",
                    c.id,
                    ["A", "B"][k],
                    kind_of(early, k),
                    simulated_of(early, k),
                );
            }
            stopped += usize::from(!kind_of(early, k).is_empty());
        }
        physics_full += full.physics_steps;
        physics_early += early.physics_steps;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4},{:.4}",
            c.id,
            full.fitness.locomotion,
            full.fitness.behavior_difference,
            full.fitness.reconstruction,
            early.fitness.reconstruction,
            df3,
            class_of(full, 0),
            class_of(early, 0),
            class_of(full, 1),
            class_of(early, 1),
            kind_of(early, 0),
            kind_of(early, 1),
            simulated_of(early, 0),
            simulated_of(early, 1),
            full.physics_steps,
            early.physics_steps,
            recorded_match.map_or("".into(), |m| m.to_string()),
            seconds[0],
            seconds[1],
        );
    }
    std::fs::write(&args[2], csv).unwrap_or_else(|e| panic!("writing {}: {e}", args[2]));
    differences.sort_by(f64::total_cmp);
    let quantile = |q: f64| {
        differences
            .get(((differences.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    println!(
        "{} phenotypes at T = Tc = {steps}: classes equal on {classes_equal} of {loops} closed loops \
         ({:.1} %), {stopped} loops stopped early",
        rows.len(),
        100.0 * classes_equal as f64 / loops.max(1) as f64,
    );
    println!(
        "|dF3|: median {:.5}, 95th percentile {:.5}, largest {:.5}; F1 or F2 changed on {objectives_differ}",
        quantile(0.5),
        quantile(0.95),
        quantile(1.0),
    );
    println!(
        "physics steps: {physics_full} full, {physics_early} with early identification ({:.2}x fewer)",
        physics_full as f64 / physics_early.max(1) as f64,
    );
    println!(
        "wall time of the evaluations (one core each, two at once): {:.1} s full, {:.1} s with \
         early identification ({:.2}x)",
        wall[0],
        wall[1],
        wall[0] / wall[1].max(1e-9),
    );
    if mismatched > 0 {
        println!(
            "{mismatched} full evaluations differ from the objectives the CSV recorded \
             (expected only where STEPS is not the run's)"
        );
    }
    if !disagreements.is_empty() {
        print!("disagreements:\n{disagreements}");
    }
}
