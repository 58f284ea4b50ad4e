//! The thesis's oedometric simulation (§4.3, §4.4) compared with the FEBEX data.
//!
//! `cargo run --release -p smectite-dem --example thesis_oedometer -- PRESET CLUSTERS PARTICLES RATE_SCALE THREADS OUT`
//! e.g. `febex-water 300 50 1 2 /tmp/oedo` is the thesis size; RATE_SCALE > 1
//! multiplies every strain per step (a faster, less quasi-static path).
//! Writes OUT/curve.csv, OUT/curve.json, OUT/diagnostics.json and snapshots, and prints
//! the uniaxial void ratio at 500, 1000 and 2000 kPa against
//! `shared/data/febex/oedometer_febex.csv` (the three measured points, no interpolation).

use smectite_dem::protocol::curve::UNIAXIAL_STAGE;
use smectite_dem::protocol::presets::preset;
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, run};
use std::path::PathBuf;

/// Measured (σ_v [kPa], e) of FEBEX bentonite, thesis table 4.1.
const WATER: [(f64, f64); 3] = [(500.0, 0.96), (1000.0, 0.93), (2000.0, 0.85)];
const NACL: [(f64, f64); 3] = [(500.0, 0.72), (1000.0, 0.68), (2000.0, 0.60)];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.to_string());
    let name = arg(0, "febex-water");
    let p = preset(&name).ok_or_else(|| format!("unknown preset {name}"))?;
    let mut sample = p.sample;
    sample.clusters = arg(1, "300").parse()?;
    sample.particles_per_cluster = arg(2, "50").parse()?;
    let scale: f64 = arg(3, "1").parse()?;
    let threads: usize = arg(4, "2").parse()?;
    let out = PathBuf::from(arg(5, "target/thesis_oedometer"));
    let job = ProtocolJob {
        parameters: p.model,
        protocol: p.protocol.with_strain_rate_scaled(scale),
        sample,
        seed: 1,
    };
    let mut last_stage = usize::MAX;
    let mut ticks = 0u64;
    let result = run(
        &job,
        &RunOptions {
            threads,
            output_dir: Some(out.clone()),
        },
        &mut |p| {
            ticks += 1;
            if p.stage_index != last_stage || ticks.is_multiple_of(50) {
                last_stage = p.stage_index;
                let r = p.record;
                eprintln!(
                    "{:<11} step {:>8} e {:.4} e_M {:.4} e_m {:.4} (gyr {:.4}) σzz {:>10.3e} σm {:>10.3e} K/U {:.1e} I {:.1e} Z {:.2} [{:.0}% of stage, {:.0} s]",
                    r.stage,
                    r.step,
                    r.e,
                    r.e_macro,
                    r.e_micro,
                    r.e_micro_gyration,
                    r.sigma_zz_pa,
                    r.sigma_mean_pa,
                    r.ke_over_ue,
                    r.inertia_number,
                    r.coordination,
                    100.0 * p.stage_fraction,
                    p.stage_wall_s
                );
            }
            Flow::Continue
        },
    )?;
    result.curve.write_files(&out)?;
    std::fs::write(
        out.join("diagnostics.json"),
        serde_json::to_string_pretty(&result.diagnostics)?,
    )?;
    let d = &result.diagnostics;
    println!(
        "preset {name}: {} clusters × {} particles = {} particles, strain-rate scale {scale}, {threads} threads",
        sample.clusters, sample.particles_per_cluster, d.particles
    );
    println!(
        "assembly {:.1} s; protocol {:.1} s; {:.3e} particle-steps, {:.3e} particle-steps/s",
        d.assembly_wall_time_s,
        d.wall_time_s - d.assembly_wall_time_s,
        d.particle_steps as f64,
        d.particle_steps as f64 / (d.wall_time_s - d.assembly_wall_time_s)
    );
    for s in &d.stages {
        println!(
            "  stage {:<11} {:>9} steps {:>8.1} s  stopped by {:?}  max K/U {:.2e}  max I {:.2e}",
            s.name, s.steps, s.wall_time_s, s.stopped_by, s.max_ke_over_ue, s.max_inertia_number
        );
    }
    for w in &d.warnings {
        println!("  warning: {w}");
    }
    let data = if name == "febex-nacl" { NACL } else { WATER };
    for (kpa, e_data) in data {
        match result
            .curve
            .void_ratio_at_sigma_zz(UNIAXIAL_STAGE, kpa * 1e3)
        {
            Some(e) => println!(
                "  σ_zz = {kpa:>6} kPa: e = {e:.4}, data {e_data}, error {:+.4}",
                e - e_data
            ),
            None => println!(
                "  σ_zz = {kpa:>6} kPa: not reached in the uniaxial stage (data e = {e_data})"
            ),
        }
    }
    Ok(())
}
