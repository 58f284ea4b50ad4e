//! Generation of one cluster by centripetal compression and release
//! (thesis §3.1, appendix A.2; the schedule of MercuryDPM's `BaseCluster`,
//! mercurydpm-algorithms.md §3.2–3.3).
//!
//! Particles start at random in a sphere; a force towards the centre is
//! ramped up over T and down over T, pushing every contact past the
//! penetration depth max so that it settles on the plastic overlap δ0; the
//! velocities are damped throughout, and at the end until K/U falls below a
//! tolerance. Every contact is then on its elastic (un/reloading) branch.

use super::geometry::ClusterShape;
use super::relations;
use crate::contact::{ContactLaw, ContactLaws, NormalLaw};
use crate::sample::layout::Template;
use crate::{Domain, Particles, Settings, Simulation, Vec3};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// Initial solid fraction of the particles in the start cube.
const INITIAL_SOLID_FRACTION: f64 = 0.1;
/// Placement attempts per particle before giving up.
const PLACEMENT_ATTEMPTS: usize = 1000;
/// Safety factors k̄1 = 5 and k̄2 = 100 of the ramp time T (thesis §3.1).
const RAMP_TIME_FACTOR: f64 = 5.0;
const RAMP_MASS_FACTOR: f64 = 100.0;
/// Per-step velocity damping α_v and force decay α_F of MercuryDPM.
const VELOCITY_DAMPING: f64 = 0.9;
const FORCE_DECAY: f64 = 0.95;
/// Lattice points per particle radius of the interior solid fraction: its
/// error is a few tenths of a percent at this density.
const INTERIOR_LATTICE_PER_RADIUS: f64 = 8.0;

/// What to build.
#[derive(Clone, Debug, PartialEq)]
pub struct ClusterSpec {
    /// Number of particles N.
    pub particles: usize,
    /// Mean particle radius r [m].
    pub mean_radius: f64,
    /// Size dispersity s: radii uniform in [2r/(1+s), 2rs/(1+s)].
    pub size_dispersity: f64,
    /// Particle density [kg/m³].
    pub density: f64,
    /// The intra-cluster law; its normal force must be hysteretic.
    pub law: ContactLaw,
    /// The final damping stops once K/U falls below this (thesis: 1e-8).
    pub energy_ratio_tolerance: f64,
    /// Seed of the placement and the radii.
    pub seed: u64,
}

/// Measures of a generated cluster (relative lengths are over the mean radius r).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterReport {
    /// R̂ = R/r with R by eq. 3.1 plus r.
    pub relative_radius: f64,
    /// Mean over the contacts of δ/(2 R_eff), to compare with δ0.
    pub mean_relative_overlap: f64,
    /// ζ = solid volume / eq.-3.1 volume.
    pub solid_fraction: f64,
    /// ζ of the interior, the ball R − r (see `interior_solid_fraction`).
    pub interior_solid_fraction: f64,
    /// e_m = 1/ζ − 1.
    pub micro_void_ratio: f64,
    /// Mean contacts per particle.
    pub coordination: f64,
    /// K/U at the end.
    pub energy_ratio: f64,
    /// Steps run.
    pub steps: u64,
    /// Whether K/U fell below the tolerance (otherwise the dissipation time ran out).
    pub settled: bool,
}

/// A generated cluster, centred on its centre of mass, at rest.
#[derive(Clone, Debug, PartialEq)]
pub struct GeneratedCluster {
    /// The particles, ready to be copied into a sample.
    pub template: Template,
    /// Its measures.
    pub report: ClusterReport,
}

/// Why a cluster could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ClusterError {
    /// A field of the spec is unusable.
    #[error("cluster field `{field}`: expected {expected}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// No overlap-free start position was found.
    #[error("cluster placement: particle {0} found no free place in {PLACEMENT_ATTEMPTS} attempts")]
    Placement(usize),
    /// The engine failed.
    #[error(transparent)]
    Engine(#[from] crate::DemError),
    /// The law rejected a derived value.
    #[error("cluster law: {0}")]
    Law(#[from] crate::contact::LawError),
}

fn invalid(field: &'static str, expected: &'static str) -> ClusterError {
    ClusterError::Invalid { field, expected }
}

/// Radii r_i ~ U[2r/(1+s), 2rs/(1+s)] (thesis §4.2, mercurydpm §3.2).
pub fn draw_radii(n: usize, mean: f64, dispersity: f64, rng: &mut Pcg64) -> Vec<f64> {
    let (lo, hi) = (
        2.0 * mean / (1.0 + dispersity),
        2.0 * mean * dispersity / (1.0 + dispersity),
    );
    (0..n)
        .map(|_| {
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                mean
            }
        })
        .collect()
}

/// Random overlap-free start positions inside a sphere of radius `half_side`:
/// ρ = r_i + cbrt(U)(L/2 − 2.01 r_i), polar angle acos(U(−1, 1)).
fn place(radii: &[f64], half_side: f64, rng: &mut Pcg64) -> Result<Vec<Vec3>, ClusterError> {
    let mut placed: Vec<Vec3> = Vec::with_capacity(radii.len());
    for (k, &r) in radii.iter().enumerate() {
        let found = (0..PLACEMENT_ATTEMPTS).find_map(|_| {
            let theta = std::f64::consts::TAU * rng.random::<f64>();
            let polar = rng.random_range(-1.0..1.0f64).acos();
            let rho = r + rng.random::<f64>().cbrt() * (half_side - 2.01 * r);
            let x = rho
                * Vec3::new(
                    polar.sin() * theta.cos(),
                    polar.sin() * theta.sin(),
                    polar.cos(),
                );
            let free = placed
                .iter()
                .zip(radii)
                .all(|(y, &ry)| (x - y).norm() > r + ry);
            free.then_some(x)
        });
        placed.push(found.ok_or(ClusterError::Placement(k))?);
    }
    Ok(placed)
}

/// Builds one cluster; `threads` is passed to the engine.
pub fn generate(spec: &ClusterSpec, threads: usize) -> Result<GeneratedCluster, ClusterError> {
    let NormalLaw::Hysteretic(normal) = spec.law.normal else {
        return Err(invalid(
            "law.normal",
            "the hysteretic law, whose plasticity glues the cluster",
        ));
    };
    let h = normal.params();
    if !(h.penetration_depth_max > 0.0 && h.k2_max > h.k1) {
        return Err(invalid(
            "law.normal",
            "penetration_depth_max > 0 and k2_max > k1",
        ));
    }
    if spec.particles < 2 {
        return Err(invalid("particles", "at least 2"));
    }
    if !(spec.size_dispersity >= 1.0 && spec.mean_radius > 0.0 && spec.density > 0.0) {
        return Err(invalid(
            "size_dispersity, mean_radius, density",
            "s ≥ 1 and positive r and ρ",
        ));
    }
    let mut rng = Pcg64::seed_from_u64(spec.seed);
    let r = spec.mean_radius;
    let radii = draw_radii(spec.particles, r, spec.size_dispersity, &mut rng);
    let solid: f64 = radii
        .iter()
        .map(|&ri| super::geometry::sphere_volume(ri))
        .sum();
    let side = (solid / INITIAL_SOLID_FRACTION).cbrt();
    let positions = place(&radii, side / 2.0, &mut rng)?;

    let mut particles = Particles::new();
    for (x, &ri) in positions.iter().zip(&radii) {
        particles.push_sphere(*x, ri, spec.density, 0);
    }
    let r_max = 2.0 * r * spec.size_dispersity / (1.0 + spec.size_dispersity);
    let m_min = particles.mass.iter().cloned().fold(f64::INFINITY, f64::min);
    let m_max = particles.mass.iter().cloned().fold(0.0, f64::max);
    let dt = spec.law.recommended_time_step(0.5 * m_min)?;
    let mut settings = Settings::new(dt, 0.5 * r);
    settings.threads = threads;
    settings.velocity_damping = VELOCITY_DAMPING;
    let mut sim = Simulation::new(
        particles,
        ContactLaws::uniform(spec.law),
        Domain::Open,
        settings,
    )?;

    // F_max: the force that takes a contact of the largest particles to δ*.
    let fluid_overlap = h.penetration_depth_max * h.k2_max / (h.k2_max - h.k1);
    let f_max = r_max * fluid_overlap * h.k1;
    let ramp = RAMP_TIME_FACTOR * (RAMP_MASS_FACTOR * side * m_max / f_max).sqrt();
    let ramp_steps = (ramp / dt).ceil() as u64;
    let dissipation_steps = ramp_steps / 2;

    let mut pull = 0.0;
    let mut settled = false;
    let total = 2 * ramp_steps + dissipation_steps;
    for step in 0..total {
        pull = if step < ramp_steps {
            f_max * step as f64 / ramp_steps as f64
        } else if step < 2 * ramp_steps {
            f_max * (2 * ramp_steps - step) as f64 / ramp_steps as f64
        } else {
            if sim.measures().energy_ratio < spec.energy_ratio_tolerance {
                settled = true;
                break;
            }
            pull * FORCE_DECAY
        };
        apply_central_force(&mut sim, pull, r);
        sim.step()?;
    }
    let measures = sim.measures();
    let mut overlaps = 0.0;
    let mut contacts = 0usize;
    for c in sim.contacts() {
        let (rp, ri) = (sim.particles().radius[c.p], sim.particles().radius[c.i]);
        overlaps += 0.5 * (c.overlap / rp + c.overlap / ri);
        contacts += 1;
    }
    let bonds = sim.contacts().map(|c| (c.p, c.i, *c.history)).collect();
    let template =
        Template::new(&sim.particles().position, &sim.particles().radius).with_bonds(bonds);
    let shape: ClusterShape = template.shape;
    let solid_fraction = shape.solid_fraction();
    let interior_solid_fraction = super::geometry::interior_solid_fraction(
        &template.positions,
        &template.radii,
        shape.centre,
        shape.radius - r,
        r / INTERIOR_LATTICE_PER_RADIUS,
    );
    Ok(GeneratedCluster {
        report: ClusterReport {
            relative_radius: shape.radius / r,
            mean_relative_overlap: if contacts > 0 {
                overlaps / contacts as f64
            } else {
                0.0
            },
            solid_fraction,
            interior_solid_fraction,
            micro_void_ratio: relations::void_ratio_from_solid_fraction(solid_fraction),
            coordination: measures.coordination_number,
            energy_ratio: measures.energy_ratio,
            steps: sim.step_count(),
            settled,
        },
        template,
    })
}

/// Sets F_i = −F (D_i/(2r) + D_i/|D_i|), D_i = x_i − X_c with X_c the origin:
/// a constant inward pull plus a part growing with distance (mercurydpm §3.3).
fn apply_central_force(sim: &mut Simulation<ContactLaws>, pull: f64, mean_radius: f64) {
    let positions = sim.particles().position.clone();
    for (f, x) in sim.external_force_mut().iter_mut().zip(&positions) {
        let d = x.norm();
        *f = if d > 0.0 {
            -pull * (x / (2.0 * mean_radius) + x / d)
        } else {
            Vec3::zeros()
        };
    }
}
