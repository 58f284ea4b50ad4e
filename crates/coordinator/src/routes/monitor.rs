//! User-scope monitoring reads: one job, and the workers.

use crate::extract::Path;
use crate::{ApiError, AppState};
use axum::extract::State;
use smectite_api::*;

/// One job: parameters, attempts, its worker, diagnostics and last error.
#[utoipa::path(get, path = "/api/v1/jobs/{job_id}", tag = "reads",
    params(("job_id" = i64, Path, description = "the job")), security(("bearer" = [])),
    responses((status = 200, body = JobView), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)))]
pub(crate) async fn job(
    State(s): State<AppState>,
    Path(job_id): Path<i64>,
) -> Result<axum::Json<JobView>, ApiError> {
    s.store
        .job(job_id)
        .await?
        .map(axum::Json)
        .ok_or_else(|| ApiError::not_found(format!("job {job_id} does not exist")))
}

/// Every registered worker with its leases and finished work.
#[utoipa::path(get, path = "/api/v1/workers", tag = "reads", security(("bearer" = [])),
    responses((status = 200, body = Vec<WorkerView>), (status = 401, body = ErrorBody)))]
pub(crate) async fn workers(
    State(s): State<AppState>,
) -> Result<axum::Json<Vec<WorkerView>>, ApiError> {
    Ok(axum::Json(s.store.workers().await?))
}
