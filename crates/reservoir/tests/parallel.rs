//! Targets A and B side by side (`Evaluator::set_parallel_targets`): the same evaluation bits
//! and the same observer calls, in the same order, as one after the other.

use mfprc_reservoir::{Clipping, EvalConfig, EvalObserver, Evaluator, Phenotype, Stage, TargetId};
use mfprc_tensegrity::{BodyObservation, RobotSnapshot};

/// Every call an observer gets, with the numbers as bits.
#[derive(Default, Debug, PartialEq)]
struct CallLog {
    calls: Vec<String>,
    wants_states: bool,
}

fn bits(observation: &BodyObservation) -> u64 {
    // A cheap order-sensitive digest of everything observed.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| h = (h ^ x.to_bits()).wrapping_mul(0x100_0000_01b3);
    observation.measurement.iter().for_each(|&x| eat(x));
    observation.com.iter().for_each(|&x| eat(x));
    observation.nodes.iter().flatten().for_each(|&x| eat(x));
    observation.axial_spin.iter().for_each(|&x| eat(x));
    h ^ observation
        .touch
        .iter()
        .fold(0u64, |m, &t| (m << 1) | u64::from(t))
}

impl EvalObserver for CallLog {
    fn stage(&mut self, stage: Stage) {
        self.calls.push(format!("stage {stage}"));
    }
    fn open_loop_step(&mut self, target: TargetId, step: u64, o: &BodyObservation, u: [f64; 2]) {
        let u = u.map(f64::to_bits);
        self.calls
            .push(format!("open {target} {step} {:x} {u:?}", bits(o)));
    }
    fn closed_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        o: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        let (y, u) = (y.map(f64::to_bits), u.map(f64::to_bits));
        self.calls
            .push(format!("closed {target} {step} {:x} {y:?} {u:?}", bits(o)));
    }
    fn initial_state(&mut self, target: TargetId, state: &RobotSnapshot) {
        let h = state.bytes.iter().fold(0u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
        });
        self.calls.push(format!("initial {target} {h:x}"));
    }
    fn wants_initial_states(&self) -> bool {
        self.wants_states
    }
}

fn both_ways(phenotype: &Phenotype, config: &EvalConfig) -> String {
    let mut logs = Vec::new();
    let mut results = Vec::new();
    for parallel in [false, true] {
        let mut log = CallLog {
            wants_states: true,
            ..CallLog::default()
        };
        let evaluation = Evaluator::new()
            .with_parallel_targets(parallel)
            .evaluate(phenotype, config, &mut log);
        results.push(serde_json::to_string(&evaluation).unwrap());
        logs.push(log);
    }
    assert_eq!(results[0], results[1], "evaluation bits");
    assert_eq!(logs[0].calls.len(), logs[1].calls.len());
    for (k, (a, b)) in logs[0].calls.iter().zip(&logs[1].calls).enumerate() {
        assert_eq!(a, b, "call {k}");
    }
    results.swap_remove(0)
}

#[test]
fn side_by_side_gives_the_same_evaluation_and_calls() {
    let evaluation = both_ways(&Phenotype::table2(), &EvalConfig::quick(600));
    assert!(evaluation.contains("\"failures\":[]"), "{evaluation}");
}

#[test]
fn side_by_side_reruns_clipped_loops_like_serial() {
    let mut config = EvalConfig::quick(300);
    // Every closed-loop output "diverges" at once, so both loops are run again clipped.
    config.max_output = 1e-6;
    config.clipping = Clipping::AfterDivergence { min: 0.2, max: 2.0 };
    let evaluation = both_ways(&Phenotype::table2(), &config);
    assert!(evaluation.contains("closed_loop_diverged"), "{evaluation}");
}

#[test]
fn side_by_side_stops_after_a_diverged_open_loop_like_serial() {
    let mut config = EvalConfig::quick(300);
    // The resting state is slower than this, the drives are not: the open loop A diverges
    // (and B's, run on its own thread, must leave no trace).
    config.robot.simulation.max_linear_speed = 0.2;
    let evaluation = both_ways(&Phenotype::table2(), &config);
    assert!(
        evaluation.contains("\"open_loop_diverged\"") && evaluation.contains("\"target\":\"A\""),
        "{evaluation}"
    );
}

#[test]
fn side_by_side_training_gives_the_same_readout_and_calls() {
    let config = EvalConfig::quick(400);
    let phenotype = Phenotype::table2();
    let mut outcomes = Vec::new();
    for parallel in [false, true] {
        let mut log = CallLog::default();
        let training = Evaluator::new()
            .with_parallel_targets(parallel)
            .train(&phenotype, &config, &mut log)
            .expect("trains");
        outcomes.push((training, log));
    }
    assert_eq!(outcomes[0].0, outcomes[1].0);
    assert_eq!(outcomes[0].1, outcomes[1].1);
}
