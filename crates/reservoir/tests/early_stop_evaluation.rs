//! Early identification in evaluations (`EvalConfig::early_stop`): a closed loop that settles
//! stops simulating, is continued from its fixed point and scores what the full loop scores;
//! the open loops and F1, F2 are untouched; the same bits on one thread or two and through
//! the paper's plan; configs without it keep their JSON; a bad field is refused by name.

use mfprc_reservoir::plan::TrainingPlan;
use mfprc_reservoir::{
    EarlyStop, EvalConfig, Evaluation, Evaluator, IdentifiedKind, Phenotype, evaluate,
};

const STEPS: usize = 5000;

/// Candidate 0 of generation 0 of seed 1 (`mfprc evolve --population 64 --steps 5000
/// --preset default --seed 1`): its closed loop A settles to a fixed point within 1000 steps,
/// its closed loop B is target B and does not.
fn settling() -> Phenotype {
    Phenotype::from_genes(&[
        0.21384733161606664,
        0.16092661978226852,
        0.17649065300571953,
        0.12348529459215228,
        89.51270779201289,
        23.42288983127488,
        14.76460020445759,
        51.7891830878451,
        5.44847975138234,
        3.466495307607446,
        5.859525465900642,
        6.014379121933541,
        0.9596636206680524,
        0.8014580693616744,
        0.7599600466445747,
        0.9343253650264876,
    ])
}

fn early() -> EvalConfig {
    EvalConfig {
        early_stop: Some(EarlyStop::default()),
        ..EvalConfig::quick(STEPS)
    }
}

fn class(e: &Evaluation, k: usize) -> String {
    let summary = e.closed_loop[k].as_ref().expect("ran");
    summary
        .classification
        .expect("classified")
        .class
        .to_string()
}

#[test]
fn a_settled_closed_loop_stops_and_scores_what_the_full_loop_scores() {
    let phenotype = settling();
    let full = evaluate(&phenotype, &EvalConfig::quick(STEPS));
    let stopped = evaluate(&phenotype, &early());
    assert!(full.failures.is_empty(), "{:?}", full.failures);
    assert!(stopped.failures.is_empty(), "{:?}", stopped.failures);

    let a = stopped.closed_loop[0].as_ref().expect("ran");
    let record = a.early_stop.expect("closed loop A stopped early");
    assert_eq!(record.kind, IdentifiedKind::FixedPoint);
    assert!(record.simulated_steps < STEPS, "{record:?}");
    // The record still stands for all Tc steps, so the windows read as many samples.
    assert_eq!(a.steps, STEPS);
    assert_eq!(stopped.closed_loop[1].as_ref().unwrap().early_stop, None);

    // The open loops, the readout, F1 and F2 are the same bits; F3 is within the
    // validation's tolerance (docs/evolution.md) and the classes are the same.
    assert_eq!(stopped.open_loop, full.open_loop);
    assert_eq!(stopped.readout, full.readout);
    assert_eq!(
        stopped.fitness.locomotion.to_bits(),
        full.fitness.locomotion.to_bits()
    );
    assert_eq!(
        stopped.fitness.behavior_difference.to_bits(),
        full.fitness.behavior_difference.to_bits()
    );
    let df3 = (stopped.fitness.reconstruction - full.fitness.reconstruction).abs();
    assert!(
        df3 < 1e-3,
        "F3 {} vs {}",
        stopped.fitness.reconstruction,
        full.fitness.reconstruction
    );
    for k in 0..2 {
        assert_eq!(class(&stopped, k), class(&full, k));
    }
    assert_eq!(class(&stopped, 0), "fixed point");
    // Fewer physics steps, by exactly the closed-loop steps not simulated.
    let per_step = full.physics_steps / (4 * STEPS as u64);
    assert_eq!(
        full.physics_steps - stopped.physics_steps,
        (STEPS - record.simulated_steps) as u64 * per_step
    );

    // The same bits with the targets on two threads.
    let parallel =
        Evaluator::new()
            .with_parallel_targets(true)
            .evaluate(&phenotype, &early(), &mut ());
    assert_eq!(parallel, stopped);
}

#[test]
fn the_papers_plan_stops_its_checks_where_the_evaluation_stops_its_loops() {
    let phenotype = settling();
    let config = early();
    let expected = evaluate(&phenotype, &config);
    let got = Evaluator::new().evaluate_plan(
        &TrainingPlan::paper(),
        &phenotype.to_genes(),
        &config,
        &mut (),
    );
    assert_eq!(
        got.fitness.to_array().map(f64::to_bits),
        expected.fitness.to_array().map(f64::to_bits)
    );
    for (check, closed) in got.checks.iter().zip(&expected.closed_loop) {
        let closed = closed.as_ref().expect("ran");
        assert_eq!(check.early_stop, closed.early_stop);
        assert_eq!(check.distance.to_bits(), closed.distance.to_bits());
    }
    assert!(got.checks[0].early_stop.is_some());
}

#[test]
fn early_identification_is_opt_in_and_checked_by_name() {
    // Without it a config's JSON (its cache key) has no trace of it.
    let json = serde_json::to_string(&EvalConfig::quick(STEPS)).unwrap();
    assert!(!json.contains("early_stop"), "{json}");
    let back: EvalConfig = serde_json::from_str(&serde_json::to_string(&early()).unwrap()).unwrap();
    assert_eq!(back, early());

    let mut bad = early();
    bad.early_stop.as_mut().unwrap().check_every = 0;
    let err = bad.validate().unwrap_err();
    assert_eq!(err.field, "early_stop");
    assert!(err.to_string().contains("`check_every`"), "{err}");
    // An evaluation with it is a contained failure, not a panic.
    let failed = evaluate(&settling(), &bad);
    assert!(!failed.failures.is_empty());
}
