//! A training plan's subject: the paper's plan gives the paper's subject's readout, states and
//! closed loops bit for bit (classified among its targets as well); a K = 3 subject survives
//! its encoding (format 2), starts from any segment's end, builds the body of rest starts
//! with overrides, retrains by its plan, and refuses bytes or specs it cannot run.

use mfprc_attractor::{
    ClosedLoopScratch, ClosedLoopSpec, InitialCondition, PLAN_SUBJECT_FORMAT, StudyKind, StudySpec,
    Subject, SubjectError, SweepParam, attractor_label, class_code, retrain, run_closed_loop,
};
use mfprc_attractor::{Stiffness, target_class_code};
use mfprc_reservoir::plan::{Overrides, TrainingPlan};
use mfprc_reservoir::{Clipping, EvalConfig, Evaluator, Phenotype, TargetId};

const STEPS: usize = 600;

/// The end-to-end tests' K = 3 plan: A and B free, C fixed; B from rest on face 8, C under
/// stiffer passive tendons.
const THREE: &str = include_str!("../../../tests/support/three-targets.toml");

fn config_with(plan: TrainingPlan) -> EvalConfig {
    EvalConfig {
        plan: Some(plan),
        ..EvalConfig::quick(STEPS)
    }
}

fn three() -> Subject {
    let config = config_with(TrainingPlan::from_toml_str(THREE).unwrap());
    let genes = Phenotype::table2().to_genes();
    Subject::train_plan("three", &genes, &config, &mut Evaluator::new()).expect("trains")
}

/// Table 2's pair trained by the paper's procedure.
fn paper() -> Subject {
    Subject::train(
        "table2",
        &Phenotype::table2(),
        &EvalConfig::quick(STEPS),
        &mut Evaluator::new(),
        &mut (),
    )
    .unwrap()
}

fn loop_from(initial: InitialCondition) -> ClosedLoopSpec {
    ClosedLoopSpec {
        initial,
        steps: STEPS,
        clipping: Clipping::Off,
        ..ClosedLoopSpec::default()
    }
}

#[test]
fn the_paper_plan_makes_the_paper_subject() {
    let paper = paper();
    let config = config_with(TrainingPlan::paper());
    let genes = Phenotype::table2().to_genes();
    let plan = Subject::train_plan("table2", &genes, &config, &mut Evaluator::new()).unwrap();
    assert_eq!(plan.phenotype, paper.phenotype);
    assert_eq!(plan.readout, paper.readout, "W differs");
    assert_eq!(plan.initial_states, paper.initial_states);
    assert_eq!(plan.last_samples, paper.last_samples);
    assert_eq!(plan.initial_bottom_faces, paper.initial_bottom_faces);
    assert_eq!(plan.target_names(), ["A", "B"]);
    let mut scratch = ClosedLoopScratch::default();
    for target in TargetId::BOTH {
        let a = run_closed_loop(
            &paper,
            &loop_from(InitialCondition::Trained { target }),
            &mut scratch,
        )
        .unwrap();
        let b = run_closed_loop(
            &plan,
            &loop_from(InitialCondition::Trained { target }),
            &mut scratch,
        )
        .unwrap();
        assert!(a.among.is_none());
        let among = b
            .among
            .clone()
            .expect("a plan's subject classifies among its targets");
        assert_eq!(b.classification, a.classification);
        assert_eq!(
            among.classification.errors[0].error.to_bits(),
            a.classification.as_ref().unwrap().error_a.error.to_bits()
        );
        assert_eq!(class_code(&b), class_code(&a));
        assert_eq!(attractor_label(&b), attractor_label(&a));
        // The same loop, apart from the class among the targets.
        assert_eq!(mfprc_attractor::ClosedLoopResult { among: None, ..b }, a);
    }
    // A phenotype's subject keeps format 1; a plan's is format 2.
    assert_eq!(paper.encode()[0], 1);
    assert_eq!(plan.encode()[0], PLAN_SUBJECT_FORMAT as u8);
}

#[test]
fn a_three_target_subject_round_trips_and_runs_from_every_segment() {
    let subject = three();
    assert_eq!(subject.target_names(), ["A", "B", "C"]);
    let bytes = subject.encode();
    let back = Subject::decode(&bytes).expect("decodes");
    assert_eq!(back, subject);
    assert_eq!(back.encode(), bytes, "deterministic");
    let part = subject.plan.as_ref().unwrap();
    assert_eq!(part.segments.len(), 3);
    assert_eq!(part.targets.len(), 3);
    // s_B^I is the end of B's first segment (from rest on face 8).
    assert_eq!(subject.initial_states[1], part.segments[1].state);
    let mut scratch = ClosedLoopScratch::default();
    let from_b = run_closed_loop(
        &subject,
        &loop_from(InitialCondition::Trained {
            target: TargetId::B,
        }),
        &mut scratch,
    )
    .unwrap();
    let from_segment = run_closed_loop(
        &subject,
        &loop_from(InitialCondition::Segment { index: 1 }),
        &mut scratch,
    )
    .unwrap();
    assert_eq!(
        mfprc_attractor::ClosedLoopResult {
            initial: from_b.initial,
            ..from_segment.clone()
        },
        from_b
    );
    for index in 0..3 {
        let r = run_closed_loop(
            &subject,
            &loop_from(InitialCondition::Segment { index }),
            &mut scratch,
        )
        .unwrap();
        let among = r.among.as_ref().expect("classified among three");
        assert_eq!(among.classification.errors.len(), 3);
        if let Some(name) = &among.target {
            assert_eq!(&attractor_label(&r), name);
            let k = ["A", "B", "C"].iter().position(|n| n == name).unwrap();
            assert_eq!(class_code(&r), target_class_code(k));
        }
    }
    // A segment the plan does not have, and a segment start of a phenotype's subject.
    let e = run_closed_loop(
        &subject,
        &loop_from(InitialCondition::Segment { index: 3 }),
        &mut scratch,
    )
    .unwrap_err();
    assert_eq!(e.field, "initial.index");
    let paper = paper();
    let e = run_closed_loop(
        &paper,
        &loop_from(InitialCondition::Segment { index: 0 }),
        &mut scratch,
    )
    .unwrap_err();
    assert_eq!(e.field, "initial");
}

#[test]
fn overrides_build_the_body_of_rest_starts_only() {
    let subject = three();
    let mut scratch = ClosedLoopScratch::default();
    let moon = ClosedLoopSpec {
        overrides: Overrides {
            gravity: Some(1.62),
            ..Overrides::default()
        },
        ..loop_from(InitialCondition::Rest { face: 3 })
    };
    let earth = run_closed_loop(
        &subject,
        &loop_from(InitialCondition::Rest { face: 3 }),
        &mut scratch,
    )
    .unwrap();
    let on_moon = run_closed_loop(&subject, &moon, &mut scratch).unwrap();
    assert_eq!(on_moon.overrides.gravity, Some(1.62), "echoed");
    assert_ne!(on_moon.tail, earth.tail, "gravity changes the loop");
    let trained = ClosedLoopSpec {
        initial: InitialCondition::Trained {
            target: TargetId::A,
        },
        ..moon.clone()
    };
    assert_eq!(trained.validate().unwrap_err().field, "overrides");
    let negative = ClosedLoopSpec {
        overrides: Overrides {
            friction: Some(-1.0),
            ..Overrides::default()
        },
        ..moon
    };
    assert_eq!(negative.validate().unwrap_err().field, "overrides.friction");
}

#[test]
fn a_label_offset_follows_its_segment_and_the_rest_starts_that_ask_for_it() {
    let plan =
        TrainingPlan::from_toml_str(include_str!("../../../tests/support/labelled.toml")).unwrap();
    let config = config_with(plan.clone());
    let genes = Phenotype::table2().to_genes();
    let evaluation = Evaluator::new().evaluate_plan(&plan, &genes, &config, &mut ());
    let subject = Subject::train_plan("labelled", &genes, &config, &mut Evaluator::new()).unwrap();
    let same = |spec: ClosedLoopSpec| ClosedLoopSpec {
        clipping: config.clipping,
        ..spec
    };
    let mut scratch = ClosedLoopScratch::default();
    let mut errors = |spec: ClosedLoopSpec| {
        let r = run_closed_loop(&subject, &same(spec), &mut scratch).unwrap();
        let among = r.among.expect("classified");
        among
            .classification
            .errors
            .iter()
            .map(|e| e.error.to_bits())
            .collect::<Vec<_>>()
    };
    let check = |k: usize| -> Vec<u64> {
        let c = evaluation.checks[k].classification.as_ref().unwrap();
        c.errors.iter().map(|e| e.error.to_bits()).collect()
    };
    // From B's segment end (s_B^I): the label comes with it, as in the plan's check.
    assert_eq!(
        errors(loop_from(InitialCondition::Segment { index: 1 })),
        check(1)
    );
    assert_eq!(
        errors(loop_from(InitialCondition::Trained {
            target: TargetId::B
        })),
        check(1)
    );
    // From rest: labelled only when the study asks, like the plan's two rest checks.
    let labelled = ClosedLoopSpec {
        overrides: Overrides {
            command_offset: Some([0.1, 0.1]),
            ..Overrides::default()
        },
        ..loop_from(InitialCondition::Rest { face: 19 })
    };
    assert_eq!(errors(labelled.clone()), check(2));
    assert_eq!(
        errors(loop_from(InitialCondition::Rest { face: 19 })),
        check(3)
    );
    assert_ne!(check(2), check(3), "the label changes the loop");
    let out_of_range = ClosedLoopSpec {
        overrides: Overrides {
            command_offset: Some([0.0, -0.5]),
            ..Overrides::default()
        },
        ..labelled
    };
    assert_eq!(
        out_of_range.validate().unwrap_err().field,
        "overrides.command_offset"
    );
}

#[test]
fn a_sweep_study_lists_values_then_faces() {
    let mut spec = StudySpec::new(StudyKind::Sweep);
    spec.faces = vec![1, 8];
    spec.sweep_range = [1.62, 9.81];
    spec.sweep_step = 4.0;
    spec.validate().unwrap();
    assert_eq!(
        spec.sweep_values(),
        vec![1.62, 1.62 + 4.0, 1.62 + 2.0 * 4.0]
    );
    let mut to_earth = spec.clone();
    to_earth.sweep_step = 8.19;
    assert_eq!(to_earth.sweep_values(), [1.62, 9.81], "the high end itself");
    let jobs = spec.jobs(19);
    assert_eq!((jobs.len(), spec.job_count()), (6, 6));
    assert_eq!(jobs[3].initial, InitialCondition::Rest { face: 8 });
    assert_eq!(jobs[3].overrides.gravity, Some(1.62 + 4.0));
    spec.sweep_param = SweepParam::Friction;
    spec.sweep_range = [-0.5, 1.0];
    assert_eq!(spec.validate().unwrap_err().field, "study.sweep_range");
    // Overrides build rest and drive starts; a study from trained states refuses them.
    let mut persistence = StudySpec::new(StudyKind::Persistence);
    persistence.overrides.gravity = Some(1.62);
    assert_eq!(persistence.validate().unwrap_err().field, "study.overrides");
    persistence.overrides = Overrides::default();
    persistence.segments = vec![0, 2];
    persistence.validate().unwrap();
    assert_eq!(
        persistence.jobs(19)[1].initial,
        InitialCondition::Segment { index: 2 }
    );
}

#[test]
fn retraining_a_plan_subject_runs_its_plan() {
    let subject = three();
    let k = Stiffness {
        passive: 380.0,
        actuator: 370.0,
    };
    let again = retrain(&subject, k, false).unwrap();
    let part = again.plan.as_ref().expect("still a plan's subject");
    assert_eq!(part.segments.len(), 3);
    assert_eq!(again.config.robot.actuators.stiffness, 370.0);
    assert_ne!(again.readout, subject.readout);
}

#[test]
fn corrupt_plan_subjects_are_refused() {
    let subject = three();
    // Another plan in the config: one segment more than the stored ends.
    let mut other = subject.clone();
    let mut plan = TrainingPlan::from_toml_str(THREE).unwrap();
    let mut extra = plan.train[0].clone();
    extra.name = "A2".into();
    plan.train.push(extra);
    other.config.plan = Some(plan);
    match Subject::decode(&other.encode()) {
        Err(SubjectError::Invalid { field, .. }) => assert_eq!(field, "segments"),
        r => panic!("{r:?}"),
    }
    let bytes = subject.encode();
    for cut in [1, bytes.len() / 2, bytes.len() - 1] {
        assert!(Subject::decode(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(
        Subject::decode(&longer),
        Err(SubjectError::Decode(_))
    ));
    // A format-1 subject cannot carry a plan.
    let mut wrong = subject.clone();
    wrong.plan = None;
    match Subject::decode(&wrong.encode()) {
        Err(SubjectError::Invalid { field, .. }) => assert_eq!(field, "config"),
        r => panic!("{r:?}"),
    }
}
