//! Building the initial sample of a model: generated cluster templates (or
//! single spheres) placed as a gas in a periodic cube.

use super::SampleSpec;
use super::laws::intra_cluster_law;
use super::layout::{Layout, LayoutError, Template, place_gas};
use super::parameters::ModelParameters;
use crate::cluster::generate::{ClusterError, ClusterSpec, draw_radii, generate};
use crate::{NO_CLUSTER, Particles, Vec3};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// K/U below which cluster generation stops damping (thesis §3.1).
const CLUSTER_ENERGY_RATIO: f64 = 1e-8;

/// Particles of a sample and what is known about its aggregates.
#[derive(Clone, Debug)]
pub struct Sample {
    /// The particles; aggregate k's particles carry cluster id k (dual
    /// porosity) or `NO_CLUSTER` (single porosity, one sphere per aggregate).
    pub particles: Particles,
    /// Particle indices of every aggregate.
    pub members: Vec<Vec<usize>>,
    /// The template every aggregate copies (its shape as generated).
    pub templates: Vec<Template>,
    /// Template index of every aggregate.
    pub template_of: Vec<usize>,
    /// Glued contacts inherited from the templates (p < i) and their histories.
    pub bonds: Vec<(usize, usize, crate::contact::ContactHistory)>,
    /// Side of the initial periodic cube [m].
    pub box_length: f64,
}

/// Why a sample could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SampleError {
    /// Generating a template cluster failed.
    #[error("cluster template {index}: {source}")]
    Cluster {
        /// The template.
        index: usize,
        /// Why.
        source: ClusterError,
    },
    /// Placing the gas failed.
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// A law could not be built from the parameters.
    #[error("model parameters: {0}")]
    Law(#[from] crate::contact::LawError),
    /// A field of the sample spec is unusable.
    #[error("sample field `{field}`: expected {expected}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
}

/// Builds the gas of `spec` for `model`; the same seed gives the same sample.
/// Templates are generated with `threads` engine threads.
pub fn assemble(
    model: &ModelParameters,
    spec: &SampleSpec,
    seed: u64,
    threads: usize,
) -> Result<Sample, SampleError> {
    if spec.clusters == 0 {
        return Err(SampleError::Invalid {
            field: "clusters",
            expected: "at least 1",
        });
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let (templates, density) = match model {
        ModelParameters::DualPorosity(p) => {
            if spec.particles_per_cluster < 2 || spec.templates == 0 {
                return Err(SampleError::Invalid {
                    field: "particles_per_cluster, templates",
                    expected: "at least 2 particles per cluster and 1 template",
                });
            }
            let law = intra_cluster_law(p)?;
            let templates = (0..spec.templates.min(spec.clusters))
                .map(|index| {
                    let cluster = ClusterSpec {
                        particles: spec.particles_per_cluster,
                        mean_radius: p.particle_radius_m,
                        size_dispersity: p.size_dispersity,
                        density: p.density_kg_per_m3,
                        law,
                        energy_ratio_tolerance: CLUSTER_ENERGY_RATIO,
                        seed: rng.random(),
                    };
                    generate(&cluster, threads)
                        .map(|c| c.template)
                        .map_err(|source| SampleError::Cluster { index, source })
                })
                .collect::<Result<Vec<_>, _>>()?;
            (templates, p.density_kg_per_m3)
        }
        ModelParameters::SinglePorosity(p) => {
            let radii = draw_radii(
                spec.clusters,
                p.particle_radius_m,
                p.size_dispersity,
                &mut rng,
            );
            let templates = radii
                .iter()
                .map(|&r| Template::new(&[Vec3::zeros()], &[r]))
                .collect();
            (templates, p.density_kg_per_m3)
        }
    };
    let Layout {
        positions,
        radii,
        cluster,
        template_of,
        bonds,
        box_length,
    } = place_gas(&templates, spec.clusters, spec.gas_fraction, &mut rng)?;
    let single = matches!(model, ModelParameters::SinglePorosity(_));
    let mut particles = Particles::new();
    let mut members = vec![Vec::new(); spec.clusters];
    for (k, (x, r)) in positions.iter().zip(&radii).enumerate() {
        particles.push_sphere(*x, *r, density, 0);
        particles.cluster[k] = if single { NO_CLUSTER } else { cluster[k] };
        members[cluster[k] as usize].push(k);
    }
    Ok(Sample {
        particles,
        members,
        templates,
        template_of,
        bonds,
        box_length,
    })
}

/// Gives the listed pairs of `sim` the histories of the sample's bonds.
///
/// The engine has no public setter for contact histories yet, so this uses
/// its crate-internal neighbour list; the first half-kick still uses the
/// forces evaluated before the histories were set (a virgin-loading
/// impulse of one half step, negligible next to the bonds' energy).
pub fn seed_bonds(
    sim: &mut crate::Simulation<crate::contact::ContactLaws>,
    bonds: &[(usize, usize, crate::contact::ContactHistory)],
) -> usize {
    let lookup: std::collections::HashMap<(usize, usize), crate::contact::ContactHistory> =
        bonds.iter().map(|&(p, i, h)| ((p, i), h)).collect();
    let (pairs, histories) = sim.state.neighbours.pairs_and_history_mut();
    let mut seeded = 0;
    for (pair, history) in pairs.iter().zip(histories.iter_mut()) {
        if let Some(h) = lookup.get(&(pair.p as usize, pair.i as usize)) {
            *history = *h;
            seeded += 1;
        }
    }
    seeded
}
