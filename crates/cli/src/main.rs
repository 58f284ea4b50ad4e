//! `smectite`: every user-facing command. Each subcommand lives in its own
//! module; this file only parses the command line and dispatches.

use clap::{Parser, Subcommand};

mod slurm;

/// Calibrate DEM models of active clays against compression data.
#[derive(Parser)]
#[command(name = "smectite", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Start workers through Slurm job arrays.
    Slurm(slurm::SlurmArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Slurm(args) => slurm::run(args),
    }
}
