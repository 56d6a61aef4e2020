//! The whole MF-PRC procedure on short runs: determinism, snapshot continuity, failures.

use mfprc_reservoir::{
    EvalConfig, EvalFailure, EvalObserver, Evaluator, Fitness, Phenotype, TargetId, evaluate,
};
use mfprc_tensegrity::{BodyObservation, Observation, Robot, RobotSnapshot};

const STEPS: usize = 1500;

fn fitness_bits(f: &Fitness) -> [u64; 3] {
    f.to_array().map(f64::to_bits)
}

#[derive(Default)]
struct Recorder {
    initial: Vec<(TargetId, RobotSnapshot)>,
    outputs: Vec<(TargetId, u64, [u64; 2])>,
}

impl EvalObserver for Recorder {
    fn closed_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        _o: &BodyObservation,
        y: [f64; 2],
        _u: [f64; 2],
    ) {
        self.outputs.push((target, step, y.map(f64::to_bits)));
    }
    fn initial_state(&mut self, target: TargetId, state: &RobotSnapshot) {
        self.initial.push((target, state.clone()));
    }
    fn wants_initial_states(&self) -> bool {
        true
    }
}

#[test]
fn short_evaluation_is_bit_identical_and_continues_across_a_snapshot() {
    let config = EvalConfig::quick(STEPS);
    let phenotype = Phenotype::table2();
    let mut first = Recorder::default();
    let a = Evaluator::new().evaluate(&phenotype, &config, &mut first);
    let b = evaluate(&phenotype, &config);
    assert_eq!(fitness_bits(&a.fitness), fitness_bits(&b.fitness));
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert!(a.fitness.to_array().iter().all(|v| v.is_finite()));
    assert!(a.fitness.locomotion > 0.0, "{:?}", a.fitness);
    assert_eq!(a.physics_steps, 4 * STEPS as u64 * 10);

    // Continue the closed loop by hand from the stored s^I: the outputs match bit for bit.
    let readout = a.readout.as_ref().expect("trained").readout.clone();
    for (target, state) in &first.initial {
        let mut robot = Robot::restore(state).unwrap();
        assert_eq!(robot.control_step(), STEPS as u64);
        let expected: Vec<_> = first.outputs.iter().filter(|o| o.0 == *target).collect();
        let mut previous = None::<[f64; 48]>;
        let mut obs = Observation::default();
        // r(T - 1) is the last open-loop measurement: re-derive it from the first output.
        for (k, &&(_, step, y_bits)) in expected.iter().enumerate().take(200) {
            let y = match previous {
                None => y_bits.map(f64::from_bits),
                Some(r) => readout.apply(&r),
            };
            assert_eq!(y.map(f64::to_bits), y_bits, "{target:?} step {step} ({k})");
            robot.observe(&mut obs);
            robot.step(y).unwrap();
            previous = Some(obs.measurement.0);
        }
    }
}

#[test]
fn a_reused_evaluator_gives_the_same_bits_as_a_fresh_one() {
    let config = EvalConfig::quick(400);
    let other = Phenotype {
        b: [0.9, 0.5, 0.6, 0.8],
        ..Phenotype::table2()
    };
    let mut evaluator = Evaluator::new();
    let _ = evaluator.evaluate(&other, &config, &mut ());
    let reused = evaluator.evaluate(&Phenotype::table2(), &config, &mut ());
    let fresh = evaluate(&Phenotype::table2(), &config);
    assert_eq!(fitness_bits(&reused.fitness), fitness_bits(&fresh.fitness));
}

#[test]
fn diverging_simulation_is_a_flagged_outcome_with_finite_worst_fitness() {
    let mut config = EvalConfig::quick(300);
    // A robot this stiff at 1 ms explodes within a few steps.
    config.robot.passive.stiffness = 1e8;
    let evaluation = evaluate(&Phenotype::table2(), &config);
    assert_eq!(evaluation.fitness, Fitness::WORST);
    assert!(evaluation.fitness.to_array().iter().all(|v| v.is_finite()));
    assert!(
        matches!(
            evaluation.failures.first(),
            Some(EvalFailure::OpenLoopDiverged { .. } | EvalFailure::Resting { .. })
        ),
        "{:?}",
        evaluation.failures
    );
}

#[test]
fn exploding_readout_diverges_the_closed_loop_only() {
    let mut config = EvalConfig::quick(300);
    // A tiny output limit makes every closed-loop output "diverge" at its first step.
    config.max_output = 1e-6;
    let evaluation = evaluate(&Phenotype::table2(), &config);
    let failures: Vec<_> = evaluation
        .failures
        .iter()
        .filter(|f| matches!(f, EvalFailure::ClosedLoopDiverged { step: 300, .. }))
        .collect();
    assert_eq!(failures.len(), 2, "{:?}", evaluation.failures);
    assert_eq!(
        evaluation.fitness.reconstruction,
        Fitness::WORST.reconstruction
    );
    assert!(evaluation.fitness.locomotion > 0.0);
}

#[test]
fn invalid_phenotype_and_config_are_recorded_not_panics() {
    let config = EvalConfig::quick(300);
    let mut bad = Phenotype::table2();
    bad.omega[2] = f64::NAN;
    let evaluation = evaluate(&bad, &config);
    assert_eq!(evaluation.fitness, Fitness::WORST);
    match &evaluation.failures[..] {
        [EvalFailure::InvalidPhenotype { message }] => {
            assert!(message.contains("omega"), "{message}")
        }
        other => panic!("{other:?}"),
    }
    let mut config = EvalConfig::quick(300);
    config.open_loop_steps = 0;
    let evaluation = evaluate(&Phenotype::table2(), &config);
    match &evaluation.failures[..] {
        [EvalFailure::InvalidConfig { message }] => {
            assert!(message.contains("open_loop_steps"), "{message}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn eval_config_toml_rejects_unknown_keys_and_round_trips() {
    let config = EvalConfig::quick(300);
    let text = toml::to_string(&config).unwrap();
    let back: EvalConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, config);
    let err = toml::from_str::<EvalConfig>("open_loop_step = 3\n").unwrap_err();
    assert!(err.to_string().contains("open_loop_step"), "{err}");
    for nested in [
        "[fitness]\nlocomotion_windw = 3\n",
        "[ridge]\nbetta = 0.1\n",
        "[classifier]\nacf_treshold = 0.9\n",
        "[robot.passive]\nstifness = 3.0\n",
        "[bounds.a]\nlow = 0.1\nhigh = 0.2\nmid = 0.15\n",
    ] {
        let err = toml::from_str::<EvalConfig>(nested)
            .unwrap_err()
            .to_string();
        let key = nested
            .split('\n')
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap();
        let key = if nested.contains("mid") { "mid" } else { key };
        assert!(err.contains(key), "{nested:?}: {err}");
    }
    let partial: EvalConfig = toml::from_str("[fitness]\nlocomotion_window = 100\n").unwrap();
    assert_eq!(partial.fitness.locomotion_window, 100);
    assert_eq!(partial.fitness.reconstruction_window, 5000);
}

#[test]
fn the_strict_forms_judge_each_channel_and_change_nothing_else() {
    let paper = EvalConfig::quick(STEPS);
    let mut strict = paper.clone();
    strict.fitness.strict_reconstruction = true;
    strict.classifier.strict = true;
    let phenotype = Phenotype::table2();
    let a = evaluate(&phenotype, &paper);
    let b = evaluate(&phenotype, &strict);
    // The same loops: open-loop objectives, errors and every diagnostic but the classes.
    assert_eq!(a.fitness.locomotion, b.fitness.locomotion);
    assert_eq!(a.fitness.behavior_difference, b.fitness.behavior_difference);
    let mut f3 = 0.0;
    for (x, y) in a.closed_loop.iter().zip(&b.closed_loop) {
        let (x, y) = (x.as_ref().unwrap(), y.as_ref().unwrap());
        let (ex, ey) = (x.reconstruction.unwrap(), y.reconstruction.unwrap());
        assert_eq!(ex, ey);
        assert!(ex.channels.is_some(), "each channel judged alone");
        f3 += ex.worst_channel().min(10.0);
        let (cx, cy) = (x.classification.unwrap(), y.classification.unwrap());
        assert_eq!((cx.error_a, cx.acf), (cy.error_a, cy.acf));
        // The strict class is reported either way; the strict config makes it the class.
        assert_eq!(cx.strict_class, cy.strict_class);
        assert_eq!(Some(cy.class), cy.strict_class);
    }
    // F3 of the strict form: each target's worse channel at the mean's best shift.
    assert_eq!(b.fitness.reconstruction, -f3);
    assert!(b.fitness.reconstruction <= a.fitness.reconstruction);
    // Off, the config serialises as before (no new keys), so stored specs keep their bytes.
    let text = serde_json::to_string(&paper).unwrap();
    assert!(!text.contains("strict"), "{text}");
}
