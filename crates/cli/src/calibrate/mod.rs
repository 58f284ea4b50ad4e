//! `smectite calibrate [FILE] [--out DIR]`: the whole campaign on this
//! machine. An embedded coordinator on `DIR/campaign.db` and local workers
//! run the campaign to its end, then `DIR/posterior.{csv,md}` and
//! `DIR/plots/` are written. Interrupted and run again on the same folder,
//! it continues from the database.

mod embedded;
mod progress;

use crate::campaign::{CampaignFile, Client, status_line};
use anyhow::{Context, bail};
use clap::Args;
use smectite_api::{CampaignStatus, CampaignView, ModelSpec};
use std::path::{Path, PathBuf};

pub use embedded::Embedded;

/// The database file inside an output folder.
pub const DATABASE: &str = "campaign.db";

/// Options of `smectite calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The campaign file [default: config/febex-water.toml, embedded].
    file: Option<PathBuf>,
    /// Output folder [default: runs/<campaign name>]; an existing one is resumed.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Jobs run at once [default: the file's local.workers, else one per core].
    #[arg(long)]
    workers: Option<usize>,
}

/// The campaign in `client`'s database that `spec` is, submitting it if the
/// database has none; refuses a database holding another campaign.
async fn find_or_submit(
    client: &Client,
    campaign: &CampaignFile,
    dir: &Path,
) -> anyhow::Result<CampaignView> {
    let existing = client.campaigns().await?;
    if let Some(c) = existing.iter().find(|c| c.spec == campaign.spec) {
        eprintln!(
            "resuming from {}: {}",
            dir.join(DATABASE).display(),
            status_line(c)
        );
        return Ok(match c.status {
            CampaignStatus::Cancelled => client.resume(c.id).await?,
            _ => c.clone(),
        });
    }
    if let Some(other) = existing.first() {
        bail!(
            "{} holds campaign {} `{}`, submitted from another campaign file; choose another --out folder",
            dir.join(DATABASE).display(),
            other.id,
            other.name
        );
    }
    let view = client.submit(&campaign.spec).await?;
    eprintln!("submitted: {}", status_line(&view));
    Ok(view)
}

/// Resolves on Ctrl-C (never, if the handler cannot be installed).
async fn interrupted() {
    if tokio::signal::ctrl_c().await.is_err() {
        std::future::pending::<()>().await;
    }
}

async fn calibrate(campaign: CampaignFile, dir: PathBuf, workers: usize) -> anyhow::Result<()> {
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("creating the output folder {}", dir.display()))?;
    let mut embedded = Embedded::start(&dir.join(DATABASE)).await?;
    let client = Client::new(&embedded.url, &embedded.user_token)?;
    let view = find_or_submit(&client, &campaign, &dir).await?;
    let finished = if view.status == CampaignStatus::Running {
        let program = match &campaign.spec.model {
            ModelSpec::Command { program, .. } => Some(program.as_str()),
            _ => None,
        };
        embedded.start_workers(workers, campaign.local.threads_per_job, program);
        eprintln!(
            "{workers} local job(s) at once, {} thread(s) each; Ctrl-C stops, the same command resumes",
            campaign.local.threads_per_job
        );
        tokio::select! {
            v = progress::follow(&client, view.id) => Some(v?),
            _ = interrupted() => None,
        }
    } else {
        Some(view)
    };
    let Some(view) = finished else {
        embedded.shutdown().await?;
        bail!(
            "interrupted; run the same command again to continue from {}",
            dir.join(DATABASE).display()
        );
    };
    embedded.shutdown().await?;
    eprintln!("{}", status_line(&view));
    crate::report::print(&crate::report::write(&dir, Some(view.id)).await?);
    Ok(())
}

/// Runs `smectite calibrate`.
pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let campaign = CampaignFile::load(args.file.as_deref())?;
    let dir = args
        .out
        .unwrap_or_else(|| Path::new("runs").join(&campaign.spec.name));
    let threads = campaign.local.threads_per_job;
    let workers = args
        .workers
        .or(campaign.local.workers)
        .unwrap_or_else(|| (smectite_worker::available_cores() / threads).max(1));
    if workers == 0 {
        bail!("--workers 0: expected at least 1");
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    runtime.block_on(calibrate(campaign, dir, workers))
}
