//! A replay of a whole MF-PRC evaluation (`mfprc_reservoir::evaluate`): an [`EvalObserver`]
//! that records the open loops A and B and the closed loops A and B as four segments, with
//! the targets dotted under the commands and outputs; a structure's evaluation
//! (`StructureObserver`) is recorded the same way.

use mfprc_reservoir::{EvalObserver, Phenotype, StructureObserver, Target, TargetId};
use mfprc_tensegrity::BodyObservation;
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

impl ReplayRobot {
    /// The drawing data of a config's structure built with `spec`, its form found as its
    /// evaluation finds it.
    pub fn for_structure_of(
        spec: &RobotSpec,
        structure: &mfprc_tensegrity::structure::StructureSpec,
    ) -> Result<ReplayRobot, String> {
        use mfprc_tensegrity::structure::MemberDefaults;
        use mfprc_tensegrity::structure::form_finding::{FormFinding, find_form};
        let form = find_form(
            structure,
            &MemberDefaults::of(spec),
            &FormFinding::default(),
        )
        .map_err(|e| e.to_string())?;
        ReplayRobot::for_structure(spec, structure, &form).map_err(|e| e.to_string())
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

impl StructureObserver for EvaluationReplay {
    fn open_loop_step(
        &mut self,
        target: TargetId,
        _step: u64,
        observation: &BodyObservation,
        u: [f64; 2],
    ) {
        let segment = self.segments[k(target)];
        let (nodes, touch) = (&observation.nodes, &observation.touch);
        self.recorder
            .record_nodes(segment, nodes, touch, u, None, Some(u));
    }

    fn closed_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        observation: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        let d = self.targets[k(target)].at_step(step as i64);
        let segment = self.segments[2 + k(target)];
        let (nodes, touch) = (&observation.nodes, &observation.touch);
        self.recorder
            .record_nodes(segment, nodes, touch, u, Some(y), Some(d));
    }
}
