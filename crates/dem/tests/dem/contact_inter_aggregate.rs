//! The dual-porosity model's inter-aggregate effects (the discovery candidates of
//! `dual_porosity`) against closed forms, on the law a pair of particles of two
//! different clusters gets from the model's law table: rolling resistance, a spring
//! k_r = 0.4 k_inter on the rolling displacement whose torque is limited to
//! 2 R_eff μ_r |f_n|, and area cohesion k_coh A. Neither touches the intra-cluster law,
//! and at 0 (their null value) the table is the thesis's.

use crate::contact_support;

use contact_support::equal_spheres;
use smectite_dem::Vec3;
use smectite_dem::contact::{AreaCohesion, ContactHistory, ContactLaws};
use smectite_dem::sample::laws::{ROLLING_STIFFNESS_OVER_K_INTER, contact_laws, time_step};
use smectite_dem::sample::parameters::{DualPorosityParameters, ModelParameters};

/// Closed forms evaluated in another order than the law: products and sums over a few
/// hundred steps, so 1e-9 is far above rounding and far below any wrong factor.
const CLOSED_FORM: f64 = 1e-9;

fn table(mu_r: f64, cohesion: f64) -> (DualPorosityParameters, ContactLaws) {
    let p = DualPorosityParameters {
        mu_r_inter: mu_r,
        cohesion_inter: cohesion,
        ..DualPorosityParameters::thesis_water()
    };
    (p, contact_laws(&ModelParameters::DualPorosity(p)).unwrap())
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn inter_cluster_rolling_torque_grows_with_the_rolling_spring_then_stays_at_2_r_eff_mu_r_f_n() {
    let mu_r = 0.3;
    let (p, laws) = table(mu_r, 0.0);
    let law = laws.law(0, 0, false);
    let k = p.stiffness().k_inter;
    let k_r = ROLLING_STIFFNESS_OVER_K_INTER * k;
    let r = p.particle_radius_m;
    let mass = p.density_kg_per_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    // Two equal particles of two clusters pressed together at rest (f_n = k δ), their
    // relative spin about x: a pure rolling motion about the contact along z.
    let overlap = 1e-3 * r;
    let mut kin = equal_spheres(r, mass, overlap, Vec3::z(), Vec3::zeros());
    let omega = 300.0;
    kin.w_rel = Vec3::x() * omega;
    let f_n = k * overlap;
    let diameter = 2.0 * kin.r_eff;
    let limit = diameter * mu_r * f_n;
    // Rolling displacement per step 2 R_eff ω dt; the spring reaches μ_r f_n / k_r after
    // `saturation` steps.
    let dt = time_step(&ModelParameters::DualPorosity(p)).unwrap();
    let saturation = mu_r * f_n / k_r / (diameter * omega * dt);
    assert!(
        (100.0..1e5).contains(&saturation),
        "{saturation} steps to the limit"
    );
    let mut hist = ContactHistory::default();
    let mut steps = 0usize;
    while (steps as f64) < 2.0 * saturation {
        steps += 1;
        let f = law.force(&kin, &mut hist, dt);
        assert!(rel_err(f.normal_force, f_n) <= CLOSED_FORM);
        // About x only, against the spin.
        assert!(f.torque.y.abs() + f.torque.z.abs() <= CLOSED_FORM * limit);
        assert!(f.torque.x < 0.0, "step {steps}: {:?}", f.torque);
        let expected = if (steps as f64) < saturation - 1.0 {
            // The spring: torque 2 R_eff k_r ξ, ξ = 2 R_eff ω t.
            diameter * k_r * diameter * omega * dt * steps as f64
        } else if (steps as f64) > saturation + 1.0 {
            limit
        } else {
            continue;
        };
        assert!(
            rel_err(f.torque.norm(), expected) <= CLOSED_FORM,
            "step {steps}: {} against {expected}",
            f.torque.norm()
        );
    }
    // The same pair inside one cluster: the intra-cluster law has no rolling resistance.
    assert!(laws.law(0, 0, true).rolling.is_none());
}

#[test]
fn inter_cluster_cohesion_is_energy_density_times_the_intersection_area() {
    let k_coh = 3e8;
    let (p, laws) = table(0.0, k_coh);
    let r = p.particle_radius_m;
    let overlap = 1e-3 * r;
    let kin = equal_spheres(r, 1e-11, overlap, Vec3::z(), Vec3::zeros());
    let f = laws
        .law(0, 0, false)
        .force(&kin, &mut ContactHistory::default(), 1e-9);
    // Equal spheres at distance d meet on a circle of radius² r² − d²/4.
    let d = 2.0 * r - overlap;
    let area = std::f64::consts::PI * (r * r - d * d / 4.0);
    assert!(rel_err(AreaCohesion::contact_area(r, r, d), area) <= CLOSED_FORM);
    let expected = p.stiffness().k_inter * overlap - k_coh * area;
    assert!(
        rel_err(f.normal_force, expected) <= CLOSED_FORM,
        "{} against {expected}",
        f.normal_force
    );
    assert!(laws.law(0, 0, true).cohesion.is_none());
}

#[test]
fn at_their_null_values_the_effects_leave_the_thesis_law_table() {
    let thesis = contact_laws(&ModelParameters::DualPorosity(
        DualPorosityParameters::thesis_water(),
    ))
    .unwrap();
    let (_, off) = table(0.0, 0.0);
    assert_eq!(off, thesis);
    let (_, on) = table(0.2, 1e8);
    assert_eq!(on.law(0, 0, true), thesis.law(0, 0, true));
    let inter = on.law(0, 0, false);
    assert_eq!(inter.normal, thesis.law(0, 0, false).normal);
    assert!(inter.rolling.is_some() && inter.cohesion.is_some() && inter.sliding.is_none());
    // The names calibration files use reach the fields.
    let mut m = ModelParameters::DualPorosity(DualPorosityParameters::thesis_water());
    m.set("mu_r", 0.2).unwrap();
    m.set("cohesion_energy_density", 1e8).unwrap();
    assert_eq!(contact_laws(&m).unwrap(), on);
}
