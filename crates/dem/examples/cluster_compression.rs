//! Uniaxial compression of one cluster (thesis §3.2, table 3.1): the
//! equivalent stiffness k_eq for the four clusters of the table.
//!
//! `cargo run --release -p smectite-dem --example cluster_compression`
//!
//! The cluster sits in a periodic box whose z side just spans it, so it is
//! pressed against its own image (the image acts as the wall; the contact
//! uses the cluster's own law, adhesion included); x and y are wide enough
//! for no lateral contact. z shrinks by 1e-5 per step until the
//! displacement is Z̄ = 0.3 R. The force is F = σ_zz L_x L_y and
//! k_eq = 2/Z̄² ∫₀^Z̄ F dz, the stiffness of the linear spring that stores the
//! same work (the thesis's (1/Z̄)∫F dz is a force; this is its stiffness form).

use smectite_dem::cluster::generate::{ClusterSpec, generate};
use smectite_dem::contact::ContactLaws;
use smectite_dem::sample::assemble::seed_bonds;
use smectite_dem::sample::laws::intra_cluster_law;
use smectite_dem::sample::parameters::DualPorosityParameters;
use smectite_dem::{AxisControl, Domain, Particles, PeriodicBox, Settings, Simulation, Vec3};

/// Table 3.1: μ, δ0, D_s and the thesis's R and k_eq [kN/m].
const TABLE: [(f64, f64, f64, f64, f64); 4] = [
    (0.5, 0.1, 1.2, 80.4, 8.01),
    (0.5, 0.3, 1.2, 71.0, 39.7),
    (0.0, 0.1, 1.2, 80.2, 3.46),
    (0.5, 0.1, 1.0, 79.5, 6.04),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("mu   delta0 D_s  | R_hat  k_eq[kN/m] | thesis R  k_eq[kN/m]");
    for (mu, delta0, dispersity, r_thesis, k_thesis) in TABLE {
        // "The stiffness of a single microparticle is set to 10 kN/m"; kc = k1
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
        let spec = ClusterSpec {
            particles: 50,
            mean_radius: p.particle_radius_m,
            size_dispersity: dispersity,
            density: p.density_kg_per_m3,
            law,
            energy_ratio_tolerance: 1e-8,
            seed: 3,
        };
        let cluster = generate(&spec, 1)?;
        let t = &cluster.template;
        let radius = t.shape.radius;
        let z_lo = t
            .positions
            .iter()
            .zip(&t.radii)
            .map(|(x, r)| x.z - r)
            .fold(f64::INFINITY, f64::min);
        let z_hi = t
            .positions
            .iter()
            .zip(&t.radii)
            .map(|(x, r)| x.z + r)
            .fold(f64::NEG_INFINITY, f64::max);
        let (side, height) = (4.0 * radius, z_hi - z_lo);
        let lower = Vec3::new(-side / 2.0, -side / 2.0, z_lo);
        let mut particles = Particles::new();
        for (x, &r) in t.positions.iter().zip(&t.radii) {
            particles.push_sphere(*x, r, p.density_kg_per_m3, 0);
        }
        let dt = law.recommended_time_step(
            0.5 * particles.mass.iter().cloned().fold(f64::INFINITY, f64::min),
        )?;
        let domain = Domain::Periodic(PeriodicBox::new(lower, Vec3::new(side, side, height))?);
        let mut sim = Simulation::new(
            particles,
            ContactLaws::uniform(law),
            domain,
            Settings::new(dt, 0.2 * p.particle_radius_m),
        )?;
        seed_bonds(&mut sim, &t.bonds);
        sim.set_control(2, AxisControl::StrainPerStep(-1e-5))?;
        let target = 0.3 * radius;
        let (mut work, mut last_z, mut last_f) = (0.0, 0.0, 0.0);
        loop {
            sim.run(100)?;
            let b = sim.domain().periodic_box().unwrap().lengths;
            let m = sim.measures();
            let s = m.periodic.unwrap();
            let force = (s.contact_stress[(2, 2)] + s.kinetic_stress[(2, 2)]) * b.x * b.y;
            let z = height - b.z;
            work += 0.5 * (force + last_f) * (z - last_z);
            (last_z, last_f) = (z, force);
            if z >= target {
                break;
            }
        }
        let k_eq = 2.0 * work / (last_z * last_z);
        println!(
            "{mu:<4} {delta0:<6} {dispersity:<4} | {:<6.2} {:<10.2} | {r_thesis:<9} {k_thesis}",
            radius / p.particle_radius_m,
            k_eq / 1e3
        );
    }
    Ok(())
}
