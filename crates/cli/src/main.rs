//! The `mfprc` command: a thin shell over the domain crates (argument parsing, files, progress).

mod candidate;
mod cli_error;
mod cmd_client;
mod cmd_evolve;
mod cmd_optimize;
mod cmd_reproduce;
mod cmd_simulate;
mod cmd_study;
mod embedded;
#[allow(dead_code)]
mod logging;
mod parallel;
mod plots;
mod replay_file;
mod robot_file;
mod study_files;
mod study_plots;
mod study_replay;
mod study_report;
mod study_spectra;
mod watch;

use clap::{Parser, Subcommand};

/// Multifunctional physical reservoir computing on a simulated six-bar tensegrity robot.
#[derive(Debug, Parser)]
#[command(
    name = "mfprc",
    version,
    about = "Multifunctional physical reservoir computing on a simulated tensegrity robot: simulate, reproduce, evolve, study, and the cluster client commands"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Drive the robot open-loop with a Lissajous signal and write a CSV of the run.
    Simulate(cmd_simulate::SimulateArgs),
    /// Run the whole MF-PRC procedure on Table 2's phenotype and write a results folder.
    Reproduce(cmd_reproduce::ReproduceArgs),
    /// Run an NSGA-II preset on a standard test problem and write the final objectives as CSV.
    Optimize(cmd_optimize::OptimizeArgs),
    /// Evolve target signals with NSGA-II in one process (embedded coordinator and workers).
    Evolve(cmd_evolve::EvolveArgs),
    /// Attractor studies of a trained system (persistence, faces, basin, switch), embedded or
    /// on a coordinator.
    Study(cmd_study::StudyArgs),
    /// Submit a run spec to a coordinator.
    Submit(cmd_client::SubmitArgs),
    /// Follow a run on a coordinator: a progress bar per generation, best/mean and hypervolume.
    Watch(cmd_client::RunArgs),
    /// List the runs on a coordinator.
    Runs(cmd_client::RunsArgs),
    /// Show a run's state and Pareto front.
    Show(cmd_client::ShowArgs),
    /// Cancel a run.
    Cancel(cmd_client::RunArgs),
    /// Delete an ended run and everything the coordinator stored of it.
    Delete(cmd_client::RunArgs),
    /// Write a run's front, population and every evaluation as CSV and JSON.
    Export(cmd_client::ExportArgs),
    /// Ask a coordinator's grpc.health.v1 service whether it is serving (exit 0 if so).
    Health(cmd_client::HealthArgs),
}

fn main() -> std::process::ExitCode {
    cli_error::finish(run(Cli::parse()))
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate(args) => cmd_simulate::run(args),
        Command::Reproduce(args) => cmd_reproduce::run(args),
        Command::Optimize(args) => cmd_optimize::run(args),
        Command::Evolve(args) => cmd_evolve::run(args),
        Command::Study(args) => cmd_study::run(args),
        Command::Submit(args) => cmd_client::run_submit(args),
        Command::Watch(args) => cmd_client::run_watch(args),
        Command::Runs(args) => cmd_client::run_runs(args),
        Command::Show(args) => cmd_client::run_show(args),
        Command::Cancel(args) => cmd_client::run_cancel(args),
        Command::Delete(args) => cmd_client::run_delete(args),
        Command::Export(args) => cmd_client::run_export(args),
        Command::Health(args) => cmd_client::run_health(args),
    }
}
