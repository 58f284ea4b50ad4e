//! Read-side views of single jobs and of the workers, for monitoring.

use crate::Diagnostics;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// `GET /api/v1/jobs/{job_id}`: one job, where it ran and how it went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobView {
    /// The job.
    pub job_id: i64,
    /// Its campaign.
    pub campaign_id: i64,
    /// Its iteration, from 0.
    pub iteration: i64,
    /// Its position in the iteration.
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
    /// The worker that holds or last held it.
    pub worker_id: Option<i64>,
    /// That worker's name.
    pub worker_name: Option<String>,
    /// That worker's host.
    pub worker_host: Option<String>,
    /// When the last lease was handed out (Unix seconds).
    pub leased_at: Option<f64>,
    /// When the current lease runs out.
    pub lease_expires_at: Option<f64>,
    /// When it finished (done or failed).
    pub finished_at: Option<f64>,
    /// The diagnostics posted with its accepted result.
    pub diagnostics: Option<Diagnostics>,
}

/// `GET /api/v1/workers` items: a registered worker and its work.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WorkerView {
    /// The worker id.
    pub worker_id: i64,
    /// Its name.
    pub name: String,
    /// Its host.
    pub host: String,
    /// Jobs it runs at once.
    pub slots: i64,
    /// Its labels.
    pub labels: BTreeMap<String, String>,
    /// Registered (Unix seconds).
    pub registered_at: f64,
    /// Its last lease request (Unix seconds).
    pub last_seen_at: f64,
    /// Jobs it holds a lease on now.
    pub leases: i64,
    /// Results of its that were accepted.
    pub done: i64,
    /// Simulation failures it reported (each attempt counts).
    pub failed: i64,
}
