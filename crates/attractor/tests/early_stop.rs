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
        let shadow = run_closed_loop_shadowed(&subject, &spec(target, None), &mut scratch).unwrap();
        let (full, shadow_early) = (shadow.full, shadow.early);
        assert_eq!(json(&shadow_early), json(&early));
        assert_eq!(
            json(&shadow.first_rules),
            json(&early),
            "the first rules stopped it"
        );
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

/// A loop the first rules leave to the full length (Table 1's pair at k_pas 400 N/m and k_act
/// 350 N/m from `s_B^I`, job 21 of the 5 x 5 stiffness study: a crawl on face 10 whose body
/// repeats only within centimetres) stops by the statistical rule with the full run's label,
/// its result the simulated windows before the stop, and exactly what the shadow computes.
#[test]
fn the_statistical_rule_stops_a_noisy_crawl_with_its_own_windows() {
    let subject = Subject::train(
        "table2",
        &Phenotype::table2(),
        &EvalConfig::default(),
        &mut Evaluator::new().with_parallel_targets(true),
        &mut (),
    )
    .unwrap();
    let mut study = mfprc_attractor::StudySpec::new(mfprc_attractor::StudyKind::Stiffness);
    study.grid = 5;
    let job = study.jobs(subject.config.robot.resting.face.label())[21].clone();
    let spec = ClosedLoopSpec {
        early_stop: Some(EarlyStop::default()),
        ..job
    };
    let mut scratch = ClosedLoopScratch::default();
    let early = run_closed_loop(&subject, &spec, &mut scratch).unwrap();
    let record = early.early_stop.expect("identified");
    assert_eq!(record.kind, IdentifiedKind::Stationary);
    assert!(record.simulated_steps <= 20_000, "{record:?}");
    assert!(record.mismatch < 1.0);
    assert_eq!(early.steps, 80_000, "it stands for the whole loop");
    let shadow = run_closed_loop_shadowed(&subject, &spec, &mut scratch).unwrap();
    assert_eq!(json(&shadow.early), json(&early));
    assert!(
        shadow.first_rules.early_stop.is_none(),
        "the first rules do not stop it"
    );
    assert_eq!(
        mfprc_attractor::attractor_label(&shadow.full),
        mfprc_attractor::attractor_label(&early)
    );
    // The checks went on to the end, and the stop is the last of five that agree.
    let stop = shadow
        .checks
        .iter()
        .position(|c| c.step == record.simulated_steps)
        .expect("the stop is a check");
    assert!(stop >= 4);
    assert_eq!(shadow.checks.last().unwrap().step, 79_000);
    // The rule applied to the recorded checks stops at the same check: the validation's
    // replay under other parameters is what a loop would do.
    let rule = EarlyStop::default().stationary;
    let classifier = mfprc_reservoir::ClassifierConfig::default();
    let replayed = (0..shadow.checks.len()).find(|&i| {
        let from = (i + 1).saturating_sub(rule.checks);
        rule.holds(&shadow.checks[from..=i], &classifier).is_some()
    });
    assert_eq!(replayed, Some(stop));
    let at_stop = &shadow.checks[stop];
    let c = early.classification.unwrap();
    assert_eq!(at_stop.errors, vec![c.error_a.error, c.error_b.error]);
    assert_eq!(at_stop.acf, c.acf.value);
    assert!((at_stop.speed - early.speed).abs() < 1e-12);
}
