//! Worker registration and credentials.

use crate::{Store, StoreError};
use smectite_api::RegisterWorker;

impl Store {
    /// Records a worker with the SHA-256 digest of its secret and returns its id.
    pub async fn register_worker(
        &self,
        w: &RegisterWorker,
        secret_sha256: &[u8; 32],
        now: f64,
    ) -> Result<i64, StoreError> {
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO workers (name, host, slots, labels_json, registered_at, last_seen_at, secret_sha256)
             VALUES (?, ?, ?, ?, ?, ?, ?) RETURNING id",
        )
        .bind(&w.name)
        .bind(&w.host)
        .bind(w.slots)
        .bind(serde_json::to_string(&w.labels)?)
        .bind(now)
        .bind(now)
        .bind(&secret_sha256[..])
        .fetch_one(&self.writer)
        .await?;
        Ok(id)
    }

    /// The digest of a registered worker's secret: `NotFound` if it never
    /// registered, `None` if it registered before workers had secrets.
    pub async fn worker_secret_digest(
        &self,
        worker_id: i64,
    ) -> Result<Option<Vec<u8>>, StoreError> {
        let row: Option<Option<Vec<u8>>> =
            sqlx::query_scalar("SELECT secret_sha256 FROM workers WHERE id = ?")
                .bind(worker_id)
                .fetch_optional(&self.reader)
                .await?;
        row.ok_or_else(|| not_registered(worker_id))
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
            return Err(not_registered(worker_id));
        }
        Ok(())
    }
}

fn not_registered(worker_id: i64) -> StoreError {
    StoreError::NotFound(format!(
        "worker_id {worker_id} is not registered: POST /api/v1/workers first"
    ))
}
