//! Analyses of a trained MF-PRC system (paper Sec. IV B-D): the trained system itself (a
//! [`Subject`]: targets, config, readout, `s_A^I`, `s_B^I`), closed loops run from any initial
//! condition with optional post-training stiffness changes and scripted perturbations
//! ([`ClosedLoopSpec`], [`run_closed_loop`]), and studies as deterministic lists of such
//! closed loops ([`StudySpec`]: persistence, the 20 bottom faces, basins over `(p, q)`,
//! switching).
//!
//! Like the other domain crates it reads no clock, file or environment: a closed loop is a pure
//! function of the subject's bytes and the spec, so any worker computes the same bits.

pub mod closed_loop;
pub mod drive;
pub mod spectra;
pub mod study;
pub mod subject;

pub use closed_loop::{
    ClosedLoopError, ClosedLoopObserver, ClosedLoopResult, ClosedLoopScratch, ClosedLoopSpec,
    InitialCondition, Push, Stiffness, TracePoint, class_code, run_closed_loop,
    run_closed_loop_observed,
};
pub use drive::{TouchWindow, drive_signal};
pub use spectra::{OutputSpectra, output_spectra};
pub use study::{StudyError, StudyKind, StudySpec, attractor_label, zoom_box};
pub use subject::{Subject, SubjectError, SubjectId};
