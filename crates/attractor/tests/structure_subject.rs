//! Subjects and closed loops of other bodies (issue 23): a structure's subject is what its
//! evaluation trains, its closed loop from `s_X^I` continues the evaluation's bit for bit, it
//! survives its encoding, rest and drive starts use the structure's own faces and nodes, early
//! identification stops its loops where the full length gives the same label, its Lyapunov
//! exponents are measured on its own bars, and what a structure lacks (faces or nodes) is
//! refused naming the field.

use mfprc_attractor::{
    ClosedLoopScratch, ClosedLoopSpec, Continuation, InitialCondition, LyapunovOf, Push, Stiffness,
    StudyKind, StudySpec, Subject, SweepParam, run_closed_loop, run_closed_loop_observed,
};
use mfprc_reservoir::{Clipping, EvalConfig, EvalObserver, Evaluator, Phenotype, TargetId};
use mfprc_tensegrity::structure::parse_robot_file;

mod common;

const STEPS: usize = 1200;

fn config(file: &str) -> EvalConfig {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    let (spec, structure) = parse_robot_file(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut config = EvalConfig::quick(STEPS);
    config.robot = spec;
    config.structure = structure;
    config.clipping = Clipping::Off;
    config
}

fn train(config: &EvalConfig) -> Subject {
    Subject::train(
        "prism",
        &Phenotype::table2(),
        config,
        &mut Evaluator::new(),
        &mut (),
    )
    .expect("Table 1's phenotype trains on a prism")
}

fn bits(y: &[[f64; 2]]) -> Vec<[u64; 2]> {
    y.iter().map(|v| v.map(f64::to_bits)).collect()
}

/// Records every closed-loop output, and the size of what each step observed.
#[derive(Default)]
struct Seen {
    y: Vec<[f64; 2]>,
    channels: usize,
    nodes: usize,
}

impl mfprc_attractor::ClosedLoopObserver for Seen {
    fn closed_loop_step(
        &mut self,
        _step: usize,
        observation: &mfprc_tensegrity::BodyObservation,
        y: [f64; 2],
        _u: [f64; 2],
    ) {
        self.y.push(y);
        self.channels = observation.measurement.len();
        self.nodes = observation.nodes.len();
        assert_eq!(observation.touch.len(), self.nodes);
    }
}

/// The readout outputs of an evaluation's closed loops A and B.
#[derive(Default)]
struct Outputs([Vec<[f64; 2]>; 2]);

impl EvalObserver for Outputs {
    fn closed_loop_step(
        &mut self,
        target: TargetId,
        _: u64,
        _: &mfprc_tensegrity::BodyObservation,
        y: [f64; 2],
        _: [f64; 2],
    ) {
        self.0[target.index()].push(y);
    }
}

/// The square prism's subject has the evaluation's readout bits; its closed loops from
/// `s_A^I` and `s_B^I` are the evaluation's closed loops, output for output.
#[test]
fn a_structures_subject_continues_its_evaluation_bit_for_bit() {
    let config = config("prism4.toml");
    let mut evaluator = Evaluator::new();
    let mut outputs = Outputs::default();
    let evaluation = evaluator.evaluate(&Phenotype::table2(), &config, &mut outputs);
    let traces = outputs.0;
    let subject = train(&config);
    let readout = &evaluation.readout.as_ref().expect("fitted").readout;
    assert_eq!(subject.readout.dim(), 24, "two channels per cable");
    assert_eq!(
        subject
            .readout
            .weights
            .iter()
            .flatten()
            .map(|w| w.to_bits())
            .collect::<Vec<_>>(),
        readout
            .weights
            .iter()
            .flatten()
            .map(|w| w.to_bits())
            .collect::<Vec<_>>()
    );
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
        let mut seen = Seen::default();
        let result = run_closed_loop_observed(&subject, &spec, &mut scratch, &mut seen).unwrap();
        assert!(
            result.diverged.is_none(),
            "{target:?}: {:?}",
            result.diverged
        );
        assert_eq!(
            bits(&result.tail),
            bits(&traces[k]),
            "closed loop {target:?}"
        );
        assert_eq!(bits(&seen.y), bits(&traces[k]));
        assert_eq!((seen.channels, seen.nodes), (24, 8));
        let summary = evaluation.closed_loop[k].as_ref().unwrap();
        assert_eq!(result.classification, summary.classification);
    }
}

/// A structure's subject encodes and decodes to itself, names its own faces and nodes, and a
/// corrupt byte of its state is refused.
#[test]
fn a_structures_subject_survives_its_encoding() {
    let config = config("prism3.toml");
    let subject = train(&config);
    let bytes = subject.encode();
    let back = Subject::decode(&bytes).expect("decodes");
    assert_eq!(back, subject);
    assert_eq!(back.encode(), bytes);
    assert_eq!(subject.faces_and_nodes(), (8, 6));
    assert_eq!(subject.resting_face(), 1);
    assert_eq!(subject.last_samples[0].len(), 18);
    for face in subject.initial_bottom_faces.iter().flatten() {
        assert!((1..=8).contains(face), "face {face}");
    }
    // A subject of another body's config is refused: the six-bar's config with the prism's
    // states.
    let mut foreign = subject.clone();
    foreign.config.structure = None;
    foreign.config.robot = mfprc_tensegrity::RobotSpec::default();
    let err = Subject::decode(&foreign.encode()).unwrap_err().to_string();
    assert!(err.contains("initial_states"), "{err}");
}

/// Rest and drive starts on a structure's own faces, a stiffness change, a continuation of
/// gravity and a push on its last node all run, deterministically, with touch over its nodes.
#[test]
fn a_structures_closed_loops_start_anywhere_on_its_body() {
    let config = config("prism3.toml");
    let subject = train(&config);
    let mut scratch = ClosedLoopScratch::default();
    let drive = ClosedLoopSpec {
        initial: InitialCondition::Drive {
            p: 0.3,
            q: 0.7,
            face: 8,
            steps: 400,
        },
        steps: 600,
        final_window: 300,
        touch_windows: vec![[0, 200], [200, 400]],
        clipping: Clipping::AfterDivergence { min: 0.2, max: 2.0 },
        ..ClosedLoopSpec::default()
    };
    let a = run_closed_loop(&subject, &drive, &mut scratch).unwrap();
    let b = run_closed_loop(&subject, &drive, &mut scratch).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap(),
        "the same spec gives the same bytes"
    );
    assert_eq!(a.drive_touch.len(), 2);
    for w in &a.drive_touch {
        assert_eq!(w.rates.len(), 6, "one rate per node");
        assert!(w.rates.iter().all(|r| (0.0..=1.0).contains(r)));
        assert!(w.bottom_face.is_none_or(|f| (1..=8).contains(&f)));
    }
    for face in 1..=8 {
        let rest = ClosedLoopSpec {
            initial: InitialCondition::Rest { face },
            steps: 300,
            final_window: 200,
            trace_every: 50,
            clipping: Clipping::AfterDivergence { min: 0.2, max: 2.0 },
            ..ClosedLoopSpec::default()
        };
        let r = run_closed_loop(&subject, &rest, &mut scratch).unwrap();
        assert!(r.initial_bottom_face.is_none_or(|f| (1..=8).contains(&f)));
        assert!(r.trace.iter().all(|t| t.touch < 1 << 6), "six touch bits");
    }
    let changed = ClosedLoopSpec {
        initial: InitialCondition::Trained {
            target: TargetId::A,
        },
        steps: 300,
        stiffness: Some(Stiffness {
            passive: 350.0,
            actuator: 390.0,
        }),
        pushes: vec![Push {
            step: 100,
            node: 5,
            impulse: [0.5, 0.0, 0.2],
        }],
        clipping: Clipping::AfterDivergence { min: 0.2, max: 2.0 },
        ..ClosedLoopSpec::default()
    };
    let unchanged = ClosedLoopSpec {
        stiffness: None,
        pushes: Vec::new(),
        ..changed.clone()
    };
    let with = run_closed_loop(&subject, &changed, &mut scratch).unwrap();
    let without = run_closed_loop(&subject, &unchanged, &mut scratch).unwrap();
    assert_ne!(
        bits(&with.tail),
        bits(&without.tail),
        "the change changes the loop"
    );
    let chain = ClosedLoopSpec {
        continuation: Some(Continuation {
            param: SweepParam::Gravity,
            values: vec![9.81, 5.0],
        }),
        ..unchanged
    };
    let c = run_closed_loop(&subject, &chain, &mut scratch).unwrap();
    // The chain's second value continues from the first loop's end (unless that diverged).
    match &c.diverged {
        Some(_) => assert!(c.continued.is_empty()),
        None => {
            assert_eq!(c.continued.len(), 1);
            let link = &c.continued[0];
            assert_eq!(link.parameter.map(|p| p.value), Some(5.0));
            assert_ne!(bits(&link.tail), bits(&c.tail));
        }
    }
}

/// Early identification on a structure: the shadowed loop (its full length and what early
/// identification gives from the same steps) has one label, bottom face and distance, and
/// `--early-stop` alone gives the shadow's early result. The square prism's loops from rest
/// settle on fixed points that still tremble (hundreds of `y1` maxima over the final
/// window), beyond the detector's tolerances: it runs them their full length, as it should
/// (`early_stop/tests.rs` checks a structure-sized detector on synthetic orbits).
#[test]
fn early_identification_stops_a_structures_loops_with_the_full_lengths_label() {
    let mut config = config("prism4.toml");
    config.open_loop_steps = 4_000;
    let subject = train(&config);
    let mut scratch = ClosedLoopScratch::default();
    for face in [1, 6] {
        let spec = ClosedLoopSpec {
            initial: InitialCondition::Rest { face },
            steps: 6_000,
            early_stop: Some(Default::default()),
            clipping: Clipping::AfterDivergence { min: 0.2, max: 2.0 },
            ..ClosedLoopSpec::default()
        };
        let mfprc_attractor::ShadowRun { full, early, .. } =
            mfprc_attractor::run_closed_loop_shadowed(&subject, &spec, &mut scratch).unwrap();
        assert_eq!(
            mfprc_attractor::attractor_label(&full),
            mfprc_attractor::attractor_label(&early),
            "face {face}"
        );
        assert_eq!(
            full.final_bottom_face, early.final_bottom_face,
            "face {face}"
        );
        assert!((full.distance - early.distance).abs() < 0.01, "face {face}");
        if let Some(record) = early.early_stop {
            assert!(record.simulated_steps < 6_000);
        }
        // Stopping early is what `--early-stop` runs: the same result as the shadow's.
        let alone = run_closed_loop(&subject, &spec, &mut scratch).unwrap();
        assert_eq!(
            serde_json::to_string(&alone).unwrap(),
            serde_json::to_string(&early).unwrap()
        );
    }
}

/// What a structure lacks is refused, naming the field: a face or node beyond its body; a
/// study of its faces is checked against them.
#[test]
fn a_structure_refuses_what_its_body_cannot_run() {
    let config = config("prism3.toml");
    let subject = train(&config);
    let mut scratch = ClosedLoopScratch::default();
    let err = |spec: ClosedLoopSpec| {
        run_closed_loop(&subject, &spec, &mut ClosedLoopScratch::default())
            .unwrap_err()
            .to_string()
    };
    let rest9 = ClosedLoopSpec {
        initial: InitialCondition::Rest { face: 9 },
        steps: 100,
        ..ClosedLoopSpec::default()
    };
    let e = err(rest9);
    assert!(e.contains("initial.face") && e.contains("1..=8"), "{e}");
    let push6 = ClosedLoopSpec {
        steps: 100,
        pushes: vec![Push {
            step: 1,
            node: 6,
            impulse: [1.0, 0.0, 0.0],
        }],
        ..ClosedLoopSpec::default()
    };
    let e = err(push6);
    assert!(e.contains("pushes[0].node") && e.contains("0..6"), "{e}");
    let _ = &mut scratch;

    let mut faces = StudySpec::new(StudyKind::Faces);
    faces.faces = (1..=8).collect();
    faces.check_body(&subject).expect("the prism's 8 faces");
    faces.faces = vec![1, 9];
    let e = faces.check_body(&subject).unwrap_err();
    assert_eq!(e.field, "study.faces[1]");
    let mut lyapunov = StudySpec::new(StudyKind::Lyapunov);
    lyapunov
        .check_body(&subject)
        .expect("exponents on any body");
    lyapunov.drive_face = Some(9);
    assert_eq!(
        lyapunov.check_body(&subject).unwrap_err().field,
        "study.drive_face"
    );
    // The six-bar's study of faces above 20 stays refused by the spec alone.
    faces.faces = vec![21];
    assert_eq!(faces.validate().unwrap_err().field, "study.faces[0]");
}

/// A structure's exponents perturb its own bars: with target B's amplitudes at their lower
/// bound its drive barely moves the square prism, and the drive forgets its start (a negative
/// conditional exponent); every direction comes out, its running value ends at its exponent,
/// and the same spec gives the same bits; a closed loop from `s_A^I` gets its exponent too.
#[test]
fn a_structures_lyapunov_exponents_are_measured_on_its_bars() {
    let config = config("prism4.toml");
    let mut phenotype = Phenotype::table2();
    phenotype.a[2] = 0.01;
    phenotype.a[3] = 0.01;
    let subject = Subject::train("prism", &phenotype, &config, &mut Evaluator::new(), &mut ())
        .expect("trains");
    let short = common::SHORT_LYAPUNOV;
    let drive = ClosedLoopSpec {
        initial: InitialCondition::Drive {
            p: 1.0,
            q: 1.0,
            face: subject.resting_face(),
            steps: 1500,
        },
        steps: 0,
        lyapunov: Some(short),
        ..ClosedLoopSpec::default()
    };
    let mut scratch = ClosedLoopScratch::default();
    let r = run_closed_loop(&subject, &drive, &mut scratch).unwrap();
    let record = r.lyapunov.clone().expect("measured");
    common::assert_short_drive_record(&record);
    assert!(record.mean().unwrap() < 0.0, "{record:?}");
    assert_eq!(run_closed_loop(&subject, &drive, &mut scratch).unwrap(), r);
    let closed = ClosedLoopSpec {
        initial: InitialCondition::Trained {
            target: TargetId::A,
        },
        steps: 600,
        lyapunov: Some(short),
        ..ClosedLoopSpec::default()
    };
    let r = run_closed_loop(&subject, &closed, &mut scratch).unwrap();
    // A loop that diverges has no end to measure from.
    assert_eq!(r.lyapunov.is_some(), r.diverged.is_none(), "{r:?}");
    if let Some(record) = r.lyapunov {
        assert_eq!(record.of, LyapunovOf::ClosedLoop);
        assert_eq!(record.directions.len(), 2);
    }
}
