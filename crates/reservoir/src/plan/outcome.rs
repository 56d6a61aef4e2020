//! What a plan's evaluation gives back ([`PlanEvaluation`]: the three objectives and a summary
//! of every segment and check, by name) and what it shows as it runs ([`PlanObserver`]).

use serde::{Deserialize, Serialize};

use crate::classify::ClassificationAmong;
use crate::early_stop::EarlyStopRecord;
use crate::fitness::Fitness;
use crate::metrics::ShiftedNrmse;
use crate::ridge::{Readout, RidgeSolver};
use mfprc_tensegrity::{BodyObservation, Divergence};

/// What went wrong in a plan's evaluation; each is recorded, none aborts the caller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum PlanFailure {
    /// The config or plan is unusable: all objectives worst.
    InvalidConfig {
        /// The validation message.
        message: String,
    },
    /// The genes do not fit the plan (count, bounds): all objectives worst.
    InvalidGenes {
        /// The validation message.
        message: String,
    },
    /// A resting state or a stored state could not be made: all objectives worst.
    Resting {
        /// Which segment or check.
        name: String,
        /// The error.
        message: String,
    },
    /// A training segment diverged: all objectives worst (no training data).
    SegmentDiverged {
        /// The segment.
        segment: String,
        /// Where and why.
        divergence: Divergence,
    },
    /// The readout could not be fitted: F3 worst.
    Readout {
        /// The error.
        message: String,
    },
    /// A closed loop diverged: its error is the cap.
    CheckDiverged {
        /// The check.
        check: String,
        /// Global control step at which it stopped.
        step: u64,
        /// Why.
        reason: String,
    },
    /// A metric could not be computed: that objective is worst.
    Metric {
        /// Which objective or diagnostic.
        what: String,
        /// The error.
        message: String,
    },
}

impl std::fmt::Display for PlanFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlanFailure::InvalidConfig { message } => write!(f, "invalid config: {message}"),
            PlanFailure::InvalidGenes { message } => write!(f, "invalid genes: {message}"),
            PlanFailure::Resting { name, message } => write!(f, "{name}: {message}"),
            PlanFailure::SegmentDiverged {
                segment,
                divergence,
            } => write!(f, "training segment {segment}: {divergence}"),
            PlanFailure::Readout { message } => write!(f, "readout: {message}"),
            PlanFailure::CheckDiverged {
                check,
                step,
                reason,
            } => write!(f, "closed loop {check} diverged at step {step}: {reason}"),
            PlanFailure::Metric { what, message } => write!(f, "{what}: {message}"),
        }
    }
}

/// One training segment, as it ran.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentSummary {
    /// Its name.
    pub name: String,
    /// Its target's name.
    pub target: String,
    /// Global control step of its first sample.
    pub first_step: u64,
    /// Control steps completed.
    pub steps: usize,
    /// COM xy distance over the final `locomotion_window` steps, m.
    pub distance: f64,
    /// `distance` over that window's duration, m/s.
    pub speed: f64,
    /// Summed xy path over the window, m.
    pub path_length: f64,
    /// Bottom face over the window.
    pub bottom_face: Option<u8>,
    /// Largest |axial spin| of any bar, rad/s.
    pub max_axial_spin: f64,
    /// Teacher-forced one-step NRMSE per channel (first segment of each target only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_forced_nrmse: Option<[f64; 2]>,
}

/// The behaviour difference of two targets' first training segments (F2 is the smallest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairDifference {
    /// The two targets' names.
    pub targets: [String; 2],
    /// The difference (the config's normalisation).
    pub value: f64,
}

/// The trained readout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanReadout {
    /// W (and bias if configured).
    pub readout: Readout,
    /// The factorisation used.
    pub solver: RidgeSolver,
    /// Relative residual of the solve.
    pub relative_residual: f64,
    /// Training samples over all segments.
    pub samples: usize,
}

/// One closed-loop check, as it ran.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckSummary {
    /// Its name.
    pub name: String,
    /// The target it should reproduce.
    pub expect: Option<String>,
    /// Global control step of its first output.
    pub first_step: u64,
    /// Control steps completed.
    pub steps: usize,
    /// Whether clipping was applied.
    pub clipped: bool,
    /// Fraction of commands changed by clipping.
    pub clipped_fraction: f64,
    /// Shifted NRMSE against the expected target over the final `reconstruction_window`.
    pub reconstruction: Option<ShiftedNrmse>,
    /// The class among the plan's targets (None if diverged).
    pub classification: Option<ClassificationAmong>,
    /// The class as a name: a target's, `fixed point`, `periodic` or `other` (`diverged`).
    pub class: String,
    /// The class by the strict rule (each output channel under the threshold;
    /// `crate::classify`) as a name; None where it was not classified.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strict_class: Option<String>,
    /// COM xy distance over the final `locomotion_window` steps, m.
    pub distance: f64,
    /// Summed xy path over that window, m.
    pub path_length: f64,
    /// Bottom face over that window.
    pub bottom_face: Option<u8>,
    /// Largest |axial spin| of any bar over the simulated steps, rad/s.
    pub max_axial_spin: f64,
    /// Where early identification stopped the simulation (the config's `early_stop`); the
    /// later steps are the identified attractor's. Absent when it ran every step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub early_stop: Option<EarlyStopRecord>,
}

/// The result of evaluating a plan: three finite objectives and everything behind them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanEvaluation {
    /// F1, F2, F3 (module docs of [`crate::plan`]).
    pub fitness: Fitness,
    /// The training segments that ran, in plan order.
    pub segments: Vec<SegmentSummary>,
    /// Behaviour differences of every pair of targets.
    pub behavior_differences: Vec<PairDifference>,
    /// The readout, if fitted.
    pub readout: Option<PlanReadout>,
    /// The checks that ran, in plan order.
    pub checks: Vec<CheckSummary>,
    /// Everything that went wrong.
    pub failures: Vec<PlanFailure>,
    /// Physics steps simulated (reruns included).
    pub physics_steps: u64,
}

impl PlanEvaluation {
    /// Nothing run yet, worst objectives.
    pub(crate) fn empty() -> PlanEvaluation {
        PlanEvaluation {
            fitness: Fitness::WORST,
            segments: Vec::new(),
            behavior_differences: Vec::new(),
            readout: None,
            checks: Vec::new(),
            failures: Vec::new(),
            physics_steps: 0,
        }
    }

    /// Nothing run, because of `failure`.
    pub(crate) fn failed(failure: PlanFailure) -> PlanEvaluation {
        PlanEvaluation {
            failures: vec![failure],
            ..PlanEvaluation::empty()
        }
    }
}

/// Receives a plan's progress and per-step data; every method does nothing by default.
pub trait PlanObserver {
    /// Training segment `segment` (plan position) starts.
    fn segment_started(&mut self, segment: usize) {
        let _ = segment;
    }
    /// One step of a training segment: the observation before `u` acts.
    fn segment_step(
        &mut self,
        segment: usize,
        step: u64,
        observation: &BodyObservation,
        u: [f64; 2],
    ) {
        let _ = (segment, step, observation, u);
    }
    /// The readout is being fitted.
    fn training(&mut self) {}
    /// Check `check` starts (again, clipped, after a divergence when the config says so).
    fn check_started(&mut self, check: usize) {
        let _ = check;
    }
    /// One closed-loop step: the observation, the output `y` and the command `u`.
    fn check_step(
        &mut self,
        check: usize,
        step: u64,
        observation: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        let _ = (check, step, observation, y, u);
    }
}

impl PlanObserver for () {}
