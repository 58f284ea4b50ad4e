//! The one place that maps a discovery file's model table to the criterion's model kind
//! and to a [`Simulator`] for every variant (the base, and each candidate effect the kind
//! supports): the job model and parameters of each run come from the coordinator's
//! mapping (`smectite_coordinator::discovery::variants`), so a discovery runs the same
//! jobs in-process as on workers; `jobs.rs` runs them through the worker's model code.

use super::jobs::Jobs;
use smectite_api::ModelSpec;
use smectite_discover::candidate::ANALYTIC;
use smectite_discover::{Candidate, Simulator};
use std::collections::BTreeMap;

/// The model table of a discovery file.
#[derive(Debug, Clone, PartialEq)]
pub enum DiscoverModel {
    /// The analytic test-bed of `smectite_discover::testbed` (σ in Pa here, as the
    /// campaign file's `stress_kpa` gives it), each run `delay_ms` long at the least.
    Analytic {
        /// Wall time added to each run, ms (stands in for a costly simulator).
        delay_ms: u64,
    },
    /// A campaign model kind.
    Campaign(ModelSpec),
}

impl DiscoverModel {
    /// The job model of the base.
    pub fn spec(&self) -> ModelSpec {
        match self {
            Self::Analytic { delay_ms } => ModelSpec::Analytic {
                effect: None,
                delay_ms: *delay_ms,
            },
            Self::Campaign(spec) => spec.clone(),
        }
    }
}

/// What decides a run's result besides its variant, parameters and seed: recorded in
/// the run journal so that runs of another model are never replayed.
pub fn identity(
    model: &DiscoverModel,
    fixed: &BTreeMap<String, f64>,
    micro_porosity_preset: &str,
) -> serde_json::Value {
    match model {
        // The delay changes no result.
        DiscoverModel::Analytic { .. } => serde_json::json!({"kind": ANALYTIC}),
        DiscoverModel::Campaign(spec) => serde_json::json!({
            "model": spec,
            "fixed": fixed,
            "micro_porosity_preset": micro_porosity_preset,
        }),
    }
}

/// The simulator of every variant of `model`, each run with `threads` engine threads.
/// Refuses parameter names a variant's model does not know, naming the field.
pub fn build(
    model: &DiscoverModel,
    fixed: &BTreeMap<String, f64>,
    free: &[String],
    candidates: &[Candidate],
    micro_porosity_preset: &str,
    threads: usize,
) -> anyhow::Result<Box<dyn Simulator>> {
    Ok(Box::new(Jobs::new(
        &model.spec(),
        fixed,
        free,
        candidates,
        micro_porosity_preset,
        threads,
    )?))
}
