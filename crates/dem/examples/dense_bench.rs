//! Runs the peers' timed segment (bench/dem-peers/RESULTS.md) and reports
//! stress, coordination and speed.
//!
//! cargo run --release -p smectite-dem --example dense_bench -- --state FILE --steps S --threads T

use clap::Parser;
use smectite_dem::io::dense::read_packing;
use smectite_dem::peers;
use std::path::PathBuf;
use std::time::Instant;

/// The dense packing compressed along z as LAMMPS and LIGGGHTS ran it.
#[derive(Parser)]
struct Args {
    /// Packing file (`box Lx Ly Lz`, then `x y z radius` lines).
    #[arg(long)]
    state: PathBuf,
    /// Number of steps.
    #[arg(long)]
    steps: u64,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Print the measures every this many steps (0: only at the end).
    #[arg(long, default_value_t = 0)]
    thermo: u64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let packing = read_packing(&args.state)?;
    let n = packing.radius.len();
    println!(
        "dense_bench: {} ({n} spheres), {} steps, {} thread(s); k_n={} N/m, m_eff·γ_n damping γ_n={} 1/s, \
         k_t={} N/m, μ={}, ρ={} kg/m³, dt={} s, z strain {} per step (constant boundary velocity), x,y fixed",
        args.state.display(),
        args.steps,
        args.threads,
        peers::NORMAL_STIFFNESS,
        peers::NORMAL_DAMPING,
        peers::TANGENTIAL_STIFFNESS,
        peers::FRICTION,
        peers::DENSITY,
        peers::TIME_STEP,
        peers::STRAIN_PER_STEP,
    );
    let mut sim = peers::simulation(&packing, args.threads)?;
    drop(packing);
    let chunk = if args.thermo == 0 {
        args.steps
    } else {
        args.thermo
    };
    let mut done = 0;
    let mut seconds = 0.0;
    println!("step sigma_xx sigma_yy sigma_zz Z Lz kinetic_energy");
    thermo(&sim);
    while done < args.steps {
        let steps = chunk.min(args.steps - done);
        let start = Instant::now();
        sim.run(steps)?;
        seconds += start.elapsed().as_secs_f64();
        done += steps;
        thermo(&sim);
    }
    let m = sim.measures();
    let b = m.periodic.as_ref().expect("periodic box");
    println!("final sigma_xx: {:e} Pa", b.contact_stress[(0, 0)]);
    println!("final sigma_yy: {:e} Pa", b.contact_stress[(1, 1)]);
    println!("final sigma_zz: {:e} Pa", b.contact_stress[(2, 2)]);
    println!(
        "final mean coordination number: {:.4}",
        m.coordination_number
    );
    println!("final elastic energy: {:e} J", m.elastic_energy);
    println!("neighbour-list builds: {}", sim.neighbours().builds());
    println!("loop time: {seconds:.3} s");
    println!(
        "particle_steps_per_second: {:.4e}",
        n as f64 * args.steps as f64 / seconds
    );
    Ok(())
}

fn thermo(sim: &smectite_dem::Simulation) {
    let m = sim.measures();
    let b = m.periodic.as_ref().expect("periodic box");
    let lz = sim.domain().periodic_box().expect("periodic box").lengths.z;
    println!(
        "{} {:.7e} {:.7e} {:.7e} {:.4} {:.8e} {:.4e}",
        sim.step_count(),
        b.contact_stress[(0, 0)],
        b.contact_stress[(1, 1)],
        b.contact_stress[(2, 2)],
        m.coordination_number,
        lz,
        m.kinetic_energy,
    );
}
