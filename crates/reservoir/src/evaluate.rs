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

use crate::body_cache::{BodyCache, CachedModel};
use crate::eval_config::TRAINING_FACE_WINDOW;
pub use crate::eval_config::{Clipping, EvalConfig, EvalConfigError, MAX_STEPS};
use crate::evaluation::{
    EvalFailure, EvalObserver, Evaluation, OpenLoopSummary, ReadoutSummary, Stage,
};
use crate::fitness::{Fitness, locomotion_fitness};
use crate::metrics::{MetricScratch, behavior_difference_columns};
use crate::phenotype::Phenotype;
use crate::scoring::{ClosedLoopRecord, behaviour_objective, score_closed_loops, train_readout};
use crate::simulations::{
    Bodies, ClosedLoopRun, OpenLoopRun, Record, Simulation, closed_loop, open_loop, run_both,
};
use crate::target::{Target, TargetId};
use mfprc_tensegrity::{Body, RobotSnapshot};

/// Reusable evaluation state for the paper's procedure and for every training plan (module
/// [`crate::plan`]): metric scratch, record buffers, and the bodies and resting states made
/// so far.
#[derive(Debug, Default)]
pub struct Evaluator {
    pub(crate) scratch: MetricScratch,
    pub(crate) bodies: BodyCache,
    records: [Record; 2],
    /// Whether the A and B simulations of a stage run on two threads.
    parallel_targets: bool,
}

/// Evaluates one phenotype with a fresh [`Evaluator`] and no observer.
pub fn evaluate(phenotype: &Phenotype, config: &EvalConfig) -> Evaluation {
    Evaluator::default().evaluate(phenotype, config, &mut ())
}

/// Why the paper's procedure refuses a config that carries a training plan.
const PLAN_ELSEWHERE: &str = "the config has a training plan: evaluate it with Evaluator::evaluate_plan, not the paper's procedure";

/// What [`Evaluator::train`] returns: the trained readout and where each open loop ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Training {
    /// The readout and its diagnostics.
    pub readout: ReadoutSummary,
    /// `s_A^I`, `s_B^I`: the body after each open loop.
    pub final_states: [RobotSnapshot; 2],
    /// `r_A(T - 1)`, `r_B(T - 1)`: the last samples (the body's channels each), from which
    /// the first closed-loop commands are computed.
    pub last_samples: [Vec<f64>; 2],
    /// Open-loop diagnostics (as in [`Evaluation::open_loop`]).
    pub open_loop: [OpenLoopSummary; 2],
    /// Bottom face over the final [`TRAINING_FACE_WINDOW`] open-loop steps.
    pub final_bottom_faces: [Option<u8>; 2],
    /// Physics steps simulated.
    pub physics_steps: u64,
}

/// The open loops' start: the body, its resting state and its reservoir dimension.
struct Start {
    body: CachedModel,
    resting: RobotSnapshot,
    dim: usize,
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

    /// Checks the config and phenotype and makes the body's resting state (cached), with
    /// the failure that stops an evaluation first.
    fn start(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        observer: &mut dyn EvalObserver,
    ) -> Result<Start, EvalFailure> {
        config.validate().map_err(|e| EvalFailure::InvalidConfig {
            message: e.to_string(),
        })?;
        if config.plan.is_some() {
            return Err(EvalFailure::InvalidConfig {
                message: PLAN_ELSEWHERE.into(),
            });
        }
        let body = self
            .bodies
            .model(&config.robot, config.structure.as_ref())
            .map_err(|message| EvalFailure::Resting { message })?;
        let model = &body.model;
        if model.motor_count() != 2 {
            return Err(EvalFailure::InvalidConfig {
                message: format!(
                    "the targets have two channels, so the structure needs two actuators, not {}",
                    model.motor_count()
                ),
            });
        }
        let dim = model.measurement_dim();
        phenotype
            .validate(&config.bounds)
            .map_err(|e| EvalFailure::InvalidPhenotype {
                message: e.to_string(),
            })?;
        observer.stage(Stage::Resting);
        let resting = self
            .bodies
            .resting(model, model.resting_face())
            .map_err(|message| EvalFailure::Resting { message })?;
        Ok(Start { body, resting, dim })
    }

    /// Runs the whole procedure (module docs) on the config's body. Deterministic: the same
    /// phenotype and config give the same bits, whatever this evaluator evaluated before.
    pub fn evaluate(
        &mut self,
        phenotype: &Phenotype,
        config: &EvalConfig,
        observer: &mut dyn EvalObserver,
    ) -> Evaluation {
        let Start {
            body: cached,
            resting,
            dim,
        } = match self.start(phenotype, config, observer) {
            Ok(start) => start,
            Err(failure) => return Evaluation::failed(failure),
        };
        let targets = Target::pair(phenotype);
        let mut evaluation = Evaluation::empty();
        // Physics steps of the open loops, then of every closed loop run (reruns included).
        let mut open_physics = [0u64; 2];
        let mut physics_steps = 0;

        // 1. Open loops.
        let mut bodies: [Option<Body>; 2] = [None, None];
        let mut initial_states: [Option<RobotSnapshot>; 2] = [None, None];
        let opened = self.open_loops(
            &cached,
            &resting,
            &targets,
            config,
            observer,
            |id, run, _, observer| {
                let k = id.index();
                open_physics[k] = run.physics_steps;
                physics_steps += run.physics_steps;
                evaluation.open_loop[k] = run.summary;
                let body = run.body?;
                if observer.wants_initial_states()
                    || matches!(config.clipping, Clipping::AfterDivergence { .. })
                {
                    let state = body.snapshot();
                    if observer.wants_initial_states() {
                        observer.initial_state(id, &state);
                    }
                    initial_states[k] = Some(state);
                }
                bodies[k] = Some(body);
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
        let f1 = locomotion_fitness(&rec_a.open.com, &rec_b.open.com, &config.fitness);
        observer.stage(Stage::Metrics);
        let f2 = behaviour_objective(
            behavior_difference_columns(
                &rec_a.open.r,
                &rec_b.open.r,
                dim,
                &config.fitness.behavior,
                &mut self.scratch,
            ),
            config,
            &mut evaluation,
        );

        // 2. Readout.
        observer.stage(Stage::Training);
        let readout = match self.fit_readout(&targets, dim, config) {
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
        let first_loops: Simulation<'_, Body, ClosedLoopRun> = &|id, body, record, observer| {
            closed_loop(id, body, &readout, clip_first, config, record, observer)
        };
        let CachedModel { model, faces } = &cached;
        let bodies = bodies.map(|b| b.expect("open loop left a body"));
        let (run_a, pending_b) = run_both(
            self.parallel_targets,
            bodies,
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
        let any_diverged = runs.iter().flatten().any(|r| r.end.diverged.is_some());
        let mut clipped = clip_first.is_some();
        if let (true, Clipping::AfterDivergence { min, max }) = (any_diverged, config.clipping) {
            for (k, run) in runs.iter_mut().enumerate() {
                if let Some(r) = run.take() {
                    physics_steps += r.body.physics_steps() - open_physics[k];
                }
            }
            // Again from s^I, clipped; each restores its own body, so a failed restore of
            // B still comes after A's loop, as in the serial order.
            let clipped_loops: Simulation<'_, &RobotSnapshot, Result<ClosedLoopRun, String>> =
                &|id, state, record, observer| {
                    let body = model.restore(state).map_err(|e| e.to_string())?;
                    Ok(closed_loop(
                        id,
                        body,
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
            physics_steps += run.body.physics_steps() - open_physics[k];
        }
        let nodes = model.node_count();
        let closed = [0, 1].map(|k| {
            let (record, run) = (&self.records[k].closed, &runs[k].end);
            ClosedLoopRecord {
                y: &record.y,
                com: &record.com,
                bottom_face: faces.bottom_face_over(&record.touch, nodes, window),
                diverged: run.diverged.clone(),
                clipped_fraction: run.clipped_fraction(record.y.len()),
                max_axial_spin: run.max_axial_spin,
                early_stop: run.early_stop,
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
        let Start {
            body: cached,
            resting,
            dim,
        } = self.start(phenotype, config, observer)?;
        let targets = Target::pair(phenotype);
        let mut physics_steps = 0;
        let mut finals = Vec::with_capacity(2);
        let nodes = cached.model.node_count();
        self.open_loops(
            &cached,
            &resting,
            &targets,
            config,
            observer,
            |id, run, records, _| {
                physics_steps += run.physics_steps;
                let body = run.body?;
                let record = &records[id.index()].open;
                finals.push((
                    body.snapshot(),
                    record.last_sample(dim).to_vec(),
                    run.summary.expect("a finished open loop has a summary"),
                    cached
                        .faces
                        .bottom_face_over(&record.touch, nodes, TRAINING_FACE_WINDOW),
                ));
                Ok(())
            },
        )?;
        observer.stage(Stage::Training);
        let readout = self
            .fit_readout(&targets, dim, config)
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
        body: &CachedModel,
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
        let bodies = Bodies {
            model: &body.model,
            faces: &body.faces,
            nodes: body.model.node_count(),
        };
        let simulation: Simulation<'_, (), OpenLoopRun> = &|id, (), record, observer| {
            open_loop(
                id,
                &bodies,
                resting,
                &targets[id.index()],
                config,
                record,
                observer,
            )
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
        dim: usize,
        config: &EvalConfig,
    ) -> Result<ReadoutSummary, String> {
        let [a, b] = &self.records;
        train_readout([&a.open.r, &b.open.r], dim, targets, config)
    }
}
