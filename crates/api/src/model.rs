//! Model kinds and the curves they produce.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// Which simulator a campaign's jobs run, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ModelSpec {
    /// The analytic stand-in model of `shared/data/synthetic`
    /// (`smectite_calib::synthetic`): x = stress in Pa, y = void ratio.
    /// Parameters `k1`, `rk_c`, `rk_t`, `mu`, `D_s`.
    Synthetic {},
    /// An external executable. In `args`, `{name}` is replaced by the value
    /// of parameter `name`, `{seed}` by the job seed and `{out}` by the path
    /// of a CSV file (with a header) that the command must write.
    Command {
        /// The executable (a path, or a name looked up in `PATH`).
        program: String,
        /// Argument templates.
        #[serde(default)]
        args: Vec<String>,
        /// Wall-clock limit of one run, seconds.
        #[serde(default = "default_timeout_s")]
        timeout_s: u64,
        /// The CSV column read as the curve's x.
        x_column: String,
        /// The CSV column read as the curve's y.
        y_column: String,
    },
    /// The oedometric DEM protocol of `smectite_dem::protocol` on the
    /// sample of a thesis preset: x = σ_zz of the uniaxial stage in Pa,
    /// y = void ratio, series `e_macro` and `e_micro` (and `k1` when
    /// anchored). Parameters use the calibration names of
    /// `smectite_dem::sample::parameters` (`k1`, `rk_c`, `rk_t`, `mu`, `D_s`,
    /// `delta0`, ...) and override the preset's values.
    DemOedometer {
        /// `febex-water`, `febex-nacl` or `single-porosity`.
        preset: String,
        /// Aggregates in the sample (clusters, or spheres for single porosity).
        clusters: usize,
        /// Particles per cluster (ignored for single porosity).
        particles_per_cluster: usize,
        /// Distinct generated clusters the sample copies.
        #[serde(default = "default_templates")]
        templates: usize,
        /// Factor on every strain per step of the preset (1 = thesis rate).
        #[serde(default = "default_strain_rate_scale")]
        strain_rate_scale: f64,
        /// How k1 enters the run (thesis §4.3 stiffness scaling).
        #[serde(default)]
        stiffness: StiffnessScaling,
    },
}

/// How the loading stiffness k1 enters a DEM run. With linear contacts in
/// the quasi-static limit, scaling every stiffness by c scales the stress
/// axis by c (thesis §4.3), so k1 need not be simulated.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum StiffnessScaling {
    /// Simulate at the job's `k1`.
    #[default]
    Simulated,
    /// Simulate at `reference_k1` and multiply the stresses by k1/reference_k1.
    Rescaled {
        /// The stiffness actually simulated [N/m].
        reference_k1: f64,
    },
    /// Simulate at `reference_k1` and choose k1 so that the uniaxial curve
    /// passes through (`stress_pa`, `void_ratio`); the job's `k1`, if any, is
    /// ignored and the chosen one is reported as the constant series `k1`.
    Anchored {
        /// The stiffness actually simulated [N/m].
        reference_k1: f64,
        /// Void ratio of the anchor point.
        void_ratio: f64,
        /// Stress of the anchor point [Pa].
        stress_pa: f64,
    },
}

fn default_templates() -> usize {
    5
}

fn default_strain_rate_scale() -> f64 {
    1.0
}

fn default_timeout_s() -> u64 {
    600
}

/// A simulated curve posted by a worker: `y(x)` plus optional extra columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    /// Abscissae (for the oedometer: vertical stress, Pa).
    pub x: Vec<f64>,
    /// Ordinates (for the oedometer: void ratio).
    pub y: Vec<f64>,
    /// Extra columns, each as long as `x` (e.g. `e_macro`, `e_micro`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub series: BTreeMap<String, Vec<f64>>,
}

/// Run diagnostics posted with a result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Diagnostics {
    /// Wall time of the run, seconds.
    pub wall_time_s: f64,
    /// DEM throughput, when the model is a DEM run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particle_steps_per_second: Option<f64>,
    /// Warnings such as a quasi-static criterion that was not met.
    #[serde(default)]
    pub warnings: Vec<String>,
}
