//! Particle storage: the spatial sort keeps every particle whole.

use smectite_dem::io::dense::read_packing;
use smectite_dem::{Particles, Vec3};
use std::path::Path;

#[test]
fn spatial_sort_permutes_whole_particles_and_brings_neighbours_together() {
    let packing = read_packing(Path::new("tests/data/dense_N1000.txt")).unwrap();
    let mut p = Particles::new();
    for (k, (x, r)) in packing.position.iter().zip(&packing.radius).enumerate() {
        let i = p.push_sphere(*x, *r, 2650.0, (k % 3) as u16);
        p.velocity[i] = Vec3::repeat(k as f64);
        p.cluster[i] = k as u32;
    }
    let before = p.clone();
    p.sort_spatially(3e-5);
    // Every particle keeps its own data: the cluster field carries the old index.
    let mut seen = vec![false; before.len()];
    for k in 0..p.len() {
        let old = p.cluster[k] as usize;
        assert!(!seen[old], "particle {old} appears twice");
        seen[old] = true;
        assert_eq!(p.position[k], before.position[old]);
        assert_eq!(p.radius[k], before.radius[old]);
        assert_eq!(p.mass[k], before.mass[old]);
        assert_eq!(p.species[k], before.species[old]);
        assert_eq!(p.velocity[k], before.velocity[old]);
    }
    // Consecutive particles end up much closer than in the file's random order.
    let mean_step = |q: &Particles| {
        q.position
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .sum::<f64>()
            / (q.len() - 1) as f64
    };
    assert!(
        mean_step(&p) < 0.5 * mean_step(&before),
        "{} vs {}",
        mean_step(&p),
        mean_step(&before)
    );
}
