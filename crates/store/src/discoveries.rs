//! Discovery rows, the campaign row of each of their model variants, and their runs as
//! jobs: queued once per (variant, parameters, seed), found again by the same key.

use crate::{NewJob, Store, StoreError, seed_to_db};
use smectite_api::{
    CreateCampaign, CreateDiscovery, Curve, DiscoveryStatus, JobCounts, VariantRuns,
};
use sqlx::Row;

/// A discovery as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscoveryRow {
    /// Its id.
    pub id: i64,
    /// What was submitted.
    pub spec: CreateDiscovery,
    /// Where it stands.
    pub status: DiscoveryStatus,
    /// The workflow's current stage.
    pub stage: Option<String>,
    /// The most runs it may spend.
    pub runs_most: i64,
    /// `report.json`, once done.
    pub report_json: Option<String>,
    /// `report.md`, once done.
    pub report_md: Option<String>,
    /// Why it failed.
    pub error: Option<String>,
    /// Created (Unix seconds).
    pub created_at: f64,
}

/// The result of one queued run: still out, failed, or its curve.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Queued or leased.
    Pending,
    /// Out of attempts.
    Failed,
    /// The accepted curve.
    Done(Curve),
}

const COLUMNS: &str =
    "id, spec_json, status, stage, runs_most, report_json, report_md, error, created_at";

impl Store {
    /// Stores a running discovery and one running campaign per model variant
    /// (`variants`: label and the campaign carrying its model). Returns the id.
    pub async fn create_discovery(
        &self,
        spec: &CreateDiscovery,
        runs_most: i64,
        variants: &[(String, CreateCampaign)],
        now: f64,
    ) -> Result<i64, StoreError> {
        let mut tx = self.writer.begin().await?;
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO discoveries (name, spec_json, status, runs_most, created_at, updated_at)
             VALUES (?, ?, 'running', ?, ?, ?) RETURNING id",
        )
        .bind(&spec.name)
        .bind(serde_json::to_string(spec)?)
        .bind(runs_most)
        .bind(now)
        .bind(now)
        .fetch_one(&mut *tx)
        .await?;
        for (label, c) in variants {
            sqlx::query(
                "INSERT INTO campaigns (name, spec_json, status, iteration, max_attempts,
                     max_lease_expiries, lease_seconds, created_at, updated_at, discovery_id, variant)
                 VALUES (?, ?, 'running', 0, ?, ?, ?, ?, ?, ?, ?)",
            )
            .bind(&c.name)
            .bind(serde_json::to_string(c)?)
            .bind(c.max_attempts)
            .bind(c.max_lease_expiries)
            .bind(c.lease_seconds)
            .bind(now)
            .bind(now)
            .bind(id)
            .bind(label)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(id)
    }

    /// One discovery, or `None`.
    pub async fn discovery(&self, id: i64) -> Result<Option<DiscoveryRow>, StoreError> {
        let row = sqlx::query(&format!("SELECT {COLUMNS} FROM discoveries WHERE id = ?"))
            .bind(id)
            .fetch_optional(&self.reader)
            .await?;
        row.map(|r| discovery_from_row(&r)).transpose()
    }

    /// Every discovery, oldest first.
    pub async fn discoveries(&self) -> Result<Vec<DiscoveryRow>, StoreError> {
        let rows = sqlx::query(&format!("SELECT {COLUMNS} FROM discoveries ORDER BY id"))
            .fetch_all(&self.reader)
            .await?;
        rows.iter().map(discovery_from_row).collect()
    }

    /// Ids of the running discoveries.
    pub async fn running_discoveries(&self) -> Result<Vec<i64>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT id FROM discoveries WHERE status = 'running' ORDER BY id")
                .fetch_all(&self.writer)
                .await?,
        )
    }

    /// The campaign of each variant of a discovery, by label.
    pub async fn discovery_variants(&self, id: i64) -> Result<Vec<(String, i64)>, StoreError> {
        let rows =
            sqlx::query("SELECT variant, id FROM campaigns WHERE discovery_id = ? ORDER BY id")
                .bind(id)
                .fetch_all(&self.writer)
                .await?;
        Ok(rows
            .iter()
            .map(|r| (r.get("variant"), r.get("id")))
            .collect())
    }

    /// Runs of each variant: done (or failed) and asked for.
    pub async fn variant_runs(&self, id: i64) -> Result<Vec<VariantRuns>, StoreError> {
        let mut out = Vec::new();
        for (model, campaign) in self.discovery_variants(id).await? {
            let counts: JobCounts = self.job_counts(campaign, None).await?;
            out.push(VariantRuns {
                model,
                done: counts.done + counts.failed,
                planned: counts.queued + counts.leased + counts.done + counts.failed,
            });
        }
        Ok(out)
    }

    /// Records the workflow's current stage.
    pub async fn set_discovery_stage(
        &self,
        id: i64,
        stage: &str,
        now: f64,
    ) -> Result<(), StoreError> {
        sqlx::query(
            "UPDATE discoveries SET stage = ?, updated_at = ? WHERE id = ? AND status = 'running'",
        )
        .bind(stage)
        .bind(now)
        .bind(id)
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    /// Ends a running discovery: `done` with its report, `failed` with an error, or
    /// `cancelled`; its variants' campaigns stop handing out jobs (leased ones go back
    /// to the queue, kept for a later discovery's key lookups). `Conflict` when it is not
    /// running.
    pub async fn end_discovery(
        &self,
        id: i64,
        status: DiscoveryStatus,
        report: Option<(&str, &str)>,
        error: Option<&str>,
        now: f64,
    ) -> Result<(), StoreError> {
        let mut tx = self.writer.begin().await?;
        let current: Option<String> =
            sqlx::query_scalar("SELECT status FROM discoveries WHERE id = ?")
                .bind(id)
                .fetch_optional(&mut *tx)
                .await?;
        match current.as_deref() {
            None => {
                return Err(StoreError::NotFound(format!(
                    "discovery {id} does not exist"
                )));
            }
            Some("running") => {}
            Some(other) => {
                return Err(StoreError::Conflict(format!(
                    "discovery {id} is {other}, only a running discovery can end or be cancelled"
                )));
            }
        }
        sqlx::query(
            "UPDATE discoveries SET status = ?, report_json = ?, report_md = ?, error = ?, updated_at = ?
             WHERE id = ?",
        )
        .bind(status.as_str())
        .bind(report.map(|r| r.0))
        .bind(report.map(|r| r.1))
        .bind(error)
        .bind(now)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        let campaign_status = match status {
            DiscoveryStatus::Failed => "failed",
            DiscoveryStatus::Cancelled => "cancelled",
            DiscoveryStatus::Done | DiscoveryStatus::Running => "finished",
        };
        sqlx::query("UPDATE campaigns SET status = ?, updated_at = ? WHERE discovery_id = ?")
            .bind(campaign_status)
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
        sqlx::query(
            "UPDATE jobs SET state = 'queued', worker_id = NULL, lease_expires_at = NULL
             WHERE state = 'leased' AND campaign_id IN (SELECT id FROM campaigns WHERE discovery_id = ?)",
        )
        .bind(id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    /// The job of each run of `campaign` (a variant's), queued unless a job with the
    /// same parameters and seed exists already; job ids in the order of `jobs`.
    pub async fn queue_runs(&self, campaign: i64, jobs: &[NewJob]) -> Result<Vec<i64>, StoreError> {
        let mut tx = self.writer.begin().await?;
        let mut next: i64 = sqlx::query_scalar(
            "SELECT COALESCE(MAX(idx) + 1, 0) FROM jobs WHERE campaign_id = ? AND iteration = 0",
        )
        .bind(campaign)
        .fetch_one(&mut *tx)
        .await?;
        let mut ids = Vec::with_capacity(jobs.len());
        for job in jobs {
            let parameters = serde_json::to_string(&job.parameters)?;
            let seed = seed_to_db(job.seed);
            let found: Option<i64> = sqlx::query_scalar(
                "SELECT id FROM jobs WHERE campaign_id = ? AND seed = ? AND parameters_json = ?",
            )
            .bind(campaign)
            .bind(seed)
            .bind(&parameters)
            .fetch_optional(&mut *tx)
            .await?;
            let id = match found {
                Some(id) => id,
                None => {
                    next += 1;
                    sqlx::query_scalar(
                        "INSERT INTO jobs (campaign_id, iteration, idx, parameters_json, seed, state)
                         VALUES (?, 0, ?, ?, ?, 'queued') RETURNING id",
                    )
                    .bind(campaign)
                    .bind(next - 1)
                    .bind(&parameters)
                    .bind(seed)
                    .fetch_one(&mut *tx)
                    .await?
                }
            };
            ids.push(id);
        }
        tx.commit().await?;
        Ok(ids)
    }

    /// The status of a discovery, or `None`.
    pub async fn discovery_status(&self, id: i64) -> Result<Option<DiscoveryStatus>, StoreError> {
        let status: Option<String> =
            sqlx::query_scalar("SELECT status FROM discoveries WHERE id = ?")
                .bind(id)
                .fetch_optional(&self.reader)
                .await?;
        Ok(status.and_then(|s| DiscoveryStatus::parse(&s)))
    }

    /// How many of `jobs` are still queued or leased.
    pub async fn pending_runs(&self, jobs: &[i64]) -> Result<i64, StoreError> {
        Ok(sqlx::query_scalar(&format!(
            "SELECT COUNT(*) FROM jobs WHERE state IN ('queued', 'leased') AND id IN ({})",
            id_list(jobs)
        ))
        .fetch_one(&self.reader)
        .await?)
    }

    /// Where each of `jobs` stands, in their order.
    pub async fn run_states(&self, jobs: &[i64]) -> Result<Vec<RunState>, StoreError> {
        let rows = sqlx::query(&format!(
            "SELECT j.id, j.state, r.curve_json FROM jobs j
             LEFT JOIN results r ON r.job_id = j.id AND r.accepted = 1 WHERE j.id IN ({})",
            id_list(jobs)
        ))
        .fetch_all(&self.reader)
        .await?;
        let mut by_id = std::collections::HashMap::with_capacity(rows.len());
        for row in rows {
            let state: String = row.get("state");
            let run = match (state.as_str(), row.get::<Option<String>, _>("curve_json")) {
                ("done", Some(c)) => RunState::Done(serde_json::from_str(&c)?),
                ("failed", _) => RunState::Failed,
                _ => RunState::Pending,
            };
            by_id.insert(row.get::<i64, _>("id"), run);
        }
        jobs.iter()
            .map(|id| {
                by_id
                    .get(id)
                    .cloned()
                    .ok_or_else(|| StoreError::NotFound(format!("job {id} does not exist")))
            })
            .collect()
    }
}

/// Job ids as an SQL list (integers: nothing to quote).
fn id_list(jobs: &[i64]) -> String {
    let ids: Vec<String> = jobs.iter().map(i64::to_string).collect();
    if ids.is_empty() {
        "NULL".into()
    } else {
        ids.join(",")
    }
}

fn discovery_from_row(r: &sqlx::sqlite::SqliteRow) -> Result<DiscoveryRow, StoreError> {
    let status: String = r.get("status");
    Ok(DiscoveryRow {
        id: r.get("id"),
        spec: serde_json::from_str(r.get("spec_json"))?,
        status: DiscoveryStatus::parse(&status).ok_or_else(|| {
            StoreError::Conflict(format!(
                "unknown discovery status {status:?} in the database"
            ))
        })?,
        stage: r.get("stage"),
        runs_most: r.get("runs_most"),
        report_json: r.get("report_json"),
        report_md: r.get("report_md"),
        error: r.get("error"),
        created_at: r.get("created_at"),
    })
}
