//! A change of pore fluid is a change of the penetration depth max δ0 of the
//! intra-cluster law (thesis ch. 5). Bonds keep their history in units of
//! the fluid-limit overlap δ*, so every bond's rest overlap follows δ0 and a
//! generated cluster shrinks (salinisation, δ0 up) or swells
//! (desalinisation, δ0 down) towards the size eq. 3.3 gives for the new δ0,
//! by a measured fraction of eq. 3.3's change (0.62 and 0.70, below).

use smectite_dem::cluster::generate::{ClusterSpec, generate};
use smectite_dem::cluster::geometry::ClusterShape;
use smectite_dem::contact::{ContactLaws, NormalLaw};
use smectite_dem::sample::assemble::seed_bonds;
use smectite_dem::sample::laws::intra_cluster_law;
use smectite_dem::sample::parameters::DualPorosityParameters;
use smectite_dem::{Domain, Particles, Settings, Simulation};

/// δ0 changes by this factor per step: 100 times the thesis's 1e-6, still
/// 0.5 % per collision time (50 steps), so the bonds follow quasi-statically.
const RAMP_RATE: f64 = 1e-4;
/// Steps of settling after the ramp.
const SETTLE_STEPS: u64 = 20_000;
/// Per-step velocity damping while the free cluster adjusts.
const VELOCITY_DAMPING: f64 = 0.999;

/// R̂ = R/r (eq. 3.1) of a 50-particle cluster generated at table 4.5's
/// δ0 = 0.123, before and after δ0 is ramped geometrically to `target`.
fn radius_before_and_after(target: f64) -> (f64, f64) {
    let p = DualPorosityParameters::thesis_water();
    let law = intra_cluster_law(&p).unwrap();
    let spec = ClusterSpec {
        particles: 50,
        mean_radius: p.particle_radius_m,
        size_dispersity: 1.2,
        density: p.density_kg_per_m3,
        law,
        energy_ratio_tolerance: 1e-8,
        seed: 1,
    };
    let cluster = generate(&spec, 1).unwrap();
    let t = &cluster.template;
    let mut particles = Particles::new();
    for (x, &r) in t.positions.iter().zip(&t.radii) {
        particles.push_sphere(*x, r, p.density_kg_per_m3, 0);
    }
    let m_min = particles.mass.iter().cloned().fold(f64::INFINITY, f64::min);
    let dt = law.recommended_time_step(0.5 * m_min).unwrap();
    let mut settings = Settings::new(dt, 0.2 * p.particle_radius_m);
    settings.velocity_damping = VELOCITY_DAMPING;
    let mut sim =
        Simulation::new(particles, ContactLaws::uniform(law), Domain::Open, settings).unwrap();
    seed_bonds(&mut sim, &t.bonds);
    let relative_radius = |sim: &Simulation<ContactLaws>| {
        ClusterShape::measure(&sim.particles().position, &sim.particles().radius).radius
            / p.particle_radius_m
    };
    let before = relative_radius(&sim);
    let mut phi = p.penetration_depth_max;
    while phi != target {
        phi = if target > phi {
            (phi * (1.0 + RAMP_RATE)).min(target)
        } else {
            (phi * (1.0 - RAMP_RATE)).max(target)
        };
        for (_, _, law) in sim.laws_mut().iter_mut() {
            if let NormalLaw::Hysteretic(h) = &mut law.normal {
                h.set_penetration_depth_max(phi).unwrap();
            }
        }
        sim.step().unwrap();
    }
    sim.run(SETTLE_STEPS).unwrap();
    (before, relative_radius(&sim))
}

/// Eq. 3.3's ratio R̂(δ1)/R̂(δ0) = (1 − ζ0 δ1)/(1 − ζ0 δ0) at fixed N.
fn eq_3_3_ratio(from: f64, to: f64) -> f64 {
    const ZETA0: f64 = 0.58;
    (1.0 - ZETA0 * to) / (1.0 - ZETA0 * from)
}

/// The fraction of eq. 3.3's relative change of R̂ that the ramped cluster
/// shows: (1 − R̂1/R̂0)/(1 − eq. 3.3's ratio).
fn fraction_of_eq_3_3(target: f64) -> f64 {
    let (before, after) = radius_before_and_after(target);
    let ratio = after / before;
    let expected = eq_3_3_ratio(0.123, target);
    let fraction = (1.0 - ratio) / (1.0 - expected);
    println!(
        "δ0 0.123 → {target}: R̂ {before:.4} → {after:.4}, ratio {ratio:.4}, eq. 3.3 {expected:.4}, fraction {fraction:.3}"
    );
    fraction
}

// The cluster follows eq. 3.3 only in part. Why was not measured; a
// candidate is that a generated cluster of 50 is 7–12 % larger than eq.
// 3.3's R̂ (a surface layer, README "Cluster geometry") whose particles have
// fewer bonds to pull them along. Measured (seed 1, deterministic): 0.615 of eq. 3.3's
// change on salinisation, 0.702 on desalinisation. The bands (±0.1 about
// those) fail if the cluster does not move (0), moves the wrong way (< 0,
// as with bond histories kept in metres) or follows eq. 3.3 fully (1).

#[test]
fn salinisation_shrinks_a_cluster_by_about_sixty_percent_of_eq_3_3() {
    // 0.123 → 0.251 (distilled water to 5.5 M NaCl): eq. 3.3 shrinks R̂ by 8.0 %.
    let fraction = fraction_of_eq_3_3(0.251);
    assert!(
        (0.5..0.72).contains(&fraction),
        "fraction of eq. 3.3's shrinkage {fraction:.3}"
    );
}

#[test]
fn desalinisation_swells_a_cluster_by_about_seventy_percent_of_eq_3_3() {
    // 0.123 → 0.06: eq. 3.3 grows R̂ by 3.9 %.
    let fraction = fraction_of_eq_3_3(0.06);
    assert!(
        (0.6..0.8).contains(&fraction),
        "fraction of eq. 3.3's swelling {fraction:.3}"
    );
}
