//! `smectite discover FILE [--out DIR]`: does the calibrated base model of a campaign
//! file miss an effect, and which candidate explains it (the criterion of
//! `smectite-discover`). Runs in-process on local threads, every run recorded in
//! `DIR/runs.jsonl` as it completes, so the same command on the same folder resumes;
//! writes `DIR/report.json`, `DIR/report.md` and the figures.

mod figures;
pub mod file;
mod journal;
mod models;
mod run;
mod runner;
mod spheres;

use crate::report::axis::CurveAxes;
use anyhow::{Context, bail};
use clap::Args;
use file::{DiscoverFile, SimulatorNoise};
use journal::{JOURNAL, Journal};
use models::DiscoverModel;
use runner::Runner;
use smectite_api::ModelSpec;
use smectite_discover::noise::simulator_scatter;
use smectite_discover::seeds::derive;
use smectite_discover::{
    DiscoveryReport, Point, Problem, Progress, Variant, discover_with_progress, expected_runs,
    validate,
};
use std::path::{Path, PathBuf};

/// The seed stage of the simulator-scatter runs (the workflow's own stages are below 100).
const SCATTER_STAGE: u64 = 100;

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
    let names: Vec<String> = file.parameters.iter().map(|p| p.name.clone()).collect();
    let sim = models::build(
        &file.model,
        &file.fixed,
        &names,
        &file.candidates,
        &file.micro_porosity_preset,
        threads,
    )?;
    let problem = Problem {
        kind: file.model.kind()?,
        base: file.parameters.clone(),
        target: file.target.clone(),
        candidates: file.candidates.clone(),
    };
    // The checks before any run; a scatter still to measure counts as positive noise.
    let mut checked = file.settings.clone();
    if let SimulatorNoise::Measure { .. } = file.simulator {
        checked.noise.simulator = f64::MIN_POSITIVE;
    }
    validate(&problem, &checked)?;
    let calibrator = file.calibrator.get();
    let scatter_runs = match file.simulator {
        SimulatorNoise::Measure { runs } => runs,
        SimulatorNoise::Given(_) => 0,
    };
    let most = expected_runs(calibrator, &problem, &file.settings) + scatter_runs;
    if let Some(max) = file.max_runs.filter(|max| most > *max) {
        bail!(
            "discover.max_runs = {max}: this discovery may spend up to {most} runs \
             (calibrator budget and {} replicates per model, {} candidate(s)); expected a limit of at least {most}, \
             or a smaller [filter] budget, fewer replicates or candidates",
            file.settings.replicates,
            problem.candidates.len()
        );
    }
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("creating the output folder {}", dir.display()))?;
    let identity = models::identity(&file.model, &file.fixed, &file.micro_porosity_preset);
    let journal = Journal::open(&dir, &identity)?;
    if journal.len() > 0 {
        eprintln!(
            "resuming: {} runs recorded in {}",
            journal.len(),
            dir.join(JOURNAL).display()
        );
    }
    eprintln!(
        "discovery on `{}`: {} candidate(s), up to {most} runs, {jobs} at once, {threads} thread(s) each",
        problem.kind,
        problem.candidates.len()
    );
    let runner = Runner::new(sim.as_ref(), &journal, jobs);
    let mut settings = file.settings.clone();
    if scatter_runs > 0 {
        settings.noise.simulator = measure_scatter(&runner, &problem, settings.seed, scatter_runs)?;
        eprintln!(
            "  simulator scatter: relative std {:.5}",
            settings.noise.simulator
        );
    }
    let report = discover_with_progress(&runner, calibrator, &problem, &settings, &runner)?;
    runner.finish();
    if let Some(e) = runner.take_failure() {
        return Err(e.context("a run could not be recorded: the discovery would not resume"));
    }
    let axes = match &file.model {
        DiscoverModel::Campaign(spec) => CurveAxes::of(spec),
        // The test-bed's curves are σ (Pa) → e, as the synthetic model's.
        DiscoverModel::Analytic { .. } => CurveAxes::of(&ModelSpec::Synthetic {}),
    };
    write(&report, &axes, &dir)?;
    let (new, replayed) = runner.counts();
    println!("{}", summary(&report));
    eprintln!(
        "runs: {new} new, {replayed} replayed; wall time {:.1} s; report in {}",
        started.elapsed().as_secs_f64(),
        dir.join("report.md").display()
    );
    Ok(())
}

/// The simulator's seed-to-seed scatter at the centre of the base's prior.
fn measure_scatter(
    runner: &Runner<'_>,
    problem: &Problem,
    seed: u64,
    runs: usize,
) -> anyhow::Result<f64> {
    runner.stage("simulator scatter", runs);
    let names: Vec<String> = problem.base.iter().map(|p| p.name.clone()).collect();
    let centre: Vec<f64> = problem.base.iter().map(|p| p.from_unit(0.5)).collect();
    let variant = Variant {
        kind: &problem.kind,
        effect: None,
    };
    let point = Point {
        names: &names,
        values: &centre,
    };
    let seeds = (0..runs as u64).map(|k| derive(seed, SCATTER_STAGE, k));
    simulator_scatter(runner, variant, point, &problem.target, seeds).context(
        "discover.simulator = \"measure\": fewer than 2 runs at the prior's centre succeeded; expected a scatter to measure",
    )
}

/// `report.json`, `report.md` (with the figures) and the figures.
fn write(report: &DiscoveryReport, axes: &CurveAxes, dir: &Path) -> anyhow::Result<()> {
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    figures::write(report, axes, dir)?;
    write("report.json", serde_json::to_string_pretty(report)? + "\n")?;
    let mut md = report.to_markdown();
    md += &format!(
        "\n## Figures\n\n![data with the posterior-predictive bands]({})\n\n\
         ![standardised residuals against the noise band]({})\n",
        figures::FIT,
        figures::RESIDUALS
    );
    write("report.md", md)
}

/// One line: the verdict, the effect and the gaps.
fn summary(report: &DiscoveryReport) -> String {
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
