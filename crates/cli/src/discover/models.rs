//! A discovery file's model table and the identity of its runs. The job model and
//! parameters of each run come from the coordinator's mapping
//! (`smectite_coordinator::discovery::plan` and `variants`), so a discovery runs the
//! same jobs in-process as on workers; `jobs.rs` runs them through the worker's model code.

use smectite_api::{CreateDiscovery, ModelSpec};
use smectite_coordinator::discovery::variants::DEFAULT_MICRO_POROSITY_PRESET;
use smectite_discover::candidate::ANALYTIC;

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
/// the run journal so that runs of another model are never replayed. With several
/// targets a run is their joint curve, so the targets (their abscissae and model keys)
/// and their `micro_porosity` presets are part of it.
pub fn identity(model: &DiscoverModel, request: &CreateDiscovery) -> serde_json::Value {
    let d = &request.discover;
    let preset = d
        .micro_porosity_preset
        .as_deref()
        .unwrap_or(DEFAULT_MICRO_POROSITY_PRESET);
    let mut id = match model {
        // The delay changes no result.
        DiscoverModel::Analytic { .. } => serde_json::json!({"kind": ANALYTIC}),
        DiscoverModel::Campaign(spec) => serde_json::json!({
            "model": spec,
            "fixed": request.fixed,
            "micro_porosity_preset": preset,
        }),
    };
    if !request.targets.is_empty() {
        id["targets"] = serde_json::json!(request.targets);
        id["micro_porosity_presets"] = serde_json::json!(d.micro_porosity_presets);
    }
    id
}
