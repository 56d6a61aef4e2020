//! A subject is exactly what `evaluate` trains, and a closed loop from `s_X^I` continues
//! exactly like `evaluate`'s; subjects survive their encoding; bad bytes are refused.

use mfprc_attractor::{
    ClosedLoopScratch, ClosedLoopSpec, InitialCondition, Push, Subject, SubjectError, SubjectId,
    run_closed_loop,
};
use mfprc_reservoir::{Clipping, EvalConfig, EvalObserver, Evaluator, Phenotype, TargetId};
use mfprc_tensegrity::BodyObservation;

const STEPS: usize = 1500;

#[derive(Default)]
struct Outputs([Vec<[f64; 2]>; 2]);

impl EvalObserver for Outputs {
    fn closed_loop_step(
        &mut self,
        target: TargetId,
        _step: u64,
        _observation: &BodyObservation,
        y: [f64; 2],
        _u: [f64; 2],
    ) {
        self.0[target.index()].push(y);
    }
}

fn bits(y: &[[f64; 2]]) -> Vec<[u64; 2]> {
    y.iter().map(|v| v.map(f64::to_bits)).collect()
}

fn subject(config: &EvalConfig) -> Subject {
    Subject::train(
        "table2",
        &Phenotype::table2(),
        config,
        &mut Evaluator::new(),
        &mut (),
    )
    .expect("Table 2 trains")
}

#[test]
fn subject_continues_evaluate_bit_for_bit() {
    let config = EvalConfig::quick(STEPS);
    let mut outputs = Outputs::default();
    let evaluation = Evaluator::new().evaluate(&Phenotype::table2(), &config, &mut outputs);
    let subject = subject(&config);
    let trained = &evaluation.readout.as_ref().expect("fitted").readout;
    let w_bits = |r: &mfprc_reservoir::Readout| {
        r.weights
            .iter()
            .flatten()
            .map(|w| w.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(w_bits(&subject.readout), w_bits(trained), "W differs");
    let mut scratch = ClosedLoopScratch::default();
    for target in TargetId::BOTH {
        let k = target.index();
        let spec = ClosedLoopSpec {
            initial: InitialCondition::Trained { target },
            steps: STEPS,
            clipping: Clipping::Off,
            tail: STEPS,
            ..ClosedLoopSpec::default()
        };
        let result = run_closed_loop(&subject, &spec, &mut scratch).unwrap();
        assert_eq!(result.steps, STEPS);
        assert_eq!(
            bits(&result.tail),
            bits(&outputs.0[k]),
            "closed loop {target:?} differs from evaluate's"
        );
        let summary = evaluation.closed_loop[k].as_ref().unwrap();
        assert_eq!(result.classification, summary.classification);
    }
}

#[test]
fn encoding_round_trips_and_is_content_addressed() {
    let subject = subject(&EvalConfig::quick(300));
    let bytes = subject.encode();
    assert_eq!(bytes, subject.encode(), "encoding is deterministic");
    let back = Subject::decode(&bytes).unwrap();
    assert_eq!(back, subject);
    let id = SubjectId::of(&bytes);
    assert_eq!(SubjectId::from_hex(&id.to_hex()), Some(id));
    assert_eq!(back.id(), id);

    assert!(matches!(
        Subject::decode(b"not a subject"),
        Err(SubjectError::Decode(_))
    ));
    assert!(Subject::decode(&bytes[..bytes.len() / 2]).is_err());
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(Subject::decode(&longer).is_err());
}

#[test]
fn other_initial_conditions_and_pushes_run() {
    let subject = subject(&EvalConfig::quick(300));
    let mut scratch = ClosedLoopScratch::default();
    let base = ClosedLoopSpec {
        steps: 400,
        final_window: 100,
        trace_every: 10,
        ..ClosedLoopSpec::default()
    };
    let rest = run_closed_loop(
        &subject,
        &ClosedLoopSpec {
            initial: InitialCondition::Rest { face: 7 },
            ..base.clone()
        },
        &mut scratch,
    )
    .unwrap();
    assert_eq!(
        rest.initial_bottom_face,
        Some(7),
        "rest on face 7 touches face 7"
    );
    assert_eq!(rest.trace.len(), 40);
    let drive = ClosedLoopSpec {
        initial: InitialCondition::Drive {
            p: 0.0,
            q: 0.0,
            face: subject.config.robot.resting.face.label(),
            steps: 300,
        },
        clipping: Clipping::Off,
        tail: 400,
        ..base.clone()
    };
    let driven = run_closed_loop(&subject, &drive, &mut scratch).unwrap();
    // p = q = 0 is target A from the standard resting state: s^I = s_A^I.
    let trained = run_closed_loop(
        &subject,
        &ClosedLoopSpec {
            initial: InitialCondition::Trained {
                target: TargetId::A,
            },
            ..drive.clone()
        },
        &mut scratch,
    )
    .unwrap();
    assert_eq!(bits(&driven.tail), bits(&trained.tail));
    // A hard push changes the trajectory; the same push twice gives the same bits.
    let pushed = ClosedLoopSpec {
        pushes: vec![Push {
            step: 50,
            node: 3,
            impulse: [0.0, 20.0, 5.0],
        }],
        ..drive.clone()
    };
    let a = run_closed_loop(&subject, &pushed, &mut scratch).unwrap();
    let b = run_closed_loop(&subject, &pushed, &mut scratch).unwrap();
    assert_eq!(bits(&a.tail), bits(&b.tail));
    assert_ne!(bits(&a.tail), bits(&driven.tail));
    // Invalid jobs are errors naming the field.
    let bad = ClosedLoopSpec {
        initial: InitialCondition::Rest { face: 0 },
        ..base
    };
    assert_eq!(
        run_closed_loop(&subject, &bad, &mut scratch)
            .unwrap_err()
            .field,
        "initial.face"
    );
}

/// The project's representative pair (docs/evolution.md), with the paper's lengths: trained
/// with T = Tc = 20 000, both trained attractors persist over 80 000 closed-loop steps; A
/// crawls at least at the paper's 0.465 m/s net over the final 5 000 steps, B stays within
/// 0.05 m/s. (About 10 s: the one long test of this crate.)
#[test]
fn the_shipped_pair_keeps_both_attractors_and_crawls_in_one() {
    let text = include_str!("../../../phenotypes/evolved-p64g20-s1-c1082.json");
    let phenotype: Phenotype = serde_json::from_str(text).unwrap();
    let config = EvalConfig::default();
    assert_eq!(config.open_loop_steps, 20_000);
    assert_eq!(config.closed_loop_steps, 20_000);
    let subject = Subject::train(
        "phenotypes/evolved-p64g20-s1-c1082.json",
        &phenotype,
        &config,
        &mut Evaluator::new(),
        &mut (),
    )
    .unwrap();
    let run = |target| {
        run_closed_loop(
            &subject,
            &ClosedLoopSpec {
                initial: InitialCondition::Trained { target },
                steps: 80_000,
                final_window: 5000,
                ..ClosedLoopSpec::default()
            },
            &mut ClosedLoopScratch::default(),
        )
        .unwrap()
    };
    let (a, b) = (run(TargetId::A), run(TargetId::B));
    let class = |r: &mfprc_attractor::ClosedLoopResult| r.classification.map(|c| c.class);
    assert_eq!(
        class(&a),
        Some(mfprc_reservoir::AttractorClass::A),
        "from s_A^I"
    );
    assert_eq!(
        class(&b),
        Some(mfprc_reservoir::AttractorClass::B),
        "from s_B^I"
    );
    assert!(!a.clipped && !b.clipped, "raw commands, no divergence");
    assert!(a.speed >= 0.465, "A crawls at {} m/s", a.speed);
    assert!(b.speed <= 0.05, "B moves at {} m/s", b.speed);
}
