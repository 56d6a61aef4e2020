//! Analyses of a trained MF-PRC system (paper Sec. IV B-D): the trained system itself (a
//! [`Subject`]: targets, config, readout, `s_A^I`, `s_B^I`), closed loops run from any initial
//! condition with optional post-training stiffness changes and scripted perturbations
//! ([`ClosedLoopSpec`], [`run_closed_loop`]), and studies as deterministic lists of such
//! closed loops ([`StudySpec`]: persistence, the 20 bottom faces, basins over `(p, q)`,
//! switching).
//!
//! Like the other domain crates it reads no clock, file or environment: a closed loop is a pure
//! function of the subject's bytes and the spec, so any worker computes the same bits.

pub mod body;
pub mod catalog;
pub mod closed_loop;
pub mod closed_loop_result;
pub mod closed_loop_spec;
pub mod continuation;
pub mod drive;
mod feedback;
mod final_window;
pub mod lyapunov;
pub mod multifunction;
pub mod observer;
pub mod shock;
pub mod shock_destinations;
pub mod spectra;
mod splitmix;
mod stationary_judge;
pub mod study;
pub mod study_continuation;
pub mod study_kind;
pub mod study_lyapunov;
pub mod study_plan;
pub mod study_shock;
pub mod study_stability;
pub mod study_sweep;
pub mod study_zoom;
pub mod subject;
pub mod subject_plan;

// Early identification lives with the closed-loop step loop it stops (`mfprc_reservoir`);
// the studies use it under its old paths.
use mfprc_reservoir::body_detector;
pub use mfprc_reservoir::early_stop::{self, EarlyStop, EarlyStopRecord, IdentifiedKind};
pub use mfprc_reservoir::stationary::{self, Stationary, WindowStatistics};

pub use catalog::{AttractorFeatures, Catalog, CatalogEntry, CatalogMember, CatalogTolerance};
pub use closed_loop::{
    ClosedLoopScratch, ShadowRun, retrain, run_closed_loop, run_closed_loop_observed,
    run_closed_loop_retrained, run_closed_loop_shadowed,
};
pub use closed_loop_result::{
    CLASS_NAMES, ClosedLoopDivergence, ClosedLoopResult, ParameterValue, PlanClass, TouchWindow,
    TracePoint, attractor_label, class_code, label_among, strict_class_code, target_class_code,
};
pub use closed_loop_spec::{
    BodyBounds, ClosedLoopError, ClosedLoopSpec, Continuation, InitialCondition, MAX_CHAIN_VALUES,
    Push, Stiffness,
};
pub use continuation::{
    Branch, BranchPoint, CONTINUATION_TOLERANCE, ContinuationLoop, ContinuationStart, Continued,
    HysteresisWindow, NEAR, continuation_branches, continuation_loops,
};
pub use drive::drive_signal;
pub use lyapunov::{
    Lyapunov, LyapunovDirection, LyapunovOf, LyapunovRecord, MAX_LYAPUNOV_STEPS, project_neutral,
    project_neutral_bars,
};
pub use multifunction::Multifunction;
pub use observer::ClosedLoopObserver;
pub use shock::{
    MAX_BISECTIONS, MAX_DIRECTIONS, ShockBracket, ShockError, ShockGrid, ShockOutcome, ShockRay,
    ShockSearch, ShockSearchError, shock_outcome,
};
pub use shock_destinations::{ShockDestinationEntry, ShockDestinations};
pub use spectra::{OutputSpectra, output_spectra};
pub use study::{StudyError, StudyKind, StudySpec};
pub use study_continuation::{CHAINS, Direction};
pub use study_plan::{
    SECONDS_PER_STEP, SECONDS_PER_TRAINING_STEP, SpectraPlanError, SpectraStudy, StudyCost,
    early_stop_fraction, evaluation_seconds, label_order, plan_evaluation_seconds, spectra_study,
};
pub use study_shock::{MAX_SHOCKS, shock_of_job};
pub use study_stability::{
    BasinFraction, MAX_STABILITY_SAMPLES, StabilityDraw, Z95, basin_fractions, stability_prefixes,
    wilson_interval,
};
pub use study_sweep::SweepParam;
pub use study_zoom::zoom_box;
pub use subject::{PLAN_SUBJECT_FORMAT, Subject, SubjectError, SubjectId};
pub use subject_plan::SubjectPlan;
