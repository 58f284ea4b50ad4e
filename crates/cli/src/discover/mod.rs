//! `smectite discover FILE [--out DIR]`: does the calibrated base model of a campaign
//! file miss an effect, and which candidate explains it (the criterion of
//! `smectite-discover`). Runs in-process on local threads, every run recorded in
//! `DIR/runs.jsonl` as it completes, so the same command on the same folder resumes;
//! writes `DIR/report.json`, `DIR/report.md` and the figures.

mod figures;
pub mod file;
mod jobs;
mod journal;
mod models;
mod remote;
mod run;
mod runner;

use crate::report::axis::CurveAxes;
use anyhow::{Context, bail};
use clap::Args;
use file::DiscoverFile;
use jobs::Jobs;
use journal::{JOURNAL, Journal};
use runner::Runner;
use smectite_coordinator::discovery::plan::execute;
use smectite_discover::DiscoveryReport;
use std::path::{Path, PathBuf};

/// Options of `smectite discover`.
#[derive(Debug, Args)]
pub struct DiscoverArgs {
    /// The discovery file: a campaign file with a [discover] table (see config/README.md).
    file: PathBuf,
    /// Output folder [default: runs/<name>-discovery]; an existing one is resumed.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Runs at once [default: the file's local.workers, else cores / threads].
    #[arg(long)]
    jobs: Option<usize>,
    /// Engine threads per run [default: the file's local.threads_per_job].
    #[arg(long)]
    threads: Option<usize>,
    /// Submit to this coordinator instead (e.g. http://host:8080), watch until the report
    /// and write it into the output folder; its workers run the jobs.
    #[arg(long)]
    coordinator: Option<String>,
    /// The coordinator's user token (prefer the environment variable: argv is visible in ps).
    #[arg(long, env = "SMECTITE_USER_TOKEN", hide_env_values = true)]
    token: Option<String>,
}

/// Runs `smectite discover`.
pub fn run(args: DiscoverArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let file = DiscoverFile::load(&args.file)?;
    let dir = args
        .out
        .unwrap_or_else(|| Path::new("runs").join(format!("{}-discovery", file.name)));
    let threads = args.threads.unwrap_or(file.local.threads_per_job);
    if threads == 0 {
        bail!("--threads 0: expected at least 1");
    }
    let jobs = args
        .jobs
        .or(file.local.workers)
        .unwrap_or_else(|| (smectite_worker::available_cores() / threads).max(1));
    if jobs == 0 {
        bail!("--jobs 0: expected at least 1");
    }
    if let Some(url) = &args.coordinator {
        return remote::run(&file, url, args.token.as_deref(), &dir, started);
    }
    // The file's checks (Plan::new, as the coordinator's) ran when it was read.
    let plan = &file.plan;
    let jobs_sim = Jobs::new(plan, threads)?;
    let joint = plan.joint(&jobs_sim);
    let most = plan.most_runs();
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("creating the output folder {}", dir.display()))?;
    let identity = models::identity(&file.model, &file.request);
    let journal = Journal::open(&dir, &identity)?;
    if journal.len() > 0 {
        eprintln!(
            "resuming: {} runs recorded in {}",
            journal.len(),
            dir.join(JOURNAL).display()
        );
    }
    eprintln!(
        "discovery on `{}`: {} candidate(s), {} target(s), up to {most} runs (each one job per target), {jobs} at once, {threads} thread(s) each",
        plan.problem.kind,
        plan.problem.candidates.len(),
        plan.targets.len()
    );
    let runner = Runner::new(&joint, &journal, jobs);
    let report = execute(plan, &runner, &runner).map_err(anyhow::Error::msg)?;
    runner.finish();
    if let Some(e) = runner.take_failure() {
        return Err(e.context("a run could not be recorded: the discovery would not resume"));
    }
    write(&report, &file, &dir)?;
    let (new, replayed) = runner.counts();
    println!("{}", summary(&report));
    eprintln!(
        "runs: {new} new, {replayed} replayed; wall time {:.1} s; report in {}",
        started.elapsed().as_secs_f64(),
        dir.join("report.md").display()
    );
    Ok(())
}

/// `report.json`, `report.md` (with the targets, when several, and the figures) and the
/// figures.
pub(crate) fn write(
    report: &DiscoveryReport,
    file: &DiscoverFile,
    dir: &Path,
) -> anyhow::Result<()> {
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    let model_axes = CurveAxes::of(&file.model.spec());
    let targets = &file.plan.targets;
    let axes = match targets.len() {
        1 => model_axes,
        _ => CurveAxes::joint(),
    };
    figures::write(report, &axes, dir)?;
    write("report.json", serde_json::to_string_pretty(report)? + "\n")?;
    let mut md = report.to_markdown();
    if targets.len() > 1 {
        md += "\n## Targets\n\nThe points above are the targets' points in this order \
               (the joint target's abscissa is the point's number).\n\n\
               | target | points | x | data |\n|---|---|---|---|\n";
        let mut first = 1;
        for t in targets {
            let n = t.curve.x.len();
            let xs: Vec<String> = t.curve.x.iter().map(|x| model_axes.x_text(*x)).collect();
            let ys: Vec<String> = t.curve.y.iter().map(|y| format!("{y}")).collect();
            md += &format!(
                "| {} | {first}–{} | {} ({}) | {} |\n",
                t.name,
                first + n - 1,
                xs.join(", "),
                model_axes.x_column,
                ys.join(", ")
            );
            first += n;
        }
    }
    md += &format!(
        "\n## Figures\n\n![data with the posterior-predictive bands]({})\n\n\
         ![standardised residuals against the noise band]({})\n",
        figures::FIT,
        figures::RESIDUALS
    );
    write("report.md", md)
}

/// One line: the verdict, the effect and the gaps.
pub(crate) fn summary(report: &DiscoveryReport) -> String {
    let verdict = serde_json::to_value(report.verdict)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    let named = match (&report.effect, report.between.as_slice()) {
        (Some(e), _) => format!(" `{e}`"),
        (None, [a, b]) => format!(" between `{a}` and `{b}`"),
        _ => String::new(),
    };
    let after = report
        .gap_after
        .map_or(String::new(), |g| format!(", gap after {g:.5}"));
    format!(
        "verdict: {verdict}{named} (gap before {:.5}{after}): {}",
        report.gap_before, report.reason
    )
}
