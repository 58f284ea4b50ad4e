//! The plain-sphere effects against closed forms: Hertz–Mindlin (LAMMPS
//! `gran/hertz/history`), area cohesion (LIGGGHTS `cohesion sjkr`) and the
//! constant directional rolling torque (LIGGGHTS `rolling_friction cdt`).

use crate::contact_support;

use contact_support::equal_spheres;
use smectite_dem::contact::{
    AreaCohesion, ConstantTorqueRolling, ContactHistory, ContactLaw, ContactLaws, Damping,
    HertzNormal, LawError, LinearNormal, PairKinematics, SlidingFriction, SpringRotation,
};
use smectite_dem::{Domain, Particles, Settings, Simulation, Vec3};
use std::f64::consts::PI;

/// Closed forms evaluated in another order than the law: a few products and
/// a square root each side, so 1e-12 is thousands of ulps and still far
/// below any wrong factor.
const CLOSED_FORM: f64 = 1e-12;

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Spheres of radii `r_p` and `r_i` overlapping by `overlap` along z, at rest.
fn unequal_spheres(r_p: f64, r_i: f64, overlap: f64) -> PairKinematics {
    let (m_p, m_i) = (1e-9 * r_p.powi(3), 1e-9 * r_i.powi(3));
    PairKinematics {
        overlap,
        normal: Vec3::z(),
        distance: r_p + r_i - overlap,
        v_rel: Vec3::zeros(),
        v_centres: Vec3::zeros(),
        w_rel: Vec3::zeros(),
        r_eff: r_p * r_i / (r_p + r_i),
        m_eff: m_p * m_i / (m_p + m_i),
    }
}

#[test]
fn hertz_force_is_k_sqrt_r_eff_overlap_to_three_halves() {
    let k = 2e8;
    let law = ContactLaw::new(HertzNormal::new(k, Damping::NONE).unwrap());
    for overlap in [1e-8, 3e-7, 2e-6] {
        let kin = unequal_spheres(12e-6, 15e-6, overlap);
        let f = law.force(&kin, &mut ContactHistory::default(), 1e-9);
        let expected = k * kin.r_eff.sqrt() * overlap.powf(1.5);
        assert!(rel_err(f.normal_force, expected) <= CLOSED_FORM);
        // The energy is the integral of the force, (2/5) k sqrt(R) δ^{5/2}.
        assert!(rel_err(f.elastic_energy, 0.4 * expected * overlap) <= CLOSED_FORM);
    }
}

#[test]
fn hertz_damping_and_mindlin_spring_scale_with_sqrt_overlap_r_eff() {
    // LAMMPS: f_n = sqrt(δR)(k_n δ − m_eff γ_n v_n), f_t = −sqrt(δR) k_t ξ.
    let (k, gamma, kt, dt) = (2e8, 1e6, 1e8, 1e-9);
    let law = ContactLaw::new(HertzNormal::new(k, Damping::PerEffectiveMass(gamma)).unwrap())
        .with_sliding(SlidingFriction::new(kt, Damping::NONE, 10.0).unwrap())
        .with_spring_rotation(SpringRotation::Projection);
    let (r, m, overlap) = (13e-6, 2.6e-11, 1e-7);
    let (v_n, v_t) = (-0.01, 0.02);
    let kin = equal_spheres(r, m, overlap, Vec3::z(), Vec3::new(v_t, 0.0, v_n));
    let scale = (overlap * kin.r_eff).sqrt();
    let f = law.force(&kin, &mut ContactHistory::default(), dt);
    let normal = scale * (k * overlap - kin.m_eff * gamma * v_n);
    assert!(rel_err(f.normal_force, normal) <= CLOSED_FORM);
    // One step of sliding stretches the spring by v_t dt.
    assert!(rel_err(f.force.x, -scale * kt * v_t * dt) <= CLOSED_FORM);
}

#[test]
fn hertz_collision_time_matches_the_analytic_value() {
    // F = K δ^{3/2}, K = k_n sqrt(R_eff): δ_max = (5 m_eff v²/(4K))^{2/5} and
    // t_c = 2 (δ_max/v) ∫0^1 (1 − x^{5/2})^{-1/2} dx = 2.94327518 δ_max/v
    // (the integral is (2/5) B(2/5, 1/2) = (2/5) Γ(2/5) Γ(1/2)/Γ(9/10)).
    const HERTZ_DURATION: f64 = 2.9432751843247047;
    let (radius, density, k, speed) = (1e-3, 2650.0, 1e9, 0.1);
    let mut particles = Particles::new();
    let a = particles.push_sphere(Vec3::zeros(), radius, density, 0);
    let m_eff = particles.mass[a] / 2.0;
    let big_k = k * (radius / 2.0).sqrt();
    let max_overlap = (5.0 * m_eff * speed * speed / (4.0 * big_k)).powf(0.4);
    let tc = HERTZ_DURATION * max_overlap / speed;
    let dt = tc / 400.0;
    let gap = 2.5 * speed * dt;
    let b = particles.push_sphere(Vec3::x() * (2.0 * radius + gap), radius, density, 0);
    particles.velocity[a] = Vec3::x() * (speed / 2.0);
    particles.velocity[b] = Vec3::x() * (-speed / 2.0);
    let law = ContactLaw::new(HertzNormal::new(k, Damping::NONE).unwrap());
    let settings = Settings::new(dt, 0.2 * radius);
    let mut sim =
        Simulation::new(particles, ContactLaws::uniform(law), Domain::Open, settings).unwrap();
    let overlap = |sim: &Simulation| {
        let p = sim.particles();
        2.0 * radius - (p.position[1] - p.position[0]).norm()
    };
    let (mut entry, mut prev, mut deepest) = (None, overlap(&sim), 0.0f64);
    let duration = loop {
        let t_prev = sim.time();
        sim.step().unwrap();
        let now = overlap(&sim);
        deepest = deepest.max(now);
        // Crossings of δ = 0 interpolated linearly between steps.
        let crossing = t_prev + (sim.time() - t_prev) * prev / (prev - now);
        match entry {
            None if now > 0.0 => entry = Some(crossing),
            Some(t_in) if now <= 0.0 => break crossing - t_in,
            _ => {}
        }
        prev = now;
        assert!(sim.step_count() < 10_000, "the spheres did not separate");
    };
    // 400 steps per contact: velocity Verlet's O(dt²) error and the
    // interpolated exit leave ~1e-4; 1e-3 still catches a wrong exponent.
    assert!(rel_err(duration, tc) <= 1e-3, "duration {duration} vs {tc}");
    assert!(rel_err(deepest, max_overlap) <= 1e-3);
    let p = sim.particles();
    assert!(
        rel_err((p.velocity[1] - p.velocity[0]).x, speed) <= 1e-4,
        "elastic rebound"
    );
}

#[test]
fn cohesion_is_energy_density_times_the_intersection_area() {
    let (k, k_coh) = (1e3, 2e5);
    let law = ContactLaw::new(LinearNormal::new(k, Damping::NONE).unwrap())
        .with_cohesion(AreaCohesion::new(k_coh).unwrap());
    for (r_p, r_i, overlap) in [
        (13e-6, 13e-6, 1e-7),
        (12e-6, 14.6e-6, 5e-7),
        (5e-6, 2e-5, 1e-6),
    ] {
        let kin = unequal_spheres(r_p, r_i, overlap);
        let d = kin.distance;
        // The circle where the spheres' surfaces meet, at x from P's centre.
        let x = (d * d + r_p * r_p - r_i * r_i) / (2.0 * d);
        let area = PI * (r_p * r_p - x * x);
        let f = law.force(&kin, &mut ContactHistory::default(), 1e-9);
        // The cancellation in r_p² − x² costs ~ r/δ ulps: 1e-9 covers it.
        assert!(rel_err(AreaCohesion::contact_area(r_p, r_i, d), area) <= 1e-9);
        assert!(rel_err(f.normal_force, k * overlap - k_coh * area) <= 1e-9);
    }
}

#[test]
fn cohesion_reduces_the_friction_limit_as_in_liggghts() {
    // The friction cone sees the net normal force f = kδ − k_coh A.
    let (k, k_coh, mu) = (1e3, 2e5, 0.3);
    let law = ContactLaw::new(LinearNormal::new(k, Damping::NONE).unwrap())
        .with_sliding(SlidingFriction::new(1e3, Damping::NONE, mu).unwrap())
        .with_cohesion(AreaCohesion::new(k_coh).unwrap());
    let mut kin = unequal_spheres(13e-6, 13e-6, 1e-7);
    kin.v_rel = Vec3::x() * 10.0;
    kin.v_centres = kin.v_rel;
    let f = law.force(&kin, &mut ContactHistory::default(), 1e-6);
    let tangential = f.force - Vec3::z() * f.normal_force;
    assert!(f.normal_force < k * 1e-7);
    assert!(rel_err(tangential.norm(), mu * f.normal_force.abs()) <= CLOSED_FORM);
}

#[test]
fn rolling_torque_is_mu_r_elastic_force_r_eff_against_the_rolling_spin() {
    let (k, gamma, mu_r) = (1e3, 3e8, 0.2);
    let law = ContactLaw::new(LinearNormal::new(k, Damping::PerEffectiveMass(gamma)).unwrap())
        .with_rolling_torque(ConstantTorqueRolling::new(mu_r).unwrap());
    let overlap = 2e-7;
    // Approaching fast, so the damped normal force differs from kδ.
    let mut kin = equal_spheres(13e-6, 2.6e-11, overlap, Vec3::z(), Vec3::z() * -0.05);
    // Spin with a rolling part along x and a twisting part along z.
    kin.w_rel = Vec3::new(3.0, 0.0, 4.0);
    let f = law.force(&kin, &mut ContactHistory::default(), 1e-9);
    assert!(rel_err(f.normal_force, k * overlap) > 0.1, "damping acts");
    // LIGGGHTS: M = −μ_r kδ R_eff ω/|ω|, minus its part along n.
    let magnitude = mu_r * k * overlap * kin.r_eff;
    let expected = Vec3::new(-magnitude * 3.0 / 5.0, 0.0, 0.0);
    assert!((f.torque - expected).norm() <= CLOSED_FORM * magnitude);
    // Without relative spin there is no torque.
    kin.w_rel = Vec3::zeros();
    let still = law.force(&kin, &mut ContactHistory::default(), 1e-9);
    assert_eq!(still.torque, Vec3::zeros());
}

#[test]
fn sphere_spinning_on_a_fixed_sphere_decelerates_at_the_cdt_rate() {
    // A sphere pressed onto a fixed one by a constant external load F sits
    // at δ = F/k; spinning about a tangential axis, it feels the torque
    // μ_r F R_eff, so ω falls linearly at α = μ_r F R_eff / I and stops at
    // ω0/α, after which it only flips within one step's change α dt.
    let (r, density, k, load, mu_r, omega0) = (1e-3, 2650.0, 1e4, 1e-2, 0.1, 5.0);
    let overlap = load / k;
    let mut particles = Particles::new();
    let fixed = particles.push_sphere(Vec3::zeros(), r, density, 0);
    particles.fixed[fixed] = true;
    let top = particles.push_sphere(Vec3::z() * (2.0 * r - overlap), r, density, 0);
    particles.angular_velocity[top] = Vec3::x() * omega0;
    // Set before the engine computes the first forces, so the load holds from step 0.
    particles.external_force[top] = Vec3::z() * -load;
    let inertia = particles.inertia[top];
    let law = ContactLaw::new(LinearNormal::new(k, Damping::NONE).unwrap())
        .with_rolling_torque(ConstantTorqueRolling::new(mu_r).unwrap());
    let alpha = mu_r * load * (r / 2.0) / inertia;
    let stop = omega0 / alpha;
    let dt = stop / 1000.5;
    let mut sim = Simulation::new(
        particles,
        ContactLaws::uniform(law),
        Domain::Open,
        Settings::new(dt, 0.2 * r),
    )
    .unwrap();
    let spin = |sim: &Simulation| sim.particles().angular_velocity[top].x;
    for _ in 0..1000 {
        sim.step().unwrap();
        let expected = omega0 - alpha * sim.time();
        // Constant torque: velocity Verlet is exact up to rounding.
        assert!(
            (spin(&sim) - expected).abs() <= 1e-9 * omega0,
            "t = {}: ω = {} vs {expected}",
            sim.time(),
            spin(&sim)
        );
    }
    for _ in 0..200 {
        sim.step().unwrap();
        assert!(spin(&sim).abs() <= alpha * dt * (1.0 + 1e-9));
    }
    let p = sim.particles();
    assert!(
        rel_err(2.0 * r - p.position[top].z, overlap) <= 1e-9,
        "the load holds δ"
    );
}

#[test]
fn effect_parameters_name_the_field_they_reject() {
    assert!(matches!(
        AreaCohesion::new(0.0),
        Err(LawError::Parameter {
            name: "cohesion.energy_density",
            ..
        })
    ));
    assert!(matches!(
        ConstantTorqueRolling::new(-0.1),
        Err(LawError::Parameter {
            name: "rolling_torque.friction",
            ..
        })
    ));
    assert!(matches!(
        HertzNormal::new(f64::NAN, Damping::NONE),
        Err(LawError::Parameter {
            name: "normal.stiffness",
            ..
        })
    ));
    let hertz = ContactLaw::new(HertzNormal::new(1e8, Damping::NONE).unwrap());
    assert_eq!(
        hertz.recommended_time_step(1e-9),
        Err(LawError::VelocityDependentCollisionTime)
    );
}
