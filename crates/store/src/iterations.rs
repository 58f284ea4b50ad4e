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
    /// What the filter needs to finish the campaign's current iteration, if
    /// the campaign is running and every job of that iteration is done or
    /// failed; `None` otherwise. Reads only: the filter then runs outside any
    /// transaction, and [`Store::apply_decision`] writes its outcome.
    pub async fn iteration_inputs(
        &self,
        campaign_id: i64,
    ) -> Result<Option<IterationInputs>, StoreError> {
        // One read transaction: a consistent snapshot of the iteration.
        let mut tx = self.reader.begin().await?;
        if status_of(&mut tx, campaign_id).await? != CampaignStatus::Running {
            return Ok(None);
        }
        let (iteration, spec_json): (i64, String) =
            sqlx::query_as("SELECT iteration, spec_json FROM campaigns WHERE id = ?")
                .bind(campaign_id)
                .fetch_one(&mut *tx)
                .await?;
        if open_jobs(&mut tx, campaign_id, iteration).await? > 0 {
            return Ok(None);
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
        Ok(Some(IterationInputs {
            campaign_id,
            spec: serde_json::from_str(&spec_json)?,
            iteration,
            state_json,
            results,
        }))
    }

    /// Applies the filter's decision on `iteration` of the campaign in one
    /// short transaction: a crash at any point leaves either the old
    /// iteration (to be decided again) or the new one, never half of each.
    /// Returns false, writing nothing, if the campaign has moved on since the
    /// inputs were read (cancelled, or the iteration already applied).
    pub async fn apply_decision(
        &self,
        campaign_id: i64,
        iteration: i64,
        decision: Decision,
        now: f64,
    ) -> Result<bool, StoreError> {
        let mut tx = self.writer.begin().await?;
        if status_of(&mut tx, campaign_id).await? != CampaignStatus::Running {
            return Ok(false);
        }
        let current: i64 = sqlx::query_scalar("SELECT iteration FROM campaigns WHERE id = ?")
            .bind(campaign_id)
            .fetch_one(&mut *tx)
            .await?;
        if current != iteration || open_jobs(&mut tx, campaign_id, iteration).await? > 0 {
            return Ok(false);
        }
        match decision {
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

    /// What extending a converged or finished campaign starts from: its
    /// spec, the final filter state and its last iteration's number. Reads
    /// only; the new iteration is computed outside any transaction and
    /// written by [`Store::extend_campaign`].
    pub async fn extension_inputs(
        &self,
        campaign_id: i64,
    ) -> Result<(CreateCampaign, String, i64), StoreError> {
        let mut tx = self.reader.begin().await?;
        let iteration = stopped_iteration(&mut tx, campaign_id).await?;
        let (spec_json, final_state): (String, Option<String>) = sqlx::query_as(
            "SELECT c.spec_json, i.final_state_json FROM campaigns c
             JOIN iterations i ON i.campaign_id = c.id AND i.iteration = c.iteration WHERE c.id = ?",
        )
        .bind(campaign_id)
        .fetch_one(&mut *tx)
        .await?;
        let final_state = final_state.ok_or_else(|| {
            StoreError::Conflict(format!(
                "campaign {campaign_id} has no final filter state to extend"
            ))
        })?;
        Ok((serde_json::from_str(&spec_json)?, final_state, iteration))
    }

    /// Reopens a converged or finished campaign whose last iteration is
    /// still `last_iteration`, with a new iteration of `state_json` and
    /// `jobs`, in one short transaction; a conflict if it has changed since.
    pub async fn extend_campaign(
        &self,
        campaign_id: i64,
        last_iteration: i64,
        state_json: &str,
        jobs: &[NewJob],
        now: f64,
    ) -> Result<(), StoreError> {
        let mut tx = self.writer.begin().await?;
        if stopped_iteration(&mut tx, campaign_id).await? != last_iteration {
            return Err(StoreError::Conflict(format!(
                "campaign {campaign_id} changed while its extension was computed; try again"
            )));
        }
        let next = last_iteration + 1;
        insert_iteration(&mut tx, campaign_id, next, state_json, jobs, now).await?;
        sqlx::query(
            "UPDATE campaigns SET iteration = ?, status = 'running', stop_reason = NULL, updated_at = ? WHERE id = ?",
        )
        .bind(next)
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

/// The current iteration of a converged or finished campaign; a conflict
/// for a campaign in any other state.
async fn stopped_iteration(
    conn: &mut sqlx::SqliteConnection,
    campaign_id: i64,
) -> Result<i64, StoreError> {
    let status = status_of(&mut *conn, campaign_id).await?;
    if !matches!(status, CampaignStatus::Converged | CampaignStatus::Finished) {
        return Err(StoreError::Conflict(format!(
            "campaign {campaign_id} is {}; only a converged or finished campaign can be extended",
            status.as_str()
        )));
    }
    Ok(
        sqlx::query_scalar("SELECT iteration FROM campaigns WHERE id = ?")
            .bind(campaign_id)
            .fetch_one(&mut *conn)
            .await?,
    )
}

/// Jobs of the iteration still queued or leased.
async fn open_jobs(
    conn: &mut sqlx::SqliteConnection,
    campaign_id: i64,
    iteration: i64,
) -> Result<i64, StoreError> {
    Ok(sqlx::query_scalar(
        "SELECT COUNT(*) FROM jobs WHERE campaign_id = ? AND iteration = ? AND state IN ('queued', 'leased')",
    )
    .bind(campaign_id)
    .bind(iteration)
    .fetch_one(&mut *conn)
    .await?)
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
