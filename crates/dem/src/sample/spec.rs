//! The size and make-up of a sample.

use serde::{Deserialize, Serialize};

/// How many aggregates a sample has and how they start.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleSpec {
    /// Number of aggregates: clusters (dual porosity) or spheres (single porosity).
    pub clusters: usize,
    /// Particles per cluster (ignored by the single-porosity model).
    pub particles_per_cluster: usize,
    /// Distinct generated clusters the sample copies, rotated at random.
    #[serde(default = "default_templates")]
    pub templates: usize,
    /// Fraction of the box the aggregates' bounding spheres fill in the initial gas.
    #[serde(default = "default_gas_fraction")]
    pub gas_fraction: f64,
}

fn default_templates() -> usize {
    5
}

fn default_gas_fraction() -> f64 {
    0.25
}

impl SampleSpec {
    /// Thesis §4.3: 300 clusters of 50 particles.
    pub fn thesis_dual_porosity() -> Self {
        Self {
            clusters: 300,
            particles_per_cluster: 50,
            templates: default_templates(),
            gas_fraction: default_gas_fraction(),
        }
    }

    /// Thesis §4.2: 1000 spheres.
    pub fn thesis_single_porosity() -> Self {
        Self {
            clusters: 1000,
            particles_per_cluster: 1,
            templates: 1,
            gas_fraction: default_gas_fraction(),
        }
    }
}
