//! The lease state machine: queued → leased → done | failed, with claims,
//! heartbeats, results, failures, releases and lease expiry.

use crate::{Store, StoreError, seed_from_db};
use smectite_api::{Curve, Diagnostics, FailureKind, FailureStatus, ReleaseStatus, ResultStatus};
use sqlx::Row;
use std::collections::BTreeMap;

/// A job just leased to a worker.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimedJob {
    /// The job.
    pub job_id: i64,
    /// This lease's attempt number (1 for the first lease).
    pub attempt: i64,
    /// Its campaign.
    pub campaign_id: i64,
    /// Its iteration.
    pub iteration: i64,
    /// Its index in the iteration.
    pub index: i64,
    /// Free and fixed parameters merged.
    pub parameters: BTreeMap<String, f64>,
    /// The recorded job seed.
    pub seed: u64,
    /// The lease length.
    pub lease_seconds: f64,
    /// The lease expiry (Unix seconds).
    pub lease_expires_at: f64,
}

/// A lease that ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExpiredLease {
    /// The job.
    pub job_id: i64,
    /// Its campaign.
    pub campaign_id: i64,
    /// True when the job ran out of lease expiries and is now failed.
    pub failed: bool,
}

/// The current holder of a job, read inside a write transaction.
struct Holder {
    state: String,
    attempt: i64,
    worker_id: Option<i64>,
}

impl Holder {
    fn holds(&self, worker_id: i64, attempt: i64) -> bool {
        self.state == "leased" && self.attempt == attempt && self.worker_id == Some(worker_id)
    }
}

impl Store {
    /// Leases up to `max_jobs` queued jobs of running campaigns to a
    /// registered worker, oldest first, in one `UPDATE … RETURNING`.
    pub async fn claim(
        &self,
        worker_id: i64,
        max_jobs: u32,
        now: f64,
    ) -> Result<Vec<ClaimedJob>, StoreError> {
        self.touch_worker(worker_id, now).await?;
        let rows = sqlx::query(
            "UPDATE jobs SET state = 'leased', attempt = attempt + 1, worker_id = ?1, leased_at = ?2,
                 lease_expires_at = ?2 + (SELECT lease_seconds FROM campaigns c WHERE c.id = jobs.campaign_id)
             WHERE id IN (SELECT j.id FROM jobs j JOIN campaigns c ON c.id = j.campaign_id
                          WHERE j.state = 'queued' AND c.status = 'running' ORDER BY j.id LIMIT ?3)
             RETURNING id, attempt, campaign_id, iteration, idx, parameters_json, seed,
                 lease_expires_at, lease_expires_at - leased_at AS lease_seconds",
        )
        .bind(worker_id)
        .bind(now)
        .bind(max_jobs)
        .fetch_all(&self.writer)
        .await?;
        let mut jobs = rows
            .iter()
            .map(|r| {
                Ok(ClaimedJob {
                    job_id: r.get("id"),
                    attempt: r.get("attempt"),
                    campaign_id: r.get("campaign_id"),
                    iteration: r.get("iteration"),
                    index: r.get("idx"),
                    parameters: serde_json::from_str(r.get("parameters_json"))?,
                    seed: seed_from_db(r.get("seed")),
                    lease_seconds: r.get("lease_seconds"),
                    lease_expires_at: r.get("lease_expires_at"),
                })
            })
            .collect::<Result<Vec<_>, StoreError>>()?;
        // RETURNING gives no order guarantee.
        jobs.sort_by_key(|j| j.job_id);
        Ok(jobs)
    }

    /// Renews a lease still held by (worker, attempt) on a running campaign;
    /// returns the new expiry, or `None` when the lease is no longer theirs.
    pub async fn heartbeat(
        &self,
        job_id: i64,
        worker_id: i64,
        attempt: i64,
        now: f64,
    ) -> Result<Option<f64>, StoreError> {
        let expiry: Option<f64> = sqlx::query_scalar(
            "UPDATE jobs SET lease_expires_at = ?1 + (SELECT lease_seconds FROM campaigns c WHERE c.id = jobs.campaign_id)
             WHERE id = ?2 AND state = 'leased' AND worker_id = ?3 AND attempt = ?4
               AND lease_expires_at >= ?1
             RETURNING lease_expires_at",
        )
        .bind(now)
        .bind(job_id)
        .bind(worker_id)
        .bind(attempt)
        .fetch_optional(&self.writer)
        .await?;
        if expiry.is_none() {
            self.require_job(job_id).await?;
        }
        Ok(expiry)
    }

    /// Records a posted result. Only the attempt holding the lease is
    /// accepted; the same (job, attempt) posted again is a duplicate; any
    /// other attempt is refused (`Conflict`) and nothing is stored.
    pub async fn post_result(
        &self,
        job_id: i64,
        worker_id: i64,
        attempt: i64,
        curve: &Curve,
        diagnostics: &Diagnostics,
        now: f64,
    ) -> Result<ResultStatus, StoreError> {
        let mut tx = self.writer.begin().await?;
        let holder = holder(&mut tx, job_id).await?;
        let accepted: Option<(i64, i64)> = sqlx::query_as(
            "SELECT attempt, worker_id FROM results WHERE job_id = ? AND accepted = 1",
        )
        .bind(job_id)
        .fetch_optional(&mut *tx)
        .await?;
        match accepted {
            Some(prior) if prior == (attempt, worker_id) => return Ok(ResultStatus::Duplicate),
            None if holder.holds(worker_id, attempt) => {}
            _ => return Err(not_holding(job_id, worker_id, attempt)),
        }
        sqlx::query(
            "INSERT INTO results (job_id, attempt, worker_id, accepted, curve_json, diagnostics_json, received_at)
             VALUES (?, ?, ?, 1, ?, ?, ?)",
        )
        .bind(job_id)
        .bind(attempt)
        .bind(worker_id)
        .bind(serde_json::to_string(curve)?)
        .bind(serde_json::to_string(diagnostics)?)
        .bind(now)
        .execute(&mut *tx)
        .await?;
        sqlx::query(
            "UPDATE jobs SET state = 'done', finished_at = ?, worker_id = NULL, lease_expires_at = NULL
             WHERE id = ?",
        )
        .bind(now)
        .bind(job_id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(ResultStatus::Accepted)
    }

    /// Records a failure of the attempt holding the lease. A simulation
    /// error requeues the job, or fails it once it has failed `max_attempts`
    /// times; a refusal ([`FailureKind::NotAllowed`]) fails the job at once
    /// and its campaign with it, since every job of a campaign runs the same
    /// program. Any other attempt is refused (`Conflict`).
    pub async fn post_failure(
        &self,
        job_id: i64,
        worker_id: i64,
        attempt: i64,
        error: &str,
        kind: FailureKind,
        now: f64,
    ) -> Result<FailureStatus, StoreError> {
        let mut tx = self.writer.begin().await?;
        let row = sqlx::query(
            "UPDATE jobs SET failures = failures + CASE WHEN ?6 THEN 0 ELSE 1 END, last_error = ?1, worker_id = NULL, lease_expires_at = NULL,
                 state = CASE WHEN ?6 OR failures + 1 >= (SELECT max_attempts FROM campaigns c WHERE c.id = jobs.campaign_id)
                              THEN 'failed' ELSE 'queued' END,
                 finished_at = ?2
             WHERE id = ?3 AND state = 'leased' AND worker_id = ?4 AND attempt = ?5
             RETURNING state, campaign_id",
        )
        .bind(error)
        .bind(now)
        .bind(job_id)
        .bind(worker_id)
        .bind(attempt)
        .bind(kind == FailureKind::NotAllowed)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = row else {
            tx.rollback().await?;
            self.require_job(job_id).await?;
            return Err(not_holding(job_id, worker_id, attempt));
        };
        sqlx::query("UPDATE workers SET failures = failures + 1 WHERE id = ?")
            .bind(worker_id)
            .execute(&mut *tx)
            .await?;
        if kind == FailureKind::NotAllowed {
            sqlx::query(
                "UPDATE campaigns SET status = 'failed', stop_reason = ?, updated_at = ?
                 WHERE id = ? AND status = 'running'",
            )
            .bind(format!(
                "job {job_id} was refused by worker {worker_id}: {error}"
            ))
            .bind(now)
            .bind(row.get::<i64, _>("campaign_id"))
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(match row.get::<String, _>("state").as_str() {
            "failed" => FailureStatus::Failed,
            _ => FailureStatus::Requeued,
        })
    }

    /// Hands a lease back (worker shutdown): requeued, nothing counted. An
    /// attempt that no longer holds the job is refused (`Conflict`).
    pub async fn release(
        &self,
        job_id: i64,
        worker_id: i64,
        attempt: i64,
    ) -> Result<ReleaseStatus, StoreError> {
        let done = sqlx::query(
            "UPDATE jobs SET state = 'queued', worker_id = NULL, lease_expires_at = NULL
             WHERE id = ? AND state = 'leased' AND worker_id = ? AND attempt = ?",
        )
        .bind(job_id)
        .bind(worker_id)
        .bind(attempt)
        .execute(&self.writer)
        .await?
        .rows_affected();
        if done == 0 {
            self.require_job(job_id).await?;
            return Err(not_holding(job_id, worker_id, attempt));
        }
        Ok(ReleaseStatus::Released)
    }

    /// Returns every lease that ran out before `now` to the queue, counting
    /// an infrastructure retry; a job out of retries is failed.
    pub async fn expire_leases(&self, now: f64) -> Result<Vec<ExpiredLease>, StoreError> {
        let rows = sqlx::query(
            "UPDATE jobs SET lease_expiries = lease_expiries + 1, worker_id = NULL, lease_expires_at = NULL,
                 state = CASE WHEN lease_expiries + 1 >= (SELECT max_lease_expiries FROM campaigns c WHERE c.id = jobs.campaign_id)
                              THEN 'failed' ELSE 'queued' END,
                 last_error = CASE WHEN lease_expiries + 1 >= (SELECT max_lease_expiries FROM campaigns c WHERE c.id = jobs.campaign_id)
                              THEN 'the lease expired ' || (lease_expiries + 1) || ' times (no heartbeat)' ELSE last_error END,
                 finished_at = ?1
             WHERE state = 'leased' AND lease_expires_at < ?1
             RETURNING id, campaign_id, state",
        )
        .bind(now)
        .fetch_all(&self.writer)
        .await?;
        Ok(rows
            .iter()
            .map(|r| ExpiredLease {
                job_id: r.get("id"),
                campaign_id: r.get("campaign_id"),
                failed: r.get::<String, _>("state") == "failed",
            })
            .collect())
    }

    /// The accepted curve of a job, or `None` while it has none.
    pub async fn curve(&self, job_id: i64) -> Result<Option<Curve>, StoreError> {
        self.require_job(job_id).await?;
        let json: Option<String> =
            sqlx::query_scalar("SELECT curve_json FROM results WHERE job_id = ? AND accepted = 1")
                .bind(job_id)
                .fetch_optional(&self.reader)
                .await?;
        json.map(|j| serde_json::from_str(&j))
            .transpose()
            .map_err(Into::into)
    }

    /// The campaign of a job; `NotFound` when there is no such job.
    pub async fn require_job(&self, job_id: i64) -> Result<i64, StoreError> {
        sqlx::query_scalar("SELECT campaign_id FROM jobs WHERE id = ?")
            .bind(job_id)
            .fetch_optional(&self.writer)
            .await?
            .ok_or_else(|| StoreError::NotFound(format!("job {job_id} does not exist")))
    }
}

/// The refusal of an attempt that does not hold the job's lease.
fn not_holding(job_id: i64, worker_id: i64, attempt: i64) -> StoreError {
    StoreError::Conflict(format!(
        "job {job_id}: attempt {attempt} of worker {worker_id} does not hold the lease \
         (expired, released, finished, cancelled, or another worker's); nothing was stored"
    ))
}

async fn holder(conn: &mut sqlx::SqliteConnection, job_id: i64) -> Result<Holder, StoreError> {
    let row = sqlx::query("SELECT state, attempt, worker_id FROM jobs WHERE id = ?")
        .bind(job_id)
        .fetch_optional(&mut *conn)
        .await?
        .ok_or_else(|| StoreError::NotFound(format!("job {job_id} does not exist")))?;
    Ok(Holder {
        state: row.get("state"),
        attempt: row.get("attempt"),
        worker_id: row.get("worker_id"),
    })
}
