//! Worker registration.

use crate::{Store, StoreError};
use smectite_api::RegisterWorker;

impl Store {
    /// Records a worker and returns its id.
    pub async fn register_worker(&self, w: &RegisterWorker, now: f64) -> Result<i64, StoreError> {
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO workers (name, host, slots, labels_json, registered_at, last_seen_at)
             VALUES (?, ?, ?, ?, ?, ?) RETURNING id",
        )
        .bind(&w.name)
        .bind(&w.host)
        .bind(w.slots)
        .bind(serde_json::to_string(&w.labels)?)
        .bind(now)
        .bind(now)
        .fetch_one(&self.writer)
        .await?;
        Ok(id)
    }

    /// Marks the worker as seen; fails with `NotFound` if it never registered.
    pub(crate) async fn touch_worker(&self, worker_id: i64, now: f64) -> Result<(), StoreError> {
        let found = sqlx::query("UPDATE workers SET last_seen_at = ? WHERE id = ?")
            .bind(now)
            .bind(worker_id)
            .execute(&self.writer)
            .await?
            .rows_affected();
        if found == 0 {
            return Err(StoreError::NotFound(format!(
                "worker_id {worker_id} is not registered: POST /api/v1/workers first"
            )));
        }
        Ok(())
    }
}
