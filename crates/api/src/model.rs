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
