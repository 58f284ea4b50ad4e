//! Unauthenticated operational endpoints.

use crate::{ApiError, AppState, metrics};
use axum::extract::{Extension, State};
use axum::http::header;
use axum::response::IntoResponse;
use smectite_api::{ErrorBody, Health};
use std::sync::Arc;

/// Liveness and a write probe: 503 (with `Retry-After`) while the database
/// cannot take writes (disk full, read-only), 200 again once it can.
#[utoipa::path(get, path = "/healthz", tag = "ops",
    responses((status = 200, body = Health), (status = 500, body = ErrorBody),
        (status = 503, body = ErrorBody, description = "storage unavailable; see Retry-After")))]
pub(crate) async fn healthz(State(s): State<AppState>) -> Result<axum::Json<Health>, ApiError> {
    s.store.probe_write(s.clock.now()).await?;
    Ok(axum::Json(Health {
        status: "ok".into(),
    }))
}

/// Prometheus metrics (text format 0.0.4).
#[utoipa::path(get, path = "/metrics", tag = "ops",
    responses((status = 200, content_type = "text/plain", body = String)))]
pub(crate) async fn metrics(State(s): State<AppState>) -> Result<impl IntoResponse, ApiError> {
    let snapshot = s.store.metrics(s.clock.now()).await?;
    Ok((
        [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
        metrics::render(
            &snapshot,
            s.refused_results.load(std::sync::atomic::Ordering::Relaxed),
        ),
    ))
}

/// This document.
#[utoipa::path(get, path = "/api/openapi.json", tag = "ops",
    responses((status = 200, content_type = "application/json", body = Object)))]
pub(crate) async fn openapi_json(
    Extension(doc): Extension<Arc<utoipa::openapi::OpenApi>>,
) -> axum::Json<serde_json::Value> {
    axum::Json(serde_json::to_value(&*doc).unwrap_or_default())
}
