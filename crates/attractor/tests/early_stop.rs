//! Early attractor identification with the paper's lengths: it stops both trained attractors
//! of an evolved subject early with the full run's class, errors, speed and face; what it
//! gives is exactly what the shadowed validation computes from the same steps; and a loop
//! without it is bit for bit the loop it was. (About 15 s: three 80 000-step loops and a
//! training.)

use mfprc_attractor::{
    ClosedLoopResult, ClosedLoopScratch, ClosedLoopSpec, EarlyStop, IdentifiedKind,
    InitialCondition, Subject, run_closed_loop, run_closed_loop_shadowed,
};
use mfprc_reservoir::{AttractorClass, EvalConfig, Evaluator, Phenotype, TargetId};

/// The evolved subject c261 of docs/studies.md: both of its trained attractors are orbits
/// early identification recognises (the shipped pair's A is not: it repeats only within 0.03).
fn c261() -> Subject {
    let text = include_str!("../../../phenotypes/evolved-s1-c261.json");
    let phenotype: Phenotype = serde_json::from_str(text).unwrap();
    Subject::train(
        "phenotypes/evolved-s1-c261.json",
        &phenotype,
        &EvalConfig::default(),
        &mut Evaluator::new().with_parallel_targets(true),
        &mut (),
    )
    .unwrap()
}

fn json(r: &ClosedLoopResult) -> String {
    serde_json::to_string(r).unwrap()
}

#[test]
fn both_trained_attractors_stop_early_with_the_full_runs_class() {
    let subject = c261();
    let mut scratch = ClosedLoopScratch::default();
    let spec = |target, early_stop| ClosedLoopSpec {
        initial: InitialCondition::Trained { target },
        early_stop,
        ..ClosedLoopSpec::default()
    };
    for (target, class) in [
        (TargetId::A, AttractorClass::A),
        (TargetId::B, AttractorClass::B),
    ] {
        let early = run_closed_loop(
            &subject,
            &spec(target, Some(EarlyStop::default())),
            &mut scratch,
        )
        .unwrap();
        let record = early.early_stop.expect("identified");
        assert_eq!(record.kind, IdentifiedKind::Periodic);
        assert_eq!(early.steps, 80_000, "it stands for the whole loop");
        assert!(
            record.simulated_steps <= 20_000,
            "{target:?}: {} steps simulated",
            record.simulated_steps
        );
        assert_eq!(early.classification.map(|c| c.class), Some(class));
        assert_eq!(early.tail.len(), 1000);
        // The shadowed run: its early result is the one above, its full one the plain loop.
        let (full, shadow_early) =
            run_closed_loop_shadowed(&subject, &spec(target, None), &mut scratch).unwrap();
        assert_eq!(json(&shadow_early), json(&early));
        assert!(full.early_stop.is_none());
        assert_eq!(full.final_bottom_face, early.final_bottom_face);
        assert_eq!(full.classification.map(|c| c.class), Some(class));
        let errors = |r: &ClosedLoopResult| {
            let c = r.classification.unwrap();
            [c.error_a.error, c.error_b.error]
        };
        for (f, e) in errors(&full).into_iter().zip(errors(&early)) {
            assert!((f - e).abs() < 0.02, "{target:?}: E {f} full, {e} early");
        }
        assert!(
            (full.speed - early.speed).abs() <= 0.05 * full.speed.max(0.01),
            "{target:?}: {} m/s full, {} early",
            full.speed,
            early.speed
        );
        if target == TargetId::A {
            let plain = run_closed_loop(&subject, &spec(target, None), &mut scratch).unwrap();
            assert_eq!(
                json(&full),
                json(&plain),
                "the detector changes nothing it watches"
            );
        }
    }
}

#[test]
fn without_early_stop_the_spec_and_its_result_read_as_before() {
    let spec = ClosedLoopSpec::default();
    let text = serde_json::to_string(&spec).unwrap();
    assert!(!text.contains("early_stop"), "{text}");
    let study = toml::to_string(&mfprc_attractor::StudySpec::default()).unwrap();
    assert!(!study.contains("early_stop"), "{study}");
    let bad = ClosedLoopSpec {
        early_stop: Some(EarlyStop {
            max_period: 10,
            ..EarlyStop::default()
        }),
        ..ClosedLoopSpec::default()
    };
    assert_eq!(bad.validate().unwrap_err().field, "early_stop.min_period");
}
