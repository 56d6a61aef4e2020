//! A replay of a whole MF-PRC evaluation (`mfprc_reservoir::evaluate`) on any body: an
//! [`EvalObserver`] that records the open loops A and B and the closed loops A and B as four
//! segments, with the targets dotted under the commands and outputs.

use mfprc_reservoir::{EvalObserver, Phenotype, Target, TargetId};
use mfprc_tensegrity::{BodyModel, BodyObservation, Robot};

use crate::{Replay, ReplayConfig, ReplayRecorder, ReplayRobot};

/// Records an evaluation's four simulations.
#[derive(Debug)]
pub struct EvaluationReplay {
    recorder: ReplayRecorder,
    /// Open loops A, B, then closed loops A, B.
    segments: [usize; 4],
    targets: [Target; 2],
}

impl ReplayRobot {
    /// The drawing data of `model`'s body: the six-bar's (its actuator length `L` that of
    /// its equilibrium), or a structure's own topology and form.
    pub fn for_body(model: &BodyModel) -> Result<ReplayRobot, String> {
        if let (Some(structure), Some(form)) = (model.structure(), model.form()) {
            return ReplayRobot::for_structure(model.spec(), structure, form)
                .map_err(|e| e.to_string());
        }
        let robot = Robot::resting(model.spec()).map_err(|e| e.to_string())?;
        Ok(ReplayRobot::new(model.spec(), robot.actuator_length()))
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
        observation: &BodyObservation,
        u: [f64; 2],
    ) {
        let segment = self.segments[target.index()];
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
        let d = self.targets[target.index()].at_step(step as i64);
        let segment = self.segments[2 + target.index()];
        let (nodes, touch) = (&observation.nodes, &observation.touch);
        self.recorder
            .record_nodes(segment, nodes, touch, u, Some(y), Some(d));
    }
}
