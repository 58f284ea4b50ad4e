//! `smectite simulate --params FILE` with a plain-sphere file: a LAMMPS
//! data file, the contact law and the protocol (`config/spheres-*.toml`).

use super::{SimulateArgs, read_protocol, scaled};
use anyhow::{Context, bail};
use smectite_dem::sample::parameters::split_override;
use smectite_dem::spheres::SphereJob;

/// The plain-sphere job of `--params`, or None if it names another model.
/// `data_file` is relative to the file's folder; `--protocol`, `--set` and
/// `--rate-scale` apply as for the presets.
pub(super) fn job(args: &SimulateArgs) -> anyhow::Result<Option<SphereJob>> {
    let Some(path) = &args.params else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading --params {}", path.display()))?;
    let table: toml::Table = toml::from_str(&text)
        .with_context(|| format!("--params {}: not a TOML file", path.display()))?;
    if !table.contains_key("data_file") {
        return Ok(None);
    }
    if args.clusters.is_some() || args.particles_per_cluster.is_some() {
        bail!(
            "--clusters, --particles-per-cluster: a plain-sphere file takes its spheres from its data_file"
        );
    }
    let mut job: SphereJob = toml::from_str(&text)
        .with_context(|| format!("--params {}: not a plain-sphere file", path.display()))?;
    if let Some(dir) = path.parent() {
        job.data_file = dir.join(&job.data_file);
    }
    for item in &args.set {
        let (name, value) = split_override(item).map_err(|e| anyhow::anyhow!("--set {e}"))?;
        job.model
            .set(name, value)
            .map_err(|e| anyhow::anyhow!("--set {e}"))?;
    }
    if let Some(path) = &args.protocol {
        job.protocol = read_protocol(path)?;
    }
    job.protocol = scaled(job.protocol, args.rate_scale)?;
    job.protocol.validate()?;
    job.model
        .contact_law()
        .with_context(|| format!("--params {}: [model]", path.display()))?;
    Ok(Some(job))
}
