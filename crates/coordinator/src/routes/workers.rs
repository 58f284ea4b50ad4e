//! Worker-scope endpoints: register, lease, heartbeat, result, failure,
//! release. Every one after registration checks the worker secret of the
//! `worker_id` it names (see [`crate::auth`]) before touching the queue.

use crate::auth::{check_worker_secret, new_worker_secret};
use crate::extract::{Json, Path};
use crate::{ApiError, AppState, validate};
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use smectite_api::*;
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::sync::atomic::Ordering;

/// How long an idle worker should wait before asking again.
const RETRY_AFTER_S: f64 = 2.0;
/// The most jobs one lease request may take.
const MAX_JOBS_PER_LEASE: u32 = 1000;

/// Register a worker.
#[utoipa::path(post, path = "/api/v1/workers", tag = "workers", request_body = RegisterWorker,
    security(("bearer" = [])),
    responses((status = 201, body = WorkerRegistered), (status = 401, body = ErrorBody),
        (status = 403, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub(crate) async fn register(
    State(s): State<AppState>,
    Json(w): Json<RegisterWorker>,
) -> Result<(StatusCode, axum::Json<WorkerRegistered>), ApiError> {
    validate::worker(&w)?;
    let (worker_secret, digest) = new_worker_secret()?;
    let worker_id = s.store.register_worker(&w, &digest, s.clock.now()).await?;
    Ok((
        StatusCode::CREATED,
        axum::Json(WorkerRegistered {
            worker_id,
            worker_secret,
        }),
    ))
}

/// Lease up to `max_jobs` queued jobs (one atomic claim).
#[utoipa::path(post, path = "/api/v1/leases", tag = "workers", request_body = LeaseRequest,
    security(("bearer" = [], "worker_secret" = [])),
    responses((status = 200, body = LeaseResponse), (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody, description = "unregistered worker_id"),
        (status = 409, body = ErrorBody, description = "the worker secret is not this worker_id's"),
        (status = 422, body = ErrorBody)))]
pub(crate) async fn lease(
    State(s): State<AppState>,
    headers: HeaderMap,
    Json(r): Json<LeaseRequest>,
) -> Result<axum::Json<LeaseResponse>, ApiError> {
    check_worker_secret(&s, &headers, r.worker_id).await?;
    if !(1..=MAX_JOBS_PER_LEASE).contains(&r.max_jobs) {
        return Err(ApiError::invalid(format!(
            "max_jobs: expected 1 to {MAX_JOBS_PER_LEASE}, got {}",
            r.max_jobs
        )));
    }
    let claimed = s
        .store
        .claim(r.worker_id, r.max_jobs, s.clock.now())
        .await?;
    let mut campaigns: HashMap<i64, CreateCampaign> = HashMap::new();
    let mut jobs = Vec::with_capacity(claimed.len());
    for j in claimed {
        let spec = match campaigns.entry(j.campaign_id) {
            Entry::Occupied(e) => e.into_mut(),
            Entry::Vacant(e) => {
                let c = s.store.campaign(j.campaign_id).await?.ok_or_else(|| {
                    ApiError::not_found(format!(
                        "campaign {} of job {} vanished",
                        j.campaign_id, j.job_id
                    ))
                })?;
                e.insert(c.spec)
            }
        };
        // Jobs run target fastest (`scheduler::jobs_for`); validated at submission.
        let k = j.index as usize % spec.target_count();
        let model = spec.model_for(k).map_err(|e| {
            ApiError::internal(format!(
                "campaign {}: the model of target {:?}: {e}",
                j.campaign_id,
                spec.target_name(k)
            ))
        })?;
        jobs.push(LeasedJob {
            job_id: j.job_id,
            attempt: j.attempt,
            campaign_id: j.campaign_id,
            iteration: j.iteration,
            index: j.index,
            model,
            parameters: j.parameters,
            seed: j.seed,
            lease_seconds: j.lease_seconds,
            lease_expires_at: j.lease_expires_at,
        });
    }
    Ok(axum::Json(LeaseResponse {
        jobs,
        retry_after_s: RETRY_AFTER_S,
    }))
}

/// Renew a lease.
#[utoipa::path(post, path = "/api/v1/jobs/{job_id}/heartbeat", tag = "workers", request_body = LeaseRef,
    params(("job_id" = i64, Path, description = "the job")), security(("bearer" = [], "worker_secret" = [])),
    responses((status = 200, body = HeartbeatResponse), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "the lease is not this worker's, or the secret is another worker's")))]
pub(crate) async fn heartbeat(
    State(s): State<AppState>,
    Path(job_id): Path<i64>,
    headers: HeaderMap,
    Json(r): Json<LeaseRef>,
) -> Result<axum::Json<HeartbeatResponse>, ApiError> {
    check_worker_secret(&s, &headers, r.worker_id).await?;
    match s
        .store
        .heartbeat(job_id, r.worker_id, r.attempt, s.clock.now())
        .await?
    {
        Some(lease_expires_at) => Ok(axum::Json(HeartbeatResponse { lease_expires_at })),
        None => Err(ApiError::conflict(format!(
            "job {job_id}: attempt {} of worker {} no longer holds the lease (expired, released, finished or cancelled)",
            r.attempt, r.worker_id
        ))),
    }
}

/// Post a job's curve.
#[utoipa::path(post, path = "/api/v1/jobs/{job_id}/result", tag = "workers", request_body = JobResult,
    params(("job_id" = i64, Path, description = "the job")), security(("bearer" = [], "worker_secret" = [])),
    responses((status = 200, body = ResultResponse), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "the attempt does not hold the lease (stale or another worker's); nothing stored"),
        (status = 422, body = ErrorBody)))]
pub(crate) async fn result(
    State(s): State<AppState>,
    Path(job_id): Path<i64>,
    headers: HeaderMap,
    Json(r): Json<JobResult>,
) -> Result<axum::Json<ResultResponse>, ApiError> {
    check_worker_secret(&s, &headers, r.worker_id).await?;
    validate::result(&r.curve, &r.diagnostics)?;
    let status = s
        .store
        .post_result(
            job_id,
            r.worker_id,
            r.attempt,
            &r.curve,
            &r.diagnostics,
            s.clock.now(),
        )
        .await
        .inspect_err(|e| {
            if matches!(e, smectite_store::StoreError::Conflict(_)) {
                s.refused_results.fetch_add(1, Ordering::Relaxed);
            }
        })?;
    if status == ResultStatus::Accepted {
        s.wake.notify_one();
        s.bump_jobs_changed();
    }
    Ok(axum::Json(ResultResponse { status }))
}

/// Report that the simulation failed, or that the worker refused to run it.
#[utoipa::path(post, path = "/api/v1/jobs/{job_id}/failure", tag = "workers", request_body = JobFailure,
    params(("job_id" = i64, Path, description = "the job")), security(("bearer" = [], "worker_secret" = [])),
    responses((status = 200, body = FailureResponse), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "the attempt does not hold the lease (stale or another worker's); nothing stored")))]
pub(crate) async fn failure(
    State(s): State<AppState>,
    Path(job_id): Path<i64>,
    headers: HeaderMap,
    Json(r): Json<JobFailure>,
) -> Result<axum::Json<FailureResponse>, ApiError> {
    check_worker_secret(&s, &headers, r.worker_id).await?;
    validate::failure_text(&r.error)?;
    let status = s
        .store
        .post_failure(
            job_id,
            r.worker_id,
            r.attempt,
            &r.error,
            r.kind,
            s.clock.now(),
        )
        .await?;
    if status == FailureStatus::Failed {
        s.wake.notify_one();
        s.bump_jobs_changed();
    }
    Ok(axum::Json(FailureResponse {
        status,
        will_retry: status == FailureStatus::Requeued,
    }))
}

/// Hand a lease back without counting an attempt.
#[utoipa::path(post, path = "/api/v1/jobs/{job_id}/release", tag = "workers", request_body = LeaseRef,
    params(("job_id" = i64, Path, description = "the job")), security(("bearer" = [], "worker_secret" = [])),
    responses((status = 200, body = ReleaseResponse), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "the attempt does not hold the lease (stale or another worker's)")))]
pub(crate) async fn release(
    State(s): State<AppState>,
    Path(job_id): Path<i64>,
    headers: HeaderMap,
    Json(r): Json<LeaseRef>,
) -> Result<axum::Json<ReleaseResponse>, ApiError> {
    check_worker_secret(&s, &headers, r.worker_id).await?;
    let status = s.store.release(job_id, r.worker_id, r.attempt).await?;
    Ok(axum::Json(ReleaseResponse { status }))
}
