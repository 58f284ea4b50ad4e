//! MercuryDPM's two numeric contact-law unit tests (`mercurydpm-algorithms.md`
//! §6.1, §6.2) run through the engine: the final positions and velocities
//! match the published ones to 1e-9.
//!
//! Why 1e-9: MercuryDPM asserts 1e-10 (§6.1) and 1e-7 (§6.2) and prints 15
//! digits; the reference harnesses of the spec's appendices reproduce them
//! to 2e-15 and 1e-13. Our operations differ from the harnesses' only in the
//! order of a few roundings (e.g. the contact-point lever arm), which a
//! stable, non-chaotic trajectory amplifies far less than 1e-9.

use smectite_dem::contact::{
    ContactLaw, ContactLaws, Damping, HystereticNormal, HystereticParams, LinearNormal,
    SlidingFriction, stiffness_and_damping,
};
use smectite_dem::{Domain, Particles, Settings, Simulation, Vec3};
use std::f64::consts::PI;

const TOL: f64 = 1e-9;
const DENSITY: f64 = 6.0 / PI;

fn assert_close(what: &str, actual: Vec3, expected: Vec3) {
    let err = (actual - expected).amax();
    assert!(
        err <= TOL,
        "{what}: {actual:?} differs from {expected:?} by {err:e}"
    );
}

/// Steps while t < t_max, t accumulated by summation as in MercuryDPM.
fn run_until(sim: &mut Simulation, t_max: f64) {
    while sim.time() < t_max {
        sim.step().unwrap();
    }
}

/// §6.1: two unit-mass spheres (r = 0.5) collide head on with relative speed
/// sqrt(2 k1)·χ δ*; k1 = 100, k2* = 500, kc = 100, φ = 0.05, no damping.
/// Returns the final x position and x velocity of the left particle.
fn plastic_collision(chi: f64) -> (f64, f64) {
    let (r, k1, k2_max) = (0.5, 100.0, 500.0);
    let normal = HystereticNormal::new(HystereticParams {
        k1,
        k2_max,
        kc: 100.0,
        penetration_depth_max: 0.05,
        damping: Damping::NONE,
        constant_unloading_stiffness: false,
    })
    .unwrap();
    let r_eff = r * r / (r + r);
    let v = (k1 * (chi * normal.fluid_overlap(r_eff)).powi(2) * 2.0).sqrt();
    let mut particles = Particles::new();
    for (x, vx) in [(1.0, v / 2.0), (2.0, -v / 2.0)] {
        let k = particles.push_sphere(Vec3::new(x, 1.0, 1.0), r, DENSITY, 0);
        // The unit test's mass is exactly 1 (the density gives it to rounding).
        particles.mass[k] = 1.0;
        particles.inertia[k] = 0.4 * r * r;
        particles.velocity[k] = Vec3::new(vx, 0.0, 0.0);
    }
    // MercuryDPM's dt = 2·computeTimeStep(m̄ = 1) = 2·0.02π/sqrt(k2*/(m̄/2)).
    let dt = 2.0 * 0.02 * PI / (k2_max / (0.5 * 1.0)).sqrt();
    let laws = ContactLaws::uniform(ContactLaw::new(normal));
    let mut sim = Simulation::new(particles, laws, Domain::Open, Settings::new(dt, 0.1)).unwrap();
    run_until(&mut sim, dt * 100.0);
    let p = sim.particles();
    // Nothing acts across x, so y, z and the spin stay exactly as they were.
    assert_eq!(p.position[0].yz(), nalgebra::Vector2::new(1.0, 1.0));
    assert_eq!(p.angular_velocity[0], Vec3::zeros());
    (p.position[0].x, p.velocity[0].x)
}

#[test]
fn plastic_adhesive_collision_at_four_impact_speeds() {
    // §6.1 table: χ < 1 stays below δ* (plastic loading, unloading and
    // adhesive detachment), χ > 1 enters the k2* branch.
    for (chi, x, v) in [
        (0.34, 0.995546292935715, -0.032721738352012),
        (0.69, 1.00695193269955, -0.0138683231953154),
        (1.1, 1.00840467123501, -0.0204655358555405),
        (1.37, 0.969386085767181, -0.163049415300304),
    ] {
        let (x_end, v_end) = plastic_collision(chi);
        assert_close(
            &format!("χ = {chi}"),
            Vec3::new(x_end, v_end, 0.0),
            Vec3::new(x, v, 0.0),
        );
    }
}

#[test]
fn particle_rolls_off_a_fixed_particle_under_gravity() {
    // §6.2: linear spring-dashpot from (t_c = 1e-3, e = 0.2, m̄ = 1/8), sliding
    // spring k_t = 2/7 k, no tangential damping, μ = 1e20 (always sticking),
    // MercuryDPM's first-order spring rotation; r = 0.25, density 6/π.
    let (k, gamma) = stiffness_and_damping(1e-3, 0.2, 1.0 / 16.0).unwrap();
    let law = ContactLaw::new(LinearNormal::new(k, Damping::Absolute(gamma)).unwrap())
        .with_sliding(SlidingFriction::new(k * 2.0 / 7.0, Damping::NONE, 1e20).unwrap());
    let mut particles = Particles::new();
    let fixed = particles.push_sphere(Vec3::new(0.5, 0.5, 0.25), 0.25, DENSITY, 0);
    particles.fixed[fixed] = true;
    let moving = particles.push_sphere(Vec3::new(0.5, 0.5, 0.75), 0.25, DENSITY, 0);
    particles.velocity[moving] = Vec3::new(0.1, 0.0, 0.0);
    let settings = Settings {
        gravity: Vec3::new(0.0, 0.0, -1.0),
        ..Settings::new(2e-5, 0.05)
    };
    let mut sim =
        Simulation::new(particles, ContactLaws::uniform(law), Domain::Open, settings).unwrap();
    run_until(&mut sim, 2.5);
    let p = sim.particles();
    assert_eq!(p.position[fixed], Vec3::new(0.5, 0.5, 0.25));
    assert_eq!(p.velocity[fixed], Vec3::zeros());
    assert_close(
        "x",
        p.position[moving],
        Vec3::new(0.961524052956078, 0.5, 0.450153103106219),
    );
    assert_close(
        "v",
        p.velocity[moving],
        Vec3::new(0.325869890236916, 0.0, -0.623251003973752),
    );
    assert_close(
        "ω",
        p.angular_velocity[moving],
        Vec3::new(0.0, 2.11896618998424, 0.0),
    );
}
