//! `smectite calibrate [FILE] [--out DIR]`: the whole campaign on this
//! machine. An embedded coordinator on `DIR/campaign.db` and local workers
//! run the campaign to its end, then `DIR/posterior.{csv,md}` and
//! `DIR/plots/` are written. Interrupted and run again on the same folder,
//! it continues from the database. With `--extend`, a file whose only
//! change is a higher iteration limit extends the stored campaign.

mod embedded;

use crate::campaign::changes::{changes, only_more_iterations};
use crate::campaign::{CampaignFile, Client, progress, status_line};
use anyhow::{Context, bail};
use clap::Args;
use smectite_api::{CampaignStatus, CampaignView, ModelSpec};
use std::path::{Path, PathBuf};

pub use embedded::Embedded;

/// The database file inside an output folder.
pub const DATABASE: &str = "campaign.db";
/// The embedded coordinator's user token, for the dashboard's sign-in
/// (owner-only; a new token each run).
pub const USER_TOKEN_FILE: &str = "user-token";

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
    /// Accept a file whose only change from the stored campaign is a higher
    /// filter.max_iterations, and run the campaign up to that limit.
    #[arg(long)]
    extend: bool,
}

/// The stored campaign a run continues, and the iteration count it runs to
/// when the file raised the limit (`--extend`).
struct Continue {
    view: CampaignView,
    extend_to: Option<u64>,
}

/// Continues stored campaign `c`: a cancelled one is resumed.
async fn resume(client: &Client, c: &CampaignView, dir: &Path) -> anyhow::Result<CampaignView> {
    eprintln!(
        "resuming from {}: {}",
        dir.join(DATABASE).display(),
        status_line(c)
    );
    Ok(match c.status {
        CampaignStatus::Cancelled => client.resume(c.id).await?,
        _ => c.clone(),
    })
}

/// The campaign in `client`'s database that `spec` is, submitting it if the
/// database has none; refuses a database holding another campaign, naming
/// what differs.
async fn find_or_submit(
    client: &Client,
    campaign: &CampaignFile,
    dir: &Path,
    extend: bool,
) -> anyhow::Result<Continue> {
    let existing = client.campaigns().await?;
    if let Some(c) = existing.iter().find(|c| c.spec == campaign.spec) {
        return Ok(Continue {
            view: resume(client, c, dir).await?,
            extend_to: None,
        });
    }
    let Some(other) = existing.first() else {
        let view = client.submit(&campaign.spec).await?;
        eprintln!("submitted: {}", status_line(&view));
        return Ok(Continue {
            view,
            extend_to: None,
        });
    };
    let found = changes(&other.spec, &campaign.spec);
    let grown = only_more_iterations(&found);
    if let (true, Some((_, limit))) = (extend, grown) {
        return Ok(Continue {
            view: resume(client, other, dir).await?,
            extend_to: Some(limit),
        });
    }
    let listed: Vec<String> = found.iter().map(|c| format!("  {c}")).collect();
    let advice = match grown {
        Some((old, new)) => format!(
            "only the iteration limit grew ({old} → {new}): add --extend to run campaign {} up to {new} iterations, \
             or choose another --out folder for a new campaign",
            other.id
        ),
        None => "choose another --out folder to run it as a new campaign".to_string(),
    };
    bail!(
        "{} holds campaign {} `{}`, submitted from a different campaign file:\n{}\n{advice}",
        dir.join(DATABASE).display(),
        other.id,
        other.name,
        listed.join("\n")
    )
}

/// Extends a stopped campaign up to `limit` iterations in all, if it has
/// fewer; returns its view (running again when extended).
async fn extend_to(
    client: &Client,
    view: CampaignView,
    limit: u64,
) -> anyhow::Result<CampaignView> {
    if !matches!(
        view.status,
        CampaignStatus::Finished | CampaignStatus::Converged
    ) {
        return Ok(view);
    }
    let ran = client.iterations(view.id).await?.len() as u64;
    match u32::try_from(limit.saturating_sub(ran))? {
        0 => Ok(view),
        more => {
            eprintln!("extending campaign {} by {more} iteration(s)", view.id);
            client.extend(view.id, more).await
        }
    }
}

/// Writes `text` to `path`, readable by its owner only.
fn write_owner_only(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
    let context = || format!("writing {}", path.display());
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(path)
        .with_context(context)?;
    // An existing file keeps its mode through open: narrow it too.
    f.set_permissions(std::fs::Permissions::from_mode(0o600))
        .with_context(context)?;
    f.write_all(text.as_bytes()).with_context(context)
}

/// Resolves on Ctrl-C (never, if the handler cannot be installed).
async fn interrupted() {
    if tokio::signal::ctrl_c().await.is_err() {
        std::future::pending::<()>().await;
    }
}

/// Runs campaign `view` to its end with local workers (and, when asked,
/// extends it and runs on); `None` when interrupted.
async fn run_to_end(
    client: &Client,
    embedded: &mut Embedded,
    campaign: &CampaignFile,
    workers: usize,
    start: Continue,
) -> anyhow::Result<Option<CampaignView>> {
    let mut view = start.view;
    let mut started = false;
    loop {
        if let Some(limit) = start.extend_to {
            view = extend_to(client, view, limit).await?;
        }
        if view.status != CampaignStatus::Running {
            return Ok(Some(view));
        }
        if !started {
            // The file's own program: its author is the one running it here.
            let program = match &campaign.spec.model {
                ModelSpec::Command { program, .. } => Some(program.as_str()),
                _ => None,
            };
            embedded.start_workers(workers, campaign.local.threads_per_job, program);
            eprintln!(
                "{workers} local job(s) at once, {} thread(s) each; Ctrl-C stops, the same command resumes",
                campaign.local.threads_per_job
            );
            started = true;
        }
        view = tokio::select! {
            v = progress::follow(client, view.id) => v?,
            _ = interrupted() => return Ok(None),
        };
    }
}

async fn calibrate(
    campaign: CampaignFile,
    dir: PathBuf,
    workers: usize,
    extend: bool,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("creating the output folder {}", dir.display()))?;
    let mut embedded = Embedded::start(&dir.join(DATABASE)).await?;
    let token_file = dir.join(USER_TOKEN_FILE);
    write_owner_only(&token_file, &embedded.user_token)?;
    eprintln!(
        "dashboard: {}/ (sign in with the token in {})",
        embedded.url,
        token_file.display()
    );
    let client = Client::new(&embedded.url, &embedded.user_token, None)?;
    let start = find_or_submit(&client, &campaign, &dir, extend).await?;
    let finished = run_to_end(&client, &mut embedded, &campaign, workers, start).await?;
    let Some(view) = finished else {
        embedded.shutdown().await?;
        bail!(
            "interrupted; run the same command again to continue from {}",
            dir.join(DATABASE).display()
        );
    };
    embedded.shutdown().await?;
    eprintln!("{}", status_line(&view));
    crate::report::print(&crate::report::write(&dir.join(DATABASE), &dir, Some(view.id)).await?);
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
    runtime.block_on(calibrate(campaign, dir, workers, args.extend))
}
