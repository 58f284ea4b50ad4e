//! `smectite report PATH`: every output of a campaign regenerated from its
//! database alone: `posterior.csv`, `posterior.md` and `plots/`. PATH is a
//! campaign folder (holding campaign.db) or a coordinator's database file.

pub(crate) mod axis;
pub(crate) mod legend;
pub mod load;
pub mod plots;
pub mod summary;

use crate::calibrate::DATABASE;
use anyhow::{Context, bail};
use axis::CurveAxes;
use clap::Args;
use load::CampaignData;
use smectite_store::Store;
use std::path::{Path, PathBuf};
use summary::Summary;

/// Options of `smectite report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A campaign folder (holding campaign.db) or a database file (`smectite serve --db`).
    path: PathBuf,
    /// The campaign, when the database holds several (the error lists them).
    #[arg(long)]
    campaign: Option<i64>,
    /// Where the outputs go [default: the campaign folder, or the database file's folder].
    #[arg(long)]
    out: Option<PathBuf>,
}

/// What a report wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The final posterior, once an iteration has closed.
    pub summary: Option<Summary>,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// The axes of the campaign's curves (the error table's columns).
    pub(crate) axes: CurveAxes,
    /// With several targets: each one's name and most probable run.
    pub targets: Vec<(String, Summary)>,
}

fn markdown(
    data: &CampaignData,
    summary: &Summary,
    targets: &[(String, Summary)],
    figures: &[PathBuf],
    dir: &Path,
) -> String {
    let c = &data.campaign;
    let mut md = format!("# Campaign {} `{}`\n\n", c.id, c.spec.name);
    md += &format!(
        "Status: **{}**{}; {} iteration(s).\n\n",
        c.status.as_str(),
        c.stop_reason
            .as_deref()
            .map_or(String::new(), |r| format!(" ({r})")),
        data.iterations.len()
    );
    md += "| iteration | done | failed | wall time (s) | ESS | ln Z |\n|---|---|---|---|---|---|\n";
    for it in &data.iterations {
        let r = &it.row;
        let wall = r
            .finished_at
            .map_or("–".into(), |f| format!("{:.0}", f - r.started_at));
        let ess = it.posterior.as_ref().map_or("–".into(), |p| {
            format!("{:.1}{}", p.ess, if p.low_ess { " (low)" } else { "" })
        });
        let lz = it
            .posterior
            .as_ref()
            .and_then(|p| p.log_evidence.zip(p.log_evidence_se))
            .map_or("–".into(), |(l, s)| format!("{l:.3} ± {s:.3}"));
        md += &format!(
            "| {} | {} | {} | {wall} | {ess} | {lz} |\n",
            r.iteration, r.jobs.done, r.jobs.failed
        );
    }
    md += &format!(
        "\n## Posterior after iteration {} (ESS {:.1}, likelihood σ = {:.3e})\n\n",
        summary.iteration, summary.ess, summary.sigma
    );
    md += &summary::markdown_table(summary);
    md += "\n";
    md += &summary::markdown_quality(summary);
    if summary.rows.iter().any(|r| r.derived) {
        md += "\nk1 (derived) is not sampled: every run simulates a reference k1 and is scaled to pass \
               through the anchor point (thesis §4.3); its statistics use the final weights.\n";
    }
    if targets.is_empty() {
        md += &format!(
            "\n## Most probable run (job {}) against the data\n\n",
            summary.best_job
        );
        md += &summary::markdown_errors(summary, &CurveAxes::of(&c.spec.model));
    }
    for (k, (name, s)) in targets.iter().enumerate() {
        let model = c.spec.model_for(k).unwrap_or_else(|_| c.spec.model.clone());
        md += &format!(
            "\n## Target `{name}`: most probable run (job {}) against its data\n\n",
            s.best_job
        );
        md += &summary::markdown_errors(s, &CurveAxes::of(&model));
    }
    md += "\n## Figures\n\n";
    for f in figures {
        let rel = f.strip_prefix(dir).unwrap_or(f);
        md += &format!("- [{}]({})\n", rel.display(), rel.display());
    }
    md
}

/// Regenerates the outputs of campaign `id` (or the only one) of the
/// database `db` in `dir`.
pub async fn write(db: &Path, dir: &Path, id: Option<i64>) -> anyhow::Result<Written> {
    let store = Store::open(db)
        .await
        .with_context(|| format!("opening {}", db.display()))?;
    let data = CampaignData::load(&store, id).await;
    store.close().await;
    let data = data?;
    let axes = CurveAxes::of(&data.campaign.spec.model);
    // The posterior is the parameter sets'; the first target's jobs list them in order.
    let Some(summary) = summary::summarise(&data.target_view(0)) else {
        return Ok(Written {
            summary: None,
            files: Vec::new(),
            axes,
            targets: Vec::new(),
        });
    };
    // Several targets: each one's figures (its data, its runs) in its own folder.
    let mut targets = Vec::new();
    let mut files = Vec::new();
    if data.campaign.spec.targets.is_empty() {
        files = plots::write_all(&data, &summary, &dir.join("plots"))?;
    } else {
        for k in 0..data.campaign.spec.target_count() {
            let view = data.target_view(k);
            let name = data.campaign.spec.target_name(k).to_string();
            let Some(s) = summary::summarise(&view) else {
                continue;
            };
            files.extend(plots::write_all(&view, &s, &dir.join("plots").join(&name))?);
            targets.push((name, s));
        }
    }
    let csv = dir.join("posterior.csv");
    std::fs::write(&csv, summary::csv(&summary))
        .with_context(|| format!("writing {}", csv.display()))?;
    let md = dir.join("posterior.md");
    std::fs::write(&md, markdown(&data, &summary, &targets, &files, dir))
        .with_context(|| format!("writing {}", md.display()))?;
    files.splice(0..0, [csv, md]);
    Ok(Written {
        summary: Some(summary),
        files,
        axes,
        targets,
    })
}

/// Prints what a report wrote: the posterior, the errors and the files.
pub fn print(written: &Written) {
    match &written.summary {
        Some(s) => {
            println!(
                "posterior after iteration {} (ESS {:.1}):\n{}\n{}",
                s.iteration,
                s.ess,
                summary::markdown_table(s),
                summary::markdown_quality(s).trim_end()
            );
            if written.targets.is_empty() {
                println!(
                    "most probable run (job {}):\n{}",
                    s.best_job,
                    summary::markdown_errors(s, &written.axes)
                );
            }
            for (name, t) in &written.targets {
                println!(
                    "target {name}: most probable run (job {}):\n{}",
                    t.best_job,
                    summary::markdown_errors(t, &written.axes)
                );
            }
        }
        None => println!("no iteration has closed yet: nothing to report"),
    }
    for f in &written.files {
        println!("wrote {}", f.display());
    }
}

/// Runs `smectite report`.
pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    let (db, folder) = if args.path.is_dir() {
        (args.path.join(DATABASE), args.path.clone())
    } else {
        let parent = args
            .path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        (args.path.clone(), parent.to_path_buf())
    };
    if !db.is_file() {
        bail!(
            "{} does not exist: expected a folder written by `smectite calibrate` or a database file",
            db.display()
        );
    }
    let dir = args.out.unwrap_or(folder);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let written = runtime.block_on(write(&db, &dir, args.campaign))?;
    print(&written);
    Ok(())
}
