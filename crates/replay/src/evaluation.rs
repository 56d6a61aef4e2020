//! A replay of a whole MF-PRC evaluation (`mfprc_reservoir::evaluate`): an [`EvalObserver`]
//! that records the open loops A and B and the closed loops A and B as four segments, with
//! the targets dotted under the commands and outputs.

use mfprc_reservoir::{EvalObserver, Phenotype, Target, TargetId};
use mfprc_tensegrity::{Observation, Robot, RobotError, RobotSpec};

use crate::{Replay, ReplayConfig, ReplayRecorder, ReplayRobot};

/// Records an evaluation's four simulations.
#[derive(Debug)]
pub struct EvaluationReplay {
    recorder: ReplayRecorder,
    /// Open loops A, B, then closed loops A, B.
    segments: [usize; 4],
    targets: [Target; 2],
}

fn k(target: TargetId) -> usize {
    match target {
        TargetId::A => 0,
        TargetId::B => 1,
    }
}

impl ReplayRobot {
    /// The drawing data of the robot built from `spec` (its actuator length `L` is that of
    /// the spec's equilibrium).
    pub fn for_spec(spec: &RobotSpec) -> Result<ReplayRobot, RobotError> {
        let robot = Robot::resting(spec)?;
        Ok(ReplayRobot::new(spec, robot.actuator_length()))
    }
}

impl EvaluationReplay {
    /// A recorder for evaluating `phenotype` on `robot` with open loops of `open_loop_steps`.
    pub fn new(
        robot: ReplayRobot,
        config: ReplayConfig,
        phenotype: &Phenotype,
        open_loop_steps: usize,
    ) -> EvaluationReplay {
        let mut recorder = ReplayRecorder::new(robot, config);
        let t = open_loop_steps as u64;
        let segments = [
            recorder.begin("open loop A", 0),
            recorder.begin("open loop B", 0),
            recorder.begin("closed loop A", t),
            recorder.begin("closed loop B", t),
        ];
        EvaluationReplay {
            recorder,
            segments,
            targets: Target::pair(phenotype),
        }
    }

    /// The replay.
    pub fn finish(self) -> Replay {
        self.recorder.finish()
    }
}

impl EvalObserver for EvaluationReplay {
    fn open_loop_step(
        &mut self,
        target: TargetId,
        _step: u64,
        observation: &Observation,
        u: [f64; 2],
    ) {
        self.recorder
            .record(self.segments[k(target)], observation, u, None, Some(u));
    }

    fn closed_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        observation: &Observation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        let d = self.targets[k(target)].at_step(step as i64);
        self.recorder.record(
            self.segments[2 + k(target)],
            observation,
            u,
            Some(y),
            Some(d),
        );
    }
}
