//! The `mfprc` command line: its subcommands and where each is run.

use clap::{Parser, Subcommand};

use crate::{
    cli_error, cmd_client, cmd_evolve, cmd_optimize, cmd_reproduce, cmd_simulate, cmd_structure,
    cmd_study,
};

/// Multifunctional physical reservoir computing on a simulated six-bar tensegrity robot.
#[derive(Debug, Parser)]
#[command(
    name = "mfprc",
    version,
    about = "Multifunctional physical reservoir computing on a simulated tensegrity robot: simulate, reproduce, evolve, study, and the cluster client commands"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Drive the robot open-loop with a Lissajous signal and write a CSV of the run.
    Simulate(cmd_simulate::SimulateArgs),
    /// Run the whole MF-PRC procedure (training and both closed loops) on the paper's phenotype
    /// (its Table 1), a phenotype file or an evolved candidate, and write a results folder.
    Reproduce(cmd_reproduce::ReproduceArgs),
    /// Run an NSGA-II preset on a standard test problem and write the final objectives as CSV.
    Optimize(cmd_optimize::OptimizeArgs),
    /// Evolve target signals with NSGA-II in one process (embedded coordinator and workers).
    Evolve(cmd_evolve::EvolveArgs),
    /// Attractor and body-parameter studies of a trained system (persistence, faces, basin,
    /// switch, stiffness, bifurcation, region, touch, spectra, sweep, stability), embedded or
    /// on a coordinator.
    Study(Box<cmd_study::StudyArgs>),
    /// Check a robot file's [structure] (any tensegrity), find its stable prestressed form and
    /// draw it (bodies other than the six-bar are not simulated yet).
    Structure(cmd_structure::StructureArgs),
    /// Submit a run spec to a coordinator.
    Submit(cmd_client::SubmitArgs),
    /// Follow a run on a coordinator: a progress bar per generation, best/mean and hypervolume.
    Watch(cmd_client::WatchArgs),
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

/// Parses the command line and runs the command; the process's exit code.
pub fn main() -> std::process::ExitCode {
    cli_error::finish(run(Cli::parse()))
}

/// Runs a parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate(args) => cmd_simulate::run(args),
        Command::Reproduce(args) => cmd_reproduce::run(args),
        Command::Optimize(args) => cmd_optimize::run(args),
        Command::Evolve(args) => cmd_evolve::run(args),
        Command::Study(args) => cmd_study::run(*args),
        Command::Structure(args) => cmd_structure::run(args),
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
