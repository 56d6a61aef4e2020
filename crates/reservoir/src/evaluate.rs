//! `evaluate`: the whole MF-PRC procedure for one phenotype (paper Sec. III B and C).
//!
//! 1. Open loop: from the standard resting state, drive with `d_A` for `T` control steps
//!    (Simulation A) and likewise `d_B`, recording `r(t)` (measured at the state before `u(t)`
//!    acts), the centre of mass and the touch flags.
//! 2. Readout: `W = D R^T (R R^T + beta I)^-1` with `R = [r_A(0..T-1), r_B(0..T-1)]` and
//!    `D = [d_A(1..T), d_B(1..T)]`.
//! 3. Closed loop: each simulation continues from its own final state `s^I` for `Tc` steps
//!    with `y(t) = W r(t - 1)` and `u(t) = y(t)` (or clipped); the first command uses the last
//!    open-loop measurement `r(T - 1)`. Time keeps counting from `T`, so the target's phase
//!    carries on (the reference's convention, a 10 ms feedback delay).
//! 4. Fitness and diagnostics (see [`crate::fitness`] and [`crate::classify`]).
//!
//! Failures are outcomes, not errors: an invalid phenotype, a diverged open loop or a failed fit
//! give [`Fitness::WORST`] in the affected objectives and a recorded [`EvalFailure`]; a diverged
//! closed loop gives the worst `F3X` for that target only. The returned fitness is always finite.
//!
//! Nothing here reads clocks: progress and timings are the caller's, through [`EvalObserver`].

use crate::RESERVOIR_DIM;
use crate::eval_config::TRAINING_FACE_WINDOW;
pub use crate::eval_config::{Clipping, EvalConfig, EvalConfigError, MAX_STEPS};
use crate::evaluation::{
    EvalFailure, EvalObserver, Evaluation, OpenLoopSummary, ReadoutSummary, Stage,
};
use crate::fitness::{Fitness, locomotion_fitness};
use crate::metrics::{MetricScratch, behavior_difference};
use crate::phenotype::Phenotype;
use crate::scoring::{ClosedLoopRecord, behaviour_objective, score_closed_loops, train_readout};
use crate::simulations::{
    ClosedLoopRun, OpenLoopRun, Record, Simulation, bottom_face_label, closed_loop, open_loop,
    run_both,
};
use crate::structure_evaluate::{
    STRUCTURE_RESTING_FACE, StructureBody, StructureEvaluator, StructureObserver, StructureTraining,
};
use crate::target::{Target, TargetId};
use mfprc_tensegrity::structure::form_finding::{Form, FormFinding, find_form};
use mfprc_tensegrity::structure::{MemberDefaults, StructureSpec};
use mfprc_tensegrity::{ReservoirMeasurement, Robot, RobotSnapshot, RobotSpec};

/// Reusable evaluation state: metric scratch, record buffers, and the resting state of the
/// last robot spec seen (settling costs about 7 000 physics steps, so it is cached).
#[derive(Debug, Default)]
pub struct Evaluator {
    scratch: MetricScratch,
    resting: Option<(RobotSpec, RobotSnapshot)>,
    records: [Record; 2],
    /// Whether the A and B simulations of a stage run on two threads.
    parallel_targets: bool,
    /// A config with a `structure` is evaluated by this, with the last form found.
    structures: StructureEvaluator,
    form: Option<(RobotSpec, StructureSpec, Form)>,
}

/// Evaluates one phenotype with a fresh [`Evaluator`] and no observer.
pub fn evaluate(phenotype: &Phenotype, config: &EvalConfig) -> Evaluation {
    Evaluator::default().evaluate(phenotype, config, &mut ())
}

fn index(target: TargetId) -> usize {
    match target {
        TargetId::A => 0,
        TargetId::B => 1,
    }
}

/// Why the paper's procedure refuses a config that carries a training plan.
const PLAN_ELSEWHERE: &str = "the config has a training plan: evaluate it with plan::PlanEvaluator, not the paper's procedure";

/// Why training alone (subjects, studies) refuses a config with a structure.
const STRUCTURE_ELSEWHERE: &str =
    "the config has a structure: train it with Evaluator::train_structure";

/// What [`Evaluator::train`] returns: the trained readout and where each open loop ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Training {
    /// The readout and its diagnostics.
    pub readout: ReadoutSummary,
    /// `s_A^I`, `s_B^I`: the robot after each open loop.
    pub final_states: [RobotSnapshot; 2],
    /// `r_A(T - 1)`, `r_B(T - 1)`: the last samples, from which the first closed-loop
    /// commands are computed.
    pub last_samples: [ReservoirMeasurement; 2],
    /// Open-loop diagnostics (as in [`Evaluation::open_loop`]).
    pub open_loop: [OpenLoopSummary; 2],
    /// Bottom face over the final [`TRAINING_FACE_WINDOW`] open-loop steps.
    pub final_bottom_faces: [Option<u8>; 2],
    /// Physics steps simulated.
    pub physics_steps: u64,
}

impl Evaluator {
    /// An evaluator with empty caches, running A and B one after the other.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs the open loops A and B, and the closed loops A and B, on two threads (`true`)
    /// or one after the other (`false`, the default). The results are the same bits either
    /// way, and the observer gets the same calls in the same order (module
    /// `simulations`); only the wall time differs. Worth it when a core is free: a worker
    /// that already runs one evaluation per core leaves it off.
    pub fn set_parallel_targets(&mut self, parallel: bool) {
        self.parallel_targets = parallel;
    }

    /// [`Evaluator::set_parallel_targets`], builder style.
    pub fn with_parallel_targets(mut self, parallel: bool) -> Self {
        self.parallel_targets = parallel;
        self
    }

    /// The structure evaluator and `config.structure` as a body, resting on its face
    /// [`STRUCTURE_RESTING_FACE`], its form found once per structure and robot sections.
    fn structure_body<'a>(
        &'a mut self,
        config: &'a EvalConfig,
    ) -> Result<(&'a mut StructureEvaluator, StructureBody<'a>), EvalFailure> {
        let structure = config
            .structure
            .as_ref()
            .ok_or_else(|| EvalFailure::InvalidConfig {
                message: "the config has no structure".into(),
            })?;
        let cached =
            matches!(&self.form, Some((spec, s, _)) if spec == &config.robot && s == structure);
        if !cached {
            let defaults = MemberDefaults::of(&config.robot);
            let form = find_form(structure, &defaults, &FormFinding::default()).map_err(|e| {
                EvalFailure::Resting {
                    message: e.to_string(),
                }
            })?;
            self.form = Some((config.robot.clone(), structure.clone(), form));
        }
        let (_, _, form) = self.form.as_ref().expect("found above");
        let body = StructureBody {
            structure,
            form,
            face: STRUCTURE_RESTING_FACE,
        };
        Ok((&mut self.structures, body))
    }

    /// The paper's procedure on `config.structure`, showing every step to `observer` (a
    /// replay records it): the bits of [`Evaluator::evaluate`] for the same config.
    pub fn evaluate_structure_observed(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        observer: &mut dyn StructureObserver,
    ) -> Evaluation {
        if let Err(e) = config.validate() {
            return Evaluation::failed(EvalFailure::InvalidConfig {
                message: e.to_string(),
            });
        }
        match self.structure_body(config) {
            Ok((evaluator, body)) => evaluator.evaluate_observed(phenotype, config, body, observer),
            Err(failure) => Evaluation::failed(failure),
        }
    }

    /// Stages 1 and 2 on `config.structure` (a structure's subject): the readout
    /// [`Evaluator::evaluate`] fits for it, and the states its closed loops start from.
    pub fn train_structure(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
    ) -> Result<StructureTraining, EvalFailure> {
        config.validate().map_err(|e| EvalFailure::InvalidConfig {
            message: e.to_string(),
        })?;
        let (evaluator, body) = self.structure_body(config)?;
        evaluator.train(phenotype, config, body)
    }

    fn resting_state(&mut self, spec: &RobotSpec) -> Result<RobotSnapshot, String> {
        if let Some((cached, snapshot)) = &self.resting
            && cached == spec
        {
            return Ok(snapshot.clone());
        }
        let robot = Robot::resting(spec).map_err(|e| e.to_string())?;
        let snapshot = robot.snapshot();
        self.resting = Some((spec.clone(), snapshot.clone()));
        Ok(snapshot)
    }

    /// Runs the whole procedure (module docs). Deterministic: the same phenotype and config
    /// give the same bits, whatever this evaluator evaluated before.
    pub fn evaluate(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        observer: &mut dyn EvalObserver,
    ) -> Evaluation {
        if let Err(e) = config.validate() {
            return Evaluation::failed(EvalFailure::InvalidConfig {
                message: e.to_string(),
            });
        }
        if config.plan.is_some() {
            return Evaluation::failed(EvalFailure::InvalidConfig {
                message: PLAN_ELSEWHERE.into(),
            });
        }
        if config.structure.is_some() {
            // Validated above; no observer calls (a structure has its own observer).
            return match self.structure_body(config) {
                Ok((evaluator, body)) => evaluator.evaluate(phenotype, config, body),
                Err(failure) => Evaluation::failed(failure),
            };
        }
        if let Err(e) = phenotype.validate(&config.bounds) {
            return Evaluation::failed(EvalFailure::InvalidPhenotype {
                message: e.to_string(),
            });
        }
        observer.stage(Stage::Resting);
        let resting = match self.resting_state(&config.robot) {
            Ok(s) => s,
            Err(message) => return Evaluation::failed(EvalFailure::Resting { message }),
        };
        let targets = Target::pair(phenotype);
        let mut evaluation = Evaluation::empty();
        // Physics steps of the open loops, then of every closed loop run (reruns included).
        let mut open_physics = [0u64; 2];
        let mut physics_steps = 0;

        // 1. Open loops.
        let mut robots: [Option<Robot>; 2] = [None, None];
        let mut initial_states: [Option<RobotSnapshot>; 2] = [None, None];
        let opened = self.open_loops(
            &resting,
            &targets,
            config,
            observer,
            |id, run, _, observer| {
                let k = index(id);
                open_physics[k] = run.physics_steps;
                physics_steps += run.physics_steps;
                evaluation.open_loop[k] = run.summary;
                let robot = run.robot?;
                if observer.wants_initial_states()
                    || matches!(config.clipping, Clipping::AfterDivergence { .. })
                {
                    let state = robot.snapshot();
                    if observer.wants_initial_states() {
                        observer.initial_state(id, &state);
                    }
                    initial_states[k] = Some(state);
                }
                robots[k] = Some(robot);
                Ok(())
            },
        );
        if let Err(failure) = opened {
            evaluation.fitness = Fitness::WORST;
            evaluation.physics_steps = physics_steps;
            evaluation.failures.push(failure);
            observer.stage(Stage::Done);
            return evaluation;
        }

        // F1 and F2 from the open loops.
        let window = config.fitness.locomotion_window;
        let [rec_a, rec_b] = &self.records;
        let f1 = locomotion_fitness(&rec_a.com, &rec_b.com, &config.fitness);
        observer.stage(Stage::Metrics);
        let f2 = behaviour_objective(
            behavior_difference(
                &rec_a.r,
                &rec_b.r,
                &config.fitness.behavior,
                &mut self.scratch,
            ),
            config,
            &mut evaluation,
        );

        // 2. Readout.
        observer.stage(Stage::Training);
        let readout = match self.fit_readout(&targets, config) {
            Ok(summary) => {
                let readout = summary.readout.clone();
                evaluation.readout = Some(summary);
                readout
            }
            Err(message) => {
                evaluation.failures.push(EvalFailure::Readout { message });
                evaluation.fitness = Fitness::new(f1, f2, Fitness::WORST.reconstruction);
                evaluation.physics_steps = physics_steps;
                observer.stage(Stage::Done);
                return evaluation;
            }
        };

        // 3. Closed loops.
        let clip_first = match config.clipping {
            Clipping::Always { min, max } => Some([min, max]),
            _ => None,
        };
        let first_loops: Simulation<'_, Robot, ClosedLoopRun> = &|id, robot, record, observer| {
            closed_loop(id, robot, &readout, clip_first, config, record, observer)
        };
        let robots = robots.map(|r| r.expect("open loop left a robot"));
        let (run_a, pending_b) = run_both(
            self.parallel_targets,
            robots,
            &mut self.records,
            observer,
            Stage::ClosedLoop,
            first_loops,
        );
        let run_b = pending_b.finish(
            &mut self.records[1],
            observer,
            Stage::ClosedLoop,
            first_loops,
        );
        let mut runs = [Some(run_a), Some(run_b)];
        let any_diverged = runs.iter().flatten().any(|r| r.diverged.is_some());
        let mut clipped = clip_first.is_some();
        if let (true, Clipping::AfterDivergence { min, max }) = (any_diverged, config.clipping) {
            for (k, run) in runs.iter_mut().enumerate() {
                if let Some(r) = run.take() {
                    physics_steps += r.robot.physics_steps() - open_physics[k];
                }
            }
            // Again from s^I, clipped; each restores its own robot, so a failed restore of
            // B still comes after A's loop, as in the serial order.
            let clipped_loops: Simulation<'_, &RobotSnapshot, Result<ClosedLoopRun, String>> =
                &|id, state, record, observer| {
                    let robot = Robot::restore(state).map_err(|e| e.to_string())?;
                    Ok(closed_loop(
                        id,
                        robot,
                        &readout,
                        Some([min, max]),
                        config,
                        record,
                        observer,
                    ))
                };
            let states = initial_states
                .each_ref()
                .map(|s| s.as_ref().expect("snapshotted for this policy"));
            let (rerun_a, pending_b) = run_both(
                self.parallel_targets,
                states,
                &mut self.records,
                observer,
                Stage::ClosedLoop,
                clipped_loops,
            );
            let mut reruns = vec![rerun_a];
            if reruns[0].is_ok() {
                reruns.push(pending_b.finish(
                    &mut self.records[1],
                    observer,
                    Stage::ClosedLoop,
                    clipped_loops,
                ));
            }
            for (k, rerun) in reruns.into_iter().enumerate() {
                match rerun {
                    Ok(r) => runs[k] = Some(r),
                    Err(message) => {
                        evaluation.failures.push(EvalFailure::Resting { message });
                        evaluation.fitness = Fitness::new(f1, f2, Fitness::WORST.reconstruction);
                        return evaluation;
                    }
                }
            }
            clipped = true;
        }

        // F3 and diagnostics.
        observer.stage(Stage::Metrics);
        let runs = runs.map(|r| r.expect("closed loop ran"));
        for (k, run) in runs.iter().enumerate() {
            physics_steps += run.robot.physics_steps() - open_physics[k];
        }
        let closed = [0, 1].map(|k| {
            let (record, run) = (&self.records[k], &runs[k]);
            ClosedLoopRecord {
                y: &record.y,
                com: &record.closed_com,
                bottom_face: bottom_face_label(&record.closed_touch, window),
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
        evaluation.physics_steps = physics_steps;
        observer.stage(Stage::Done);
        evaluation
    }

    /// Stages 1 and 2 only: both open loops and the readout, without closed loops or
    /// fitness. The readout has the same bits as [`Evaluator::evaluate`]'s for the same
    /// inputs, and a closed loop continued from [`Training::final_states`] with
    /// [`Training::last_samples`] continues exactly like `evaluate`'s.
    pub fn train(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        observer: &mut dyn EvalObserver,
    ) -> Result<Training, EvalFailure> {
        config.validate().map_err(|e| EvalFailure::InvalidConfig {
            message: e.to_string(),
        })?;
        if config.plan.is_some() {
            return Err(EvalFailure::InvalidConfig {
                message: PLAN_ELSEWHERE.into(),
            });
        }
        if config.structure.is_some() {
            return Err(EvalFailure::InvalidConfig {
                message: STRUCTURE_ELSEWHERE.into(),
            });
        }
        phenotype
            .validate(&config.bounds)
            .map_err(|e| EvalFailure::InvalidPhenotype {
                message: e.to_string(),
            })?;
        observer.stage(Stage::Resting);
        let resting = self
            .resting_state(&config.robot)
            .map_err(|message| EvalFailure::Resting { message })?;
        let targets = Target::pair(phenotype);
        let mut physics_steps = 0;
        let mut finals = Vec::with_capacity(2);
        self.open_loops(
            &resting,
            &targets,
            config,
            observer,
            |id, run, records, _| {
                physics_steps += run.physics_steps;
                let robot = run.robot?;
                let record = &records[index(id)];
                finals.push((
                    robot.snapshot(),
                    ReservoirMeasurement(*record.r.last().expect("open loop recorded")),
                    run.summary.expect("a finished open loop has a summary"),
                    bottom_face_label(&record.touch, TRAINING_FACE_WINDOW),
                ));
                Ok(())
            },
        )?;
        observer.stage(Stage::Training);
        let readout = self
            .fit_readout(&targets, config)
            .map_err(|message| EvalFailure::Readout { message })?;
        observer.stage(Stage::Done);
        let [
            (state_a, last_a, open_a, face_a),
            (state_b, last_b, open_b, face_b),
        ]: [_; 2] = finals.try_into().expect("two open loops");
        Ok(Training {
            readout,
            final_states: [state_a, state_b],
            last_samples: [last_a, last_b],
            open_loop: [open_a, open_b],
            final_bottom_faces: [face_a, face_b],
            physics_steps,
        })
    }

    /// Both open loops from `resting`, side by side if so set, handed to `each` in the serial
    /// order with the records and the observer; an error from `each` for A stops there, and
    /// B is then never delivered (nor its observer calls).
    fn open_loops(
        &mut self,
        resting: &RobotSnapshot,
        targets: &[Target; 2],
        config: &EvalConfig,
        observer: &mut dyn EvalObserver,
        mut each: impl FnMut(
            TargetId,
            OpenLoopRun,
            &[Record; 2],
            &mut dyn EvalObserver,
        ) -> Result<(), EvalFailure>,
    ) -> Result<(), EvalFailure> {
        let simulation: Simulation<'_, (), OpenLoopRun> = &|id, (), record, observer| {
            open_loop(id, resting, &targets[index(id)], config, record, observer)
        };
        let (run_a, pending_b) = run_both(
            self.parallel_targets,
            [(), ()],
            &mut self.records,
            observer,
            Stage::OpenLoop,
            simulation,
        );
        each(TargetId::A, run_a, &self.records, observer)?;
        let run_b = pending_b.finish(&mut self.records[1], observer, Stage::OpenLoop, simulation);
        each(TargetId::B, run_b, &self.records, observer)
    }

    fn fit_readout(
        &mut self,
        targets: &[Target; 2],
        config: &EvalConfig,
    ) -> Result<ReadoutSummary, String> {
        let [a, b] = &self.records;
        let records = [a.r.as_flattened(), b.r.as_flattened()];
        train_readout(records, RESERVOIR_DIM, targets, config)
    }
}
