//! Discovery submission and status (`/api/v1/discoveries`): a campaign's base
//! model, free parameters and target with the `[discover]` table of
//! `smectite discover` (`config/README.md`), run by the coordinator as jobs.

use crate::limits::{
    MAX_FIXED_PARAMETERS, MAX_FREE_PARAMETERS, MAX_LIST_ITEMS, MAX_TARGETS, bounded_map,
    bounded_vec,
};
use crate::{CreateCampaign, FilterSpec, ModelSpec, NamedTarget, ParameterSpec, TargetSpec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// The most runs one discovery may plan (every stage at its budget).
pub const MAX_DISCOVERY_RUNS: usize = 1_000_000;

/// The simulator's seed-to-seed scatter: a relative std, or `"measure"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum SimulatorNoiseSpec {
    /// A relative std (finite, ≥ 0).
    Given(f64),
    /// Measured before the discovery by `scatter_runs` runs at the prior's centre.
    Measure(MeasureWord),
}

/// The word `measure`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum MeasureWord {
    /// Measure the scatter.
    Measure,
}

impl<'de> Deserialize<'de> for SimulatorNoiseSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = SimulatorNoiseSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a relative std (e.g. 0.005) or \"measure\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(SimulatorNoiseSpec::Given(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(SimulatorNoiseSpec::Given(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(SimulatorNoiseSpec::Given(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                match v {
                    "measure" => Ok(SimulatorNoiseSpec::Measure(MeasureWord::Measure)),
                    other => Err(E::custom(format!(
                        "discover.simulator = {other:?}: expected a relative std (e.g. 0.005) or \"measure\""
                    ))),
                }
            }
        }
        d.deserialize_any(Visit)
    }
}

/// Which calibrator each model of a discovery is calibrated with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CalibratorKind {
    /// The iterative Bayesian filter with the `[filter]` budget.
    #[default]
    Filter,
    /// Importance sampling from a Laplace approximation (cheap simulators).
    Laplace,
}

/// How the simulator's scatter enters the noise model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ScatterKind {
    /// Independent at every point.
    #[default]
    Independent,
    /// One relative amplitude common to every point of a run, measured with the
    /// scatter, plus an independent rest.
    CommonMode,
}

/// The `[discover]` table; each key left out takes its default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DiscoverSpec {
    /// Candidate names [default: every candidate the model kind supports].
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "optional_names"
    )]
    #[schema(max_items = 64)]
    pub candidates: Option<Vec<String>>,
    /// Relative std of the measurement noise (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0, maximum = 10)]
    pub observation: Option<f64>,
    /// Relative std of the simulator's scatter, or `"measure"` [default].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulator: Option<SimulatorNoiseSpec>,
    /// Runs of the scatter measurement [default 8; at least 2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 2, maximum = 1000)]
    pub scatter_runs: Option<usize>,
    /// `independent` [default] or `common_mode` (needs `simulator = "measure"`).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "optional_scatter"
    )]
    pub scatter: Option<ScatterKind>,
    /// `filter` [default] or `laplace`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibrator: Option<CalibratorKind>,
    /// The discovery's seed [default: the campaign's].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Replicate runs of each predictive check [default 100; at least 20].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 20, maximum = 10000)]
    pub replicates: Option<usize>,
    /// The most runs the discovery may spend.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1, maximum = 1000000)]
    pub max_runs: Option<usize>,
    /// The dual-porosity preset `micro_porosity` runs [default `febex-water-nc`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_length = 1, max_length = 64)]
    pub micro_porosity_preset: Option<String>,
    /// With several targets: the `micro_porosity` preset of the targets named here
    /// (target name → preset), over `micro_porosity_preset` [default: none].
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "optional_presets"
    )]
    pub micro_porosity_presets: Option<BTreeMap<String, String>>,
    /// With several targets: parameter names (of the base or of a candidate) that take one
    /// value per target, as `name@target` [default: none].
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "optional_names"
    )]
    #[schema(max_items = 64)]
    pub per_target: Option<Vec<String>>,
    /// Objective evaluations of each absorbability re-fit [default 80; at least 10].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 10, maximum = 10000)]
    pub absorb_evaluations: Option<usize>,
    /// Seeds each absorbability curve is averaged over [default 2; at least 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1, maximum = 100)]
    pub absorb_seeds: Option<usize>,
}

fn optional_names<'de, D>(d: D) -> Result<Option<Vec<String>>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    bounded_vec::<_, String, MAX_LIST_ITEMS>(d).map(Some)
}

fn optional_scatter<'de, D>(d: D) -> Result<Option<ScatterKind>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    match String::deserialize(d)?.as_str() {
        "independent" => Ok(Some(ScatterKind::Independent)),
        "common_mode" => Ok(Some(ScatterKind::CommonMode)),
        other => Err(serde::de::Error::custom(format!(
            "discover.scatter = {other:?}: expected \"independent\" or \"common_mode\""
        ))),
    }
}

fn optional_presets<'de, D>(d: D) -> Result<Option<BTreeMap<String, String>>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    bounded_map::<_, String, MAX_TARGETS>(d).map(Some)
}

/// `POST /api/v1/discoveries`: what `smectite discover` reads from a
/// discovery file, as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateDiscovery {
    /// A human-readable name (not blank).
    #[schema(min_length = 1, max_length = 200, pattern = "[^ \t\r\n]")]
    pub name: String,
    /// The base model: `dem_oedometer`, `spheres` or `analytic`.
    pub model: ModelSpec,
    /// The base model's free parameters (at least one, distinct names).
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_FREE_PARAMETERS>")]
    #[schema(min_items = 1, max_items = 32)]
    pub parameters: Vec<ParameterSpec>,
    /// Fixed parameters by name (disjoint from the free ones), in every variant.
    #[serde(
        default,
        deserialize_with = "bounded_map::<_, _, MAX_FIXED_PARAMETERS>"
    )]
    #[schema(schema_with = crate::limits::fixed_schema)]
    pub fixed: BTreeMap<String, f64>,
    /// The observed curve (no `y_err`: the noise model is `discover`'s); or several
    /// in `targets` (one of the two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetSpec>,
    /// Several observed curves compared at once, as a campaign's `targets` (no
    /// `y_err`): each run of a model variant runs every target's job.
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "bounded_vec::<_, _, MAX_TARGETS>"
    )]
    #[schema(max_items = 16)]
    pub targets: Vec<NamedTarget>,
    /// The filter's budget per calibration (with `calibrator = "filter"`).
    #[serde(default)]
    pub filter: FilterSpec,
    /// The campaign seed.
    pub seed: u64,
    /// The `[discover]` table.
    pub discover: DiscoverSpec,
}

impl CreateDiscovery {
    /// The discovery as a campaign of its base model (one attempt per job): its target
    /// list, each target's model and job parameters are the campaign's.
    pub fn campaign(&self) -> CreateCampaign {
        CreateCampaign {
            name: self.name.clone(),
            model: self.model.clone(),
            parameters: self.parameters.clone(),
            fixed: self.fixed.clone(),
            target: self.target.clone(),
            targets: self.targets.clone(),
            filter: self.filter.clone(),
            seed: self.seed,
            max_attempts: 1,
            max_lease_expiries: 10,
            lease_seconds: 300.0,
        }
    }
}

/// Where a discovery stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DiscoveryStatus {
    /// Its workflow runs (or will run again after a restart).
    Running,
    /// The report is written.
    Done,
    /// Stopped by a user.
    Cancelled,
    /// The workflow stopped on an error (see `error`).
    Failed,
}

impl DiscoveryStatus {
    /// The name used in JSON and in the database.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Done => "done",
            Self::Cancelled => "cancelled",
            Self::Failed => "failed",
        }
    }

    /// The inverse of [`DiscoveryStatus::as_str`].
    pub fn parse(s: &str) -> Option<Self> {
        [Self::Running, Self::Done, Self::Cancelled, Self::Failed]
            .into_iter()
            .find(|v| v.as_str() == s)
    }
}

/// The runs of one model variant (`base` or a candidate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct VariantRuns {
    /// `base` or the candidate's name.
    pub model: String,
    /// Runs with a result (or out of attempts).
    pub done: i64,
    /// Runs asked for so far (queued, leased or done).
    pub planned: i64,
}

/// `GET /api/v1/discoveries` items and `GET /api/v1/discoveries/{id}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DiscoveryView {
    /// The discovery id.
    pub id: i64,
    /// Its name.
    pub name: String,
    /// Where it stands.
    pub status: DiscoveryStatus,
    /// The workflow's current stage (`base calibration`, `<candidate> check`, ...).
    pub stage: Option<String>,
    /// The most runs the discovery may spend.
    pub runs_most: i64,
    /// Runs per model variant.
    pub runs: Vec<VariantRuns>,
    /// The verdict once done (`effect`, `none`, `ambiguous`, `unexplained`).
    pub verdict: Option<String>,
    /// The effect named, once done.
    pub effect: Option<String>,
    /// Why it failed.
    pub error: Option<String>,
    /// Created (Unix seconds).
    pub created_at: f64,
}

/// `GET /api/v1/discoveries/{id}/report`: `report.json` and `report.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DiscoveryReportView {
    /// `report.json` (the shape of `smectite_discover::DiscoveryReport`).
    #[schema(value_type = Object)]
    pub report: serde_json::Value,
    /// `report.md` (without the figures).
    pub markdown: String,
}
