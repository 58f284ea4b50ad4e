//! Generates clusters of N particles for several penetration depths and
//! compares their radius and solid fraction with eqs. 3.3 and 3.4.
//!
//! `cargo run --release -p smectite-dem --example cluster_generate -- [N] [seeds] [rk_c] [mu] [rk_t]`
//! (the law is table 4.5's unless rk_c, μ or rk_t are given).

use smectite_dem::cluster::generate::{ClusterSpec, generate};
use smectite_dem::cluster::relations;
use smectite_dem::sample::laws::intra_cluster_law;
use smectite_dem::sample::parameters::DualPorosityParameters;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(50);
    let seeds: u64 = args.next().map(|a| a.parse()).transpose()?.unwrap_or(3);
    let thesis = DualPorosityParameters::thesis_water();
    let mut next = |default: f64| -> Result<f64, std::num::ParseFloatError> {
        Ok(args
            .next()
            .map(|a| a.parse())
            .transpose()?
            .unwrap_or(default))
    };
    let (rk_c, mu, rk_t) = (next(thesis.rk_c)?, next(thesis.mu)?, next(thesis.rk_t)?);
    println!("N = {n}, {seeds} seeds per δ0, rk_c = {rk_c}, μ = {mu}, rk_t = {rk_t}, D_s = 1.2");
    println!(
        "delta0  R_hat(eq3.3)  R_hat(mean)  err%   zeta(eq3.4)  zeta(mean)  err%   zeta_int(mean)  err%   mean_overlap  steps   settled  wall_s"
    );
    for delta0 in [0.1, 0.123, 0.2, 0.251] {
        let params = DualPorosityParameters {
            penetration_depth_max: delta0,
            rk_c,
            mu,
            rk_t,
            ..thesis
        };
        let (mut radius, mut zeta, mut interior, mut overlap, mut steps, mut settled) =
            (0.0, 0.0, 0.0, 0.0, 0, 0);
        let start = Instant::now();
        for seed in 0..seeds {
            let spec = ClusterSpec {
                particles: n,
                mean_radius: params.particle_radius_m,
                size_dispersity: params.size_dispersity,
                density: params.density_kg_per_m3,
                law: intra_cluster_law(&params)?,
                energy_ratio_tolerance: 1e-8,
                seed,
            };
            let c = generate(&spec, 1)?;
            radius += c.report.relative_radius / seeds as f64;
            zeta += c.report.solid_fraction / seeds as f64;
            interior += c.report.interior_solid_fraction / seeds as f64;
            overlap += c.report.mean_relative_overlap / seeds as f64;
            steps += c.report.steps;
            settled += usize::from(c.report.settled);
        }
        let (r_eq, z_eq) = (
            relations::relative_radius(n, delta0),
            relations::solid_fraction(delta0),
        );
        println!(
            "{delta0:<7} {r_eq:<13.3} {radius:<12.3} {:<6.1} {z_eq:<12.3} {zeta:<11.3} {:<6.1} {interior:<15.3} {:<6.1} {overlap:<13.4} {:<7} {settled}/{seeds}    {:.2}",
            100.0 * (radius / r_eq - 1.0),
            100.0 * (zeta / z_eq - 1.0),
            100.0 * (interior / z_eq - 1.0),
            steps / seeds,
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
