//! The linear spring-dashpot (thesis eq. 2.3) and its helpers (eqs. 2.4, 2.5)
//! as pure functions.

use crate::contact_support;

use contact_support::equal_spheres;
use smectite_dem::Vec3;
use smectite_dem::contact::{
    ContactHistory, ContactLaw, Damping, LawError, LinearNormal, collision_time,
    damping_for_restitution, recommended_time_step, restitution, stiffness_and_damping,
};
use std::f64::consts::PI;

/// Relative tolerance for closed-form round trips: each direction takes a
/// logarithm or exponential, a square root and a few products, each within
/// an ulp, so 1e-13 is ~500 ulps of slack and still catches any wrong factor.
const ROUND_TRIP: f64 = 1e-13;

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn force_is_spring_plus_dashpot_along_the_normal() {
    let (k, gamma, m, overlap) = (1.0e3, 0.02, 3.0e-3, 1.0e-4);
    let normal = Vec3::new(1.0, 2.0, 2.0) / 3.0;
    let v_n = -0.3;
    // A tangential velocity part must not change the normal force.
    let v_rel = normal * v_n + Vec3::new(2.0, -1.0, 0.0) * 0.7;
    for (damping, c) in [
        (Damping::Absolute(gamma), gamma),
        (Damping::PerEffectiveMass(gamma / (m / 2.0)), gamma),
    ] {
        let law = ContactLaw::new(LinearNormal::new(k, damping).unwrap());
        let kin = equal_spheres(1e-3, m, overlap, normal, v_rel);
        let f = law.force(&kin, &mut ContactHistory::default(), 1e-6);
        let expected = k * overlap - c * v_n;
        assert!(rel_err(f.normal_force, expected) <= ROUND_TRIP);
        assert!((f.force - normal * f.normal_force).norm() <= ROUND_TRIP * expected);
        assert!(rel_err(f.elastic_energy, 0.5 * k * overlap * overlap) <= ROUND_TRIP);
        assert_eq!(f.torque, Vec3::zeros());
    }
}

#[test]
fn receding_contact_can_pull_as_in_mercurydpm_and_lammps() {
    // The force is not clipped at zero: a fast-separating damped contact is tensile.
    let law = ContactLaw::new(LinearNormal::new(10.0, Damping::Absolute(1.0)).unwrap());
    let kin = equal_spheres(1.0, 1.0, 1e-3, Vec3::z(), Vec3::z() * 1.0);
    let f = law.force(&kin, &mut ContactHistory::default(), 1e-3);
    assert!(f.normal_force < 0.0);
    let open = equal_spheres(1.0, 1.0, 0.0, Vec3::z(), Vec3::z() * -1.0);
    assert_eq!(
        law.force(&open, &mut ContactHistory::default(), 1e-3).force,
        Vec3::zeros()
    );
}

#[test]
fn collision_time_and_restitution_round_trip() {
    for (tc, e, m_eff) in [
        (1e-3, 0.2, 1.0 / 16.0),
        (3.7e-7, 0.5, 1.3e-11),
        (0.05, 1.0, 2.0),
        (1e-5, 0.01, 1e-4),
    ] {
        let (k, gamma) = stiffness_and_damping(tc, e, m_eff).unwrap();
        let damping = Damping::Absolute(gamma);
        assert!(rel_err(collision_time(k, damping, m_eff).unwrap(), tc) <= ROUND_TRIP);
        assert!(rel_err(restitution(k, damping, m_eff).unwrap(), e) <= ROUND_TRIP);
        // The (k, e) → γ helper agrees with the (t_c, e) → (k, γ) one.
        if e < 1.0 {
            assert!(rel_err(damping_for_restitution(k, e, m_eff).unwrap(), gamma) <= ROUND_TRIP);
        }
    }
}

#[test]
fn undamped_collision_time_is_half_the_oscillator_period() {
    // Eq. 2.4 with η0 = 0: t_c = π sqrt(m_eff/k), and then e = 1.
    let (k, m_eff) = (250.0, 0.4);
    let tc = collision_time(k, Damping::NONE, m_eff).unwrap();
    assert!(rel_err(tc, PI * (m_eff / k).sqrt()) <= ROUND_TRIP);
    assert_eq!(restitution(k, Damping::NONE, m_eff).unwrap(), 1.0);
    assert_eq!(recommended_time_step(tc), tc / 50.0);
}

#[test]
fn peer_benchmark_parameters_give_the_published_collision() {
    // bench/dem-peers/RESULTS.md: k_n = 1000 N/m and γ_n = 3.72884761730072e6 1/s
    // per effective mass give e = 0.5 and t_c = 3.7177554660e-7 s for two mean
    // spheres (r = 13.4e-6 m, density 2650), and dt = t_c/50 = 7.435510932052605e-9 s.
    let mass = 2650.0 * 4.0 / 3.0 * PI * 13.4e-6_f64.powi(3);
    let m_eff = mass / 2.0;
    let law = LinearNormal::new(1000.0, Damping::PerEffectiveMass(3.72884761730072e6)).unwrap();
    let tc = law.collision_time(m_eff).unwrap();
    // The published γ_n has 15 digits and t_c 11: compare to those digits.
    assert!(rel_err(law.restitution(m_eff).unwrap(), 0.5) <= 1e-13);
    assert!(rel_err(tc, 3.7177554660e-7) <= 1e-10);
    assert!(rel_err(recommended_time_step(tc), 7.435510932052605e-9) <= 1e-13);
    // A linear law's recommended time step is that of its only spring.
    let dt = ContactLaw::new(law).recommended_time_step(m_eff).unwrap();
    assert_eq!(dt, recommended_time_step(tc));
}

#[test]
fn mercurydpm_tangential_test_species() {
    // §6.2: (t_c = 1e-3, e = 0.2, m̄ = 1/8) → γ = −(m̄/t_c) ln e,
    // k = (m̄/2)((π/t_c)² + (γ/m̄)²), with m_eff = m̄/2. Same operations, so exact.
    let mbar = 1.0 / 8.0;
    let (k, gamma) = stiffness_and_damping(1e-3, 0.2, mbar / 2.0).unwrap();
    let gamma_ref = -mbar / 1e-3 * 0.2_f64.ln();
    assert_eq!(gamma, gamma_ref);
    assert_eq!(
        k,
        0.5 * mbar * ((PI / 1e-3).powi(2) + (gamma_ref / mbar).powi(2))
    );
}

#[test]
fn bad_inputs_are_named() {
    let named = |r: Result<f64, LawError>, name: &str| match r {
        Err(LawError::Parameter { name: got, .. }) => assert_eq!(got, name),
        other => panic!("expected an error on {name}, got {other:?}"),
    };
    named(collision_time(-1.0, Damping::NONE, 1.0), "stiffness");
    named(collision_time(1.0, Damping::NONE, 0.0), "effective_mass");
    named(
        stiffness_and_damping(1e-3, 0.0, 1.0).map(|(k, _)| k),
        "restitution",
    );
    named(
        stiffness_and_damping(1e-3, 1.5, 1.0).map(|(k, _)| k),
        "restitution",
    );
    named(
        stiffness_and_damping(0.0, 0.5, 1.0).map(|(k, _)| k),
        "collision_time",
    );
    assert!(matches!(
        LinearNormal::new(0.0, Damping::NONE),
        Err(LawError::Parameter {
            name: "normal.stiffness",
            ..
        })
    ));
    assert!(matches!(
        LinearNormal::new(1.0, Damping::PerEffectiveMass(f64::NAN)),
        Err(LawError::Parameter {
            name: "normal.damping",
            ..
        })
    ));
    // Critical damping 2 sqrt(k m_eff) and beyond: no oscillation, no t_c.
    let critical = Damping::Absolute(2.0 * (4.0_f64 * 1.0).sqrt());
    let err = collision_time(4.0, critical, 1.0).unwrap_err();
    assert!(matches!(err, LawError::Overdamped { .. }));
    assert!(err.to_string().contains("overdamped"));
}
