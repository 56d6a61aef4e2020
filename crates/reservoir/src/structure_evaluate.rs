//! The paper's procedure on any structure (issue 23): [`StructureEvaluator::evaluate`] is
//! [`crate::evaluate`] with a `StructureRobot` for the six-bar's `Robot`. The open loops
//! drive the structure's two actuators with `d_A` and `d_B` from its resting state, the
//! readout is trained on every cable's length and rate (`2C` channels for `C` cables), and the
//! closed loops feed `y = W r` back; F1, F2 and F3 are computed by the same code as the
//! six-bar's (`crate::scoring`), at the structure's reservoir dimension.
//!
//! What differs from the six-bar's procedure: the resting face is the caller's (a label of
//! the structure's hull, not `robot.resting.face`, which names a six-bar face); a training
//! plan is refused (plans drive the six-bar); the A and B simulations run one after the
//! other; and there is no observer. The clipping policies are the same.

use crate::eval_config::{Clipping, EvalConfig, clipped_command, output_diverged};
use crate::evaluation::ReadoutSummary;
use crate::evaluation::{EvalFailure, Evaluation, OpenLoopSummary};
use crate::fitness::{Fitness, locomotion_fitness};
use crate::metrics::{MetricScratch, behavior_difference_columns};
use crate::phenotype::Phenotype;
use crate::ridge::Readout;
use crate::scoring::{
    ClosedLoopRecord, behaviour_objective, open_loop_summary, score_closed_loops, train_readout,
};
use crate::target::{Target, TargetId};
use mfprc_tensegrity::BodyObservation;
use mfprc_tensegrity::RobotSnapshot;
use mfprc_tensegrity::structure::form_finding::Form;
use mfprc_tensegrity::structure::{StructureRobot, StructureSpec};

/// What a structure's evaluation shows as it runs, step by step (a replay records it): the
/// six-bar's `EvalObserver` for a structure's `BodyObservation`. Every method defaults to
/// nothing, `()` watches nothing, and observing never changes the evaluation.
pub trait StructureObserver {
    /// Open-loop step `step`: `observation` is the state before it, `u` the command.
    fn open_loop_step(
        &mut self,
        _target: TargetId,
        _step: u64,
        _observation: &BodyObservation,
        _u: [f64; 2],
    ) {
    }
    /// Closed-loop step `step` (global): `y` the readout output, `u` the applied command (a
    /// clipped rerun calls it again from `T`).
    fn closed_loop_step(
        &mut self,
        _target: TargetId,
        _step: u64,
        _observation: &BodyObservation,
        _y: [f64; 2],
        _u: [f64; 2],
    ) {
    }
}

impl StructureObserver for () {}

/// The hull face a config's structure rests on (`EvalConfig::structure`).
pub const STRUCTURE_RESTING_FACE: usize = 1;

/// A structure to evaluate: its members and form (the robot sections are the config's
/// `robot`), and the hull face its resting state lies on.
#[derive(Clone, Copy, Debug)]
pub struct StructureBody<'a> {
    /// Its bars, cables and actuators; exactly two actuators.
    pub structure: &'a StructureSpec,
    /// Its stable prestressed form.
    pub form: &'a Form,
    /// The resting face, a label of `form.faces` (1-based).
    pub face: usize,
}

/// What one target's simulations recorded; reused across evaluations.
#[derive(Debug, Default)]
struct BodyRecord {
    /// r(t), one sample of `dim` channels after the other.
    r: Vec<f64>,
    com: Vec<[f64; 3]>,
    /// Touch flags, one node after the other, one step after the other.
    touch: Vec<bool>,
    y: Vec<[f64; 2]>,
    closed_com: Vec<[f64; 3]>,
    closed_touch: Vec<bool>,
}

/// What one target's simulations recorded in the last evaluation (empty before any, and
/// for the stages it did not reach).
#[derive(Clone, Copy, Debug)]
pub struct StructureTrace<'a> {
    /// The open loop's reservoir r(t), one per control step from step 0, each the `2C`
    /// channels (every cable's length, then every cable's rate) one after the other.
    pub open_r: &'a [f64],
    /// The open loop's centre of mass, one per control step from step 0.
    pub open_com: &'a [[f64; 3]],
    /// The closed loop's readout outputs, one per control step from step `T`.
    pub y: &'a [[f64; 2]],
    /// The closed loop's centre of mass, one per control step from step `T`.
    pub closed_com: &'a [[f64; 3]],
}

/// How one closed loop ended.
struct ClosedRun {
    robot: StructureRobot,
    diverged: Option<(u64, String)>,
    clipped_steps: usize,
    max_axial_spin: f64,
}

/// Reusable evaluation state for structures.
#[derive(Debug, Default)]
pub struct StructureEvaluator {
    scratch: MetricScratch,
    records: [BodyRecord; 2],
}

/// The paper's procedure failed before its closed loops could run: the objectives so far.
type Stopped = Box<Evaluation>;

/// Stages 1 and 2 done: the open loops' robots and states, F1, F2 and the readout.
struct Trained {
    robots: Vec<StructureRobot>,
    initial_states: Vec<RobotSnapshot>,
    open_physics: Vec<u64>,
    f1: f64,
    f2: f64,
    readout: ReadoutSummary,
    evaluation: Box<Evaluation>,
}

/// What [`StructureEvaluator::train`] returns (the six-bar's `Training` for a structure).
#[derive(Clone, Debug, PartialEq)]
pub struct StructureTraining {
    /// The readout and its diagnostics.
    pub readout: ReadoutSummary,
    /// `s_A^I`, `s_B^I`: the structure after each open loop.
    pub final_states: [RobotSnapshot; 2],
    /// `r_A(T - 1)`, `r_B(T - 1)`: `2C` channels each.
    pub last_samples: [Vec<f64>; 2],
    /// Bottom face (hull label) over the final `TRAINING_FACE_WINDOW` open-loop steps.
    pub final_bottom_faces: [Option<u8>; 2],
    /// Physics steps simulated.
    pub physics_steps: u64,
}

impl StructureEvaluator {
    /// An evaluator with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// What targets A and B recorded in the last evaluation (for CSVs and figures).
    pub fn traces(&self) -> [StructureTrace<'_>; 2] {
        [0, 1].map(|k| {
            let record = &self.records[k];
            StructureTrace {
                open_r: &record.r,
                open_com: &record.com,
                y: &record.y,
                closed_com: &record.closed_com,
            }
        })
    }

    /// Runs the whole procedure on `body` (module docs). Deterministic: the same phenotype,
    /// config and body give the same bits. Failures are outcomes, as for the six-bar: the
    /// returned fitness is always finite.
    pub fn evaluate(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        body: StructureBody<'_>,
    ) -> Evaluation {
        self.evaluate_observed(phenotype, config, body, &mut ())
    }

    /// [`StructureEvaluator::evaluate`], showing every open- and closed-loop step to
    /// `observer` (a replay records them); observing changes no bit.
    pub fn evaluate_observed(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        body: StructureBody<'_>,
        observer: &mut dyn StructureObserver,
    ) -> Evaluation {
        match self.run(phenotype, config, body, observer) {
            Ok(evaluation) | Err(evaluation) => *evaluation,
        }
    }

    /// Stages 1 and 2 alone: both open loops and the readout (a subject's training). The
    /// readout has the bits [`StructureEvaluator::evaluate`] fits, and a closed loop
    /// continued from the final states with the last samples continues as `evaluate`'s does.
    pub fn train(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        body: StructureBody<'_>,
    ) -> Result<StructureTraining, EvalFailure> {
        let trained = self
            .open_loops_and_readout(phenotype, config, body, &mut ())
            .map_err(|e| {
                e.failures.last().cloned().unwrap_or(EvalFailure::Readout {
                    message: "training failed".into(),
                })
            })?;
        let window = crate::eval_config::TRAINING_FACE_WINDOW;
        let dim = trained.readout.readout.dim();
        let mut physics_steps = 0;
        let mut faces = [None; 2];
        let mut last_samples = [Vec::new(), Vec::new()];
        for (k, robot) in trained.robots.iter().enumerate() {
            let record = &self.records[k];
            physics_steps += robot.physics_steps();
            faces[k] = face_over(robot, &record.touch, window);
            last_samples[k] = record.r[record.r.len() - dim..].to_vec();
        }
        Ok(StructureTraining {
            readout: trained.readout,
            final_states: [
                trained.initial_states[0].clone(),
                trained.initial_states[1].clone(),
            ],
            last_samples,
            final_bottom_faces: faces,
            physics_steps,
        })
    }

    fn run(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        body: StructureBody<'_>,
        observer: &mut dyn StructureObserver,
    ) -> Result<Stopped, Stopped> {
        let Trained {
            robots,
            initial_states,
            open_physics,
            f1,
            f2,
            readout,
            mut evaluation,
        } = self.open_loops_and_readout(phenotype, config, body, observer)?;
        let readout = readout.readout;
        let targets = Target::pair(phenotype);

        // 3. Closed loops, clipped again from s^I if the policy says so.
        let clip_first = match config.clipping {
            Clipping::Always { min, max } => Some([min, max]),
            _ => None,
        };
        let mut runs: Vec<ClosedRun> = robots
            .into_iter()
            .enumerate()
            .map(|(k, robot)| self.closed_loop(k, robot, &readout, clip_first, config, observer))
            .collect();
        let mut clipped = clip_first.is_some();
        if let (true, Clipping::AfterDivergence { min, max }) =
            (runs.iter().any(|r| r.diverged.is_some()), config.clipping)
        {
            for (k, run) in runs.iter().enumerate() {
                evaluation.physics_steps += run.robot.physics_steps() - open_physics[k];
            }
            let mut reruns = Vec::with_capacity(2);
            for (k, state) in initial_states.iter().enumerate() {
                match StructureRobot::restore(state) {
                    Ok(robot) => {
                        let clip = Some([min, max]);
                        reruns.push(self.closed_loop(k, robot, &readout, clip, config, observer))
                    }
                    Err(e) => {
                        evaluation.failures.push(EvalFailure::Resting {
                            message: e.to_string(),
                        });
                        evaluation.fitness = Fitness::new(f1, f2, Fitness::WORST.reconstruction);
                        return Err(evaluation);
                    }
                }
            }
            runs = reruns;
            clipped = true;
        }

        // F3 and diagnostics.
        let window = config.fitness.locomotion_window;
        for (k, run) in runs.iter().enumerate() {
            evaluation.physics_steps += run.robot.physics_steps() - open_physics[k];
        }
        let faces =
            [0, 1].map(|k| face_over(&runs[k].robot, &self.records[k].closed_touch, window));
        let closed = [0, 1].map(|k| {
            let (record, run) = (&self.records[k], &runs[k]);
            ClosedLoopRecord {
                y: &record.y,
                com: &record.closed_com,
                bottom_face: faces[k],
                diverged: run.diverged.clone(),
                clipped_steps: run.clipped_steps,
                max_axial_spin: run.max_axial_spin,
            }
        });
        let f3 = score_closed_loops(
            closed,
            clipped,
            &targets,
            config,
            &mut self.scratch,
            &mut evaluation,
        );
        evaluation.fitness = Fitness::new(f1, f2, f3);
        Ok(evaluation)
    }

    /// Stages 1 and 2 and the open loops' objectives, or the evaluation so far.
    fn open_loops_and_readout(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        body: StructureBody<'_>,
        observer: &mut dyn StructureObserver,
    ) -> Result<Trained, Stopped> {
        let fail = |failure| Box::new(Evaluation::failed(failure));
        let invalid = |message: String| fail(EvalFailure::InvalidConfig { message });
        // The structure is `body`'s; the config's own (if any) only chose it.
        let mut sections = config.clone();
        sections.structure = None;
        sections.validate().map_err(|e| invalid(e.to_string()))?;
        if config.plan.is_some() {
            return Err(invalid(
                "a training plan drives the six-bar; a structure runs the paper's procedure".into(),
            ));
        }
        if body.structure.actuators.len() != 2 {
            return Err(invalid(format!(
                "the targets have two channels, so the structure needs two actuators, not {}",
                body.structure.actuators.len()
            )));
        }
        phenotype.validate(&config.bounds).map_err(|e| {
            fail(EvalFailure::InvalidPhenotype {
                message: e.to_string(),
            })
        })?;
        let resting =
            StructureRobot::resting_on(&config.robot, body.structure, body.form, body.face)
                .map_err(|e| {
                    fail(EvalFailure::Resting {
                        message: e.to_string(),
                    })
                })?;
        let dim = resting.measurement_dim();
        let resting = resting.snapshot();
        let targets = Target::pair(phenotype);
        let mut evaluation = Box::new(Evaluation::empty());

        // 1. Open loops.
        let mut robots = Vec::with_capacity(2);
        for (k, id) in TargetId::BOTH.into_iter().enumerate() {
            let (robot, summary) = self
                .open_loop(k, &resting, &targets[k], config, observer)
                .map_err(|message| fail(EvalFailure::Resting { message }))?;
            evaluation.physics_steps += robot.physics_steps();
            evaluation.open_loop[k] = Some(summary);
            match robot.diverged {
                None => robots.push(robot.robot),
                Some(divergence) => {
                    evaluation.fitness = Fitness::WORST;
                    evaluation.failures.push(EvalFailure::OpenLoopDiverged {
                        target: id,
                        divergence,
                    });
                    return Err(evaluation);
                }
            }
        }
        let open_physics: Vec<u64> = robots.iter().map(|r| r.physics_steps()).collect();
        let initial_states: Vec<RobotSnapshot> = robots.iter().map(|r| r.snapshot()).collect();

        // F1 and F2 from the open loops.
        let [rec_a, rec_b] = &self.records;
        let f1 = locomotion_fitness(&rec_a.com, &rec_b.com, &config.fitness);
        let f2 = behaviour_objective(
            behavior_difference_columns(
                &rec_a.r,
                &rec_b.r,
                dim,
                &config.fitness.behavior,
                &mut self.scratch,
            ),
            config,
            &mut evaluation,
        );

        // 2. Readout.
        let records = [self.records[0].r.as_slice(), self.records[1].r.as_slice()];
        let readout = match train_readout(records, dim, &targets, config) {
            Ok(summary) => {
                evaluation.readout = Some(summary.clone());
                summary
            }
            Err(message) => {
                evaluation.failures.push(EvalFailure::Readout { message });
                evaluation.fitness = Fitness::new(f1, f2, Fitness::WORST.reconstruction);
                return Err(evaluation);
            }
        };
        Ok(Trained {
            robots,
            initial_states,
            open_physics,
            f1,
            f2,
            readout,
            evaluation,
        })
    }

    /// One open loop from the resting state into record `k`.
    fn open_loop(
        &mut self,
        k: usize,
        resting: &RobotSnapshot,
        target: &Target,
        config: &EvalConfig,
        observer: &mut dyn StructureObserver,
    ) -> Result<(OpenRun, OpenLoopSummary), String> {
        let record = &mut self.records[k];
        record.r.clear();
        record.com.clear();
        record.touch.clear();
        let mut robot = StructureRobot::restore(resting).map_err(|e| e.to_string())?;
        let mut observation = robot.new_observation();
        let mut spin: f64 = 0.0;
        let mut diverged = None;
        for t in 0..config.open_loop_steps {
            let u = target.at_step(t as i64);
            robot.observe(&mut observation);
            record.r.extend_from_slice(&observation.measurement);
            record.com.push(observation.com);
            record.touch.extend_from_slice(&observation.touch);
            observer.open_loop_step(TargetId::BOTH[k], t as u64, &observation, u);
            spin = observation
                .axial_spin
                .iter()
                .fold(spin, |m, s| m.max(s.abs()));
            if let Err(d) = robot.step(&u) {
                diverged = Some(d);
                break;
            }
        }
        let window = config.fitness.locomotion_window;
        let face = face_over(&robot, &record.touch, window);
        let summary = open_loop_summary(&record.com, face, spin, config);
        Ok((OpenRun { robot, diverged }, summary))
    }

    /// One closed loop continuing `robot` from the end of open loop `k`.
    fn closed_loop(
        &mut self,
        k: usize,
        mut robot: StructureRobot,
        readout: &Readout,
        clip: Option<[f64; 2]>,
        config: &EvalConfig,
        observer: &mut dyn StructureObserver,
    ) -> ClosedRun {
        let record = &mut self.records[k];
        record.y.clear();
        record.closed_com.clear();
        record.closed_touch.clear();
        let dim = readout.dim();
        let start = config.open_loop_steps as u64;
        let mut previous = record.r[record.r.len() - dim..].to_vec();
        let mut observation = robot.new_observation();
        let (mut diverged, mut clipped_steps, mut max_axial_spin) = (None, 0, 0.0f64);
        for t in start..start + config.closed_loop_steps as u64 {
            let y = readout.apply(&previous);
            if let Some(why) = output_diverged(y, config) {
                diverged = Some((t, why));
                break;
            }
            let u = clipped_command(y, clip);
            clipped_steps += usize::from(u != y);
            robot.observe(&mut observation);
            record.y.push(y);
            record.closed_com.push(observation.com);
            record.closed_touch.extend_from_slice(&observation.touch);
            observer.closed_loop_step(TargetId::BOTH[k], t, &observation, y, u);
            max_axial_spin = observation
                .axial_spin
                .iter()
                .fold(max_axial_spin, |m, s| m.max(s.abs()));
            if let Err(d) = robot.step(&u) {
                diverged = Some((t, d.to_string()));
                break;
            }
            previous.copy_from_slice(&observation.measurement);
        }
        ClosedRun {
            robot,
            diverged,
            clipped_steps,
            max_axial_spin,
        }
    }
}

/// An open loop's robot and whether it diverged.
struct OpenRun {
    robot: StructureRobot,
    diverged: Option<mfprc_tensegrity::Divergence>,
}

impl OpenRun {
    fn physics_steps(&self) -> u64 {
        self.robot.physics_steps()
    }
}

/// The bottom face (its hull label) over the last `window` steps of a touch record.
fn face_over(robot: &StructureRobot, touch: &[bool], window: usize) -> Option<u8> {
    robot
        .bottom_face(&robot.touch_counts(touch, window))
        .map(|f| u8::try_from(f).unwrap_or(u8::MAX))
}
