//! A preset at its fixed rates against the same with a quasi-static adaptive
//! rate (`spec::AdaptiveRate`), stage by stage: steps, wall time, the
//! largest K/U and inertia number while loaded, and the uniaxial curve.
//!
//! `cargo run --release -p smectite-dem --example adaptive_rate -- PRESET CLUSTERS PARTICLES RATE_SCALE THREADS SEED MODE [I_MAX KU_MAX MIN MAX LOADED_PA UNJAMMED_I OUT]`
//! MODE is `fixed`, `adaptive` or `both`; the adaptive settings default to
//! the thesis's limits as targets (1e-3, 1e-5), strains per step from
//! 1e-8 to 1e-4, all multiplied by RATE_SCALE like the preset's rates, and
//! the presets' jamming stress (1 kPa) as the loaded threshold, and no
//! inertia number counted as unjammed (`inf`). With OUT,
//! each run's curve and diagnostics go to OUT/fixed and OUT/adaptive.

use smectite_dem::protocol::curve::UNIAXIAL_STAGE;
use smectite_dem::protocol::presets::preset;
use smectite_dem::protocol::spec::AdaptiveRate;
use smectite_dem::protocol::{Flow, ProtocolJob, RunOptions, run};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.into());
    let name = arg(0, "febex-water-nc");
    let p = preset(&name).ok_or_else(|| format!("unknown preset {name}"))?;
    let mut sample = p.sample;
    sample.clusters = arg(1, "20").parse()?;
    sample.particles_per_cluster = arg(2, "20").parse()?;
    let scale: f64 = arg(3, "10").parse()?;
    let threads: usize = arg(4, "1").parse()?;
    let seed: u64 = arg(5, "5").parse()?;
    let mode = arg(6, "both");
    let adaptive = AdaptiveRate {
        inertia_number_max: arg(7, "1e-3").parse()?,
        kinetic_over_elastic_max: arg(8, "1e-5").parse()?,
        min_strain_per_step: arg(9, "1e-8").parse()?,
        max_strain_per_step: arg(10, "1e-4").parse()?,
        loaded_above_pa: arg(11, "1e3").parse()?,
        unjammed_inertia_number: arg(12, "inf").parse()?,
    };
    let out_dir = args.get(13).map(std::path::PathBuf::from);
    let fixed = p.protocol.clone();
    let runs = match mode.as_str() {
        "fixed" => vec![("fixed", fixed)],
        "adaptive" => vec![("adaptive", fixed.with_adaptive_rate(adaptive))],
        _ => vec![
            ("fixed", fixed.clone()),
            ("adaptive", fixed.with_adaptive_rate(adaptive)),
        ],
    };
    for (label, protocol) in runs {
        let job = ProtocolJob {
            parameters: p.model,
            protocol: protocol.with_strain_rate_scaled(scale),
            sample,
            seed,
        };
        let options = RunOptions {
            threads,
            output_dir: None,
        };
        let mut records = 0u64;
        let out = run(&job, &options, &mut |p| {
            records += 1;
            if records.is_multiple_of(20) {
                let r = p.record;
                eprintln!(
                    "{label} {} step {} e {:.4} σzz {:.3e} σm {:.3e} K/U {:.1e} I {:.1e} [{:.0} s]",
                    r.stage,
                    r.step,
                    r.e,
                    r.sigma_zz_pa,
                    r.sigma_mean_pa,
                    r.ke_over_ue,
                    r.inertia_number,
                    p.stage_wall_s
                );
            }
            Flow::Continue
        })?;
        println!(
            "{label}: {} particles, seed {seed}, rates ×{scale}",
            out.diagnostics.particles
        );
        println!("| stage | steps | wall s | max K/U | max I | stopped by |");
        println!("|---|---|---|---|---|---|");
        let mut total = 0;
        for s in &out.diagnostics.stages {
            total += s.steps;
            println!(
                "| {} | {} | {:.1} | {:.2e} | {:.2e} | {} |",
                s.name,
                s.steps,
                s.wall_time_s,
                s.max_ke_over_ue,
                s.max_inertia_number,
                s.stopped_by
            );
        }
        println!(
            "| total | {total} | {:.1} | | | |",
            out.diagnostics.wall_time_s
        );
        println!(
            "particle-steps: {:.3e}",
            out.diagnostics.particle_steps as f64
        );
        let curve: Vec<String> = out
            .curve
            .stage(UNIAXIAL_STAGE)
            .step_by(10)
            .map(|r| format!("{:.4}:{:.4e}", r.e, r.sigma_zz_pa))
            .collect();
        println!("uniaxial e:σ_zz every 10 records: {}", curve.join(" "));
        if let Some(dir) = &out_dir {
            let dir = dir.join(label);
            std::fs::create_dir_all(&dir)?;
            out.curve.write_files(&dir)?;
            std::fs::write(
                dir.join("diagnostics.json"),
                serde_json::to_string_pretty(&out.diagnostics)?,
            )?;
        }
    }
    Ok(())
}
