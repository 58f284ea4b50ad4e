//! `smectite simulate`: one oedometric DEM run from a preset or a protocol
//! file, with parameters from the command line or a TOML file, or a
//! plain-sphere file (`spheres`); writes the curve (CSV and JSON),
//! diagnostics, figures, VTK snapshots and restart files.

mod figures;
mod spheres;

use anyhow::{Context, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use smectite_dem::protocol::presets::lookup;
use smectite_dem::protocol::spec::Protocol;
use smectite_dem::protocol::{
    Flow, Progress, ProtocolError, ProtocolJob, RunOptions, RunOutput, run as run_protocol,
};
use smectite_dem::sample::parameters::ModelParameters;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `smectite simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Preset: febex-water, febex-nacl (thesis §4.3), febex-water-nc, febex-nacl-nc
    /// (without compaction and relaxation), single-porosity, or a chemical-loading
    /// test of thesis ch. 5 named {DW|NaCl}_{NC|OC}_{Sa|Des}_{Mo|Cy}_{kPa}, e.g.
    /// DW_NC_Sa_Mo_1600 (its model, protocol and sample).
    #[arg(long, default_value = "febex-water")]
    preset: String,
    /// A protocol file (TOML) replacing the preset's protocol.
    #[arg(long)]
    protocol: Option<PathBuf>,
    /// A model file (TOML, `model = "dual_porosity"` plus its fields) replacing the preset's
    /// parameters, or a plain-sphere file (`data_file`, `[model]`, `[protocol]`; see
    /// config/README.md) that replaces the preset altogether.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Parameter overrides NAME=VALUE (k1, rk_c, rk_t, mu, D_s, delta0, r, density, restitution;
    /// for a plain-sphere file kn, kt, gamma_n, mu, dt, mu_r, cohesion_energy_density).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Number of aggregates (clusters, or spheres for single porosity).
    #[arg(long)]
    clusters: Option<usize>,
    /// Particles per cluster.
    #[arg(long)]
    particles_per_cluster: Option<usize>,
    /// Multiply every loading rate (strain per step, servo rate, chemical α) by this factor and divide the step limits and the record spacing (sample_every) by it.
    #[arg(long, default_value_t = 1.0)]
    rate_scale: f64,
    /// Seed of the sample.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Engine threads.
    #[arg(long, default_value_t = 2, value_parser = at_least_one)]
    threads: usize,
    /// Output folder (new, or without an earlier run in it).
    #[arg(long)]
    out: PathBuf,
}

/// A count given on the command line that must be at least 1; clap names
/// the flag and the value in the error.
fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(0) => Err("expected at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("expected a whole number ({e})")),
    }
}

/// Files by which an earlier run's folder is recognised.
const EARLIER_RUN: [&str; 3] = ["job.json", "curve.csv", "diagnostics.json"];

/// Refuses an `--out` folder holding an earlier run, whose analysis,
/// figures and snapshots would otherwise stay beside the new curve.
fn refuse_earlier_run(out: &Path) -> anyhow::Result<()> {
    let found: Vec<&str> = EARLIER_RUN
        .into_iter()
        .filter(|f| out.join(f).exists())
        .collect();
    if !found.is_empty() {
        bail!(
            "--out {} holds an earlier run ({}): choose a new folder, or remove that one first",
            out.display(),
            found.join(", ")
        );
    }
    Ok(())
}

fn job(args: &SimulateArgs) -> anyhow::Result<ProtocolJob> {
    let p = lookup(&args.preset).context("--preset")?;
    let mut parameters = p.model;
    if let Some(path) = &args.params {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading --params {}", path.display()))?;
        parameters = toml::from_str::<ModelParameters>(&text)
            .with_context(|| format!("--params {}: not a model file", path.display()))?;
    }
    for item in &args.set {
        parameters
            .apply_override(item)
            .map_err(|e| anyhow::anyhow!("--set {e}"))?;
    }
    let mut protocol = match &args.protocol {
        Some(path) => read_protocol(path)?,
        None => p.protocol,
    };
    protocol = scaled(protocol, args.rate_scale)?;
    protocol.validate()?;
    let mut sample = p.sample;
    if let Some(n) = args.clusters {
        sample.clusters = n;
    }
    if let Some(n) = args.particles_per_cluster {
        sample.particles_per_cluster = n;
    }
    Ok(ProtocolJob {
        parameters,
        protocol,
        sample,
        seed: args.seed,
    })
}

/// `protocol` with its rates multiplied by `--rate-scale` (unchanged at 1).
fn scaled(protocol: Protocol, rate_scale: f64) -> anyhow::Result<Protocol> {
    if rate_scale == 1.0 {
        return Ok(protocol);
    }
    if rate_scale.is_nan() || rate_scale <= 0.0 {
        bail!("--rate-scale {rate_scale}: expected a positive factor");
    }
    Ok(protocol.with_strain_rate_scaled(rate_scale))
}

/// Reads a `--protocol` file.
fn read_protocol(path: &std::path::Path) -> anyhow::Result<Protocol> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading --protocol {}", path.display()))?;
    toml::from_str::<Protocol>(&text)
        .with_context(|| format!("--protocol {}: not a protocol file", path.display()))
}

/// Runs the command.
pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    if let Some(job) = spheres::job(&args)? {
        return execute(&args, &job, |options, progress| {
            smectite_dem::spheres::run(&job, options, progress)
        });
    }
    let job = job(&args)?;
    execute(&args, &job, |options, progress| {
        run_protocol(&job, options, progress)
    })
}

/// Writes `job`, runs it with a progress bar and writes the outputs.
fn execute<J: serde::Serialize>(
    args: &SimulateArgs,
    job: &J,
    run: impl FnOnce(&RunOptions, &mut dyn FnMut(&Progress) -> Flow) -> Result<RunOutput, ProtocolError>,
) -> anyhow::Result<()> {
    refuse_earlier_run(&args.out)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating --out {}", args.out.display()))?;
    std::fs::write(
        args.out.join("job.json"),
        serde_json::to_string_pretty(job)?,
    )?;
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:30}] {msg}")?.progress_chars("=> "),
    );
    let started = Instant::now();
    let mut current = usize::MAX;
    let output = run(
        &RunOptions {
            threads: args.threads,
            output_dir: Some(args.out.clone()),
        },
        &mut |p| {
            if p.stage_index != current {
                current = p.stage_index;
                bar.set_prefix(format!(
                    "{}/{} {}",
                    p.stage_index + 1,
                    p.stage_count,
                    p.record.stage
                ));
            }
            bar.set_position((p.stage_fraction * 1000.0) as u64);
            let eta = if p.stage_fraction > 0.0 {
                format!(
                    "{:.0} s",
                    p.stage_wall_s * (1.0 - p.stage_fraction) / p.stage_fraction
                )
            } else {
                "?".into()
            };
            let r = p.record;
            bar.set_message(format!(
                "step {} e {:.4} (e_M {:.3}, e_m {:.3}) σzz {:.3e} Pa, δ0 {:.4}, K/U {:.1e}, stage ETA {eta}, {:.0} s",
                r.step,
                r.e,
                r.e_macro,
                r.e_micro,
                r.sigma_zz_pa,
                r.delta0,
                r.ke_over_ue,
                started.elapsed().as_secs_f64()
            ));
            Flow::Continue
        },
    )?;
    bar.finish_and_clear();
    output.curve.write_files(&args.out)?;
    let analysis = crate::chemistry::write_if_chemical(&output.curve, &args.out)?;
    figures::write(&output.curve, analysis.as_ref(), &args.out)?;
    std::fs::write(
        args.out.join("diagnostics.json"),
        serde_json::to_string_pretty(&output.diagnostics)?,
    )?;
    let d = &output.diagnostics;
    println!(
        "{} particles, {:.1} s, {:.3e} particle-steps/s; wrote {}",
        d.particles,
        d.wall_time_s,
        d.particle_steps as f64 / (d.wall_time_s - d.assembly_wall_time_s).max(1e-9),
        args.out.join("curve.csv").display()
    );
    for s in &d.stages {
        println!(
            "  {:<11} {:>9} steps {:>8.1} s  stopped: {}",
            s.name, s.steps, s.wall_time_s, s.stopped_by
        );
    }
    for w in &d.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}
