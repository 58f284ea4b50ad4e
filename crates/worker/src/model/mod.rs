//! Model kinds: what a job runs. Each kind implements [`Model`]; [`build`]
//! picks the implementation for a job's [`ModelSpec`], refusing a `command`
//! whose program the worker was not started with. A new kind (the DEM
//! oedometer protocol, plain spheres) is one more module and one more arm in [`build`].

mod analytic;
mod command;
mod dem;
mod observed;
mod spheres;
mod synthetic;

use std::collections::{BTreeMap, BTreeSet};

use smectite_api::{Curve, ModelSpec};
use thiserror::Error;
use tokio_util::sync::CancellationToken;

use crate::secrets::Secrets;

pub use analytic::AnalyticModel;
pub use command::{CommandModel, INHERITED_ENV};
pub use dem::DemOedometerModel;
pub use spheres::SpheresModel;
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

/// What a worker lets its jobs run, and what they must never echo back.
#[derive(Debug, Clone, Default)]
pub struct Policy {
    /// Programs a `command` job may start, matched exactly as the campaign
    /// writes `model.program` (empty: the `command` kind is refused).
    pub allowed_commands: BTreeSet<String>,
    /// Scrubbed from what a program prints before it is reported.
    pub secrets: Secrets,
}

/// A job the worker will not run; the message says why.
#[derive(Debug, Error, PartialEq, Eq)]
#[error("{0}")]
pub struct NotAllowed(pub String);

/// The implementation of a job's model kind, or why this worker refuses it.
pub fn build(spec: &ModelSpec, policy: &Policy) -> Result<Box<dyn Model>, NotAllowed> {
    Ok(match spec {
        ModelSpec::Synthetic {} => Box::new(SyntheticModel),
        ModelSpec::Command {
            program,
            args,
            timeout_s,
            x_column,
            y_column,
        } => {
            if !policy.allowed_commands.contains(program) {
                return Err(NotAllowed(format!(
                    "model.program {program:?} is not allowed on this worker \
                     (start the worker with --allow-command {program} to run it)"
                )));
            }
            Box::new(CommandModel {
                program: program.clone(),
                args: args.clone(),
                timeout: std::time::Duration::from_secs(*timeout_s),
                x_column: x_column.clone(),
                y_column: y_column.clone(),
                secrets: policy.secrets.clone(),
            })
        }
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
        ModelSpec::Spheres {
            data,
            law,
            protocol,
            observable,
            timeout_s,
            seed_velocity_std,
        } => Box::new(SpheresModel {
            data: data.clone(),
            law: *law,
            protocol: protocol.clone(),
            observable: observable.clone(),
            timeout: std::time::Duration::from_secs(*timeout_s),
            seed_velocity_std: *seed_velocity_std,
        }),
        ModelSpec::Analytic { effect, delay_ms } => Box::new(AnalyticModel {
            effect: effect.clone(),
            delay: std::time::Duration::from_millis(*delay_ms),
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(program: &str) -> ModelSpec {
        ModelSpec::Command {
            program: program.into(),
            args: vec![],
            timeout_s: 1,
            x_column: "x".into(),
            y_column: "y".into(),
        }
    }

    #[test]
    fn a_command_runs_only_when_its_program_is_allowed_exactly() {
        let policy = Policy {
            allowed_commands: BTreeSet::from(["/opt/sim/bin/run".to_string()]),
            ..Policy::default()
        };
        assert!(build(&command("/opt/sim/bin/run"), &policy).is_ok());
        for other in [
            "/bin/sh",
            "run",
            "/opt/sim/bin/../bin/run",
            "/opt/sim/bin/run ",
        ] {
            let err = build(&command(other), &policy).err().expect(other);
            assert!(err.0.contains("not allowed on this worker"), "{err}");
        }
        assert!(build(&command("/bin/sh"), &Policy::default()).is_err());
        assert!(build(&ModelSpec::Synthetic {}, &Policy::default()).is_ok());
    }
}
