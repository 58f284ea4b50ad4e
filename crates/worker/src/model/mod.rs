//! Model kinds: what a job runs. Each kind implements [`Model`]; [`build`]
//! picks the implementation for a job's [`ModelSpec`]. A new kind (the DEM
//! oedometer protocol) is one more module and one more arm in [`build`].

mod command;
mod dem;
mod synthetic;

use std::collections::BTreeMap;

use smectite_api::{Curve, ModelSpec};
use thiserror::Error;
use tokio_util::sync::CancellationToken;

pub use command::CommandModel;
pub use dem::DemOedometerModel;
pub use synthetic::SyntheticModel;

/// What one run gets: the parameter set and seed of the job.
#[derive(Debug, Clone)]
pub struct RunInput {
    /// Free and fixed parameters merged, by name.
    pub parameters: BTreeMap<String, f64>,
    /// The job's seed; a model must give identical output for identical input.
    pub seed: u64,
}

/// The environment of one run.
#[derive(Debug, Clone)]
pub struct RunContext {
    /// Cancelled when the worker shuts down or loses the lease; a long run
    /// should check it and return [`ModelError::Cancelled`].
    pub cancel: CancellationToken,
    /// Threads the run may use (its share of the worker's cores).
    pub threads: usize,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The simulated curve.
    pub curve: Curve,
    /// Particle-steps computed, for DEM runs (throughput = this / wall time).
    pub particle_steps: Option<f64>,
    /// Non-fatal problems worth reporting (e.g. quasi-static criterion not met).
    pub warnings: Vec<String>,
}

/// Why a run produced no curve.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The run was stopped on request; not a simulation failure.
    #[error("cancelled")]
    Cancelled,
    /// The simulation failed; the message is reported to the coordinator.
    #[error("{0}")]
    Failed(String),
}

/// A simulator the worker can run. Runs are blocking and CPU-bound: the worker
/// calls [`Model::run`] on a blocking thread, never on the async runtime.
pub trait Model: Send + Sync {
    /// Run one parameter set.
    fn run(&self, input: &RunInput, ctx: &RunContext) -> Result<RunOutput, ModelError>;
}

/// The implementation of a job's model kind.
pub fn build(spec: &ModelSpec) -> Box<dyn Model> {
    match spec {
        ModelSpec::Synthetic {} => Box::new(SyntheticModel),
        ModelSpec::Command {
            program,
            args,
            timeout_s,
            x_column,
            y_column,
        } => Box::new(CommandModel {
            program: program.clone(),
            args: args.clone(),
            timeout: std::time::Duration::from_secs(*timeout_s),
            x_column: x_column.clone(),
            y_column: y_column.clone(),
        }),
        ModelSpec::DemOedometer {
            preset,
            clusters,
            particles_per_cluster,
            templates,
            strain_rate_scale,
            stiffness,
            observable,
            timeout_s,
        } => Box::new(DemOedometerModel {
            preset: preset.clone(),
            sample: smectite_dem::sample::SampleSpec {
                clusters: *clusters,
                particles_per_cluster: *particles_per_cluster,
                templates: *templates,
                ..smectite_dem::sample::SampleSpec::thesis_dual_porosity()
            },
            strain_rate_scale: *strain_rate_scale,
            stiffness: *stiffness,
            observable: observable.clone(),
            timeout: std::time::Duration::from_secs(*timeout_s),
        }),
    }
}
