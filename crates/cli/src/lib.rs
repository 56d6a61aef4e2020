//! The library behind the three mfprc binaries (ripgrep's shape: thin binaries over a library):
//! `mfprc` ([`app`]), `mfprc-coordinator` ([`coordinator_daemon`]) and `mfprc-worker`
//! ([`worker_daemon`]). Argument parsing, configuration, files, progress and printing; the
//! science is in the domain crates and the figures in `mfprc-figures`.

pub mod app;
pub mod cli_error;
pub mod coordinator_daemon;
pub mod worker_daemon;

mod body_cost;
pub mod cmd_client;
mod cmd_evolve;
mod cmd_optimize;
mod cmd_reproduce;
mod cmd_reproduce_plan;
mod cmd_simulate;
mod cmd_structure;
mod cmd_study;
mod daemon;
mod evaluation_report;
mod logging;
mod parallel;
mod plan_file;
mod replay_file;
pub mod robot_file;
mod run_output;
mod run_spec_args;
mod study_flags;
mod study_kind_arg;
mod study_level;
mod study_lyapunov;
mod study_replay;
mod study_shock;
mod study_subject;
mod watch;
