//! `smectite backup`: a consistent copy of a coordinator's database, taken
//! through a read-only connection of its own, so the coordinator can keep
//! running (SQLite's `VACUUM INTO`).

use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `smectite backup`.
#[derive(Args, Debug)]
pub struct BackupArgs {
    /// The coordinator's SQLite database.
    #[arg(long)]
    db: PathBuf,
    /// The copy to write (must not exist yet).
    #[arg(long)]
    out: PathBuf,
}

/// Writes the copy and says where.
pub fn run(args: BackupArgs) -> anyhow::Result<()> {
    if !args.db.is_file() {
        anyhow::bail!("--db {}: no such database file", args.db.display());
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    runtime
        .block_on(smectite_store::backup(&args.db, &args.out))
        .with_context(|| format!("backing up {} to {}", args.db.display(), args.out.display()))?;
    println!("backed up {} to {}", args.db.display(), args.out.display());
    Ok(())
}
