//! Iteration rows and the transactional advance from one iteration to the next.

use crate::campaigns::{add_count, insert_iteration, status_of};
use crate::{NewJob, Store, StoreError, seed_from_db};
use smectite_api::{CampaignStatus, CreateCampaign, Curve, JobCounts, SampleRecord};
use sqlx::Row;

/// What the filter needs to finish an iteration.
#[derive(Debug, Clone)]
pub struct IterationInputs {
    /// The campaign.
    pub campaign_id: i64,
    /// What was submitted.
    pub spec: CreateCampaign,
    /// The iteration being finished.
    pub iteration: i64,
    /// The filter state whose proposals it ran.
    pub state_json: String,
    /// One entry per job in index order; `None` for a failed job.
    pub results: Vec<Option<Curve>>,
}

/// What to do once an iteration is complete.
#[derive(Debug, Clone)]
pub enum Decision {
    /// Store the posterior and enqueue the next iteration.
    Next {
        /// The posterior summary after this iteration (JSON).
        posterior_json: String,
        /// The filter state that proposed `jobs` (JSON).
        state_json: String,
        /// The next iteration's jobs.
        jobs: Vec<NewJob>,
    },
    /// Store the posterior and stop the campaign.
    Stop {
        /// The posterior summary after this iteration (JSON).
        posterior_json: String,
        /// The final filter state (JSON).
        state_json: String,
        /// `Converged` or `Finished`.
        status: CampaignStatus,
        /// Why, for people.
        reason: String,
    },
    /// The filter could not go on: fail the campaign.
    Fail {
        /// Why, for people.
        reason: String,
    },
}

/// An iteration as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRow {
    /// Its number.
    pub iteration: i64,
    /// Its jobs by state.
    pub jobs: JobCounts,
    /// Enqueued at.
    pub started_at: f64,
    /// Consumed by the filter at.
    pub finished_at: Option<f64>,
    /// The filter's posterior summary after it (JSON).
    pub posterior_json: Option<String>,
}

impl Store {
    /// If the campaign is running and every job of its current iteration is
    /// done or failed, calls `decide` and applies its decision, all in one
    /// transaction: a crash at any point leaves either the old iteration
    /// (to be decided again) or the new one, never half of each.
    /// Returns whether the iteration was advanced.
    pub async fn advance<F>(
        &self,
        campaign_id: i64,
        now: f64,
        decide: F,
    ) -> Result<bool, StoreError>
    where
        F: FnOnce(IterationInputs) -> Decision,
    {
        let mut tx = self.writer.begin().await?;
        if status_of(&mut tx, campaign_id).await? != CampaignStatus::Running {
            return Ok(false);
        }
        let (iteration, spec_json): (i64, String) =
            sqlx::query_as("SELECT iteration, spec_json FROM campaigns WHERE id = ?")
                .bind(campaign_id)
                .fetch_one(&mut *tx)
                .await?;
        let open: i64 = sqlx::query_scalar(
            "SELECT COUNT(*) FROM jobs WHERE campaign_id = ? AND iteration = ? AND state IN ('queued', 'leased')",
        )
        .bind(campaign_id)
        .bind(iteration)
        .fetch_one(&mut *tx)
        .await?;
        if open > 0 {
            return Ok(false);
        }
        let state_json: String = sqlx::query_scalar(
            "SELECT state_json FROM iterations WHERE campaign_id = ? AND iteration = ?",
        )
        .bind(campaign_id)
        .bind(iteration)
        .fetch_one(&mut *tx)
        .await?;
        let curves: Vec<Option<String>> = sqlx::query_scalar(
            "SELECT r.curve_json FROM jobs j LEFT JOIN results r ON r.job_id = j.id AND r.accepted = 1
             WHERE j.campaign_id = ? AND j.iteration = ? ORDER BY j.idx",
        )
        .bind(campaign_id)
        .bind(iteration)
        .fetch_all(&mut *tx)
        .await?;
        let results = curves
            .into_iter()
            .map(|c| c.map(|c| serde_json::from_str(&c)).transpose())
            .collect::<Result<Vec<Option<Curve>>, _>>()?;
        let inputs = IterationInputs {
            campaign_id,
            spec: serde_json::from_str(&spec_json)?,
            iteration,
            state_json,
            results,
        };
        match decide(inputs) {
            Decision::Next {
                posterior_json,
                state_json,
                jobs,
            } => {
                finish_iteration(&mut tx, campaign_id, iteration, &posterior_json, None, now)
                    .await?;
                insert_iteration(&mut tx, campaign_id, iteration + 1, &state_json, &jobs, now)
                    .await?;
                sqlx::query("UPDATE campaigns SET iteration = ?, updated_at = ? WHERE id = ?")
                    .bind(iteration + 1)
                    .bind(now)
                    .bind(campaign_id)
                    .execute(&mut *tx)
                    .await?;
            }
            Decision::Stop {
                posterior_json,
                state_json,
                status,
                reason,
            } => {
                finish_iteration(
                    &mut tx,
                    campaign_id,
                    iteration,
                    &posterior_json,
                    Some(&state_json),
                    now,
                )
                .await?;
                stop(&mut tx, campaign_id, status, &reason, now).await?;
            }
            Decision::Fail { reason } => {
                stop(&mut tx, campaign_id, CampaignStatus::Failed, &reason, now).await?
            }
        }
        tx.commit().await?;
        Ok(true)
    }

    /// Reopens a converged or finished campaign: `propose` gets the spec,
    /// the final filter state and the new iteration's number, and returns the next state (JSON) and jobs,
    /// which become a new iteration, in one transaction.
    pub async fn extend_campaign<F>(
        &self,
        campaign_id: i64,
        now: f64,
        propose: F,
    ) -> Result<(), StoreError>
    where
        F: FnOnce(&CreateCampaign, &str, i64) -> Result<(String, Vec<NewJob>), String>,
    {
        let mut tx = self.writer.begin().await?;
        let status = status_of(&mut tx, campaign_id).await?;
        if !matches!(status, CampaignStatus::Converged | CampaignStatus::Finished) {
            return Err(StoreError::Conflict(format!(
                "campaign {campaign_id} is {}; only a converged or finished campaign can be extended",
                status.as_str()
            )));
        }
        let (iteration, spec_json): (i64, String) =
            sqlx::query_as("SELECT iteration, spec_json FROM campaigns WHERE id = ?")
                .bind(campaign_id)
                .fetch_one(&mut *tx)
                .await?;
        let final_state: Option<String> = sqlx::query_scalar(
            "SELECT final_state_json FROM iterations WHERE campaign_id = ? AND iteration = ?",
        )
        .bind(campaign_id)
        .bind(iteration)
        .fetch_one(&mut *tx)
        .await?;
        let final_state = final_state.ok_or_else(|| {
            StoreError::Conflict(format!(
                "campaign {campaign_id} has no final filter state to extend"
            ))
        })?;
        let spec: CreateCampaign = serde_json::from_str(&spec_json)?;
        let (state_json, jobs) =
            propose(&spec, &final_state, iteration + 1).map_err(StoreError::Conflict)?;
        insert_iteration(&mut tx, campaign_id, iteration + 1, &state_json, &jobs, now).await?;
        sqlx::query(
            "UPDATE campaigns SET iteration = ?, status = 'running', stop_reason = NULL, updated_at = ? WHERE id = ?",
        )
        .bind(iteration + 1)
        .bind(now)
        .bind(campaign_id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    /// A campaign's iterations, in order.
    pub async fn iterations(&self, campaign_id: i64) -> Result<Vec<IterationRow>, StoreError> {
        let rows = sqlx::query(
            "SELECT iteration, started_at, finished_at, posterior_json FROM iterations
             WHERE campaign_id = ? ORDER BY iteration",
        )
        .bind(campaign_id)
        .fetch_all(&self.reader)
        .await?;
        let mut its: Vec<IterationRow> = rows
            .iter()
            .map(|r| IterationRow {
                iteration: r.get("iteration"),
                jobs: JobCounts::default(),
                started_at: r.get("started_at"),
                finished_at: r.get("finished_at"),
                posterior_json: r.get("posterior_json"),
            })
            .collect();
        let counts = sqlx::query(
            "SELECT iteration, state, COUNT(*) AS n FROM jobs WHERE campaign_id = ? GROUP BY iteration, state",
        )
        .bind(campaign_id)
        .fetch_all(&self.reader)
        .await?;
        for r in counts {
            let it: i64 = r.get("iteration");
            if let Some(row) = its.iter_mut().find(|row| row.iteration == it) {
                add_count(&mut row.jobs, r.get("state"), r.get("n"));
            }
        }
        Ok(its)
    }

    /// The jobs of one iteration, in index order.
    pub async fn samples(
        &self,
        campaign_id: i64,
        iteration: i64,
    ) -> Result<Vec<SampleRecord>, StoreError> {
        let rows = sqlx::query(
            "SELECT j.id, j.idx, j.state, j.parameters_json, j.seed, j.attempt, j.failures,
                    j.lease_expiries, j.last_error, w.id AS worker_id, w.name AS worker_name
             FROM jobs j
             LEFT JOIN workers w ON w.id = COALESCE(
                 (SELECT r.worker_id FROM results r WHERE r.job_id = j.id AND r.accepted = 1),
                 j.worker_id)
             WHERE j.campaign_id = ? AND j.iteration = ? ORDER BY j.idx",
        )
        .bind(campaign_id)
        .bind(iteration)
        .fetch_all(&self.reader)
        .await?;
        rows.iter()
            .map(|r| {
                Ok(SampleRecord {
                    job_id: r.get("id"),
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
                })
            })
            .collect()
    }

    /// The stored filter states of a campaign by iteration: the one each
    /// iteration ran, and the final one after the last.
    pub async fn filter_states(
        &self,
        campaign_id: i64,
    ) -> Result<Vec<(i64, String, Option<String>)>, StoreError> {
        Ok(sqlx::query_as(
            "SELECT iteration, state_json, final_state_json FROM iterations WHERE campaign_id = ? ORDER BY iteration",
        )
        .bind(campaign_id)
        .fetch_all(&self.reader)
        .await?)
    }
}

async fn finish_iteration(
    conn: &mut sqlx::SqliteConnection,
    campaign_id: i64,
    iteration: i64,
    posterior_json: &str,
    final_state_json: Option<&str>,
    now: f64,
) -> Result<(), StoreError> {
    sqlx::query(
        "UPDATE iterations SET finished_at = ?, posterior_json = ?, final_state_json = ?
         WHERE campaign_id = ? AND iteration = ?",
    )
    .bind(now)
    .bind(posterior_json)
    .bind(final_state_json)
    .bind(campaign_id)
    .bind(iteration)
    .execute(&mut *conn)
    .await?;
    Ok(())
}

async fn stop(
    conn: &mut sqlx::SqliteConnection,
    campaign_id: i64,
    status: CampaignStatus,
    reason: &str,
    now: f64,
) -> Result<(), StoreError> {
    sqlx::query("UPDATE campaigns SET status = ?, stop_reason = ?, updated_at = ? WHERE id = ?")
        .bind(status.as_str())
        .bind(reason)
        .bind(now)
        .bind(campaign_id)
        .execute(&mut *conn)
        .await?;
    Ok(())
}
