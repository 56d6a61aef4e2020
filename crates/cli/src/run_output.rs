//! What the client commands print about a run for people: its summary, a study's attractor
//! counts, the Pareto front.

use mfprc_runs::{RunResults, RunState, RunSummary};

use crate::watch::{generation_line, run_label};

/// A study run's state and how many of its jobs ended in each attractor, for people.
pub fn print_study(r: &RunResults) {
    let s = &r.summary;
    println!(
        "study {}: {}, {}/{} {} ({} from the cache)",
        run_label(s.run_id, &s.name),
        s.state.as_str(),
        s.evaluations,
        s.evaluations_total,
        s.job_noun(),
        s.cache_hits
    );
    if let Some(e) = &s.error {
        println!("error: {e}");
    }
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for row in mfprc_reports::files::study_rows(r) {
        *counts.entry(row.attractor).or_default() += 1;
    }
    for (label, n) in &counts {
        println!("  {label:<20} {n:>6}");
    }
    if s.state == RunState::Finished {
        println!("result digest {}", s.population_digest);
    }
}

/// A run's state, last generation and digest, for people.
pub fn print_summary(s: &RunSummary) {
    println!(
        "{}: {} at generation {}/{}, {}/{} evaluations ({} from the cache)",
        run_label(s.run_id, &s.name),
        s.state.as_str(),
        s.generation,
        s.generations,
        s.evaluations,
        s.evaluations_total,
        s.cache_hits
    );
    if let Some(e) = &s.error {
        println!("error: {e}");
    }
    if let Some(h) = s.history.last() {
        println!(
            "{}",
            generation_line(h, &s.objective_names, &s.directions())
        );
    }
    if s.state == RunState::Finished {
        println!("population digest {}", s.population_digest);
    }
}

/// The Pareto front's objectives, for people.
pub fn print_front(r: &RunResults) {
    println!("Pareto front ({} members):", r.pareto_front.len());
    println!("{:>8}  {}", "id", r.summary.objective_names.join("  "));
    for i in &r.pareto_front {
        let objs: Vec<String> = i
            .outcome
            .objectives()
            .unwrap_or(&[])
            .iter()
            .map(|x| format!("{x:.6}"))
            .collect();
        println!("{:>8}  {}", i.id.0, objs.join("  "));
    }
}

/// A bottom face for people: its label 1..20, or "none" while not resting on one.
pub(crate) fn face(f: Option<u8>) -> String {
    f.map_or("none".to_string(), |f| f.to_string())
}
