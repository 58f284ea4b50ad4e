//! `smectite`: every user-facing command.

use clap::Parser;

/// Calibrate DEM models of active clays against compression data.
#[derive(Parser)]
#[command(name = "smectite", version, about)]
struct Cli {}

fn main() -> anyhow::Result<()> {
    let _cli = Cli::parse();
    Ok(())
}
