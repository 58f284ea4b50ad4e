//! The peers' benchmark (`bench/dem-peers/RESULTS.md`): the dense packing
//! compressed along z as LAMMPS `gran/hooke/history` and LIGGGHTS ran it.

use crate::contact::{
    ContactLaw, ContactLaws, Damping, LinearNormal, SlidingFriction, SpringRotation,
};
use crate::domain::{AxisControl, Domain};
use crate::error::DemError;
use crate::io::dense::Packing;
use crate::particles::Particles;
use crate::settings::Settings;
use crate::simulation::Simulation;

/// Particle density [kg/m³].
pub const DENSITY: f64 = 2650.0;
/// Normal stiffness k_n [N/m].
pub const NORMAL_STIFFNESS: f64 = 1000.0;
/// Normal damping per effective mass γ_n [1/s] (e = 0.5 for two mean spheres).
pub const NORMAL_DAMPING: f64 = 3.72884761730072e6;
/// Tangential stiffness k_t [N/m].
pub const TANGENTIAL_STIFFNESS: f64 = 500.0;
/// Friction coefficient μ.
pub const FRICTION: f64 = 0.3;
/// Time step [s]: t_c/50 for two mean spheres.
pub const TIME_STEP: f64 = 7.435510932052605e-9;
/// Verlet skin [m] (0.2 mean radius).
pub const SKIN: f64 = 2.68e-6;
/// Engineering strain of the z side per step: L_z^n = L_z^0 (1 − 1e-6 n).
pub const STRAIN_PER_STEP: f64 = 1e-6;

/// F_n = k_n δ − m_eff γ_n v_n, tangential history spring with Coulomb limit,
/// projected on the tangent plane each step, no tangential damping.
pub fn law() -> ContactLaw {
    let normal = LinearNormal::new(NORMAL_STIFFNESS, Damping::PerEffectiveMass(NORMAL_DAMPING))
        .expect("valid constants");
    let sliding = SlidingFriction::new(TANGENTIAL_STIFFNESS, Damping::NONE, FRICTION)
        .expect("valid constants");
    ContactLaw::new(normal)
        .with_sliding(sliding)
        .with_spring_rotation(SpringRotation::Projection)
}

/// The timed segment: `packing` at rest with no history, z compressed at a
/// constant boundary velocity, x and y fixed, on `threads` threads.
pub fn simulation(packing: &Packing, threads: usize) -> Result<Simulation, DemError> {
    let mut particles = Particles::new();
    for (x, r) in packing.position.iter().zip(&packing.radius) {
        particles.push_sphere(*x, *r, DENSITY, 0);
    }
    // Memory order follows space (the peers sort atoms likewise): fewer cache misses.
    particles.sort_spatially(2.0 * SKIN + 2.0 * packing.radius.iter().copied().fold(0.0, f64::max));
    let settings = Settings {
        threads,
        ..Settings::new(TIME_STEP, SKIN)
    };
    let domain = Domain::Periodic(packing.periodic_box);
    let mut sim = Simulation::new(particles, ContactLaws::uniform(law()), domain, settings)?;
    let length_per_step = -STRAIN_PER_STEP * packing.periodic_box.lengths.z;
    sim.set_control(2, AxisControl::LengthPerStep(length_per_step))?;
    Ok(sim)
}
