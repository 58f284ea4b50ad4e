//! Uniaxial compression of one cluster and its equivalent stiffness k_eq
//! (thesis §3.2, table 3.1).
//!
//! The cluster sits in a periodic box whose z side just spans it, so it is
//! pressed against its own image (the image acts as the wall; the contact
//! uses the cluster's own law, adhesion included); x and y are wide enough
//! for no lateral contact. z shrinks at a constant strain per step until the
//! displacement is Z̄ (the thesis: 0.3 R). The force is F = σ_zz L_x L_y and
//! k_eq = 2/Z̄² ∫₀^Z̄ F dz, the stiffness of the linear spring that stores the
//! same work (the thesis's (1/Z̄)∫F dz is a force; this is its stiffness form).

use super::generate::{ClusterError, GeneratedCluster};
use crate::contact::{ContactLaw, ContactLaws};
use crate::sample::assemble::seed_bonds;
use crate::{AxisControl, Domain, Particles, PeriodicBox, Settings, Simulation, Vec3};

/// Steps between two force samples of the work integral.
const SAMPLE_STEPS: u64 = 100;
/// Box side across the loading axis, in cluster radii: no lateral images touch.
const LATERAL_SIDE_IN_RADII: f64 = 4.0;

/// How to compress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compression {
    /// The law of the cluster's contacts (the one it was generated with).
    pub law: ContactLaw,
    /// Particle density [kg/m³].
    pub density: f64,
    /// Strain of the z side per step (positive; the thesis's 1e-5 and below).
    pub strain_per_step: f64,
    /// Z̄ over the cluster's eq.-3.1 radius (the thesis: 0.3).
    pub displacement_over_radius: f64,
}

/// k_eq [N/m] of `cluster` compressed as `how` says.
pub fn equivalent_stiffness(
    cluster: &GeneratedCluster,
    how: &Compression,
) -> Result<f64, ClusterError> {
    let t = &cluster.template;
    let radius = t.shape.radius;
    let (z_lo, z_hi) = t
        .positions
        .iter()
        .zip(&t.radii)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (x, r)| {
            (lo.min(x.z - r), hi.max(x.z + r))
        });
    let (side, height) = (LATERAL_SIDE_IN_RADII * radius, z_hi - z_lo);
    let lower = Vec3::new(-side / 2.0, -side / 2.0, z_lo);
    let mut particles = Particles::new();
    for (x, &r) in t.positions.iter().zip(&t.radii) {
        particles.push_sphere(*x, r, how.density, 0);
    }
    let lightest = particles.mass.iter().cloned().fold(f64::INFINITY, f64::min);
    let dt = how.law.recommended_time_step(0.5 * lightest)?;
    let mean_radius = t.radii.iter().sum::<f64>() / t.radii.len() as f64;
    let domain = Domain::Periodic(PeriodicBox::new(lower, Vec3::new(side, side, height))?);
    let mut sim = Simulation::new(
        particles,
        ContactLaws::uniform(how.law),
        domain,
        Settings::new(dt, 0.2 * mean_radius),
    )?;
    seed_bonds(&mut sim, &t.bonds);
    sim.set_control(2, AxisControl::StrainPerStep(-how.strain_per_step))?;
    let target = how.displacement_over_radius * radius;
    let (mut work, mut last_z, mut last_f) = (0.0, 0.0, 0.0);
    while last_z < target {
        sim.run(SAMPLE_STEPS)?;
        let lengths = sim
            .domain()
            .periodic_box()
            .expect("the compression box is periodic")
            .lengths;
        let stress = sim
            .measures()
            .periodic
            .expect("a periodic box has a stress");
        let force =
            (stress.contact_stress[(2, 2)] + stress.kinetic_stress[(2, 2)]) * lengths.x * lengths.y;
        let z = height - lengths.z;
        work += 0.5 * (force + last_f) * (z - last_z);
        (last_z, last_f) = (z, force);
    }
    Ok(2.0 * work / (last_z * last_z))
}
