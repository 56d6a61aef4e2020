//! Continuation: a chain's loops each start from the end state of the one before, its first
//! loop is the independent loop at that value (and, for `k_act`, the bifurcation study's);
//! a live gravity or friction change acts and the same value changes nothing; the study's jobs
//! are in the documented order; branches are born, continue, split and end by the documented
//! rule, hysteresis windows are where the up and down chains part; bad parameters are refused
//! by field.

use mfprc_attractor::{
    CHAINS, CatalogTolerance, ClosedLoopResult, ClosedLoopScratch, ClosedLoopSpec, Continuation,
    Direction, InitialCondition, Push, Stiffness, StudyKind, StudySpec, Subject, SweepParam,
    continuation_branches, continuation_loops, run_closed_loop,
};
use mfprc_reservoir::TargetId;

mod common;

fn subject() -> Subject {
    common::quick_table2()
}

fn from(target: TargetId, param: SweepParam, values: &[f64]) -> ClosedLoopSpec {
    ClosedLoopSpec {
        initial: InitialCondition::Trained { target },
        steps: 700,
        tail: 300,
        continuation: Some(Continuation {
            param,
            values: values.to_vec(),
        }),
        ..ClosedLoopSpec::default()
    }
}

fn run(subject: &Subject, spec: &ClosedLoopSpec) -> ClosedLoopResult {
    run_closed_loop(subject, spec, &mut ClosedLoopScratch::default()).unwrap()
}

#[test]
fn a_chain_goes_on_from_each_loops_end_state() {
    let subject = subject();
    let chain = run(
        &subject,
        &from(TargetId::B, SweepParam::KAct, &[370.0, 375.0, 380.0]),
    );
    let alone = run(&subject, &from(TargetId::B, SweepParam::KAct, &[370.0]));
    assert_eq!(
        ClosedLoopResult {
            continued: Vec::new(),
            ..chain.clone()
        },
        alone,
        "the chain's first loop is the loop at its first value"
    );
    // And the bifurcation study's loop at that k_act, k_pas kept as trained.
    let bifurcation = run(
        &subject,
        &ClosedLoopSpec {
            continuation: None,
            stiffness: Some(Stiffness {
                passive: subject.config.robot.passive.stiffness,
                actuator: 370.0,
            }),
            ..from(TargetId::B, SweepParam::KAct, &[370.0])
        },
    );
    assert_eq!(bifurcation.tail, alone.tail);
    assert_eq!(bifurcation.y1_maxima, alone.y1_maxima);
    assert_eq!(bifurcation.classification, alone.classification);
    assert_eq!(chain.continued.len(), 2);
    let mut before = &chain;
    for (link, value) in chain.continued.iter().zip([375.0, 380.0]) {
        assert_eq!(link.parameter.map(|p| p.value), Some(value));
        assert_eq!(link.steps, 700);
        assert_eq!(
            link.initial_bottom_face, before.final_bottom_face,
            "starts where the loop before ended"
        );
        before = link;
    }
    // Starting from the end state is not starting from s_B^I at that value.
    let fresh = run(&subject, &from(TargetId::B, SweepParam::KAct, &[375.0]));
    assert_ne!(chain.continued[0].tail, fresh.tail);
    // A chain that repeats one value goes on along its attractor: the later loop's outputs
    // stay within the range the first one settled to.
    let twice = run(
        &subject,
        &from(TargetId::B, SweepParam::KAct, &[375.0, 375.0]),
    );
    let range = |r: &ClosedLoopResult| {
        let y1 = r.tail.iter().map(|y| y[0]);
        (
            y1.clone().fold(f64::INFINITY, f64::min),
            y1.fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (a, b) = (range(&twice), range(&twice.continued[0]));
    assert!(
        (a.0 - b.0).abs() < 0.05 && (a.1 - b.1).abs() < 0.05,
        "{a:?} then {b:?}"
    );
}

#[test]
fn live_gravity_and_friction_act_and_their_own_values_change_nothing() {
    let subject = subject();
    let plain = run(
        &subject,
        &ClosedLoopSpec {
            continuation: None,
            ..from(TargetId::A, SweepParam::Gravity, &[1.0])
        },
    );
    let robot = &subject.config.robot;
    for (param, same, other) in [
        (SweepParam::Gravity, robot.simulation.gravity, 1.62),
        (SweepParam::Friction, robot.ground.friction, 0.3),
    ] {
        let kept = run(&subject, &from(TargetId::A, param, &[same]));
        assert_eq!(kept.tail, plain.tail, "{param:?} at its own value");
        assert_eq!(kept.physics_steps, plain.physics_steps);
        let changed = run(&subject, &from(TargetId::A, param, &[other]));
        assert_ne!(changed.tail, plain.tail, "{param:?} at {other} acts");
        assert_eq!(
            changed.parameter.map(|p| (p.param, p.value)),
            Some((param, other))
        );
    }
}

fn continuation(param: SweepParam, range: [f64; 2], step: f64, samples: usize) -> StudySpec {
    StudySpec {
        sweep_param: param,
        sweep_range: range,
        sweep_step: step,
        samples,
        ..StudySpec::new(StudyKind::Continuation)
    }
}

#[test]
fn a_continuation_study_lists_its_chains_then_each_values_starts() {
    let spec = continuation(SweepParam::KAct, [370.0, 380.0], 5.0, 3);
    spec.validate().unwrap();
    let jobs = spec.jobs(19);
    assert_eq!(jobs.len(), spec.job_count());
    assert_eq!(jobs.len(), 4 + 3 * (2 + 3));
    for (job, (target, direction)) in jobs.iter().zip(CHAINS) {
        assert_eq!(job.initial, InitialCondition::Trained { target });
        let values = &job.continuation.as_ref().unwrap().values;
        match direction {
            Direction::Up => assert_eq!(values, &[370.0, 375.0, 380.0]),
            Direction::Down => assert_eq!(values, &[380.0, 375.0, 370.0]),
        }
    }
    let draws: Vec<_> = (0..3).map(|i| spec.stability_draw(i)).collect();
    for (v, value) in [370.0, 375.0, 380.0].into_iter().enumerate() {
        let at = &jobs[4 + v * 5..4 + (v + 1) * 5];
        for job in at {
            assert_eq!(job.continuation.as_ref().unwrap().values, [value]);
            assert!(
                job.overrides.is_empty(),
                "a stiffness is set after the drive"
            );
        }
        assert_eq!(
            at[0].initial,
            InitialCondition::Trained {
                target: TargetId::A
            }
        );
        assert_eq!(
            at[1].initial,
            InitialCondition::Trained {
                target: TargetId::B
            }
        );
        for (job, d) in at[2..].iter().zip(&draws) {
            let InitialCondition::Drive { p, q, face, .. } = job.initial else {
                panic!("{:?}", job.initial)
            };
            assert_eq!(
                (p, q, face),
                (d.p, d.q, d.face),
                "the same draws at every value"
            );
        }
    }
    // Gravity's drives run on the body built with the value.
    let moon = continuation(SweepParam::Gravity, [1.62, 9.81], 8.19, 1);
    let jobs = moon.jobs(19);
    assert_eq!(jobs.len(), 4 + 2 * 3);
    assert_eq!(jobs[6].overrides.gravity, Some(1.62));
    assert_eq!(jobs[9].overrides.gravity, Some(9.81));
    assert!(
        jobs[4].overrides.is_empty(),
        "a trained state keeps its body"
    );
}

#[test]
fn bad_continuation_parameters_are_refused_by_field() {
    let ok = continuation(SweepParam::KAct, [370.0, 380.0], 2.5, 4);
    ok.validate().unwrap();
    let cases: Vec<(StudySpec, &str)> = vec![
        (
            StudySpec {
                sweep_step: 0.0,
                ..ok.clone()
            },
            "study.sweep_step",
        ),
        (
            StudySpec {
                sweep_step: f64::NAN,
                ..ok.clone()
            },
            "study.sweep_step",
        ),
        (
            StudySpec {
                sweep_range: [380.0, 370.0],
                ..ok.clone()
            },
            "study.sweep_range",
        ),
        (
            StudySpec {
                sweep_range: [f64::NAN, 370.0],
                ..ok.clone()
            },
            "study.sweep_range",
        ),
        (
            StudySpec {
                sweep_range: [-5.0, 370.0],
                ..ok.clone()
            },
            "study.sweep_range",
        ),
        (
            StudySpec {
                sweep_range: [350.0, 400.0],
                sweep_step: 0.01,
                ..ok.clone()
            },
            "study.sweep_step",
        ),
        (
            StudySpec {
                samples: 100_001,
                ..ok.clone()
            },
            "study.samples",
        ),
        (
            StudySpec {
                stiffness: Some(Stiffness {
                    passive: 375.0,
                    actuator: 375.0,
                }),
                ..ok.clone()
            },
            "study.stiffness",
        ),
        (
            StudySpec {
                drive_face: Some(3),
                ..ok.clone()
            },
            "study.drive_face",
        ),
        (
            StudySpec {
                tail: 0,
                ..ok.clone()
            },
            "study.tail",
        ),
        (
            StudySpec {
                faces: Vec::new(),
                ..ok.clone()
            },
            "study.faces",
        ),
        (
            StudySpec {
                faces: vec![21],
                ..ok.clone()
            },
            "study.faces[0]",
        ),
        (
            StudySpec {
                p: [0.5, 0.2],
                ..ok.clone()
            },
            "study.p",
        ),
        (
            StudySpec {
                drive_steps: 0,
                ..ok.clone()
            },
            "study.drive_steps",
        ),
        (
            StudySpec {
                steps: 1,
                ..ok.clone()
            },
            "study.steps",
        ),
        (
            StudySpec {
                cases: vec![ClosedLoopSpec::default()],
                ..ok.clone()
            },
            "study.cases",
        ),
    ];
    assert!(cases.len() >= 10);
    for (spec, field) in cases {
        let e = spec.validate().expect_err(field);
        assert_eq!(e.field, field, "{e}");
    }
    // A zero-draw study (chains and trained states alone) is allowed.
    continuation(SweepParam::Friction, [0.5, 1.0], 0.25, 0)
        .validate()
        .unwrap();
    // The closed loop's own checks.
    let good = from(TargetId::A, SweepParam::Friction, &[0.5, 1.0]);
    good.validate().unwrap();
    let chain = |values: Vec<f64>| ClosedLoopSpec {
        continuation: Some(Continuation {
            param: SweepParam::Friction,
            values,
        }),
        ..good.clone()
    };
    let loops: Vec<(ClosedLoopSpec, &str)> = vec![
        (chain(Vec::new()), "continuation.values"),
        (chain(vec![0.5, f64::NAN]), "continuation.values[1]"),
        (chain(vec![-0.1]), "continuation.values[0]"),
        (chain(vec![0.5; 1002]), "continuation.values"),
        (
            ClosedLoopSpec {
                stiffness: Some(Stiffness {
                    passive: 375.0,
                    actuator: 375.0,
                }),
                ..good.clone()
            },
            "stiffness",
        ),
        (
            ClosedLoopSpec {
                pushes: vec![Push {
                    step: 1,
                    node: 0,
                    impulse: [0.0, 0.0, 1.0],
                }],
                ..good.clone()
            },
            "pushes",
        ),
        (
            ClosedLoopSpec {
                retrain: Some(Stiffness {
                    passive: 375.0,
                    actuator: 375.0,
                }),
                ..good.clone()
            },
            "retrain",
        ),
    ];
    for (spec, field) in loops {
        let e = spec.validate().expect_err(field);
        assert_eq!(e.field, field, "{e}");
    }
}

/// A loop of `template`'s class whose tail is `y1` throughout, on `face`.
fn at(template: &ClosedLoopResult, y1: f64, face: u8) -> ClosedLoopResult {
    ClosedLoopResult {
        tail: vec![[y1, 0.5]; 100],
        final_bottom_face: Some(face),
        speed: 0.0,
        continued: Vec::new(),
        ..template.clone()
    }
}

/// A chain through `y1s` in its own order.
fn chain(template: &ClosedLoopResult, y1s: &[f64]) -> ClosedLoopResult {
    ClosedLoopResult {
        continued: y1s[1..].iter().map(|&y| at(template, y, 3)).collect(),
        ..at(template, y1s[0], 3)
    }
}

#[test]
fn branches_are_born_continue_split_and_end_and_the_chains_show_hysteresis() {
    let subject = subject();
    let template = run(&subject, &from(TargetId::A, SweepParam::KAct, &[375.0]));
    assert!(template.classification.is_some());
    let spec = continuation(SweepParam::Friction, [1.0, 3.0], 1.0, 2);
    // Attractor X drifts 0.5, 0.55, 0.6 (near from value to value); Y is at 1.0 and then
    // jumps to 1.5 (a new attractor); at the last value draw 0 leaves X for Z at 0.68 (near
    // X's 0.55 before, but apart from X's 0.6 now): a split.
    let x = [0.5, 0.55, 0.6];
    let mut results: Vec<ClosedLoopResult> = vec![
        chain(&template, &x),                // up from s_A^I
        chain(&template, &x),                // up from s_B^I
        chain(&template, &[0.6, 0.55, 0.5]), // down from s_A^I
        chain(&template, &[1.5, 1.0, 1.0]),  // down from s_B^I
    ];
    for v in 0..3 {
        let y = if v < 2 { 1.0 } else { 1.5 };
        let z = if v < 2 { x[v] } else { 0.68 };
        results.extend([at(&template, x[v], 3), at(&template, x[v], 3)]);
        results.extend([at(&template, z, 3), at(&template, y, 3)]);
    }
    assert_eq!(results.len(), spec.job_count());
    let refs: Vec<Option<&ClosedLoopResult>> = results.iter().map(Some).collect();
    let loops = continuation_loops(&spec, &refs);
    assert_eq!(loops.len(), 4 * 3 + 3 * 4);
    let c = continuation_branches(&spec, &loops, &CatalogTolerance::default());
    let summary: Vec<(usize, Option<usize>, usize, usize)> = c
        .branches
        .iter()
        .map(|b| (b.id, b.parent, b.first, b.last))
        .collect();
    assert_eq!(
        summary,
        [
            (1, None, 0, 2),
            (2, None, 0, 1),
            (3, None, 2, 2),
            (4, Some(1), 2, 2)
        ],
        "X throughout, Y ends where 1.5 is born, Z splits from X"
    );
    let fraction = |v: usize, b: usize| {
        c.points
            .iter()
            .find(|p| p.value_index == v && p.branch == b)
            .map(|p| p.fraction)
    };
    assert_eq!(fraction(0, 1), Some(0.5));
    assert_eq!(fraction(1, 2), Some(0.5));
    assert_eq!(fraction(2, 1), Some(0.0), "its draw left for Z");
    assert_eq!(fraction(2, 4), Some(0.5));
    assert_eq!(fraction(2, 3), Some(0.5));
    // The chains from s_B^I part over the whole range; those from s_A^I agree.
    assert_eq!(c.chains[1], [Some(1), Some(1), Some(1)]);
    assert_eq!(c.chains[3], [Some(2), Some(2), Some(3)]);
    assert_eq!(c.hysteresis.len(), 1);
    let w = &c.hysteresis[0];
    assert_eq!(w.target, TargetId::B);
    assert_eq!(w.values, [1.0, 3.0]);
    assert_eq!((w.up.0, w.down.0), (1, 2));
    // Two near branches are not two attractors: down from s_A^I on Z at the last value, up on
    // X, 1.6 tolerances apart, is no window.
    let mut near = results.clone();
    near[2] = chain(&template, &[0.68, 0.55, 0.5]);
    let refs: Vec<Option<&ClosedLoopResult>> = near.iter().map(Some).collect();
    let c = continuation_branches(
        &spec,
        &continuation_loops(&spec, &refs),
        &CatalogTolerance::default(),
    );
    assert_eq!(
        c.chains[2],
        [Some(1), Some(1), Some(3)],
        "Z is born third here"
    );
    assert!(c.hysteresis.iter().all(|w| w.target == TargetId::B));
    // A chain that ended early (a divergence) has no loop at the later values.
    results[3].continued.truncate(1);
    let refs: Vec<Option<&ClosedLoopResult>> = results.iter().map(Some).collect();
    let loops = continuation_loops(&spec, &refs);
    let c = continuation_branches(&spec, &loops, &CatalogTolerance::default());
    assert_eq!(c.chains[3], [None, Some(2), Some(3)]);
}
