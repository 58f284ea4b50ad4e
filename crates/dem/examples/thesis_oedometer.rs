//! The thesis's oedometric simulation (§4.3, §4.4) compared with the FEBEX data.
//!
//! `cargo run --release -p smectite-dem --example thesis_oedometer -- PRESET CLUSTERS PARTICLES RATE_SCALE THREADS OUT [NAME=VALUE ...]`
//! e.g. `febex-water 300 50 1 2 /tmp/oedo` is the thesis size; RATE_SCALE > 1
//! multiplies every strain per step (a faster, less quasi-static path), and
//! NAME=VALUE overrides a model parameter (`rk_c=1`).
//! Writes OUT/curve.csv, OUT/curve.json, OUT/job.json (as `smectite simulate`
//! does, so `smectite compare` can report the implied k1), OUT/diagnostics.json
//! and snapshots, and prints
//! * the uniaxial void ratio at 500, 1000 and 2000 kPa against
//!   `shared/data/febex/oedometer_febex.csv` (the three measured points), as
//!   simulated and with the stresses rescaled so that the curve passes
//!   through the first point (the thesis's σ_ref/σ_res normalisation, §4.3),
//!   with the k1 that rescaling implies;
//! * λ and N of the isotropic compression line (isotropic and compaction
//!   stages, mean stress above 1 kPa) against the thesis's table 4.6.

use smectite_dem::analysis::line::CompressionLine;
use smectite_dem::analysis::oedometer::{Estimate, MeasuredPoint, compare};
use smectite_dem::protocol::presets::preset;
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, run};
use std::path::PathBuf;

/// Measured (σ_v [kPa], e) of FEBEX bentonite, thesis table 4.1.
const WATER: [MeasuredPoint; 3] = [point(500.0, 0.96), point(1000.0, 0.93), point(2000.0, 0.85)];
const NACL: [MeasuredPoint; 3] = [point(500.0, 0.72), point(1000.0, 0.68), point(2000.0, 0.60)];
/// λ and N of the isotropic compression lines, thesis table 4.6.
const TABLE_4_6_WATER: (f64, f64) = (0.679, 3.210);
const TABLE_4_6_NACL: (f64, f64) = (0.609, 2.739);
/// Half-width of the void-ratio window the anchor stress is averaged over
/// (the worker's anchored mode uses the same).
const ANCHOR_WINDOW: f64 = 0.02;
/// Mean stress above which the isotropic stages count as loaded [Pa].
const LOADED_PA: f64 = 1e3;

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
    let mut parameters = p.model;
    for item in args.iter().skip(6) {
        parameters.apply_override(item)?;
    }
    let job = ProtocolJob {
        parameters,
        protocol: p.protocol.with_strain_rate_scaled(scale),
        sample,
        seed: 1,
    };
    std::fs::create_dir_all(&out)?;
    std::fs::write(out.join("job.json"), serde_json::to_string_pretty(&job)?)?;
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
    let saline = name.starts_with("febex-nacl");
    let data = if saline { NACL } else { WATER };
    let comparison = compare(&result.curve, &data, ANCHOR_WINDOW)?;
    println!("uniaxial stage against the data, as simulated:");
    for p in &comparison.points {
        print_point(&p.point, p.simulated);
    }
    match comparison.rescaling {
        Some(r) => {
            println!(
                "rescaled through ({} kPa, e = {}): σ_res = {:.4e} Pa, σ_res/σ_ref = {:.4}, k1 = {:.4e} N/m",
                r.sigma_ref_pa / 1e3,
                r.e_ref,
                r.sigma_res_pa,
                1.0 / r.factor,
                r.implied_k1(job.parameters.k1())
            );
            for p in &comparison.points {
                print_point(&p.point, p.rescaled);
            }
        }
        None => println!(
            "no uniaxial stress near e = {}: nothing to rescale",
            data[0].e
        ),
    }
    let loaded: Vec<(f64, f64)> = result
        .curve
        .records
        .iter()
        .filter(|r| {
            (r.stage == "isotropic" || r.stage == "compaction") && r.sigma_mean_pa > LOADED_PA
        })
        .map(|r| (r.sigma_mean_pa, r.e))
        .collect();
    let (lambda, n) = if saline {
        TABLE_4_6_NACL
    } else {
        TABLE_4_6_WATER
    };
    match CompressionLine::fit(&loaded) {
        Some(line) => println!(
            "isotropic compression line (mean stress > 1 kPa, {} samples): λ = {:.3}, N = {:.3} (rms {:.3}); table 4.6: λ = {lambda}, N = {n}",
            line.points, line.slope, line.n, line.rms_residual
        ),
        None => println!("isotropic compression line: fewer than two loaded samples"),
    }
    Ok(())
}

const fn point(sigma_v_kpa: f64, e: f64) -> MeasuredPoint {
    MeasuredPoint { sigma_v_kpa, e }
}

/// Prints the uniaxial void ratio at a data stress.
fn print_point(p: &MeasuredPoint, estimate: Option<Estimate>) {
    let (kpa, e_data) = (p.sigma_v_kpa, p.e);
    match estimate {
        Some(s) => println!(
            "  σ_zz = {kpa:>6} kPa: e = {:.4}, data {e_data}, error {:+.4}",
            s.e, s.error
        ),
        None => {
            println!("  σ_zz = {kpa:>6} kPa: not reached in the uniaxial stage (data e = {e_data})")
        }
    }
}
