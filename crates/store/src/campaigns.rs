//! Campaign rows: create, read, cancel, resume, job counts.

use crate::{Store, StoreError, seed_to_db};
use smectite_api::{CampaignStatus, CreateCampaign, JobCounts};
use sqlx::{Row, SqliteConnection};
use std::collections::BTreeMap;

/// A job to enqueue.
#[derive(Debug, Clone, PartialEq)]
pub struct NewJob {
    /// Free and fixed parameters merged.
    pub parameters: BTreeMap<String, f64>,
    /// Derived from (campaign seed, iteration, index).
    pub seed: u64,
}

/// A campaign as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignRow {
    /// Its id.
    pub id: i64,
    /// What was submitted.
    pub spec: CreateCampaign,
    /// Where it stands.
    pub status: CampaignStatus,
    /// The iteration whose jobs are out (or the last one).
    pub iteration: i64,
    /// Why it stopped.
    pub stop_reason: Option<String>,
    /// Created (Unix seconds).
    pub created_at: f64,
}

impl Store {
    /// Stores a campaign with its first iteration (the filter's initial
    /// state) and jobs, in one transaction. Returns the campaign id.
    pub async fn create_campaign(
        &self,
        spec: &CreateCampaign,
        state_json: &str,
        jobs: &[NewJob],
        now: f64,
    ) -> Result<i64, StoreError> {
        let mut tx = self.writer.begin().await?;
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO campaigns (name, spec_json, status, iteration, max_attempts,
                 max_lease_expiries, lease_seconds, created_at, updated_at)
             VALUES (?, ?, 'running', 0, ?, ?, ?, ?, ?) RETURNING id",
        )
        .bind(&spec.name)
        .bind(serde_json::to_string(spec)?)
        .bind(spec.max_attempts)
        .bind(spec.max_lease_expiries)
        .bind(spec.lease_seconds)
        .bind(now)
        .bind(now)
        .fetch_one(&mut *tx)
        .await?;
        insert_iteration(&mut tx, id, 0, state_json, jobs, now).await?;
        tx.commit().await?;
        Ok(id)
    }

    /// One campaign, or `None`.
    pub async fn campaign(&self, id: i64) -> Result<Option<CampaignRow>, StoreError> {
        let row = sqlx::query(
            "SELECT id, spec_json, status, iteration, stop_reason, created_at
             FROM campaigns WHERE id = ?",
        )
        .bind(id)
        .fetch_optional(&self.reader)
        .await?;
        row.map(|r| campaign_from_row(&r)).transpose()
    }

    /// Every campaign, oldest first.
    pub async fn campaigns(&self) -> Result<Vec<CampaignRow>, StoreError> {
        let rows = sqlx::query(
            "SELECT id, spec_json, status, iteration, stop_reason, created_at
             FROM campaigns WHERE discovery_id IS NULL ORDER BY id",
        )
        .fetch_all(&self.reader)
        .await?;
        rows.iter().map(campaign_from_row).collect()
    }

    /// Ids of the campaigns still running (the scheduler's work list).
    pub async fn running_campaigns(&self) -> Result<Vec<i64>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT id FROM campaigns WHERE status = 'running' AND discovery_id IS NULL ORDER BY id")
                .fetch_all(&self.reader)
                .await?,
        )
    }

    /// Stops handing out a running campaign's jobs; leased ones go back to
    /// the queue without counting an attempt, so a resume reruns them.
    pub async fn cancel_campaign(&self, id: i64, now: f64) -> Result<(), StoreError> {
        let mut tx = self.writer.begin().await?;
        let status = status_of(&mut tx, id).await?;
        if status != CampaignStatus::Running {
            return Err(StoreError::Conflict(format!(
                "campaign {id} is {}, only a running campaign can be cancelled",
                status.as_str()
            )));
        }
        sqlx::query("UPDATE campaigns SET status = 'cancelled', updated_at = ? WHERE id = ?")
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
        sqlx::query(
            "UPDATE jobs SET state = 'queued', worker_id = NULL, lease_expires_at = NULL
             WHERE campaign_id = ? AND state = 'leased'",
        )
        .bind(id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    /// Puts a cancelled campaign back to running.
    pub async fn resume_campaign(&self, id: i64, now: f64) -> Result<(), StoreError> {
        let mut tx = self.writer.begin().await?;
        let status = status_of(&mut tx, id).await?;
        if status != CampaignStatus::Cancelled {
            return Err(StoreError::Conflict(format!(
                "campaign {id} is {}, only a cancelled campaign can be resumed",
                status.as_str()
            )));
        }
        sqlx::query("UPDATE campaigns SET status = 'running', updated_at = ? WHERE id = ?")
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    /// Job counts of a campaign, of one iteration or of all.
    pub async fn job_counts(
        &self,
        campaign_id: i64,
        iteration: Option<i64>,
    ) -> Result<JobCounts, StoreError> {
        let rows = sqlx::query(
            "SELECT state, COUNT(*) AS n FROM jobs
             WHERE campaign_id = ?1 AND (?2 IS NULL OR iteration = ?2) GROUP BY state",
        )
        .bind(campaign_id)
        .bind(iteration)
        .fetch_all(&self.reader)
        .await?;
        let mut counts = JobCounts::default();
        for r in rows {
            add_count(&mut counts, r.get("state"), r.get("n"));
        }
        Ok(counts)
    }

    /// Accepted results of a campaign received at or after `since`.
    pub async fn results_since(&self, campaign_id: i64, since: f64) -> Result<i64, StoreError> {
        Ok(sqlx::query_scalar(
            "SELECT COUNT(*) FROM results r JOIN jobs j ON j.id = r.job_id
             WHERE j.campaign_id = ? AND r.accepted = 1 AND r.received_at >= ?",
        )
        .bind(campaign_id)
        .bind(since)
        .fetch_one(&self.reader)
        .await?)
    }
}

/// Adds `n` jobs in `state` to `counts`.
pub(crate) fn add_count(counts: &mut JobCounts, state: &str, n: i64) {
    match state {
        "queued" => counts.queued += n,
        "leased" => counts.leased += n,
        "done" => counts.done += n,
        _ => counts.failed += n,
    }
}

/// Inserts an iteration row and its jobs.
pub(crate) async fn insert_iteration(
    conn: &mut SqliteConnection,
    campaign_id: i64,
    iteration: i64,
    state_json: &str,
    jobs: &[NewJob],
    now: f64,
) -> Result<(), StoreError> {
    sqlx::query("INSERT INTO iterations (campaign_id, iteration, state_json, started_at) VALUES (?, ?, ?, ?)")
        .bind(campaign_id)
        .bind(iteration)
        .bind(state_json)
        .bind(now)
        .execute(&mut *conn)
        .await?;
    for (idx, job) in jobs.iter().enumerate() {
        sqlx::query(
            "INSERT INTO jobs (campaign_id, iteration, idx, parameters_json, seed, state)
             VALUES (?, ?, ?, ?, ?, 'queued')",
        )
        .bind(campaign_id)
        .bind(iteration)
        .bind(idx as i64)
        .bind(serde_json::to_string(&job.parameters)?)
        .bind(seed_to_db(job.seed))
        .execute(&mut *conn)
        .await?;
    }
    Ok(())
}

pub(crate) async fn status_of(
    conn: &mut SqliteConnection,
    id: i64,
) -> Result<CampaignStatus, StoreError> {
    let status: Option<String> = sqlx::query_scalar("SELECT status FROM campaigns WHERE id = ?")
        .bind(id)
        .fetch_optional(&mut *conn)
        .await?;
    let status =
        status.ok_or_else(|| StoreError::NotFound(format!("campaign {id} does not exist")))?;
    parse_status(&status)
}

fn parse_status(s: &str) -> Result<CampaignStatus, StoreError> {
    CampaignStatus::parse(s).ok_or_else(|| {
        StoreError::Conflict(format!("unknown campaign status {s:?} in the database"))
    })
}

fn campaign_from_row(r: &sqlx::sqlite::SqliteRow) -> Result<CampaignRow, StoreError> {
    Ok(CampaignRow {
        id: r.get("id"),
        spec: serde_json::from_str(r.get("spec_json"))?,
        status: parse_status(r.get("status"))?,
        iteration: r.get("iteration"),
        stop_reason: r.get("stop_reason"),
        created_at: r.get("created_at"),
    })
}
