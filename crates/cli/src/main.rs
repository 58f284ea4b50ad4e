//! `smectite`: every user-facing command. Each subcommand lives in its own
//! module; this file only parses the command line and dispatches.

use clap::{Parser, Subcommand};

mod backup;
mod calibrate;
mod campaign;
mod chemistry;
mod compare;
mod discover;
mod logging;
mod report;
mod serve;
mod simulate;
mod slurm;
mod worker;

/// Calibrate DEM models of active clays against compression data.
#[derive(Parser)]
#[command(name = "smectite", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Copy a coordinator's database to a new file, while it runs.
    Backup(backup::BackupArgs),
    /// Run a calibration campaign on this machine, to its end, with its report.
    Calibrate(calibrate::CalibrateArgs),
    /// Submit and follow campaigns on a running coordinator.
    Campaign(campaign::CampaignArgs),
    /// Compare run folders' uniaxial stages with measured (σ_v, e) points, as simulated and rescaled.
    Compare(compare::CompareArgs),
    /// Find whether the calibrated base model misses an effect, and which candidate explains it.
    Discover(discover::DiscoverArgs),
    /// Regenerate a campaign folder's posterior tables and plots from its database.
    Report(report::ReportArgs),
    /// Run the coordinator: REST API, job queue and campaign scheduler.
    Serve(serve::ServeArgs),
    /// Run one oedometric DEM simulation and write its curve.
    Simulate(simulate::SimulateArgs),
    /// Start workers through Slurm job arrays.
    Slurm(slurm::SlurmArgs),
    /// Lease jobs from a coordinator, run them, post the curves.
    Worker(worker::WorkerArgs),
}

/// Restores the default SIGPIPE action, so that a command whose output is
/// piped into `head` ends quietly when the reader stops (Rust ignores
/// SIGPIPE, and printing then panics). Only for the commands that print
/// tables: the daemons keep ignoring it.
fn quiet_on_closed_pipe() {
    // SAFETY: signal(2) with SIG_DFL installs no handler; no Rust code runs in it.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if matches!(
        cli.command,
        Command::Campaign(_) | Command::Compare(_) | Command::Report(_)
    ) {
        quiet_on_closed_pipe();
    }
    match cli.command {
        Command::Backup(args) => backup::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Campaign(args) => campaign::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Discover(args) => discover::run(args),
        Command::Report(args) => report::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Slurm(args) => slurm::run(args),
        Command::Worker(args) => worker::run(args),
    }
}
