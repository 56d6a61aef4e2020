//! Multifunctional physical reservoir computing (MF-PRC) maths: the phenotype and its target
//! signals, the ridge-regression readout, the analysis metrics of the paper (shifted NRMSE,
//! autocorrelation, locomotion distance, behaviour difference), the Appendix C attractor
//! classifier (with each output channel judged alone, [`channels`]) and the three fitness
//! objectives.
//!
//! Conventions shared by every module (the paper, Sec. III B, and the MuJoCo reference):
//!
//! * Time is counted in reservoir steps `t` (`i64`, the *global* step index since the start of
//!   the open loop); step `t` is at `t * tau` seconds with `tau = 0.01` s
//!   ([`target::RESERVOIR_STEP_SECONDS`]).
//! * A reservoir sample `r(t)` is a `[f64; 48]` ([`ReservoirSample`]): the 24 passive tendon
//!   lengths followed by their 24 velocities. Sample sequences are slices of samples, i.e.
//!   column-major `R` (48 x N) with one contiguous column per step.
//! * Readout outputs and targets are `[f64; 2]` per step.
//!
//! Everything except [`evaluate`] is pure maths: no simulation, I/O, clocks or environment. The
//! simulation loops live in the robot crate and in [`evaluate`], which drives them.

mod body_cache;
pub mod body_detector;
pub mod channels;
pub mod classify;
pub mod early_stop;
pub mod eval_config;
pub mod evaluate;
pub mod evaluation;
pub mod fitness;
mod limits;
pub mod metrics;
pub mod phenotype;
pub mod plan;
pub mod ridge;
mod scoring;
mod simulations;
pub mod stationary;
pub mod target;

/// Dimension of a reservoir measurement: 24 passive tendon lengths + 24 tendon velocities.
pub const RESERVOIR_DIM: usize = 48;

/// One reservoir measurement `r(t)` (lengths `r_1..r_24`, then velocities `r_25..r_48`).
pub type ReservoirSample = [f64; RESERVOIR_DIM];

pub use channels::{JudgedChannel, JudgedLoop, judged_channels};
pub use classify::{
    AttractorClass, ClassAmong, Classification, ClassificationAmong, ClassifierConfig, classify,
    classify_among,
};
pub use early_stop::{EarlyStop, EarlyStopRecord, IdentifiedKind};
pub use eval_config::{
    Clipping, EvalConfig, EvalConfigError, MAX_STEPS, TRAINING_FACE_WINDOW, clipped_command,
};
pub use evaluate::{Evaluator, Training, evaluate};
pub use evaluation::{
    ClosedLoopSummary, EvalFailure, EvalObserver, Evaluation, OpenLoopSummary, ReadoutSummary,
    Stage,
};
pub use fitness::{Fitness, FitnessConfig, RECONSTRUCTION_ERROR_CAP};
pub use metrics::{MetricError, MetricScratch};
pub use phenotype::{
    GENE_COUNT, Gene, GeneKind, Interval, Phenotype, PhenotypeBounds, PhenotypeError,
};
pub use ridge::{Readout, RidgeAccumulator, RidgeConfig, RidgeError, RidgeFit, RidgeSolver};
pub use target::{RESERVOIR_STEP_SECONDS, Sinusoid, Target, TargetId};
