//! Read-side views: iterations, samples, posteriors.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// One iteration of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct IterationView {
    /// The iteration number, from 0.
    pub iteration: i64,
    /// Its jobs by state.
    pub jobs: crate::JobCounts,
    /// When its jobs were enqueued (Unix seconds).
    pub started_at: f64,
    /// When the filter consumed its results.
    pub finished_at: Option<f64>,
    /// `finished_at - started_at`.
    pub duration_s: Option<f64>,
    /// The posterior after this iteration, once finished.
    pub posterior: Option<PosteriorView>,
}

/// One parameter set of an iteration and what became of its job, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SampleRecord {
    /// The job that ran it.
    pub job_id: i64,
    /// Its position in the iteration: parameter set × targets + target.
    pub index: i64,
    /// `queued`, `leased`, `done` or `failed`.
    pub state: String,
    /// Free and fixed parameters merged.
    pub parameters: BTreeMap<String, f64>,
    /// The job seed.
    pub seed: u64,
    /// Leases handed out so far.
    pub attempts: i64,
    /// Simulation failures so far.
    pub failures: i64,
    /// Leases that expired so far.
    pub lease_expiries: i64,
    /// The last simulation error.
    pub last_error: Option<String>,
    /// The worker whose result was accepted (or that holds the lease).
    #[serde(default)]
    pub worker_id: Option<i64>,
    /// That worker's name, as it registered.
    #[serde(default)]
    pub worker_name: Option<String>,
}

/// A sample as the API shows it: the stored record and its posterior weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SampleView {
    /// The parameter set and its job (flattened into this object).
    #[serde(flatten)]
    pub record: SampleRecord,
    /// The posterior weight after this iteration, once computed: the
    /// parameter set's, shared by its jobs of every target.
    pub weight: Option<f64>,
    /// The target the job ran for (`target` for a campaign's single one).
    #[serde(default)]
    pub target: Option<String>,
}

/// A posterior summary: the filter's, as stored after an iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PosteriorView {
    /// The iteration after which it was computed.
    pub iteration: i64,
    /// Free parameter names, in order.
    pub names: Vec<String>,
    /// Posterior mean per parameter.
    pub mean: Vec<f64>,
    /// Posterior standard deviation per parameter.
    pub std: Vec<f64>,
    /// Posterior covariance.
    pub covariance: Vec<Vec<f64>>,
    /// 95 % credible interval per parameter, `[lo, hi]`.
    pub credible_intervals: Vec<[f64; 2]>,
    /// The most probable parameter set.
    pub most_probable: Vec<f64>,
    /// Effective sample size.
    pub ess: f64,
    /// The effective sample size below which the posterior is flagged `low_ess`.
    #[serde(default)]
    pub min_ess: f64,
    /// True when `ess < min_ess`: too few effective samples for the moments and intervals
    /// to describe the posterior (they describe a handful of runs).
    #[serde(default)]
    pub low_ess: bool,
    /// The likelihood width chosen.
    pub sigma: f64,
    /// Natural log of the evidence (marginal likelihood of the target under the model and
    /// its prior), when the noise model defines one (fixed `relative_noise`); else null.
    #[serde(default)]
    pub log_evidence: Option<f64>,
    /// Monte Carlo standard error of `log_evidence`.
    #[serde(default)]
    pub log_evidence_se: Option<f64>,
    /// Parameters whose posterior separates into modes (absent: unimodal).
    #[serde(default)]
    pub modes: Vec<ParameterModesView>,
}

/// The separated modes of one parameter's posterior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ParameterModesView {
    /// Parameter name.
    pub name: String,
    /// Its modes, by increasing mean.
    pub modes: Vec<ModeView>,
}

/// One mode of a parameter's posterior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ModeView {
    /// Posterior mass (a parameter's modes sum to 1).
    pub mass: f64,
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}
