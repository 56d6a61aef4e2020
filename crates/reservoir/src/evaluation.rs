//! What an evaluation gives back ([`Evaluation`]: fitness, per-simulation summaries, the
//! readout, any [`EvalFailure`]) and what it shows as it runs ([`Stage`]s and per-step data
//! to an [`EvalObserver`]). Shared by the procedure (`evaluate`) and its loops (`simulations`).

use crate::classify::Classification;
use crate::early_stop::EarlyStopRecord;
use crate::fitness::Fitness;
use crate::metrics::{BehaviorDifference, ShiftedNrmse};
use crate::ridge::{Readout, RidgeSolver};
use crate::target::TargetId;
use mfprc_tensegrity::{BodyObservation, Divergence, RobotSnapshot};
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
    /// Largest |axial spin| of any bar over the simulated steps, rad/s.
    pub max_axial_spin: f64,
    /// Where early identification stopped the simulation (the config's `early_stop`); the
    /// later steps are the identified attractor's. Absent when it ran every step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub early_stop: Option<EarlyStopRecord>,
}

impl ClosedLoopSummary {
    /// Control steps simulated: all of them, or where early identification stopped the loop.
    pub fn simulated_steps(&self) -> usize {
        self.early_stop.map_or(self.steps, |e| e.simulated_steps)
    }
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
    pub(crate) fn failed(failure: EvalFailure) -> Evaluation {
        Evaluation {
            failures: vec![failure],
            ..Evaluation::empty()
        }
    }

    pub(crate) fn empty() -> Evaluation {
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
        _observation: &BodyObservation,
        _u: [f64; 2],
    ) {
    }
    /// Closed-loop step `step` (global): `y` the readout output, `u` the applied command.
    fn closed_loop_step(
        &mut self,
        _target: TargetId,
        _step: u64,
        _observation: &BodyObservation,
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
