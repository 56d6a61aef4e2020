//! Training plans: the paper's procedure generalised to K targets, training segments from any
//! rest face or from the end of another segment under body and environment overrides, one
//! ridge readout on all of their data, and closed-loop checks classified among the K targets
//! (the paper's Discussion: designed basins, parameter-aware MF-PRC, more than two behaviours).
//!
//! A plan is data ([`TrainingPlan`], TOML in `plans/*.toml`, read by
//! [`TrainingPlan::from_toml_str`], unknown keys refused, every error naming its field); it is
//! evaluated by [`crate::Evaluator::evaluate_plan`], the evaluator of the paper's procedure, on
//! its body cache and step loops. The paper's procedure is [`TrainingPlan::paper`], and with it
//! the objectives are [`crate::evaluate`]'s, bit for bit.
//!
//! # Objectives (all maximised)
//!
//! * `F1`: the summed final-window locomotion distance of the first training segment of each
//!   of the plan's `locomotion` targets (default every target: the paper's `dist_A + dist_B`).
//! * `F2`: the smallest behaviour difference over pairs of targets, each target represented by
//!   its first training segment (the paper's one pair; 0 with a single target).
//! * `F3`: `-(2 / n) * sum_i e_i` over the `n` checks that expect a target, `e_i` the capped
//!   shifted NRMSE of the check's final window against that target: the paper's
//!   `-(F3A + F3B)` for its two checks, the mean error otherwise, scaled to the same
//!   `[-20, 0]`. Checks that expect nothing are only classified.
//!
//! # Time and starts
//!
//! A segment or check at rest starts at global step 0 with the robot built from the config's
//! robot with its overrides (its resting state found anew); one after a segment continues that
//! segment's end state, its time and its last reservoir sample (the first closed-loop command is
//! `W r(T - 1)`, as in the paper). After a segment only the stiffnesses and the command offset may
//! change (on the live robot, as in the paper's post-learning sweeps); gravity and friction are
//! inherited.
//!
//! # Labels
//!
//! [`Overrides::command_offset`] is a label input: a constant added to the motor commands of a
//! segment and of the checks that carry the same label, so the body itself tells the readout
//! which behaviour is asked for (for example one offset on Earth, another on the Moon).

mod format;
mod genome;
mod outcome;
mod parse;
mod run;

pub use format::{
    LoopCheck, MAX_COMMAND_OFFSET, MAX_PLAN_STEPS, MAX_SEGMENTS, MAX_TARGETS, Overrides,
    PLAN_VERSION, PlanError, PlanTarget, Start, TargetGenes, TrainSegment, TrainingPlan,
    offset_command,
};
pub use outcome::{
    CheckSummary, PairDifference, PlanEvaluation, PlanFailure, PlanObserver, PlanReadout,
    SegmentSummary,
};
pub use run::{PlanSegmentEnd, PlanTraining, class_name};
