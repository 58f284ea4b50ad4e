//! A linear head-on collision integrated by the engine: contact duration and
//! restitution against eqs. 2.4 and 2.5, and energy conservation without damping.

use smectite_dem::contact::{
    ContactLaw, ContactLaws, Damping, LinearNormal, STEPS_PER_COLLISION, collision_time,
    damping_for_restitution, recommended_time_step, restitution,
};
use smectite_dem::{Domain, Particles, Settings, Simulation, Vec3};

const RADIUS: f64 = 1e-3;
const DENSITY: f64 = 2650.0;
const STIFFNESS: f64 = 1e3;
const SPEED: f64 = 0.1;

/// Two equal spheres approaching along x at relative speed `SPEED`, a gap of
/// a few steps apart, damped for restitution `e`, with dt = t_c/`steps_per_tc`.
/// Returns the simulation and t_c.
fn collision(e: f64, steps_per_tc: f64) -> (Simulation, f64) {
    let mut particles = Particles::new();
    let a = particles.push_sphere(Vec3::zeros(), RADIUS, DENSITY, 0);
    let m_eff = particles.mass[a] / 2.0;
    let gamma = if e < 1.0 {
        damping_for_restitution(STIFFNESS, e, m_eff).unwrap()
    } else {
        0.0
    };
    let damping = Damping::Absolute(gamma);
    assert!((restitution(STIFFNESS, damping, m_eff).unwrap() - e).abs() <= 1e-12);
    let tc = collision_time(STIFFNESS, damping, m_eff).unwrap();
    let dt = tc / steps_per_tc;
    let gap = 3.5 * SPEED * dt;
    let b = particles.push_sphere(Vec3::new(2.0 * RADIUS + gap, 0.0, 0.0), RADIUS, DENSITY, 0);
    particles.velocity[a] = Vec3::x() * (SPEED / 2.0);
    particles.velocity[b] = Vec3::x() * (-SPEED / 2.0);
    let law = ContactLaw::new(LinearNormal::new(STIFFNESS, damping).unwrap());
    let settings = Settings::new(dt, 0.2 * RADIUS);
    let sim =
        Simulation::new(particles, ContactLaws::uniform(law), Domain::Open, settings).unwrap();
    (sim, tc)
}

fn overlap(sim: &Simulation) -> f64 {
    let p = sim.particles();
    2.0 * RADIUS - (p.position[1] - p.position[0]).norm()
}

fn approach_speed(sim: &Simulation) -> f64 {
    let p = sim.particles();
    (p.velocity[0] - p.velocity[1]).x
}

/// Runs the collision through; returns its duration, with the times the
/// overlap crosses 0 found by linear interpolation between steps (exact at
/// the entry, where the spheres move uniformly), and the restitution.
fn measure(sim: &mut Simulation) -> (f64, f64) {
    let v_in = approach_speed(sim);
    let (mut entry, mut prev) = (None, overlap(sim));
    loop {
        let t_prev = sim.time();
        sim.step().unwrap();
        let now = overlap(sim);
        let crossing = t_prev + (sim.time() - t_prev) * prev / (prev - now);
        match entry {
            None if now > 0.0 => entry = Some(crossing),
            Some(t_in) if now <= 0.0 => return (crossing - t_in, -approach_speed(sim) / v_in),
            _ => {}
        }
        prev = now;
        assert!(sim.step_count() < 10_000, "the spheres did not separate");
    }
}

#[test]
fn duration_and_restitution_follow_the_damped_oscillator() {
    // 1%: at dt = t_c/50 the contact is resolved by ~50 steps, and the
    // dashpot sees the velocity half a step late (velocity Verlet in
    // MercuryDPM's order), which shifts e by ~(dt/2t_c)(1 − e²)|ln e|. For
    // e ≥ 0.8 both effects stay below 0.3% (measured at e = 0.8: duration
    // −0.24%, restitution −0.16%); at e = 0.5 the lag alone reaches 1.4%.
    for e in [0.8, 0.9, 1.0] {
        let (mut sim, tc) = collision(e, STEPS_PER_COLLISION);
        assert_eq!(sim.settings().dt, recommended_time_step(tc));
        let (duration, measured_e) = measure(&mut sim);
        assert!(
            (duration / tc - 1.0).abs() <= 0.01,
            "e = {e}: duration {duration} vs t_c {tc}"
        );
        assert!(
            (measured_e / e - 1.0).abs() <= 0.01,
            "e = {e}: measured restitution {measured_e}"
        );
    }
}

#[test]
fn undamped_collision_conserves_energy() {
    // Velocity Verlet conserves the energy of a smooth force to O(dt²) while
    // in contact and returns it after the contact to O((dt/t_c)³), since the
    // force has a kink at δ = 0. Over the phases of the contact start between
    // steps the engine loses at most 2.6e-5 of the energy at t_c/50, 4e-7 at
    // t_c/200 and 5e-8 at t_c/400: t_c/400 leaves the 1e-6 bound a margin of 20.
    let (mut sim, tc) = collision(1.0, 400.0);
    let energy = |sim: &Simulation| {
        let m = sim.measures();
        m.kinetic_energy + m.rotational_energy + m.elastic_energy
    };
    let e0 = energy(&sim);
    let dt = sim.settings().dt;
    // During the contact: the harmonic oscillator's shadow energy differs from
    // the true one by at most (ω dt)²/4 relative; (ω dt)² = (π dt/t_c)² bounds it.
    let omega_dt_sq = (std::f64::consts::PI * dt / tc).powi(2);
    let mut touched = false;
    while !(touched && overlap(&sim) <= 0.0) {
        sim.step().unwrap();
        touched |= overlap(&sim) > 0.0;
        assert!((energy(&sim) / e0 - 1.0).abs() <= omega_dt_sq);
    }
    let e1 = energy(&sim);
    assert!(
        (e1 / e0 - 1.0).abs() <= 1e-6,
        "energy {e0} before, {e1} after the collision"
    );
    assert!((approach_speed(&sim) / SPEED + 1.0).abs() <= 1e-6);
}
