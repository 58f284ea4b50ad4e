//! Aggregates for the Prometheus endpoint.

use crate::{Store, StoreError};
use smectite_api::JobCounts;
use sqlx::Row;

/// Counts the /metrics endpoint reports.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MetricsSnapshot {
    /// Jobs of every campaign by state.
    pub jobs: JobCounts,
    /// Leases that ran out, over all time.
    pub leases_expired_total: i64,
    /// Accepted results over all time.
    pub results_total: i64,
    /// Accepted results in the last 60 s.
    pub results_last_minute: i64,
    /// Durations of finished iterations, seconds.
    pub iteration_durations_s: Vec<f64>,
}

impl Store {
    /// Reads the metrics at time `now`.
    pub async fn metrics(&self, now: f64) -> Result<MetricsSnapshot, StoreError> {
        let mut m = MetricsSnapshot::default();
        for r in sqlx::query("SELECT state, COUNT(*) AS n FROM jobs GROUP BY state")
            .fetch_all(&self.reader)
            .await?
        {
            crate::campaigns::add_count(&mut m.jobs, r.get("state"), r.get("n"));
        }
        m.leases_expired_total =
            sqlx::query_scalar("SELECT COALESCE(SUM(lease_expiries), 0) FROM jobs")
                .fetch_one(&self.reader)
                .await?;
        let r = sqlx::query(
            "SELECT COALESCE(SUM(accepted), 0) AS accepted,
                    COALESCE(SUM(accepted AND received_at >= ?), 0) AS recent FROM results",
        )
        .bind(now - 60.0)
        .fetch_one(&self.reader)
        .await?;
        m.results_total = r.get("accepted");
        m.results_last_minute = r.get("recent");
        m.iteration_durations_s = sqlx::query_scalar(
            "SELECT finished_at - started_at FROM iterations WHERE finished_at IS NOT NULL",
        )
        .fetch_all(&self.reader)
        .await?;
        Ok(m)
    }
}
