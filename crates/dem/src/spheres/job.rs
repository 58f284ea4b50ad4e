//! Running a plain-sphere job: the data file's spheres in its periodic box,
//! the model's law, the protocol's stages.

use super::model::SphereModel;
use crate::contact::ContactLaws;
use crate::io::lammps_data::{DataFile, read_data_file};
use crate::protocol::run::run_stages;
use crate::protocol::spec::Protocol;
use crate::protocol::{Flow, Progress, ProtocolError, RunOptions, RunOutput};
use crate::sample::assemble::Sample;
use crate::{Domain, Settings, Simulation};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

/// Verlet skin over the mean radius when the model gives none (as the peers' decks).
const SKIN_OVER_RADIUS: f64 = 0.2;

/// Everything that defines a plain-sphere run; the same job gives the same curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereJob {
    /// The LAMMPS data file (atom style sphere) of the start state.
    pub data_file: PathBuf,
    /// The contact law and time step.
    pub model: SphereModel,
    /// The loading path.
    pub protocol: Protocol,
}

/// Runs `job`; `progress` is called at every sampling point and may cancel.
pub fn run(
    job: &SphereJob,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress) -> Flow,
) -> Result<RunOutput, ProtocolError> {
    let started = Instant::now();
    let data = read_data_file(&job.data_file)?;
    run_data(&data, &job.model, &job.protocol, options, progress, started)
}

/// Runs `protocol` with `model` from the start state `data` (a data file
/// already read, such as one a campaign carries); `started` is when the
/// job began, for the wall times. Each sphere is its own aggregate, so
/// e_m = 0 and e_M = e.
pub fn run_data(
    data: &DataFile,
    model: &SphereModel,
    protocol: &Protocol,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress) -> Flow,
    started: Instant,
) -> Result<RunOutput, ProtocolError> {
    protocol.validate()?;
    super::reach::check_reachable(data, protocol)?;
    let law = model.contact_law()?;
    let mut particles = data.particles();
    let n = particles.len();
    let max_radius = particles.radius.iter().copied().fold(0.0, f64::max);
    let mean_radius = particles.radius.iter().sum::<f64>() / n.max(1) as f64;
    let skin = model.skin.unwrap_or(SKIN_OVER_RADIUS * mean_radius);
    // Memory order follows space, as the peers sort atoms: fewer cache misses.
    particles.sort_spatially(2.0 * (skin + max_radius));
    let sample = Sample {
        particles: particles.clone(),
        members: (0..n).map(|k| vec![k]).collect(),
        templates: Vec::new(),
        template_of: vec![0; n],
        bonds: Vec::new(),
        box_length: data.periodic_box.lengths.max(),
    };
    let mut settings = Settings::new(model.dt, skin);
    settings.threads = options.threads;
    let domain = Domain::Periodic(data.periodic_box);
    let mut sim = Simulation::new(particles, ContactLaws::uniform(law), domain, settings)?;
    let assembly_wall_time_s = started.elapsed().as_secs_f64();
    run_stages(
        &mut sim,
        &sample,
        protocol,
        options,
        progress,
        (started, assembly_wall_time_s),
    )
}
