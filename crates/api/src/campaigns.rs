//! Campaign submission and status.

use crate::ModelSpec;
use crate::NamedTarget;
use crate::limits::{
    MAX_FIXED_PARAMETERS, MAX_FREE_PARAMETERS, MAX_TARGET_POINTS, MAX_TARGETS, bounded_map,
    bounded_vec, optional_bounded_vec,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// How a free parameter is sampled between its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Uniform in the value.
    #[default]
    Linear,
    /// Uniform in the logarithm (bounds must be positive).
    Log,
}

/// A free parameter with its bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// The parameter name, as the model knows it.
    #[schema(min_length = 1, max_length = 64, pattern = "[^ \t\r\n]")]
    pub name: String,
    /// Lower bound (finite, below `hi`).
    pub lo: f64,
    /// Upper bound (finite, above `lo`).
    pub hi: f64,
    /// Sampling scale.
    #[serde(default)]
    pub scale: Scale,
}

/// The observed curve the campaign calibrates against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Abscissae (for the oedometer: vertical stress, Pa), positive and increasing.
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_TARGET_POINTS>")]
    #[schema(min_items = 1, max_items = 10000)]
    pub x: Vec<f64>,
    /// Observed ordinates, as many as `x`.
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_TARGET_POINTS>")]
    #[schema(min_items = 1, max_items = 10000)]
    pub y: Vec<f64>,
    /// The standard deviation of each observed ordinate (y's units,
    /// positive), as many as `x`. Given, each residual is
    /// `(y_sim − y)/y_err` instead of `(y_sim − y)/|y|`; see
    /// [`TargetSpec::residual_scales`] for how it combines with
    /// `filter.relative_noise`.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "optional_bounded_vec::<_, MAX_TARGET_POINTS>"
    )]
    #[schema(min_items = 1, max_items = 10000)]
    pub y_err: Option<Vec<f64>>,
}

impl TargetSpec {
    /// The standard deviation of each point's residual when the target has
    /// `y_err`: `y_err` alone (the likelihood's σ, a common factor on its
    /// square, is then inferred), or with a `relative_noise` ρ (the
    /// simulator's relative noise) added in quadrature,
    /// `sqrt(y_err² + (ρ·y)²)` (σ is then 1). `None` without `y_err`: the
    /// residuals are relative and ρ² is σ.
    pub fn residual_scales(&self, relative_noise: Option<f64>) -> Option<Vec<f64>> {
        let err = self.y_err.as_ref()?;
        Some(match relative_noise {
            None => err.clone(),
            Some(rho) => err
                .iter()
                .zip(&self.y)
                .map(|(e, y)| e.hypot(rho * y))
                .collect(),
        })
    }
}

/// Filter settings; each one left out takes the filter's default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// Parameter sets per iteration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 2, maximum = 10000)]
    pub samples_per_iteration: Option<usize>,
    /// Iteration limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1, maximum = 1000)]
    pub max_iterations: Option<usize>,
    /// Target effective sample size, as a fraction of the samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0, maximum = 1)]
    pub ess_target: Option<f64>,
    /// Convergence tolerance of the filter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0)]
    pub tolerance: Option<f64>,
    /// Known relative standard deviation of an observed point (measurement
    /// and simulator noise together, e.g. 0.02 for 2 %). Left out, the filter
    /// infers the noise from its best fit so far, which suits a noise-free
    /// model; a noisy one (a small DEM sample) then collapses onto the run
    /// that happened to fit best. With `target.y_err`, added to each point's
    /// uncertainty in quadrature ([`TargetSpec::residual_scales`]). Between
    /// 1e-6 and 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.000001, maximum = 10)]
    pub relative_noise: Option<f64>,
    /// Share of each proposal drawn from the posterior of a quadratic
    /// emulator of the residuals, fitted to every run so far (0 turns it off:
    /// the filter before the emulator). Between 0 and 1 (filter default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0, maximum = 1)]
    pub emulator_weight: Option<f64>,
    /// How the emulator's posterior becomes proposal components: 0, a
    /// mixture of at most three Gaussians; k > 0, a Gaussian kernel on each
    /// of k of its 2048 draws (a kernel density estimate, which follows a
    /// curved ridge that a few Gaussians cut across). Between 0 and 2048
    /// (filter default 512).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0, maximum = 2048)]
    pub emulator_kernels: Option<usize>,
    /// Fraction of the first design that repeats earlier points of it, each
    /// run with its own seed, to measure the simulator's seed noise (0: no
    /// repeats, the noise taken as none). Between 0 and 0.5 (filter default
    /// 0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0, maximum = 0.5)]
    pub replicate_fraction: Option<f64>,
}

/// `POST /api/v1/campaigns`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateCampaign {
    /// A human-readable name (not blank).
    #[schema(min_length = 1, max_length = 200, pattern = "[^ \t\r\n]")]
    pub name: String,
    /// What each job runs.
    pub model: ModelSpec,
    /// The free parameters (at least one, distinct names).
    #[serde(deserialize_with = "bounded_vec::<_, _, MAX_FREE_PARAMETERS>")]
    #[schema(min_items = 1, max_items = 32)]
    pub parameters: Vec<ParameterSpec>,
    /// Fixed parameters by name (disjoint from the free ones).
    #[serde(
        default,
        deserialize_with = "bounded_map::<_, _, MAX_FIXED_PARAMETERS>"
    )]
    #[schema(schema_with = crate::limits::fixed_schema)]
    pub fixed: BTreeMap<String, f64>,
    /// The observed curve; or several in `targets` (one of the two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetSpec>,
    /// Several observed curves fitted together, each with its own model
    /// settings, sharing the free parameters: one job per target and
    /// parameter set, the log-likelihoods summed (see [`NamedTarget`]).
    #[serde(
        default,
        skip_serializing_if = "Vec::is_empty",
        deserialize_with = "bounded_vec::<_, _, MAX_TARGETS>"
    )]
    #[schema(max_items = 16)]
    pub targets: Vec<NamedTarget>,
    /// Filter settings.
    #[serde(default)]
    pub filter: FilterSpec,
    /// The campaign seed: job seeds and the filter derive from it.
    pub seed: u64,
    /// Simulation failures allowed per job before it is marked failed.
    #[serde(default = "default_max_attempts")]
    #[schema(minimum = 1)]
    pub max_attempts: u32,
    /// Expired leases allowed per job before it is marked failed
    /// (infrastructure retries, budgeted apart from `max_attempts`).
    #[serde(default = "default_max_lease_expiries")]
    #[schema(minimum = 1)]
    pub max_lease_expiries: u32,
    /// Lease length, seconds.
    #[serde(default = "default_lease_seconds")]
    #[schema(minimum = 1, maximum = 604800)]
    pub lease_seconds: f64,
}

fn default_max_attempts() -> u32 {
    3
}

fn default_max_lease_expiries() -> u32 {
    10
}

fn default_lease_seconds() -> f64 {
    300.0
}

/// `POST /api/v1/campaigns/{id}/extend`: more iterations for a stopped
/// campaign, proposed from its stored posterior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ExtendCampaign {
    /// Iterations to add.
    #[serde(deserialize_with = "crate::whole_number")]
    #[schema(minimum = 1, maximum = 1000)]
    pub iterations: u32,
}

/// Where a campaign stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CampaignStatus {
    /// Jobs are being handed out.
    Running,
    /// The filter reported convergence.
    Converged,
    /// The iteration limit was reached.
    Finished,
    /// Stopped by a user; `resume` continues it.
    Cancelled,
    /// The filter could not go on (see `stop_reason`).
    Failed,
}

impl CampaignStatus {
    /// The name used in JSON and in the database.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Converged => "converged",
            Self::Finished => "finished",
            Self::Cancelled => "cancelled",
            Self::Failed => "failed",
        }
    }

    /// The inverse of [`CampaignStatus::as_str`].
    pub fn parse(s: &str) -> Option<Self> {
        [
            Self::Running,
            Self::Converged,
            Self::Finished,
            Self::Cancelled,
            Self::Failed,
        ]
        .into_iter()
        .find(|v| v.as_str() == s)
    }
}

/// Jobs of one iteration (or campaign) by state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
pub struct JobCounts {
    /// Waiting for a worker.
    pub queued: i64,
    /// Held by a worker.
    pub leased: i64,
    /// With an accepted result.
    pub done: i64,
    /// Out of attempts.
    pub failed: i64,
}

/// `GET /api/v1/campaigns` items and `GET /api/v1/campaigns/{id}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CampaignView {
    /// The campaign id.
    pub id: i64,
    /// Its name.
    pub name: String,
    /// Where it stands.
    pub status: CampaignStatus,
    /// The current (or last) iteration, from 0.
    pub iteration: i64,
    /// Jobs of the current iteration by state.
    pub jobs: JobCounts,
    /// Jobs of all iterations by state.
    pub jobs_total: JobCounts,
    /// Why it stopped, once it has.
    pub stop_reason: Option<String>,
    /// Estimated seconds to the iteration limit at the recent result rate
    /// (absent while no rate is known or once stopped).
    pub eta_s: Option<f64>,
    /// Created (Unix seconds).
    pub created_at: f64,
    /// What was submitted.
    pub spec: CreateCampaign,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residual_scales_add_the_relative_noise_in_quadrature() {
        let t = TargetSpec {
            x: vec![1.0, 2.0],
            y: vec![0.75, -2.0],
            y_err: Some(vec![0.04, 0.1]),
        };
        assert_eq!(t.residual_scales(None), Some(vec![0.04, 0.1]));
        // sqrt(0.04² + 0.03²) = 0.05; sqrt(0.1² + 0.08²) ≈ 0.128062.
        let s = t.residual_scales(Some(0.04)).unwrap();
        assert!((s[0] - 0.05).abs() < 1e-15, "{s:?}");
        assert!((s[1] - 0.0164f64.sqrt()).abs() < 1e-15, "{s:?}");
        let bare = TargetSpec { y_err: None, ..t };
        assert_eq!(bare.residual_scales(Some(0.04)), None);
    }
}
