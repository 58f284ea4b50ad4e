//! `smectite discover FILE --coordinator URL`: the file submitted as a discovery (the
//! coordinator checks it as this command does and its workers run the jobs), followed
//! stage by stage until its report, which is written into the output folder as the
//! in-process command writes it.

use super::file::DiscoverFile;
use crate::campaign::Client;
use anyhow::{Context, bail};
use smectite_api::{DiscoveryStatus, DiscoveryView};
use smectite_discover::DiscoveryReport;
use std::path::Path;
use std::time::{Duration, Instant};

/// How often the discovery's status is read.
const POLL: Duration = Duration::from_millis(500);

/// Submits `file` to the coordinator at `url`, waits for the report, writes it to `dir`.
pub fn run(
    file: &DiscoverFile,
    url: &str,
    token: Option<&str>,
    dir: &Path,
    started: Instant,
) -> anyhow::Result<()> {
    let token = token.context("no user token: set SMECTITE_USER_TOKEN (or pass --token)")?;
    let client = Client::new(url, token, None)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    let report = runtime.block_on(async {
        let view = client.submit_discovery(&file.request).await?;
        eprintln!(
            "discovery {} on {url}: up to {} runs",
            view.id, view.runs_most
        );
        let mut stage = None;
        let view = loop {
            let v = client.discovery(view.id).await?;
            if v.stage != stage {
                stage.clone_from(&v.stage);
                eprintln!(
                    "{}: {}",
                    v.stage.as_deref().unwrap_or("queued"),
                    runs_line(&v)
                );
            }
            match v.status {
                DiscoveryStatus::Running => tokio::time::sleep(POLL).await,
                DiscoveryStatus::Done => break v,
                DiscoveryStatus::Cancelled => bail!("discovery {} was cancelled", v.id),
                DiscoveryStatus::Failed => bail!(
                    "discovery {} failed: {}",
                    v.id,
                    v.error.as_deref().unwrap_or("no reason given")
                ),
            }
        };
        eprintln!("done: {}", runs_line(&view));
        let r = client.discovery_report(view.id).await?;
        serde_json::from_value::<DiscoveryReport>(r.report)
            .context("the coordinator's report is not a discovery report")
    })?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating the output folder {}", dir.display()))?;
    super::write(&report, file, dir)?;
    println!("{}", super::summary(&report));
    eprintln!(
        "wall time {:.1} s; report in {}",
        started.elapsed().as_secs_f64(),
        dir.join("report.md").display()
    );
    Ok(())
}

/// Runs done of asked for, per model.
fn runs_line(v: &DiscoveryView) -> String {
    let parts: Vec<String> = v
        .runs
        .iter()
        .map(|r| format!("{} {}/{}", r.model, r.done, r.planned))
        .collect();
    format!("runs {} (of at most {})", parts.join(", "), v.runs_most)
}
