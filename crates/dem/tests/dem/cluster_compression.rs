//! Single-cluster uniaxial compression (thesis §3.2, table 3.1): the trends
//! of the equivalent stiffness k_eq with the penetration depth max δ0 and
//! with friction, over twelve clusters of 50 per case (seeds 0–11).
//!
//! One cluster's k_eq scatters by a factor of about 3 either way (internal
//! breakages), so the cases are compared by their means. Measured
//! (`examples/cluster_compression.rs`, 12 seeds): 1.23 ± 0.15 kN/m at
//! μ = 0.5, δ0 = 0.1; 0.77 ± 0.12 without friction (ratio 0.63; table 3.1:
//! 3.46/8.01 = 0.43); 3.35 ± 0.46 at δ0 = 0.3 (ratio 2.7; table 3.1: 5.0).
//! The magnitudes are 4–12x below table 3.1's, whose k_eq is a mean force
//! labelled kN/m and whose cluster size is not stated, so only trends are
//! asserted.

use rayon::prelude::*;
use smectite_dem::cluster::compression::{Compression, equivalent_stiffness};
use smectite_dem::cluster::generate::{ClusterSpec, generate};
use smectite_dem::sample::laws::intra_cluster_law;
use smectite_dem::sample::parameters::DualPorosityParameters;

const SEEDS: u64 = 12;

/// Mean k_eq [N/m] over the seeds for friction μ and penetration depth δ0,
/// with the thesis's single-particle stiffness 10 kN/m (kc = 0.2 k2,
/// kt = 2/7 k1 as in MercuryDPM's cluster examples).
fn mean_stiffness(mu: f64, delta0: f64) -> f64 {
    let p = DualPorosityParameters {
        k1_n_per_m: 1e4,
        rk_c: 0.2,
        rk_t: 2.0 / 7.0,
        mu,
        penetration_depth_max: delta0,
        ..DualPorosityParameters::thesis_water()
    };
    let law = intra_cluster_law(&p).unwrap();
    let how = Compression {
        law,
        density: p.density_kg_per_m3,
        strain_per_step: 1e-5,
        displacement_over_radius: 0.3,
    };
    let total: f64 = (0..SEEDS)
        .into_par_iter()
        .map(|seed| {
            let spec = ClusterSpec {
                particles: 50,
                mean_radius: p.particle_radius_m,
                size_dispersity: p.size_dispersity,
                density: p.density_kg_per_m3,
                law,
                energy_ratio_tolerance: 1e-8,
                seed,
            };
            equivalent_stiffness(&generate(&spec, 1).unwrap(), &how).unwrap()
        })
        .collect::<Vec<f64>>()
        .iter()
        .sum();
    total / SEEDS as f64
}

#[test]
fn k_eq_grows_with_the_penetration_depth_and_drops_without_friction() {
    let reference = mean_stiffness(0.5, 0.1);
    let deeper = mean_stiffness(0.5, 0.3);
    let frictionless = mean_stiffness(0.0, 0.1);
    // δ0 0.1 → 0.3: measured ×2.7 (standard errors 12–14 %); ×2 is the bound.
    assert!(
        deeper > 2.0 * reference,
        "k_eq(δ0 = 0.3) = {deeper:.1} N/m against {reference:.1} N/m at 0.1"
    );
    // No friction: measured ×0.63, 2.4 standard errors below 1; 0.8 is the bound.
    assert!(
        frictionless < 0.8 * reference,
        "k_eq(μ = 0) = {frictionless:.1} N/m against {reference:.1} N/m at μ = 0.5"
    );
}
