//! The contact stress σ_ij = (1/V) Σ_c f_i l_j (thesis eq. 3.5) against
//! closed forms: one loaded contact, and a simple cubic lattice.

use crate::engine_support;

use engine_support::{linear_spring, spheres};
use smectite_dem::{Domain, PeriodicBox, Settings, Simulation, Vec3};

/// Rounding only: positions of order 1 and overlaps of order 1e-2 leave
/// about 1e-14 relative error in δ, hence in every stress component.
const TOLERANCE: f64 = 1e-12;

#[test]
fn single_contact_stress_is_force_times_branch_over_volume() {
    let (k, r1, r2, delta) = (1e3, 0.5, 0.3, 0.01);
    let d = r1 + r2 - delta;
    let dir = Vec3::new(1.0, 2.0, 2.0) / 3.0;
    let centre = Vec3::new(5.0, 5.0, 5.0);
    let p = spheres(&[centre, centre - dir * d], &[r1, r2], 1.0);
    let b = PeriodicBox::new(Vec3::zeros(), Vec3::new(10.0, 8.0, 9.0)).unwrap();
    let sim = Simulation::new(
        p,
        linear_spring(k),
        Domain::Periodic(b),
        Settings::new(1e-4, 0.05),
    )
    .unwrap();
    let m = sim.measures();
    assert_eq!(m.contacts, 1);
    let stress = m.periodic.unwrap().contact_stress;
    // f = k δ n on P (index 0), l = x_P − x_I = d n.
    let expected = dir * dir.transpose() * (k * delta * d / b.volume());
    for a in 0..3 {
        for c in 0..3 {
            let scale = expected.abs().max();
            assert!(
                (stress[(a, c)] - expected[(a, c)]).abs() <= TOLERANCE * scale,
                "σ[{a}{c}] = {} expected {}",
                stress[(a, c)],
                expected[(a, c)]
            );
        }
    }
}

#[test]
fn simple_cubic_lattice_stress_is_k_delta_over_spacing_squared() {
    // n³ spheres of radius r on a cubic lattice of spacing a = 2r − δ fill a
    // periodic box of side n a; each has 6 contacts of force k δ and branch a,
    // so σ_aa = (1/V)·N·(k δ)·a = k δ/a² and σ_ab = 0 for a ≠ b; Z = 6.
    let (n, r, delta, k) = (4usize, 0.5, 0.004, 2e3);
    let a = 2.0 * r - delta;
    let mut positions = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for l in 0..n {
                positions.push(Vec3::new(i as f64, j as f64, l as f64) * a + Vec3::repeat(0.25));
            }
        }
    }
    let radii = vec![r; positions.len()];
    let b = PeriodicBox::new(Vec3::zeros(), Vec3::repeat(n as f64 * a)).unwrap();
    let sim = Simulation::new(
        spheres(&positions, &radii, 1.0),
        linear_spring(k),
        Domain::Periodic(b),
        Settings::new(1e-4, 0.1),
    )
    .unwrap();
    let m = sim.measures();
    assert_eq!(m.contacts, 3 * n * n * n);
    assert_eq!(m.coordination_number, 6.0);
    let stress = m.periodic.unwrap().contact_stress;
    let expected = k * delta / (a * a);
    for x in 0..3 {
        for y in 0..3 {
            let want = if x == y { expected } else { 0.0 };
            assert!(
                (stress[(x, y)] - want).abs() <= TOLERANCE * expected,
                "σ[{x}{y}] = {} expected {want}",
                stress[(x, y)]
            );
        }
    }
}
