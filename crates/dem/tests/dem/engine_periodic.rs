//! The periodic box: contacts through the wrap, and the affine remap.

use crate::engine_support;

use engine_support::{NoForce, spheres};
use smectite_dem::contact::ContactLaws;
use smectite_dem::{AxisControl, Domain, PeriodicBox, Settings, Simulation, Vec3, peers};

/// The two placements differ only in the absolute positions (≈ 1e-4 m)
/// against an overlap of ≈ 1e-7 m, so rounding leaves ≈ 1e-16·1e-4/1e-7 ≈ 1e-13
/// relative difference in the force after the few steps run.
const TOLERANCE: f64 = 1e-9;

/// Two spheres overlapping along (1, 0.3, −0.2) with relative sliding and
/// spin, P at `at`; returns the force on P after `steps` steps.
fn pair_force(at: Vec3, steps: u64) -> (Vec3, Vec3) {
    let r = 13.4e-6;
    let dir = Vec3::new(1.0, 0.3, -0.2).normalize();
    let b = PeriodicBox::new(Vec3::zeros(), Vec3::repeat(2.5e-4)).unwrap();
    let mut p = spheres(
        &[at, b.wrap(at - dir * (2.0 * r - 1e-7))],
        &[r, r],
        peers::DENSITY,
    );
    p.velocity[0] = Vec3::new(0.01, -0.02, 0.005);
    p.angular_velocity[1] = Vec3::new(300.0, 0.0, -200.0);
    let laws = ContactLaws::uniform(peers::law());
    let mut sim = Simulation::new(
        p,
        laws,
        Domain::Periodic(b),
        Settings::new(peers::TIME_STEP, 2e-6),
    )
    .unwrap();
    sim.run(steps).unwrap();
    let c: Vec<_> = sim.contacts().collect();
    assert_eq!(c.len(), 1, "one contact");
    (c[0].force, sim.particles().torque[1])
}

#[test]
fn contact_across_the_boundary_equals_the_same_contact_inside() {
    // P just inside the lower corner, so I sits across three faces; then the
    // same pair in the middle of the box.
    let across = pair_force(Vec3::new(5e-6, 4e-6, 2.4e-4), 8);
    let inside = pair_force(Vec3::new(1.2e-4, 1.3e-4, 1.1e-4), 8);
    for (a, b) in [(across.0, inside.0), (across.1, inside.1)] {
        assert!(a.norm() > 0.0);
        assert!(
            (a - b).norm() <= TOLERANCE * b.norm(),
            "across {a:?} inside {b:?}"
        );
    }
}

#[test]
fn affine_strain_moves_every_particle_with_the_box() {
    // Without forces and at rest, only the remap moves the particles, so each
    // keeps its box fraction (x − lower)/L. 300 steps of rounding in the
    // remap leave ≈ 300·1e-16 relative error.
    let b = PeriodicBox::new(Vec3::new(-1.0, 0.5, 2.0), Vec3::new(10.0, 12.0, 9.0)).unwrap();
    let positions: Vec<Vec3> = (0..60)
        .map(|k| {
            let t = k as f64;
            b.lower
                + Vec3::new(
                    (t * 0.37).fract() * 10.0,
                    (t * 0.61).fract() * 12.0,
                    (t * 0.83).fract() * 9.0,
                )
        })
        .collect();
    let radii = vec![0.2; positions.len()];
    let mut sim = Simulation::new(
        spheres(&positions, &radii, 1.0),
        NoForce,
        Domain::Periodic(b),
        Settings::new(1e-3, 0.1),
    )
    .unwrap();
    sim.set_control(0, AxisControl::StrainPerStep(-1e-3))
        .unwrap();
    sim.set_control(1, AxisControl::StrainPerStep(5e-4))
        .unwrap();
    sim.set_control(2, AxisControl::LengthPerStep(-2e-3))
        .unwrap();
    let before: Vec<Vec3> = positions
        .iter()
        .map(|x| (x - b.lower).component_div(&b.lengths))
        .collect();
    sim.run(300).unwrap();
    let now = *sim.domain().periodic_box().unwrap();
    assert!((now.lengths.x - 10.0 * (1.0f64 - 1e-3).powi(300)).abs() < 1e-12 * 10.0);
    assert!((now.lengths.z - (9.0 - 300.0 * 2e-3)).abs() < 1e-12 * 9.0);
    for (k, x) in sim.particles().position.iter().enumerate() {
        let s = (x - now.lower).component_div(&now.lengths);
        // Rebuilds wrap positions into the box, so compare modulo 1.
        let diff = (s - before[k]).map(|d| d - d.round());
        assert!(
            diff.norm() < 1e-12,
            "particle {k} left its box fraction by {diff:?}"
        );
    }
}
