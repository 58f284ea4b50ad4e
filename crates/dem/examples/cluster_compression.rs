//! Uniaxial compression of one cluster (thesis §3.2, table 3.1): the mean
//! equivalent stiffness k_eq over several generated clusters for each of the
//! four rows of the table (`cluster::compression` says how it is measured).
//!
//! `cargo run --release -p smectite-dem --example cluster_compression -- [SEEDS]`
//!
//! One cluster of 50 gives k_eq within a factor of about 3 either way
//! (breakages), so rows are compared by their means over SEEDS (default 12)
//! clusters, with the standard error.

use smectite_dem::cluster::compression::{Compression, equivalent_stiffness};
use smectite_dem::cluster::generate::{ClusterSpec, generate};
use smectite_dem::sample::laws::intra_cluster_law;
use smectite_dem::sample::parameters::DualPorosityParameters;

/// Table 3.1: μ, δ0, D_s and the thesis's R and k_eq [kN/m].
const TABLE: [(f64, f64, f64, f64, f64); 4] = [
    (0.5, 0.1, 1.2, 80.4, 8.01),
    (0.5, 0.3, 1.2, 71.0, 39.7),
    (0.0, 0.1, 1.2, 80.2, 3.46),
    (0.5, 0.1, 1.0, 79.5, 6.04),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seeds: u64 = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(12);
    println!("{seeds} clusters of 50 per row");
    println!("mu   delta0 D_s  | R_hat  k_eq mean ± s.e. [kN/m] | thesis R  k_eq[kN/m]");
    for (mu, delta0, dispersity, r_thesis, k_thesis) in TABLE {
        // "The stiffness of a single microparticle is set to 10 kN/m"; kc = 0.2 k2
        // and kt = 2/7 k1 as in the MercuryDPM cluster examples.
        let p = DualPorosityParameters {
            k1_n_per_m: 1e4,
            rk_c: 0.2,
            rk_t: 2.0 / 7.0,
            mu,
            size_dispersity: dispersity,
            penetration_depth_max: delta0,
            ..DualPorosityParameters::thesis_water()
        };
        let law = intra_cluster_law(&p)?;
        let how = Compression {
            law,
            density: p.density_kg_per_m3,
            strain_per_step: 1e-5,
            displacement_over_radius: 0.3,
        };
        let (mut radii, mut stiffnesses) = (Vec::new(), Vec::new());
        for seed in 0..seeds {
            let cluster = generate(
                &ClusterSpec {
                    particles: 50,
                    mean_radius: p.particle_radius_m,
                    size_dispersity: dispersity,
                    density: p.density_kg_per_m3,
                    law,
                    energy_ratio_tolerance: 1e-8,
                    seed,
                },
                1,
            )?;
            radii.push(cluster.report.relative_radius);
            stiffnesses.push(equivalent_stiffness(&cluster, &how)? / 1e3);
        }
        let n = seeds as f64;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
        let k = mean(&stiffnesses);
        let se = (stiffnesses.iter().map(|x| (x - k).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        println!(
            "{mu:<4} {delta0:<6} {dispersity:<4} | {:<6.2} {k:>6.2} ± {se:<5.2}               | {r_thesis:<9} {k_thesis}",
            mean(&radii)
        );
    }
    Ok(())
}
