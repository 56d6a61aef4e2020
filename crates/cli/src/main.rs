//! The `mfprc` command: a thin shell over the domain crates (argument parsing, files, progress).

mod cmd_optimize;
mod cmd_reproduce;
mod cmd_simulate;
mod plots;
mod robot_file;

use clap::{Parser, Subcommand};

/// Multifunctional physical reservoir computing on a simulated six-bar tensegrity robot.
#[derive(Debug, Parser)]
#[command(name = "mfprc", version, about)]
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
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Simulate(args) => cmd_simulate::run(args),
        Command::Reproduce(args) => cmd_reproduce::run(args),
        Command::Optimize(args) => cmd_optimize::run(args),
    }
}
