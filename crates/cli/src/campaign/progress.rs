//! Terminal progress of a campaign: one bar per iteration (jobs done,
//! running, queued, ETA), and the ESS and posterior as each iteration closes.

use super::{Client, format_seconds, posterior_text, status_line};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use smectite_api::{CampaignStatus, CampaignView};
use std::time::Duration;

/// How often the campaign is polled.
const POLL: Duration = Duration::from_millis(500);

/// Follows campaign `id` until it stops; returns its final view.
pub async fn follow(client: &Client, id: i64) -> anyhow::Result<CampaignView> {
    let bars = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "iteration {prefix:>2} [{bar:30}] {pos}/{len} done, {msg} ETA {eta}",
    )
    .expect("a valid template")
    .progress_chars("=> ");
    let mut current: Option<(i64, ProgressBar)> = None;
    let mut last_state = None;
    let mut reported = client
        .iterations(id)
        .await?
        .iter()
        .filter(|i| i.posterior.is_some())
        .count();
    loop {
        let view = client.campaign(id).await?;
        if current.as_ref().is_none_or(|(n, _)| *n != view.iteration) {
            if let Some((_, bar)) = current.take() {
                // An iteration closes only once all its jobs have ended.
                bar.set_position(bar.length().unwrap_or(0));
                bar.finish();
            }
            let bar = bars.add(
                ProgressBar::new(0)
                    .with_style(style.clone())
                    .with_prefix(view.iteration.to_string()),
            );
            current = Some((view.iteration, bar));
        }
        if let Some((_, bar)) = &current {
            let j = &view.jobs;
            bar.set_length((j.queued + j.leased + j.done + j.failed) as u64);
            bar.set_position((j.done + j.failed) as u64);
            let failed = if j.failed > 0 {
                format!(", {} failed", j.failed)
            } else {
                String::new()
            };
            let total_eta = view.eta_s.map_or(String::new(), |s| {
                format!(" (campaign {})", format_seconds(s))
            });
            bar.set_message(format!(
                "{} running, {} queued{failed}{total_eta},",
                j.leased, j.queued
            ));
        }
        // Without a terminal the bars are hidden: plain lines say it instead.
        let say = |text: &str| bars.suspend(|| eprintln!("{text}"));
        let state = (view.iteration, view.jobs.done + view.jobs.failed);
        if bars.is_hidden() && last_state != Some(state) {
            say(&status_line(&view));
            last_state = Some(state);
        }
        let iterations = client.iterations(id).await?;
        for it in iterations
            .iter()
            .filter_map(|i| i.posterior.as_ref())
            .skip(reported)
        {
            say(posterior_text(it).trim_end());
            reported += 1;
        }
        if view.status != CampaignStatus::Running {
            if let Some((_, bar)) = current.take() {
                bar.finish();
            }
            return Ok(view);
        }
        tokio::time::sleep(POLL).await;
    }
}
