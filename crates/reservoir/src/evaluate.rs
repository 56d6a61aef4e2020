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

use crate::classify::{Classification, classify};
pub use crate::eval_config::{Clipping, EvalConfig, EvalConfigError, MAX_STEPS};
use crate::fitness::{Fitness, RECONSTRUCTION_ERROR_CAP, locomotion_fitness};
use crate::metrics::{
    BehaviorDifference, MetricScratch, ShiftedNrmse, behavior_difference, final_window,
    locomotion_distance, path_length, shifted_nrmse,
};
use crate::phenotype::Phenotype;
use crate::ridge::{Readout, RidgeAccumulator, RidgeSolver, teacher_forced_nrmse};
use crate::simulations::{
    ClosedLoopRun, OpenLoopRun, Record, Simulation, bottom_face_label, closed_loop, open_loop,
    run_both,
};
use crate::target::{Target, TargetId};
use mfprc_tensegrity::{
    Divergence, Observation, ReservoirMeasurement, Robot, RobotSnapshot, RobotSpec,
};
use serde::{Deserialize, Serialize};

/// What went wrong in an evaluation; each is recorded, none aborts the caller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum EvalFailure {
    /// The config is unusable: all objectives worst.
    InvalidConfig {
        /// The validation message.
        message: String,
    },
    /// The phenotype is out of bounds or not finite: all objectives worst.
    InvalidPhenotype {
        /// The validation message.
        message: String,
    },
    /// The resting state could not be made: all objectives worst.
    Resting {
        /// The error.
        message: String,
    },
    /// An open loop diverged: all objectives worst (no training data).
    OpenLoopDiverged {
        /// Which simulation.
        target: TargetId,
        /// Where and why.
        divergence: Divergence,
    },
    /// The readout could not be fitted: F3 worst.
    Readout {
        /// The error.
        message: String,
    },
    /// A closed loop diverged (physics or `|y| > max_output`): that target's F3X is the cap.
    ClosedLoopDiverged {
        /// Which simulation.
        target: TargetId,
        /// Global control step at which it stopped.
        step: u64,
        /// Why.
        reason: String,
    },
    /// A metric could not be computed (e.g. non-finite data): the objective is worst.
    Metric {
        /// Which objective or diagnostic.
        what: String,
        /// The error.
        message: String,
    },
}

impl std::fmt::Display for EvalFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EvalFailure::InvalidConfig { message } => write!(f, "invalid config: {message}"),
            EvalFailure::InvalidPhenotype { message } => {
                write!(f, "invalid phenotype: {message}")
            }
            EvalFailure::Resting { message } => write!(f, "resting state: {message}"),
            EvalFailure::OpenLoopDiverged { target, divergence } => {
                write!(f, "open loop {target}: {divergence}")
            }
            EvalFailure::Readout { message } => write!(f, "readout: {message}"),
            EvalFailure::ClosedLoopDiverged {
                target,
                step,
                reason,
            } => write!(f, "closed loop {target} diverged at step {step}: {reason}"),
            EvalFailure::Metric { what, message } => write!(f, "{what}: {message}"),
        }
    }
}

/// Open-loop diagnostics of one simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpenLoopSummary {
    /// Control steps completed.
    pub steps: usize,
    /// COM xy distance over the final `locomotion_window` steps, m.
    pub distance: f64,
    /// `distance` over the window's duration, m/s.
    pub speed: f64,
    /// Summed xy path over the same window, m.
    pub path_length: f64,
    /// Bottom face label over the window (None if the top three touching nodes are no face).
    pub bottom_face: Option<u8>,
    /// Largest |axial spin| of any bar, rad/s.
    pub max_axial_spin: f64,
}

/// Closed-loop diagnostics of one simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopSummary {
    /// Control steps completed.
    pub steps: usize,
    /// Whether clipping was applied.
    pub clipped: bool,
    /// Fraction of commands changed by clipping.
    pub clipped_fraction: f64,
    /// F3X: shifted NRMSE of y against this simulation's own target (None if not computable).
    pub reconstruction: Option<ShiftedNrmse>,
    /// Appendix C class of the output (None if diverged or not computable).
    pub classification: Option<Classification>,
    /// COM xy distance over the final `locomotion_window` steps, m.
    pub distance: f64,
    /// Summed xy path over that window, m.
    pub path_length: f64,
    /// Bottom face label over that window.
    pub bottom_face: Option<u8>,
    /// Largest |axial spin| of any bar, rad/s.
    pub max_axial_spin: f64,
}

/// The trained readout and its diagnostics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReadoutSummary {
    /// W (and bias if configured).
    pub readout: Readout,
    /// The factorisation used.
    pub solver: RidgeSolver,
    /// Relative residual of the solve.
    pub relative_residual: f64,
    /// Teacher-forced one-step NRMSE per channel on the A and B training data.
    pub teacher_forced_nrmse: [[f64; 2]; 2],
}

/// The result of [`evaluate`]: three finite fitness values and everything behind them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// F1, F2, F3 (all maximised, always finite).
    pub fitness: Fitness,
    /// What went wrong, in order; empty for a clean evaluation.
    pub failures: Vec<EvalFailure>,
    /// Open-loop A and B (None if not run).
    pub open_loop: [Option<OpenLoopSummary>; 2],
    /// F2 with both normalisations.
    pub behavior_difference: Option<BehaviorDifference>,
    /// The readout.
    pub readout: Option<ReadoutSummary>,
    /// Closed-loop A and B (None if not run).
    pub closed_loop: [Option<ClosedLoopSummary>; 2],
    /// Physics steps simulated (a deterministic cost measure).
    pub physics_steps: u64,
}

impl Evaluation {
    fn failed(failure: EvalFailure) -> Evaluation {
        Evaluation {
            failures: vec![failure],
            ..Evaluation::empty()
        }
    }

    fn empty() -> Evaluation {
        Evaluation {
            fitness: Fitness::WORST,
            failures: Vec::new(),
            open_loop: [None, None],
            behavior_difference: None,
            readout: None,
            closed_loop: [None, None],
            physics_steps: 0,
        }
    }

    /// Whether nothing went wrong.
    pub fn is_clean(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Where an evaluation is; reported to [`EvalObserver::stage`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Settling the resting state (skipped when cached).
    Resting,
    /// Open loop of a target.
    OpenLoop(TargetId),
    /// Fitting the readout.
    Training,
    /// Closed loop of a target.
    ClosedLoop(TargetId),
    /// Computing F2, F3 and the classes.
    Metrics,
    /// Finished.
    Done,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stage::Resting => f.write_str("resting state"),
            Stage::OpenLoop(t) => write!(f, "open loop {t}"),
            Stage::Training => f.write_str("training"),
            Stage::ClosedLoop(t) => write!(f, "closed loop {t}"),
            Stage::Metrics => f.write_str("metrics"),
            Stage::Done => f.write_str("done"),
        }
    }
}

/// Callbacks during an evaluation, for progress bars, timings and trace recording. Every
/// method has an empty default; `()` observes nothing.
pub trait EvalObserver {
    /// A new stage starts.
    fn stage(&mut self, _stage: Stage) {}
    /// Open-loop step `step`: `observation` is s(step), `u` the command about to act.
    fn open_loop_step(
        &mut self,
        _target: TargetId,
        _step: u64,
        _observation: &Observation,
        _u: [f64; 2],
    ) {
    }
    /// Closed-loop step `step` (global): `y` the readout output, `u` the applied command.
    fn closed_loop_step(
        &mut self,
        _target: TargetId,
        _step: u64,
        _observation: &Observation,
        _y: [f64; 2],
        _u: [f64; 2],
    ) {
    }
    /// The final open-loop state of a simulation, s^I (called only if
    /// [`EvalObserver::wants_initial_states`]).
    fn initial_state(&mut self, _target: TargetId, _state: &RobotSnapshot) {}
    /// Whether to snapshot s_A^I and s_B^I for [`EvalObserver::initial_state`].
    fn wants_initial_states(&self) -> bool {
        false
    }
    /// Whether the per-step calls are wanted at all. With
    /// [`Evaluator::set_parallel_targets`] on, B's calls are buffered until A's are made;
    /// an observer that answers false spares that buffer.
    fn wants_steps(&self) -> bool {
        true
    }
}

impl EvalObserver for () {
    fn wants_steps(&self) -> bool {
        false
    }
}

/// Reusable evaluation state: metric scratch, record buffers, and the resting state of the
/// last robot spec seen (settling costs about 7 000 physics steps, so it is cached).
#[derive(Debug, Default)]
pub struct Evaluator {
    scratch: MetricScratch,
    resting: Option<(RobotSpec, RobotSnapshot)>,
    records: [Record; 2],
    /// Whether the A and B simulations of a stage run on two threads.
    parallel_targets: bool,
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

/// Touch samples over which [`Training::final_bottom_faces`] is taken (the final 10 s).
pub const TRAINING_FACE_WINDOW: usize = 1000;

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
        let f2 = match behavior_difference(
            &rec_a.r,
            &rec_b.r,
            &config.fitness.behavior,
            &mut self.scratch,
        ) {
            Ok(bd) => {
                evaluation.behavior_difference = Some(bd);
                bd.value(config.fitness.behavior.normalisation)
            }
            Err(e) => {
                evaluation.failures.push(EvalFailure::Metric {
                    what: "behavior_difference".into(),
                    message: e.to_string(),
                });
                Fitness::WORST.behavior_difference
            }
        };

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
        let mut errors = [RECONSTRUCTION_ERROR_CAP; 2];
        for id in TargetId::BOTH {
            let k = index(id);
            let run = runs[k].take().expect("closed loop ran");
            physics_steps += run.robot.physics_steps() - open_physics[k];
            let record = &self.records[k];
            let first_step = config.open_loop_steps as i64;
            let mut summary = ClosedLoopSummary {
                steps: record.y.len(),
                clipped,
                clipped_fraction: run.clipped_steps as f64 / record.y.len().max(1) as f64,
                reconstruction: None,
                classification: None,
                distance: locomotion_distance(&record.closed_com, window),
                path_length: path_length(&record.closed_com, window),
                bottom_face: bottom_face_label(&record.closed_touch, window),
                max_axial_spin: run.max_axial_spin,
            };
            if let Some((step, reason)) = run.diverged {
                evaluation.failures.push(EvalFailure::ClosedLoopDiverged {
                    target: id,
                    step,
                    reason,
                });
            } else {
                let (y, start) =
                    final_window(&record.y, first_step, config.fitness.reconstruction_window);
                match shifted_nrmse(
                    y,
                    start,
                    &targets[k],
                    config.fitness.reconstruction_max_shift,
                    &mut self.scratch,
                ) {
                    Ok(e) => {
                        errors[k] = if e.error.is_finite() {
                            e.error.min(RECONSTRUCTION_ERROR_CAP)
                        } else {
                            RECONSTRUCTION_ERROR_CAP
                        };
                        summary.reconstruction = Some(e);
                    }
                    Err(e) => evaluation.failures.push(EvalFailure::Metric {
                        what: format!("reconstruction {id:?}"),
                        message: e.to_string(),
                    }),
                }
                match classify(
                    &record.y,
                    first_step,
                    &targets[0],
                    &targets[1],
                    &config.classifier,
                    &mut self.scratch,
                ) {
                    Ok(c) => summary.classification = Some(c),
                    Err(e) => evaluation.failures.push(EvalFailure::Metric {
                        what: format!("classification {id:?}"),
                        message: e.to_string(),
                    }),
                }
            }
            evaluation.closed_loop[k] = Some(summary);
        }
        evaluation.fitness = Fitness::new(f1, f2, -(errors[0] + errors[1]));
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
        let mut accumulator = RidgeAccumulator::new(config.ridge);
        let mut next_targets: [Vec<[f64; 2]>; 2] = [Vec::new(), Vec::new()];
        for (k, record) in self.records.iter().enumerate() {
            // D holds d(t + 1) for each r(t).
            let d = &mut next_targets[k];
            d.resize(record.r.len(), [0.0; 2]);
            targets[k].fill(1, d);
            accumulator.add(&record.r, d).map_err(|e| e.to_string())?;
        }
        let fit = accumulator.fit().map_err(|e| e.to_string())?;
        let mut teacher = [[f64::NAN; 2]; 2];
        for (k, record) in self.records.iter().enumerate() {
            teacher[k] = teacher_forced_nrmse(&fit.readout, &record.r, &next_targets[k])
                .map_err(|e| e.to_string())?;
        }
        Ok(ReadoutSummary {
            readout: fit.readout,
            solver: fit.solver,
            relative_residual: fit.relative_residual,
            teacher_forced_nrmse: teacher,
        })
    }
}
