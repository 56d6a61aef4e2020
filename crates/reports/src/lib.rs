//! Finished runs and studies as people read them, for every front end (the `mfprc` commands,
//! Python): a run's result files ([`run_files`]: fronts, populations, evaluations,
//! `results.json`), a reproduce's time series ([`traces`]), a study's rows ([`files::StudyRow`]) and the files of its folder
//! ([`files::write_study_files`]), the report of each study kind that has one (stability,
//! continuation, shock, Lyapunov, spectra: their CSVs, JSON, figure and printed summary), the
//! figures' inputs and the printed table of the rest ([`report`]), one level's whole report
//! whatever its kind ([`level`]), and the catalogue folder
//! that studies file their loops into ([`catalog_store`], [`folders`]).
//!
//! The science is in `mfprc-attractor` (what a study computes) and the drawing in
//! `mfprc-figures`; this crate arranges their results into files and text. A report writes
//! its files into the folder it is given, its summary into one writer it is given and what it
//! leaves out into another (the command passes standard output and standard error); it prints
//! nothing itself, so the same study gives the same bytes from any front end.

pub mod catalog_store;
pub mod continuation;
pub mod files;
pub mod folders;
pub mod level;
pub mod lyapunov;
pub mod report;
pub mod run_files;
pub mod shock;
pub mod spectra;
pub mod stability;
pub mod traces;
