//! Engine speed on the oedometer protocol's contact mix (hysteretic bonds
//! with friction inside the clusters, linear contacts between them), from a
//! fixed jammed state so that runs of different builds compare.
//!
//! cargo bench -p smectite-dem --bench cluster_steps -- --state FILE --steps S --threads T
//!
//! If FILE does not exist, a sample is assembled (`--preset`, `--clusters`,
//! `--particles`, seed 1), taken through the preset's deposition stage and
//! saved there first. The timed run strains the box sides (`--strain`, by
//! default the thesis's isotropic compression at 1e-6 per step) and takes the
//! measures every `sample_every` steps, as the protocol does.

use clap::Parser;
use smectite_dem::io::restart::read_state;
use smectite_dem::protocol::presets::{THESIS_STRAIN_PER_STEP, preset};
use smectite_dem::protocol::{Flow, ProtocolError, ProtocolJob, RunOptions, run};
use smectite_dem::sample::laws::contact_laws;
use smectite_dem::{AxisControl, Simulation};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A fixed number of steps of a jammed cluster sample.
#[derive(Parser)]
struct Args {
    /// Restart file of the jammed sample (written first if missing).
    #[arg(long)]
    state: PathBuf,
    /// Steps to time.
    #[arg(long, default_value_t = 2000)]
    steps: u64,
    /// Engine threads.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Preset of the model and protocol.
    #[arg(long, default_value = "febex-water")]
    preset: String,
    /// Clusters of a new sample.
    #[arg(long, default_value_t = 100)]
    clusters: usize,
    /// Particles per cluster of a new sample.
    #[arg(long, default_value_t = 50)]
    particles: usize,
    /// Strain per step of the x, y and z sides (default: the thesis's
    /// isotropic compression; `1e-6,1e-6,1e-6` is the relaxation,
    /// `0,0,-1e-6` the uniaxial stage).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true,
          default_values_t = [-THESIS_STRAIN_PER_STEP; 3])]
    strain: Vec<f64>,
    /// Verlet skin over the mean radius (default: the state's skin). The
    /// skin changes only the cost: every contact is listed whatever it is.
    #[arg(long)]
    skin_over_radius: Option<f64>,
    /// Passed by `cargo bench` to every bench binary; nothing to do with it.
    #[arg(long, hide = true)]
    bench: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let p = preset(&args.preset).ok_or_else(|| format!("--preset: unknown {}", args.preset))?;
    if !args.state.exists() {
        deposit(&args, &p.model, &p.protocol, &p.sample)?;
    }
    let mut sim = Simulation::from_state(read_state(&args.state)?, contact_laws(&p.model)?)?;
    let mut settings = sim.settings().clone();
    settings.threads = args.threads;
    if let Some(factor) = args.skin_over_radius {
        let radius = sim.particles().radius.iter().sum::<f64>() / sim.particles().len() as f64;
        settings.skin = factor * radius;
    }
    sim.set_settings(settings)?;
    if args.strain.len() != 3 {
        return Err(format!("--strain: expected 3 values x,y,z, got {:?}", args.strain).into());
    }
    for (axis, &strain) in args.strain.iter().enumerate() {
        let control = if strain == 0.0 {
            AxisControl::Fixed
        } else {
            AxisControl::StrainPerStep(strain)
        };
        sim.set_control(axis, control)?;
    }
    let n = sim.particles().len();
    let contacts = sim.measures().contacts;
    println!(
        "cluster_steps: {} ({n} particles, {contacts} contacts, {} pairs), {} steps at strains {:?} per step, {} thread(s)",
        args.state.display(),
        sim.neighbours().pairs().len(),
        args.steps,
        args.strain,
        args.threads
    );
    let builds = sim.neighbours().builds();
    let every = p.protocol.sample_every;
    let mut seconds = 0.0;
    let mut done = 0;
    let mut energy = 0.0;
    while done < args.steps {
        let chunk = every.min(args.steps - done);
        let start = Instant::now();
        sim.run(chunk)?;
        let m = sim.measures();
        seconds += start.elapsed().as_secs_f64();
        energy += m.elastic_energy;
        done += chunk;
    }
    let m = sim.measures();
    let b = m.periodic.as_ref().expect("periodic box");
    // Full precision, so that two builds can be checked for the same bits.
    println!(
        "final contact stress diagonal: {:?}",
        b.contact_stress.diagonal().as_slice()
    );
    println!(
        "final contacts: {} elastic energy: {:e} J",
        m.contacts, m.elastic_energy
    );
    println!("sum of sampled elastic energies: {energy:e} J");
    println!(
        "neighbour-list builds in the run: {} (skin {:e} m)",
        sim.neighbours().builds() - builds,
        sim.settings().skin
    );
    println!("loop time: {seconds:.3} s");
    println!(
        "particle_steps_per_second: {:.4e}",
        n as f64 * args.steps as f64 / seconds
    );
    Ok(())
}

/// Assembles the sample, runs the deposition stage and saves its end state.
fn deposit(
    args: &Args,
    model: &smectite_dem::sample::parameters::ModelParameters,
    protocol: &smectite_dem::protocol::spec::Protocol,
    sample: &smectite_dem::sample::SampleSpec,
) -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempdir_beside(&args.state)?;
    let mut sample = *sample;
    sample.clusters = args.clusters;
    sample.particles_per_cluster = args.particles;
    let job = ProtocolJob {
        parameters: *model,
        protocol: protocol.clone(),
        sample,
        seed: 1,
    };
    let options = RunOptions {
        threads: args.threads,
        output_dir: Some(dir.clone()),
    };
    eprintln!(
        "assembling and depositing {} × {}",
        args.clusters, args.particles
    );
    // The restart file of stage 0 is written when it ends; stop right then.
    match run(&job, &options, &mut |p| {
        if p.stage_index > 0 {
            Flow::Cancel
        } else {
            Flow::Continue
        }
    }) {
        Err(ProtocolError::Cancelled(_)) => {}
        Err(e) => return Err(e.into()),
        Ok(_) => return Err("the protocol ended before its second stage".into()),
    }
    let name = format!("restart_0_{}.json", protocol.stages[0].name);
    std::fs::copy(dir.join(name), &args.state)?;
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

/// A fresh directory next to `file` for the deposition's output files.
fn tempdir_beside(file: &Path) -> std::io::Result<PathBuf> {
    let dir = file.with_extension("deposition");
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}
