//! Monitoring reads: one job with its worker and diagnostics, and the
//! workers with their current and finished work.

use crate::{Store, StoreError, seed_from_db};
use smectite_api::{JobView, WorkerView};
use sqlx::Row;

impl Store {
    /// One job, or `None` when there is no such job. The worker is the one
    /// whose result was accepted, else the one that holds or last held it.
    pub async fn job(&self, job_id: i64) -> Result<Option<JobView>, StoreError> {
        let row = sqlx::query(
            "SELECT j.id, j.campaign_id, j.iteration, j.idx, j.state, j.parameters_json, j.seed,
                    j.attempt, j.failures, j.lease_expiries, j.last_error, j.leased_at,
                    j.lease_expires_at, j.finished_at, r.diagnostics_json,
                    w.id AS worker_id, w.name AS worker_name, w.host AS worker_host
             FROM jobs j
             LEFT JOIN results r ON r.job_id = j.id AND r.accepted = 1
             LEFT JOIN workers w ON w.id = COALESCE(r.worker_id, j.worker_id)
             WHERE j.id = ?",
        )
        .bind(job_id)
        .fetch_optional(&self.reader)
        .await?;
        let Some(r) = row else { return Ok(None) };
        let diagnostics: Option<String> = r.get("diagnostics_json");
        Ok(Some(JobView {
            job_id: r.get("id"),
            campaign_id: r.get("campaign_id"),
            iteration: r.get("iteration"),
            index: r.get("idx"),
            state: r.get("state"),
            parameters: serde_json::from_str(r.get("parameters_json"))?,
            seed: seed_from_db(r.get("seed")),
            attempts: r.get("attempt"),
            failures: r.get("failures"),
            lease_expiries: r.get("lease_expiries"),
            last_error: r.get("last_error"),
            worker_id: r.get("worker_id"),
            worker_name: r.get("worker_name"),
            worker_host: r.get("worker_host"),
            leased_at: r.get("leased_at"),
            lease_expires_at: r.get("lease_expires_at"),
            finished_at: r.get("finished_at"),
            diagnostics: diagnostics.map(|d| serde_json::from_str(&d)).transpose()?,
        }))
    }

    /// Every registered worker, by id, with its leases now, its accepted
    /// results and the simulation failures it reported.
    pub async fn workers(&self) -> Result<Vec<WorkerView>, StoreError> {
        let rows = sqlx::query(
            "SELECT w.id, w.name, w.host, w.slots, w.labels_json, w.registered_at, w.last_seen_at,
                    (SELECT COUNT(*) FROM jobs j WHERE j.worker_id = w.id AND j.state = 'leased') AS leases,
                    (SELECT COUNT(*) FROM results r WHERE r.worker_id = w.id AND r.accepted = 1) AS done,
                    w.failures AS failed
             FROM workers w ORDER BY w.id",
        )
        .fetch_all(&self.reader)
        .await?;
        rows.iter()
            .map(|r| {
                Ok(WorkerView {
                    worker_id: r.get("id"),
                    name: r.get("name"),
                    host: r.get("host"),
                    slots: r.get("slots"),
                    labels: serde_json::from_str(r.get("labels_json"))?,
                    registered_at: r.get("registered_at"),
                    last_seen_at: r.get("last_seen_at"),
                    leases: r.get("leases"),
                    done: r.get("done"),
                    failed: r.get("failed"),
                })
            })
            .collect()
    }
}
