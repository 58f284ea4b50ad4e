//! `smectite campaign submit|status|posterior`: a campaign file against a
//! running coordinator. The user-scope token comes from SMECTITE_USER_TOKEN.

pub mod client;
pub mod file;

use anyhow::Context;
use clap::{Args, Subcommand};
use smectite_api::{CampaignView, PosteriorView};
use std::path::PathBuf;

pub use client::Client;
pub use file::CampaignFile;

/// Options of `smectite campaign`.
#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// Coordinator base URL, e.g. http://login2:8080.
    #[arg(long, global = true, env = "SMECTITE_COORDINATOR")]
    coordinator: Option<String>,
    /// User-scope token (prefer the environment variable: argv is visible in ps).
    #[arg(
        long,
        global = true,
        env = "SMECTITE_USER_TOKEN",
        hide_env_values = true
    )]
    token: Option<String>,
    #[command(subcommand)]
    action: Action,
}

#[derive(Debug, Subcommand)]
enum Action {
    /// Submit the campaign of a TOML file; prints its id.
    Submit {
        /// The campaign file (see config/README.md).
        file: PathBuf,
    },
    /// Show where a campaign stands.
    Status {
        /// The campaign id.
        id: i64,
    },
    /// Print a campaign's latest posterior as a table.
    Posterior {
        /// The campaign id.
        id: i64,
    },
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
    let client = Client::new(&base, &token)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    runtime.block_on(async {
        match args.action {
            Action::Submit { file } => {
                let campaign = CampaignFile::load(Some(&file))?;
                let view = client.submit(&campaign.spec).await?;
                println!("{}", view.id);
                eprintln!("{}", status_line(&view));
            }
            Action::Status { id } => println!("{}", status_line(&client.campaign(id).await?)),
            Action::Posterior { id } => print!("{}", posterior_text(&client.posterior(id).await?)),
        }
        Ok(())
    })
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
