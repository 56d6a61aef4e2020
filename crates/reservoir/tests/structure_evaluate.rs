//! The paper's procedure on other bodies (`Evaluator` with a config's `structure`): the
//! shipped prisms train a readout on their own reservoir and close the loop, with A and B
//! side by side or one after the other and any observer; the evaluation is deterministic,
//! and what cannot run is refused or recorded.

use mfprc_reservoir::{
    EvalConfig, EvalFailure, EvalObserver, Evaluator, Phenotype, TargetId, evaluate,
};
use mfprc_tensegrity::BodyObservation;
use mfprc_tensegrity::RobotSpec;
use mfprc_tensegrity::structure::form_finding::{Form, FormFinding, find_form};
use mfprc_tensegrity::structure::{MemberDefaults, StructureSpec, parse_robot_file};

fn body(file: &str) -> (RobotSpec, StructureSpec, Form) {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    let (spec, structure) = parse_robot_file(&std::fs::read_to_string(path).unwrap()).unwrap();
    let structure = structure.unwrap();
    let form = find_form(
        &structure,
        &MemberDefaults::of(&spec),
        &FormFinding::default(),
    )
    .unwrap();
    (spec, structure, form)
}

fn config_for(spec: &RobotSpec, structure: &StructureSpec, steps: usize) -> EvalConfig {
    let mut config = EvalConfig::quick(steps);
    config.robot = spec.clone();
    config.structure = Some(structure.clone());
    config
}

/// Both prisms run the whole procedure: a readout of 2C weights a row, both open and closed
/// loops recorded, finite objectives; the same inputs give the same bytes, through the
/// structure evaluator and through `evaluate` with the config's structure.
#[test]
fn the_prisms_train_a_readout_and_close_the_loop() {
    for (file, cables) in [("prism3.toml", 9), ("prism4.toml", 12)] {
        let (spec, structure, _) = body(file);
        let config = config_for(&spec, &structure, 1_500);
        let mut steps = Steps::default();
        let direct = Evaluator::new().evaluate(&Phenotype::table2(), &config, &mut steps);
        assert_eq!(
            steps.dims,
            vec![2 * cables],
            "{file}: every step sized by the body"
        );
        assert_eq!(steps.open, [1_500, 1_500], "{file}");
        let readout = &direct.readout.as_ref().expect("trained").readout;
        assert_eq!(readout.dim(), 2 * cables, "{file}");
        assert!(
            direct
                .open_loop
                .iter()
                .all(|o| o.as_ref().unwrap().steps == 1_500)
        );
        assert!(direct.closed_loop.iter().all(Option::is_some), "{file}");
        let f = direct.fitness.to_array();
        assert!(f.iter().all(|v| v.is_finite()), "{file}: {f:?}");
        assert!(direct.behavior_difference.is_some());
        // Both open loops ran whole; Table 1's phenotype, evolved for the six-bar, may
        // diverge in a prism's closed loop, which is a recorded outcome.
        assert!(direct.physics_steps > 2 * 1_500 * 10, "{file}");
        assert!(
            direct
                .failures
                .iter()
                .all(|f| matches!(f, EvalFailure::ClosedLoopDiverged { .. })),
            "{file}: {:?}",
            direct.failures
        );
        let json = |e: &mfprc_reservoir::Evaluation| serde_json::to_string(e).unwrap();
        let again = evaluate(&Phenotype::table2(), &config);
        assert_eq!(json(&direct), json(&again), "{file}");
        let mut evaluator = Evaluator::new();
        evaluator.evaluate(&Phenotype::table2(), &EvalConfig::quick(300), &mut ());
        let reused = evaluator.evaluate(&Phenotype::table2(), &config, &mut ());
        assert_eq!(
            json(&direct),
            json(&reused),
            "{file}: after a six-bar evaluation"
        );
        // A and B side by side: the same bits and the same observer calls.
        let mut side_by_side = Steps::default();
        let parallel = Evaluator::new().with_parallel_targets(true).evaluate(
            &Phenotype::table2(),
            &config,
            &mut side_by_side,
        );
        assert_eq!(json(&direct), json(&parallel), "{file}: side by side");
        assert_eq!(steps, side_by_side, "{file}: the observer's calls");
        // Training alone gives the evaluation's readout, on the body's channels.
        let training = Evaluator::new()
            .train(&Phenotype::table2(), &config, &mut ())
            .unwrap();
        assert_eq!(Some(&training.readout), direct.readout.as_ref(), "{file}");
        assert!(training.last_samples.iter().all(|r| r.len() == 2 * cables));
    }
}

/// What an observer saw of an evaluation: the observation sizes, the steps per open loop,
/// and a digest of every closed-loop output in call order.
#[derive(Default, Debug, PartialEq)]
struct Steps {
    dims: Vec<usize>,
    open: [usize; 2],
    outputs: Vec<(TargetId, u64, [u64; 2])>,
}

impl EvalObserver for Steps {
    fn open_loop_step(&mut self, target: TargetId, _: u64, o: &BodyObservation, _: [f64; 2]) {
        if !self.dims.contains(&o.measurement.len()) {
            self.dims.push(o.measurement.len());
        }
        self.open[target.index()] += 1;
    }
    fn closed_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        _: &BodyObservation,
        y: [f64; 2],
        _: [f64; 2],
    ) {
        self.outputs.push((target, step, y.map(f64::to_bits)));
    }
}

#[test]
fn what_a_structure_cannot_run_is_refused_or_recorded() {
    let (spec, mut structure, _) = body("prism3.toml");
    // One actuator: the targets have two channels.
    let mut one = structure.clone();
    one.actuators.pop();
    let err = config_for(&spec, &one, 500).validate().unwrap_err();
    assert_eq!(err.field, "structure.actuators");
    let e = evaluate(&Phenotype::table2(), &config_for(&spec, &one, 500));
    assert!(matches!(
        &e.failures[..],
        [EvalFailure::InvalidConfig { .. }]
    ));
    // A structure without a stable form is a recorded failure, not a panic.
    let config = config_for(&spec, &structure, 500);
    let mut slack = config.clone();
    for cable in &mut slack.structure.as_mut().unwrap().cables {
        cable.rest_length = Some(10.0);
    }
    if slack.validate().is_ok() {
        let e = evaluate(&Phenotype::table2(), &slack);
        assert!(
            matches!(&e.failures[..], [EvalFailure::Resting { .. }]),
            "{:?}",
            e.failures
        );
        assert!(e.fitness.to_array().iter().all(|v| v.is_finite()));
    }
    // The procedure trains a structure as it trains the six-bar.
    assert!(
        Evaluator::new()
            .train(&Phenotype::table2(), &config, &mut ())
            .is_ok()
    );
    // A bad member is refused with its field.
    structure.cables[0].nodes = [0, 0];
    let err = config_for(&spec, &structure, 500).validate().unwrap_err();
    assert_eq!(err.field, "structure");
    assert!(
        err.reason.contains("structure.cables[0].nodes"),
        "{}",
        err.reason
    );
}

/// The six-bar's configs keep their text (and so their cache keys): no `structure` key
/// appears unless there is one.
#[test]
fn a_six_bar_config_has_no_structure_key() {
    let json = serde_json::to_string(&EvalConfig::default()).unwrap();
    assert!(!json.contains("structure"), "{json}");
    let (spec, structure, _) = body("prism4.toml");
    let json = serde_json::to_string(&config_for(&spec, &structure, 500)).unwrap();
    let back: EvalConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back.structure.as_ref(), Some(&structure));
}
