//! The neighbour list finds exactly the contacts brute force finds, on a
//! dense periodic set with radius ratio 10, after free flight and box strains.

use crate::engine_support;

use engine_support::{NoForce, spheres};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use smectite_dem::{AxisControl, Domain, PeriodicBox, Settings, Simulation, Vec3};
use std::collections::BTreeMap;

/// All overlapping pairs (p < i) by minimum image, with their overlaps.
fn brute_force(x: &[Vec3], r: &[f64], b: &PeriodicBox) -> BTreeMap<(usize, usize), f64> {
    let mut out = BTreeMap::new();
    for p in 0..x.len() {
        for i in p + 1..x.len() {
            let d = b.minimum_image(x[p] - x[i]).norm();
            if d < r[p] + r[i] {
                out.insert((p, i), r[p] + r[i] - d);
            }
        }
    }
    out
}

fn check(seed: u64, strain: [f64; 3]) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let n = 300;
    // Radii log-uniform in [1, 10]: many small, some large spheres.
    let radii: Vec<f64> = (0..n)
        .map(|_| 10f64.powf(rng.random_range(0.0..1.0)))
        .collect();
    let solids: f64 = radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
        .sum();
    let side = (solids / 0.6).cbrt(); // solid fraction 0.6, overlaps allowed
    let b = PeriodicBox::new(Vec3::repeat(-0.5 * side), Vec3::repeat(side)).unwrap();
    let positions: Vec<Vec3> = (0..n)
        .map(|_| {
            b.lower + Vec3::new(rng.random(), rng.random(), rng.random()).component_mul(&b.lengths)
        })
        .collect();
    let mut p = spheres(&positions, &radii, 1.0);
    for v in p.velocity.iter_mut() {
        *v = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
    }
    let mut sim =
        Simulation::new(p, NoForce, Domain::Periodic(b), Settings::new(0.02, 0.3)).unwrap();
    for (a, e) in strain.into_iter().enumerate() {
        sim.set_control(a, AxisControl::StrainPerStep(e)).unwrap();
    }
    for round in 0..6 {
        sim.run(25).unwrap();
        let b = *sim.domain().periodic_box().unwrap();
        let expected = brute_force(&sim.particles().position, &sim.particles().radius, &b);
        let found: BTreeMap<(usize, usize), f64> =
            sim.contacts().map(|c| ((c.p, c.i), c.overlap)).collect();
        assert_eq!(
            found.keys().collect::<Vec<_>>(),
            expected.keys().collect::<Vec<_>>(),
            "round {round}: contact sets differ"
        );
        for (key, overlap) in &expected {
            // Separations of order 10 computed two ways: rounding ≈ 1e-14.
            assert!((found[key] - overlap).abs() < 1e-10, "overlap of {key:?}");
        }
    }
    assert!(
        sim.neighbours().builds() > 2,
        "the test must cross rebuilds"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]
    #[test]
    fn neighbour_list_matches_brute_force(
        seed in any::<u64>(),
        ex in -4e-4f64..4e-4,
        ey in -4e-4f64..4e-4,
        ez in -4e-4f64..4e-4,
    ) {
        check(seed, [ex, ey, ez]);
    }
}
