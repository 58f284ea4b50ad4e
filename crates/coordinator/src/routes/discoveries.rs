//! User-scope discovery endpoints: submit, list, status, report, cancel.

use crate::discovery::plan::Plan;
use crate::extract::{Json, Path};
use crate::{ApiError, AppState, discovery, validate};
use axum::extract::State;
use axum::http::StatusCode;
use smectite_api::*;
use smectite_store::DiscoveryRow;

/// Submit a discovery: checked as `smectite discover` checks its file, stored with
/// a campaign per model variant, and its workflow started.
#[utoipa::path(post, path = "/api/v1/discoveries", tag = "discoveries", request_body = CreateDiscovery,
    security(("bearer" = [])),
    responses((status = 201, body = DiscoveryView), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 403, body = ErrorBody), (status = 413, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub(crate) async fn create(
    State(s): State<AppState>,
    Json(req): Json<CreateDiscovery>,
) -> Result<(StatusCode, axum::Json<DiscoveryView>), ApiError> {
    validate::discovery(&req)?;
    let (req, plan) = crate::scheduler::off_runtime(move || {
        let plan = Plan::new(&req).map_err(ApiError::invalid);
        plan.map(|p| (req, p))
    })
    .await??;
    let carriers = discovery::carriers(&req, &plan);
    let id = s
        .store
        .create_discovery(&req, plan.most_jobs() as i64, &carriers, s.clock.now())
        .await?;
    discovery::spawn(s.clone(), id);
    let row = load(&s, id).await?;
    Ok((StatusCode::CREATED, axum::Json(view(&s, row).await?)))
}

/// Every discovery.
#[utoipa::path(get, path = "/api/v1/discoveries", tag = "discoveries", security(("bearer" = [])),
    responses((status = 200, body = Vec<DiscoveryView>), (status = 401, body = ErrorBody)))]
pub(crate) async fn list(
    State(s): State<AppState>,
) -> Result<axum::Json<Vec<DiscoveryView>>, ApiError> {
    let mut out = Vec::new();
    for row in s.store.discoveries().await? {
        out.push(view(&s, row).await?);
    }
    Ok(axum::Json(out))
}

/// One discovery: status, stage, runs done and asked for per model, verdict once done.
#[utoipa::path(get, path = "/api/v1/discoveries/{id}", tag = "discoveries",
    params(("id" = i64, Path, description = "the discovery")), security(("bearer" = [])),
    responses((status = 200, body = DiscoveryView), (status = 404, body = ErrorBody)))]
pub(crate) async fn get(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<DiscoveryView>, ApiError> {
    Ok(axum::Json(view(&s, load(&s, id).await?).await?))
}

/// The report of a finished discovery: `report.json` and `report.md`.
#[utoipa::path(get, path = "/api/v1/discoveries/{id}/report", tag = "discoveries",
    params(("id" = i64, Path, description = "the discovery")), security(("bearer" = [])),
    responses((status = 200, body = DiscoveryReportView), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "no report: still running, cancelled or failed")))]
pub(crate) async fn report(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<DiscoveryReportView>, ApiError> {
    let row = load(&s, id).await?;
    match (row.report_json, row.report_md) {
        (Some(json), Some(markdown)) => Ok(axum::Json(DiscoveryReportView {
            report: serde_json::from_str(&json)?,
            markdown,
        })),
        _ => Err(ApiError::conflict(format!(
            "discovery {id} is {} and has no report{}",
            row.status.as_str(),
            row.error.map_or(String::new(), |e| format!(": {e}"))
        ))),
    }
}

/// Stop a running discovery: its jobs are no longer handed out.
#[utoipa::path(post, path = "/api/v1/discoveries/{id}/cancel", tag = "discoveries",
    params(("id" = i64, Path, description = "the discovery")), security(("bearer" = [])),
    responses((status = 200, body = DiscoveryView), (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "not running")))]
pub(crate) async fn cancel(
    State(s): State<AppState>,
    Path(id): Path<i64>,
) -> Result<axum::Json<DiscoveryView>, ApiError> {
    s.store
        .end_discovery(id, DiscoveryStatus::Cancelled, None, None, s.clock.now())
        .await?;
    s.bump_jobs_changed();
    Ok(axum::Json(view(&s, load(&s, id).await?).await?))
}

async fn load(s: &AppState, id: i64) -> Result<DiscoveryRow, ApiError> {
    s.store
        .discovery(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("discovery {id} does not exist")))
}

async fn view(s: &AppState, row: DiscoveryRow) -> Result<DiscoveryView, ApiError> {
    let summary = row
        .report_json
        .as_deref()
        .map(serde_json::from_str::<serde_json::Value>)
        .transpose()?;
    let text = |key: &str| {
        summary
            .as_ref()
            .and_then(|r| r[key].as_str())
            .map(String::from)
    };
    Ok(DiscoveryView {
        id: row.id,
        name: row.spec.name.clone(),
        status: row.status,
        stage: row.stage.clone(),
        runs_most: row.runs_most,
        runs: s.store.variant_runs(row.id).await?,
        verdict: text("verdict"),
        effect: text("effect"),
        error: row.error.clone(),
        created_at: row.created_at,
    })
}
