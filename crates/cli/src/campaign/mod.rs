//! `smectite campaign submit|list|status|watch|posterior|cancel|resume|extend|export`:
//! campaigns on a running coordinator. The user-scope token comes from
//! SMECTITE_USER_TOKEN.

pub mod changes;
pub mod client;
pub mod export;
pub mod file;
pub mod progress;
mod target_file;

use anyhow::{Context, bail};
use clap::{Args, Subcommand, ValueEnum};
use smectite_api::{CampaignStatus, CampaignView, PosteriorView};
use std::path::{Path, PathBuf};

pub use client::Client;
pub use file::CampaignFile;

/// Options of `smectite campaign`.
#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// Coordinator base URL, e.g. http://login2:8080.
    #[arg(
        long,
        global = true,
        env = "SMECTITE_COORDINATOR",
        hide_env_values = true
    )]
    coordinator: Option<String>,
    /// User-scope token (prefer the environment variable: argv is visible in ps).
    #[arg(
        long,
        global = true,
        env = "SMECTITE_USER_TOKEN",
        hide_env_values = true
    )]
    token: Option<String>,
    /// PEM file of the CA that signed an HTTPS coordinator's certificate
    /// (trusted beside the system's roots).
    #[arg(long, global = true, env = "SMECTITE_CA_CERT", hide_env_values = true)]
    ca_cert: Option<PathBuf>,
    #[command(subcommand)]
    action: Action,
}

#[derive(Debug, Subcommand)]
enum Action {
    /// Submit the campaign of a TOML file; prints its id. A campaign already
    /// submitted from the same file is not submitted again: its id is printed.
    Submit {
        /// The campaign file (see config/README.md).
        file: PathBuf,
        /// Submit a second copy even when the same campaign exists.
        #[arg(long)]
        again: bool,
    },
    /// List the coordinator's campaigns: id, status, iteration, jobs, name.
    List,
    /// Show where a campaign stands.
    Status {
        /// The campaign id.
        id: i64,
    },
    /// Follow a campaign until it stops, then print its posterior.
    Watch {
        /// The campaign id.
        id: i64,
    },
    /// Print a campaign's latest posterior as a table.
    Posterior {
        /// The campaign id.
        id: i64,
    },
    /// Stop handing out a campaign's jobs (leased ones go back to the queue).
    Cancel {
        /// The campaign id.
        id: i64,
    },
    /// Continue a cancelled campaign where it stopped.
    Resume {
        /// The campaign id.
        id: i64,
    },
    /// Add iterations to a finished or converged campaign.
    Extend {
        /// The campaign id.
        id: i64,
        /// Iterations to add.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        iterations: u32,
    },
    /// Every sample as one table (iteration, index, job, status, worker,
    /// attempts, weight, misfit, parameters), with the curves beside it.
    Export {
        /// The campaign id.
        id: i64,
        /// Table format.
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
        /// Folder for samples.csv and curves.csv (or samples.json with each
        /// curve inline); without it the table goes to standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// The format of `campaign export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// Comma-separated values with a header line.
    Csv,
    /// A JSON array of objects.
    Json,
}

/// One line per campaign state: status, iteration, jobs, ETA.
pub fn status_line(c: &CampaignView) -> String {
    let j = &c.jobs;
    let eta = c
        .eta_s
        .map_or(String::new(), |s| format!(", ETA {}", format_seconds(s)));
    let reason = c
        .stop_reason
        .as_deref()
        .map_or(String::new(), |r| format!(" ({r})"));
    format!(
        "campaign {} `{}`: {}{reason}, iteration {}: {} done, {} running, {} queued, {} failed{eta}",
        c.id,
        c.name,
        c.status.as_str(),
        c.iteration,
        j.done,
        j.leased,
        j.queued,
        j.failed
    )
}

/// The campaigns as an aligned table, one line each.
pub fn list_text(campaigns: &[CampaignView]) -> String {
    let mut out = format!(
        "{:>4}  {:<10} {:>9} {:>11} {:>6}  name\n",
        "id", "status", "iteration", "done/total", "failed"
    );
    for c in campaigns {
        let t = &c.jobs_total;
        out += &format!(
            "{:>4}  {:<10} {:>9} {:>11} {:>6}  {}\n",
            c.id,
            c.status.as_str(),
            c.iteration,
            format!("{}/{}", t.done, t.queued + t.leased + t.done + t.failed),
            t.failed,
            c.name
        );
    }
    out
}

/// Seconds as `1h02m`, `3m05s` or `12s`.
pub fn format_seconds(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    match (s / 3600, (s % 3600) / 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, m, sec) => format!("{m}m{sec:02}s"),
        (h, m, _) => format!("{h}h{m:02}m"),
    }
}

/// A posterior as aligned text: mean, std, 95 % interval, most probable.
pub fn posterior_text(p: &PosteriorView) -> String {
    let mut out = format!(
        "posterior after iteration {} (ESS {:.1}{}, σ = {:.3e}{})\n",
        p.iteration,
        p.ess,
        if p.low_ess {
            format!(": LOW, below {:.1}; moments not trustworthy", p.min_ess)
        } else {
            String::new()
        },
        p.sigma,
        p.log_evidence
            .zip(p.log_evidence_se)
            .map_or(String::new(), |(l, s)| format!(", ln Z = {l:.3} ± {s:.3}"))
    );
    out += &format!(
        "  {:<10} {:>11} {:>11} {:>25} {:>13}\n",
        "parameter", "mean", "std", "95% interval", "most probable"
    );
    for (i, name) in p.names.iter().enumerate() {
        let [lo, hi] = p.credible_intervals[i];
        out += &format!(
            "  {:<10} {:>11.4e} {:>11.4e} {:>25} {:>13.4e}\n",
            name,
            p.mean[i],
            p.std[i],
            format!("[{lo:.4e}, {hi:.4e}]"),
            p.most_probable[i]
        );
    }
    for pm in &p.modes {
        let modes: Vec<String> = pm
            .modes
            .iter()
            .map(|m| format!("{:.2} at {:.4e} ± {:.4e}", m.mass, m.mean, m.std))
            .collect();
        out += &format!("  modes of {}: {}\n", pm.name, modes.join("; "));
    }
    out
}

/// Runs `smectite campaign`.
pub fn run(args: CampaignArgs) -> anyhow::Result<()> {
    let base = args
        .coordinator
        .context("--coordinator: expected the coordinator's URL (or set SMECTITE_COORDINATOR)")?;
    let token = args
        .token
        .context("no user token: set SMECTITE_USER_TOKEN (or pass --token)")?;
    let client = Client::new(&base, &token, args.ca_cert.as_deref())?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    runtime.block_on(async {
        match args.action {
            Action::Submit { file, again } => submit(&client, &file, again).await?,
            Action::List => print!("{}", list_text(&client.campaigns().await?)),
            Action::Status { id } => println!("{}", status_line(&client.campaign(id).await?)),
            Action::Watch { id } => watch(&client, id).await?,
            Action::Posterior { id } => print!("{}", posterior_text(&client.posterior(id).await?)),
            Action::Cancel { id } => println!("{}", status_line(&client.cancel(id).await?)),
            Action::Resume { id } => println!("{}", status_line(&client.resume(id).await?)),
            Action::Extend { id, iterations } => {
                println!("{}", status_line(&client.extend(id, iterations).await?))
            }
            Action::Export { id, format, out } => {
                export_campaign(&client, id, format, out.as_deref()).await?
            }
        }
        Ok(())
    })
}

/// Submits `file` unless the coordinator holds the same campaign already.
async fn submit(client: &Client, file: &Path, again: bool) -> anyhow::Result<()> {
    let campaign = CampaignFile::load(Some(file))?;
    if !again {
        let existing = client.campaigns().await?;
        if let Some(same) = existing.iter().find(|c| c.spec == campaign.spec) {
            println!("{}", same.id);
            eprintln!(
                "{} was submitted already, as campaign {}; not submitted again (--again submits a copy)\n{}",
                file.display(),
                same.id,
                status_line(same)
            );
            return Ok(());
        }
    }
    let view = client.submit(&campaign.spec).await?;
    println!("{}", view.id);
    eprintln!("{}", status_line(&view));
    Ok(())
}

/// Follows campaign `id` to its end; a failed campaign is an error.
async fn watch(client: &Client, id: i64) -> anyhow::Result<()> {
    let view = progress::follow(client, id).await?;
    println!("{}", status_line(&view));
    if view.status == CampaignStatus::Failed {
        bail!(
            "campaign {id} failed: {}",
            view.stop_reason.as_deref().unwrap_or("no reason given")
        );
    }
    // A campaign cancelled before its first iteration closed has no posterior.
    if client
        .iterations(id)
        .await?
        .iter()
        .any(|i| i.posterior.is_some())
    {
        print!("{}", posterior_text(&client.posterior(id).await?));
    }
    Ok(())
}

/// Writes campaign `id`'s samples table (and curves) to `out`, or the table
/// to standard output.
async fn export_campaign(
    client: &Client,
    id: i64,
    format: Format,
    out: Option<&Path>,
) -> anyhow::Result<()> {
    let campaign = client.campaign(id).await?;
    let rows = export::rows(client, &campaign, out.is_some()).await?;
    let parameters = export::parameter_columns(&campaign);
    let Some(dir) = out else {
        match format {
            Format::Csv => print!("{}", export::samples_csv(&rows, &parameters)?),
            Format::Json => println!("{}", serde_json::to_string_pretty(&rows)?),
        }
        return Ok(());
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = Vec::new();
    if format == Format::Json {
        files.push((
            dir.join("samples.json"),
            serde_json::to_string_pretty(&rows)?,
        ));
    } else {
        let curves: Vec<(i64, &smectite_api::Curve)> = rows
            .iter()
            .filter_map(|r| Some((r.job_id, r.curve.as_ref()?)))
            .collect();
        files.push((
            dir.join("samples.csv"),
            export::samples_csv(&rows, &parameters)?,
        ));
        files.push((dir.join("curves.csv"), export::curves_csv(&curves)?));
    }
    for (path, text) in files {
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::format_seconds;

    #[test]
    fn durations_read_naturally() {
        assert_eq!(format_seconds(12.4), "12s");
        assert_eq!(format_seconds(185.0), "3m05s");
        assert_eq!(format_seconds(3720.0), "1h02m");
    }
}
