//! The worker endpoints: register, lease, heartbeat, result, failure, release.

use crate::limits::{MAX_LIST_ITEMS, bounded_map};
use crate::{Curve, Diagnostics, ModelSpec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// `POST /api/v1/workers`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RegisterWorker {
    /// A human-readable name (not blank).
    #[schema(min_length = 1, max_length = 200, pattern = "[^ \t\r\n]")]
    pub name: String,
    /// The host the worker runs on.
    #[schema(max_length = 200)]
    pub host: String,
    /// How many jobs it runs at once.
    #[serde(deserialize_with = "crate::whole_number")]
    #[schema(minimum = 1, maximum = 1000)]
    pub slots: u32,
    /// Free-form labels, e.g. `slurm_job_id`, `slurm_array_task_id` (keys at
    /// most 64 characters, values at most 4096).
    #[serde(default, deserialize_with = "bounded_map::<_, _, MAX_LIST_ITEMS>")]
    #[schema(schema_with = crate::limits::labels_schema)]
    pub labels: BTreeMap<String, String>,
}

/// The header carrying a worker's secret on every request after registration
/// (lease, heartbeat, result, failure, release), beside the worker token.
pub const WORKER_SECRET_HEADER: &str = "x-smectite-worker-secret";

/// 201 reply to [`RegisterWorker`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WorkerRegistered {
    /// The id to quote in every later worker request.
    pub worker_id: i64,
    /// This worker's secret: 64 hex digits, answered once and stored only as
    /// a SHA-256 digest. Send it in the `X-Smectite-Worker-Secret` header of
    /// every later worker request; it proves the request comes from
    /// `worker_id`.
    pub worker_secret: String,
}

/// `POST /api/v1/leases`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LeaseRequest {
    /// The registered worker asking.
    #[serde(deserialize_with = "crate::whole_number")]
    pub worker_id: i64,
    /// At most this many jobs.
    #[serde(deserialize_with = "crate::whole_number")]
    #[schema(minimum = 1, maximum = 1000)]
    pub max_jobs: u32,
}

/// One leased job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LeasedJob {
    /// The job.
    pub job_id: i64,
    /// The attempt number of this lease (1 for the first); quote it back.
    pub attempt: i64,
    /// The campaign the job belongs to.
    pub campaign_id: i64,
    /// The iteration of the filter (0 for the first).
    pub iteration: i64,
    /// The job's position in its iteration: parameter set × targets + target
    /// (the parameter set's own position for a single target).
    pub index: i64,
    /// What to run.
    pub model: ModelSpec,
    /// Free and fixed parameters merged, by name.
    pub parameters: BTreeMap<String, f64>,
    /// The job's seed, derived from (campaign seed, iteration, index).
    pub seed: u64,
    /// The lease length: heartbeat well within it.
    pub lease_seconds: f64,
    /// When the lease runs out unless renewed (Unix seconds).
    pub lease_expires_at: f64,
}

/// Reply to [`LeaseRequest`]; `jobs` is empty when there is no work.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LeaseResponse {
    /// The jobs now leased to the worker.
    pub jobs: Vec<LeasedJob>,
    /// When `jobs` is empty: how long to wait before asking again.
    pub retry_after_s: f64,
}

/// `POST /api/v1/jobs/{job_id}/heartbeat` and `/release`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LeaseRef {
    /// The worker holding the lease.
    #[serde(deserialize_with = "crate::whole_number")]
    pub worker_id: i64,
    /// The attempt number it was given.
    #[serde(deserialize_with = "crate::whole_number")]
    pub attempt: i64,
}

/// Reply to a heartbeat: the renewed expiry (409 if the lease is gone).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct HeartbeatResponse {
    /// The new expiry (Unix seconds).
    pub lease_expires_at: f64,
}

/// `POST /api/v1/jobs/{job_id}/result`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JobResult {
    /// The worker that ran the job.
    #[serde(deserialize_with = "crate::whole_number")]
    pub worker_id: i64,
    /// The attempt it was given.
    #[serde(deserialize_with = "crate::whole_number")]
    pub attempt: i64,
    /// The simulated curve.
    pub curve: Curve,
    /// How the run went.
    pub diagnostics: Diagnostics,
}

/// How a posted result was taken. An attempt that no longer holds the job
/// (its lease expired, or another attempt finished first) gets 409 and is not
/// stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ResultStatus {
    /// Stored as the job's result.
    Accepted,
    /// This (job, attempt) had already been accepted; nothing changed.
    Duplicate,
}

/// Reply to [`JobResult`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResultResponse {
    /// How the result was taken.
    pub status: ResultStatus,
}

/// `POST /api/v1/jobs/{job_id}/failure`: the simulation itself failed, or
/// the worker refused to run it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JobFailure {
    /// The worker that ran the job.
    #[serde(deserialize_with = "crate::whole_number")]
    pub worker_id: i64,
    /// The attempt it was given.
    #[serde(deserialize_with = "crate::whole_number")]
    pub attempt: i64,
    /// What went wrong (kept as the job's last error).
    #[schema(max_length = 8192)]
    pub error: String,
    /// Why there is no curve; `simulation` when absent.
    #[serde(default)]
    pub kind: FailureKind,
}

/// Why a job produced no curve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The run failed; the job is retried up to the campaign's `max_attempts`.
    #[default]
    Simulation,
    /// The worker refused the job's program (`command` not on its
    /// allowlist). Every job of a campaign runs the same program, so the job
    /// is failed at once and its campaign with it (`stop_reason` says why),
    /// instead of being retried on other workers.
    NotAllowed,
}

/// What a reported failure did to the job (409 when the attempt no longer
/// holds the job).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum FailureStatus {
    /// Back in the queue for another attempt.
    Requeued,
    /// Out of attempts, or refused by the worker: the job is failed (and,
    /// when refused, its campaign too).
    Failed,
}

/// Reply to [`JobFailure`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FailureResponse {
    /// What happened to the job.
    pub status: FailureStatus,
    /// Whether the job will run again.
    pub will_retry: bool,
}

/// What a release did (409 when the attempt no longer holds the job).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReleaseStatus {
    /// Back in the queue; no attempt was counted against the job.
    Released,
}

/// Reply to a release.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReleaseResponse {
    /// What happened to the job.
    pub status: ReleaseStatus,
}
