//! Running a plan: its training segments in order, one ridge readout on all of their data,
//! its closed-loop checks, the K-target classes and the three objectives.
//!
//! These are [`Evaluator`]'s plan methods, on the same body cache and the same step loops as
//! the paper's procedure (module `evaluate`): a segment is the one open-loop loop
//! (`simulations::drive`), its samples `r(t)` are paired with `d(t + 1)` and added to the
//! accumulator in plan order, and a check is the one closed-loop loop
//! (`simulations::feed_back`). So the paper's plan ([`TrainingPlan::paper`]) gives
//! [`crate::evaluate`]'s bits (tested in `tests/plan.rs`), while a check restores its start
//! from a snapshot (which continues bit for bit) instead of moving the segment's robot.

use super::format::{Overrides, Start, TrainingPlan, offset_command};
use super::outcome::{
    CheckSummary, PairDifference, PlanEvaluation, PlanFailure, PlanObserver, PlanReadout,
    SegmentSummary,
};
use crate::body_cache::CachedModel;
use crate::classify::{ClassAmong, classify_among};
use crate::eval_config::{Clipping, EvalConfig};
use crate::evaluate::Evaluator;
use crate::fitness::{Fitness, RECONSTRUCTION_ERROR_CAP};
use crate::metrics::{
    behavior_difference_columns, final_window, locomotion_distance, path_length, shifted_nrmse,
};
use crate::ridge::{Readout, RidgeAccumulator, teacher_forced_nrmse_columns};
use crate::simulations::{Driven, FedBack, FeedBackEnd, drive, feed_back};
use crate::target::Target;
use mfprc_tensegrity::{Body, BodyFaces, BodyModel, RobotSnapshot, RobotSpec};

/// Where one training segment ended ([`Evaluator::train_plan`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanSegmentEnd {
    /// The segment's name.
    pub name: String,
    /// Position of its target in the plan.
    pub target: usize,
    /// The robot (its body is the segment's, overrides included).
    pub state: RobotSnapshot,
    /// `r` at its last step (the body's channels): a continuing closed loop's first command
    /// is `W` times it.
    pub last_sample: Vec<f64>,
    /// The global control step after its last one.
    pub step: u64,
    /// Its bottom face over the final `locomotion_window` steps.
    pub bottom_face: Option<u8>,
}

/// A trained plan without its checks ([`Evaluator::train_plan`]).
#[derive(Clone, Debug)]
pub struct PlanTraining {
    /// The K targets, in plan order.
    pub targets: Vec<Target>,
    /// The one readout.
    pub readout: PlanReadout,
    /// Each segment as it ran (teacher forcing on each target's first).
    pub segments: Vec<SegmentSummary>,
    /// Where each segment ended, in plan order.
    pub ends: Vec<PlanSegmentEnd>,
}

/// How a segment or check starts: its body, the last sample it continues from (none at
/// rest), its first global step and its robot sections.
struct Started {
    body: Body,
    last_sample: Option<Vec<f64>>,
    first_step: u64,
    spec: RobotSpec,
}

/// What every segment and check of one plan's run shares: its base body (the config's), how
/// the body's faces are labelled, its node count and reservoir dimension.
struct PlanBody {
    model: BodyModel,
    faces: BodyFaces,
    nodes: usize,
    dim: usize,
}

impl PlanBody {
    fn bottom_face(&self, touch: &[bool], window: usize) -> Option<u8> {
        self.faces.bottom_face_over(touch, self.nodes, window)
    }
}

/// Where a training segment ended.
#[derive(Clone, Debug)]
struct SegmentEnd {
    /// The robot.
    state: RobotSnapshot,
    /// `r` at the last step, from which a closed loop's first command is computed.
    last_sample: Vec<f64>,
    /// The global control step after the last one.
    step: u64,
    /// Its body after its overrides (what a segment or check continuing it inherits).
    robot: RobotSpec,
}

/// The training stage's outcome short of the fit.
struct Trained {
    ends: Vec<SegmentEnd>,
    segments: Vec<SegmentSummary>,
    /// Records of each target's first segment (F1, F2, teacher forcing), by segment position.
    kept: Vec<Option<Driven>>,
    accumulator: RidgeAccumulator,
    /// An error adding a segment's data, reported when the fit is asked for.
    add_error: Option<String>,
    physics_steps: u64,
}

/// How a check started and ran.
struct CheckRun {
    record: FedBack,
    end: FeedBackEnd,
    first_step: u64,
    physics_steps: u64,
}

fn apply_live(body: &mut Body, overrides: &Overrides) {
    if let Some(k) = overrides.k_pas {
        body.set_passive_stiffness(k);
    }
    if let Some(k) = overrides.k_act {
        body.set_actuator_stiffness(k);
    }
}

impl Evaluator {
    /// A resting body of `model` on `face`.
    fn resting_body(&mut self, model: &BodyModel, face: u8) -> Result<Body, String> {
        let snapshot = self.bodies.resting(model, face)?;
        model.restore(&snapshot).map_err(|e| e.to_string())
    }

    /// The body a segment or check starts with, its last sample, first step and robot
    /// sections.
    fn plan_start(
        &mut self,
        start: &Start,
        overrides: &Overrides,
        config: &EvalConfig,
        ends: &[SegmentEnd],
        plan: &TrainingPlan,
        body: &PlanBody,
    ) -> Result<Started, String> {
        match start {
            Start::Rest { face } => {
                let spec = overrides.apply(&config.robot);
                let model = self.bodies.model(&spec, config.structure.as_ref())?.model;
                let face = face.unwrap_or_else(|| model.resting_face());
                model.check_face(face).map_err(|e| format!("face {e}"))?;
                let body = self.resting_body(&model, face)?;
                Ok(Started {
                    body,
                    last_sample: None,
                    first_step: 0,
                    spec,
                })
            }
            Start::After { segment } => {
                let k = plan
                    .segment_index(segment)
                    .ok_or_else(|| format!("no segment {segment}"))?;
                let end = &ends[k];
                let mut robot = body.model.restore(&end.state).map_err(|e| e.to_string())?;
                apply_live(&mut robot, overrides);
                let mut spec = end.robot.clone();
                spec.passive.stiffness = overrides.k_pas.unwrap_or(spec.passive.stiffness);
                spec.actuators.stiffness = overrides.k_act.unwrap_or(spec.actuators.stiffness);
                Ok(Started {
                    body: robot,
                    last_sample: Some(end.last_sample.clone()),
                    first_step: end.step,
                    spec,
                })
            }
        }
    }

    /// Runs the training segments and accumulates their data.
    fn run_segments(
        &mut self,
        plan: &TrainingPlan,
        targets: &[Target],
        config: &EvalConfig,
        body: &PlanBody,
        observer: &mut dyn PlanObserver,
    ) -> Result<Trained, (PlanFailure, u64)> {
        let firsts = plan.first_segments();
        let window = config.fitness.locomotion_window;
        let mut trained = Trained {
            ends: Vec::with_capacity(plan.train.len()),
            segments: Vec::with_capacity(plan.train.len()),
            kept: Vec::with_capacity(plan.train.len()),
            accumulator: RidgeAccumulator::with_dim(config.ridge, body.dim),
            add_error: None,
            physics_steps: 0,
        };
        let mut targets_next: Vec<[f64; 2]> = Vec::new();
        for (i, segment) in plan.train.iter().enumerate() {
            observer.segment_started(i);
            let Started {
                body: mut robot,
                first_step,
                spec,
                ..
            } = self
                .plan_start(
                    &segment.start,
                    &segment.overrides,
                    config,
                    &trained.ends,
                    plan,
                    body,
                )
                .map_err(|message| {
                    (
                        PlanFailure::Resting {
                            name: format!("training segment {}", segment.name),
                            message,
                        },
                        trained.physics_steps,
                    )
                })?;
            let physics_before = robot.physics_steps();
            let target = &targets[plan.target_index(&segment.target).expect("validated")];
            let offset = plan.segment_command_offset(i);
            let steps = segment.steps.unwrap_or(config.open_loop_steps);
            let mut record = Driven {
                r: Vec::with_capacity(steps * body.dim),
                com: Vec::with_capacity(steps),
                touch: Vec::with_capacity(steps * body.nodes),
            };
            let end = drive(
                &mut robot,
                first_step..first_step + steps as u64,
                |t| offset_command(target.at_step(t as i64), offset),
                &mut record,
                |t, observation, u| observer.segment_step(i, t, observation, u),
            );
            if let Some(divergence) = end.diverged {
                trained.physics_steps += robot.physics_steps() - physics_before;
                return Err((
                    PlanFailure::SegmentDiverged {
                        segment: segment.name.clone(),
                        divergence,
                    },
                    trained.physics_steps,
                ));
            }
            trained.physics_steps += robot.physics_steps() - physics_before;
            let distance = locomotion_distance(&record.com, window);
            let duration = window.min(record.com.len()) as f64 * spec.control_period();
            trained.segments.push(SegmentSummary {
                name: segment.name.clone(),
                target: segment.target.clone(),
                first_step,
                steps: record.com.len(),
                distance,
                speed: if duration > 0.0 {
                    distance / duration
                } else {
                    0.0
                },
                path_length: path_length(&record.com, window),
                bottom_face: body.bottom_face(&record.touch, window),
                max_axial_spin: end.max_axial_spin,
                teacher_forced_nrmse: None,
            });
            // D holds d(t + 1) for each r(t) after the washout.
            let used = &record.r[segment.washout * body.dim..];
            targets_next.clear();
            targets_next.resize(used.len() / body.dim, [0.0; 2]);
            target.fill(
                (first_step + segment.washout as u64) as i64 + 1,
                &mut targets_next,
            );
            if trained.add_error.is_none()
                && let Err(e) = trained.accumulator.add_columns(used, &targets_next)
            {
                trained.add_error = Some(e.to_string());
            }
            trained.ends.push(SegmentEnd {
                state: robot.snapshot(),
                last_sample: record.last_sample(body.dim).to_vec(),
                step: first_step + steps as u64,
                robot: spec,
            });
            trained.kept.push(firsts.contains(&i).then_some(record));
        }
        Ok(trained)
    }

    /// Fits the readout on the accumulated data, with each kept segment's teacher forcing.
    fn fit_plan(
        trained: &mut Trained,
        plan: &TrainingPlan,
        targets: &[Target],
        dim: usize,
    ) -> Result<PlanReadout, String> {
        if let Some(e) = trained.add_error.take() {
            return Err(e);
        }
        let fit = trained.accumulator.fit().map_err(|e| e.to_string())?;
        let mut next = Vec::new();
        for (i, kept) in trained.kept.iter().enumerate() {
            let Some(record) = kept else { continue };
            let segment = &plan.train[i];
            let target = &targets[plan.target_index(&segment.target).expect("validated")];
            let used = &record.r[segment.washout * dim..];
            next.clear();
            next.resize(used.len() / dim, [0.0; 2]);
            target.fill(
                (trained.segments[i].first_step + segment.washout as u64) as i64 + 1,
                &mut next,
            );
            trained.segments[i].teacher_forced_nrmse = Some(
                teacher_forced_nrmse_columns(&fit.readout, used, &next)
                    .map_err(|e| e.to_string())?,
            );
        }
        Ok(PlanReadout {
            readout: fit.readout,
            solver: fit.solver,
            relative_residual: fit.relative_residual,
            samples: fit.samples,
        })
    }

    /// Trains `plan` with the free targets' `genes` without its checks: the targets, the
    /// readout (the same bits as [`Evaluator::evaluate_plan`] fits) and where each segment
    /// ended, from which closed loops continue exactly like the plan's checks (a study's
    /// subject of a plan).
    pub fn train_plan(
        &mut self,
        plan: &TrainingPlan,
        genes: &[f64],
        config: &EvalConfig,
        observer: &mut dyn PlanObserver,
    ) -> Result<PlanTraining, PlanFailure> {
        check_config(plan, config)?;
        let body = self.plan_body(config)?;
        let targets =
            plan.targets_for(genes, &config.bounds)
                .map_err(|e| PlanFailure::InvalidGenes {
                    message: e.to_string(),
                })?;
        let mut trained = self
            .run_segments(plan, &targets, config, &body, observer)
            .map_err(|(failure, _)| failure)?;
        observer.training();
        let readout = Self::fit_plan(&mut trained, plan, &targets, body.dim)
            .map_err(|message| PlanFailure::Readout { message })?;
        let ends = trained
            .ends
            .into_iter()
            .zip(&trained.segments)
            .zip(&plan.train)
            .map(|((end, summary), segment)| PlanSegmentEnd {
                name: segment.name.clone(),
                target: plan.target_index(&segment.target).expect("validated"),
                state: end.state,
                last_sample: end.last_sample,
                step: end.step,
                bottom_face: summary.bottom_face,
            })
            .collect();
        Ok(PlanTraining {
            targets,
            readout,
            segments: trained.segments,
            ends,
        })
    }

    /// Evaluates `plan` with the free targets' `genes` (module docs of [`crate::plan`] for
    /// the objectives). Deterministic, and never fails: failures are recorded with the
    /// worst objective values they imply.
    pub fn evaluate_plan(
        &mut self,
        plan: &TrainingPlan,
        genes: &[f64],
        config: &EvalConfig,
        observer: &mut dyn PlanObserver,
    ) -> PlanEvaluation {
        if let Err(failure) = check_config(plan, config) {
            return PlanEvaluation::failed(failure);
        }
        let body = match self.plan_body(config) {
            Ok(body) => body,
            Err(failure) => return PlanEvaluation::failed(failure),
        };
        let targets = match plan.targets_for(genes, &config.bounds) {
            Ok(t) => t,
            Err(e) => {
                return PlanEvaluation::failed(PlanFailure::InvalidGenes {
                    message: e.to_string(),
                });
            }
        };
        let mut trained = match self.run_segments(plan, &targets, config, &body, observer) {
            Ok(t) => t,
            Err((failure, physics_steps)) => {
                let mut evaluation = PlanEvaluation::failed(failure);
                evaluation.physics_steps = physics_steps;
                return evaluation;
            }
        };
        let mut evaluation = PlanEvaluation::empty();
        evaluation.physics_steps = trained.physics_steps;

        // F1: the locomotion targets' first segments.
        let firsts = plan.first_segments();
        let window = config.fitness.locomotion_window;
        let kept = |k: usize| {
            trained.kept[firsts[k]]
                .as_ref()
                .expect("first segments kept")
        };
        let f1 = plan
            .locomotion_targets()
            .into_iter()
            .map(|k| locomotion_distance(&kept(k).com, window))
            .reduce(|a, b| a + b)
            .unwrap_or(0.0);
        let f1 = if f1.is_finite() {
            f1
        } else {
            Fitness::WORST.locomotion
        };

        // F2: the smallest behaviour difference over pairs of targets.
        let mut f2: Option<f64> = None;
        for i in 0..targets.len() {
            for j in i + 1..targets.len() {
                let value = match behavior_difference_columns(
                    &kept(i).r,
                    &kept(j).r,
                    body.dim,
                    &config.fitness.behavior,
                    &mut self.scratch,
                ) {
                    Ok(bd) => bd.value(config.fitness.behavior.normalisation),
                    Err(e) => {
                        evaluation.failures.push(PlanFailure::Metric {
                            what: format!(
                                "behavior_difference {} {}",
                                plan.targets[i].name, plan.targets[j].name
                            ),
                            message: e.to_string(),
                        });
                        Fitness::WORST.behavior_difference
                    }
                };
                evaluation.behavior_differences.push(PairDifference {
                    targets: [plan.targets[i].name.clone(), plan.targets[j].name.clone()],
                    value,
                });
                f2 = Some(f2.map_or(value, |m| m.min(value)));
            }
        }
        let f2 = f2.unwrap_or(Fitness::WORST.behavior_difference);

        // The readout.
        observer.training();
        let fitted = Self::fit_plan(&mut trained, plan, &targets, body.dim);
        evaluation.segments = std::mem::take(&mut trained.segments);
        let readout = match fitted {
            Ok(r) => r,
            Err(message) => {
                evaluation.failures.push(PlanFailure::Readout { message });
                evaluation.fitness = Fitness::new(f1, f2, Fitness::WORST.reconstruction);
                return evaluation;
            }
        };
        let weights = readout.readout.clone();
        evaluation.readout = Some(readout);
        drop(trained.kept);

        // The checks, again all clipped if one diverged and the config says so.
        let clip_first = match config.clipping {
            Clipping::Always { min, max } => Some([min, max]),
            _ => None,
        };
        let mut runs = Vec::with_capacity(plan.closed_loop.len());
        for i in 0..plan.closed_loop.len() {
            match self.run_check(
                plan,
                i,
                &weights,
                clip_first,
                config,
                &trained.ends,
                &body,
                observer,
            ) {
                Ok(run) => {
                    evaluation.physics_steps += run.physics_steps;
                    runs.push(run);
                }
                Err(failure) => {
                    evaluation.failures.push(failure);
                    evaluation.fitness = Fitness::new(f1, f2, Fitness::WORST.reconstruction);
                    return evaluation;
                }
            }
        }
        let mut clipped = clip_first.is_some();
        if let (true, Clipping::AfterDivergence { min, max }) = (
            runs.iter().any(|r| r.end.diverged.is_some()),
            config.clipping,
        ) {
            for (i, run) in runs.iter_mut().enumerate() {
                match self.run_check(
                    plan,
                    i,
                    &weights,
                    Some([min, max]),
                    config,
                    &trained.ends,
                    &body,
                    observer,
                ) {
                    Ok(rerun) => {
                        evaluation.physics_steps += rerun.physics_steps;
                        *run = rerun;
                    }
                    Err(failure) => {
                        evaluation.failures.push(failure);
                        evaluation.fitness = Fitness::new(f1, f2, Fitness::WORST.reconstruction);
                        return evaluation;
                    }
                }
            }
            clipped = true;
        }

        // F3 and the classes.
        let mut errors = Vec::new();
        for (check, run) in plan.closed_loop.iter().zip(&runs) {
            let expect = check
                .expect
                .as_ref()
                .map(|e| plan.target_index(e).expect("validated"));
            let mut summary = CheckSummary {
                name: check.name.clone(),
                expect: check.expect.clone(),
                first_step: run.first_step,
                steps: run.record.y.len(),
                clipped,
                clipped_fraction: run.end.clipped_fraction(run.record.y.len()),
                reconstruction: None,
                classification: None,
                class: "diverged".into(),
                strict_class: None,
                distance: locomotion_distance(&run.record.com, window),
                path_length: path_length(&run.record.com, window),
                bottom_face: body.bottom_face(&run.record.touch, window),
                max_axial_spin: run.end.max_axial_spin,
                early_stop: run.end.early_stop,
            };
            let mut error = RECONSTRUCTION_ERROR_CAP;
            if let Some((step, reason)) = &run.end.diverged {
                evaluation.failures.push(PlanFailure::CheckDiverged {
                    check: check.name.clone(),
                    step: *step,
                    reason: reason.clone(),
                });
            } else {
                let first = run.first_step as i64;
                if let Some(k) = expect {
                    let (y, start) =
                        final_window(&run.record.y, first, config.fitness.reconstruction_window);
                    match shifted_nrmse(
                        y,
                        start,
                        &targets[k],
                        config.fitness.reconstruction_max_shift,
                        &mut self.scratch,
                    ) {
                        Ok(e) => {
                            error = config.fitness.reconstruction_term(&e);
                            summary.reconstruction = Some(e);
                        }
                        Err(e) => evaluation.failures.push(PlanFailure::Metric {
                            what: format!("reconstruction {}", check.name),
                            message: e.to_string(),
                        }),
                    }
                }
                match classify_among(
                    &run.record.y,
                    first,
                    &targets,
                    &config.classifier,
                    &mut self.scratch,
                ) {
                    Ok(c) => {
                        summary.class = class_name(plan, c.class);
                        summary.strict_class = c.strict_class.map(|k| class_name(plan, k));
                        summary.classification = Some(c);
                    }
                    Err(e) => evaluation.failures.push(PlanFailure::Metric {
                        what: format!("classification {}", check.name),
                        message: e.to_string(),
                    }),
                }
            }
            if expect.is_some() {
                errors.push(error);
            }
            evaluation.checks.push(summary);
        }
        // -(2 / n) sum: the paper's -(F3A + F3B) for its two checks (times exactly 1), the
        // mean error scaled to that range otherwise.
        let n = errors.len() as f64;
        let sum = errors.into_iter().reduce(|a, b| a + b).unwrap_or(0.0);
        evaluation.fitness = Fitness::new(f1, f2, -(sum * (2.0 / n)));
        evaluation
    }

    /// The config's body for a plan's run (a structure's form found once).
    fn plan_body(&mut self, config: &EvalConfig) -> Result<PlanBody, PlanFailure> {
        let CachedModel { model, faces } = self
            .bodies
            .model(&config.robot, config.structure.as_ref())
            .map_err(|message| PlanFailure::Resting {
                name: "the robot".into(),
                message,
            })?;
        Ok(PlanBody {
            faces,
            nodes: model.node_count(),
            dim: model.measurement_dim(),
            model,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn run_check(
        &mut self,
        plan: &TrainingPlan,
        index: usize,
        readout: &Readout,
        clip: Option<[f64; 2]>,
        config: &EvalConfig,
        ends: &[SegmentEnd],
        body: &PlanBody,
        observer: &mut dyn PlanObserver,
    ) -> Result<CheckRun, PlanFailure> {
        let check = &plan.closed_loop[index];
        observer.check_started(index);
        let Started {
            body: mut robot,
            last_sample: last,
            first_step,
            ..
        } = self
            .plan_start(&check.start, &check.overrides, config, ends, plan, body)
            .map_err(|message| PlanFailure::Resting {
                name: format!("closed loop {}", check.name),
                message,
            })?;
        let offset = check
            .overrides
            .command_offset
            .or_else(|| plan.inherited_command_offset(&check.start));
        let physics_before = robot.physics_steps();
        let previous: Vec<f64> = match last {
            Some(r) => r,
            None => {
                // At rest: the first command reads the resting robot, like a study's.
                let mut observation = body.model.new_observation();
                robot.observe(&mut observation);
                observation.measurement
            }
        };
        let steps = check.steps.unwrap_or(config.closed_loop_steps);
        let mut record = FedBack {
            y: Vec::with_capacity(steps),
            com: Vec::with_capacity(steps),
            touch: Vec::with_capacity(steps * body.nodes),
        };
        let end = feed_back(
            &mut robot,
            readout,
            previous,
            first_step..first_step + steps as u64,
            clip,
            offset,
            config,
            &mut record,
            |t, observation, y, u| observer.check_step(index, t, observation, y, u),
        );
        Ok(CheckRun {
            record,
            end,
            first_step,
            physics_steps: robot.physics_steps() - physics_before,
        })
    }
}

/// The name of a class among a plan's targets.
pub fn class_name(plan: &TrainingPlan, class: ClassAmong) -> String {
    match class {
        ClassAmong::Target { index } => plan.targets[index].name.clone(),
        ClassAmong::FixedPoint => "fixed point".into(),
        ClassAmong::Periodic => "periodic".into(),
        ClassAmong::Other => "other".into(),
    }
}

fn check_config(plan: &TrainingPlan, config: &EvalConfig) -> Result<(), PlanFailure> {
    let invalid = |message: String| PlanFailure::InvalidConfig { message };
    config.validate().map_err(|e| invalid(e.to_string()))?;
    plan.validate().map_err(|e| invalid(e.to_string()))?;
    plan.total_steps(config.open_loop_steps, config.closed_loop_steps)
        .map_err(|e| invalid(e.to_string()))?;
    Ok(())
}
