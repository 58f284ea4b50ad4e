//! The router: public, user-scope and worker-scope route groups, each
//! handler registered once for both routing and the OpenAPI document.

mod campaigns;
mod discoveries;
mod monitor;
mod ops;
mod reads;
mod workers;

use crate::auth::{require_user, require_worker};
use crate::{AppState, openapi};
use axum::body::Body;
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::{StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::{Json, Router};
use smectite_api::ErrorBody;
use tower_http::limit::RequestBodyLimitLayer;
use utoipa::openapi::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The routes and the document describing them.
pub(crate) fn split(state: AppState) -> (Router, OpenApi) {
    let user = OpenApiRouter::new()
        .routes(routes!(campaigns::create, campaigns::list))
        .routes(routes!(campaigns::get))
        .routes(routes!(campaigns::cancel))
        .routes(routes!(campaigns::resume))
        .routes(routes!(campaigns::extend))
        .routes(routes!(discoveries::create, discoveries::list))
        .routes(routes!(discoveries::get))
        .routes(routes!(discoveries::report))
        .routes(routes!(discoveries::cancel))
        .routes(routes!(reads::iterations))
        .routes(routes!(reads::samples))
        .routes(routes!(reads::posterior))
        .routes(routes!(reads::curve))
        .routes(routes!(monitor::job))
        .routes(routes!(monitor::workers))
        .route_layer(middleware::from_fn_with_state(state.clone(), require_user));
    let worker = OpenApiRouter::new()
        .routes(routes!(workers::register))
        .routes(routes!(workers::lease))
        .routes(routes!(workers::heartbeat))
        .routes(routes!(workers::result))
        .routes(routes!(workers::failure))
        .routes(routes!(workers::release))
        .route_layer(middleware::from_fn_with_state(
            state.clone(),
            require_worker,
        ));
    let public = OpenApiRouter::new()
        .routes(routes!(ops::healthz))
        .routes(routes!(ops::metrics))
        .routes(routes!(ops::openapi_json));
    let (router, mut api) = OpenApiRouter::with_openapi(openapi::base())
        .merge(user)
        .merge(worker)
        .merge(public)
        .split_for_parts();
    openapi::complete(&mut api);
    (router.with_state(state), api)
}

/// The complete service: routes, the OpenAPI document as an extension, the
/// body limit, JSON errors for everything, and a JSON 404.
pub(crate) fn router(state: AppState, body_limit_bytes: usize) -> Router {
    let (router, api) = split(state);
    router
        .merge(crate::dashboard::routes())
        .fallback(no_route)
        .layer(axum::Extension(std::sync::Arc::new(api)))
        .layer(DefaultBodyLimit::disable())
        .layer(RequestBodyLimitLayer::new(body_limit_bytes))
        .layer(middleware::from_fn(move |req, next| {
            json_errors(req, next, body_limit_bytes)
        }))
}

async fn no_route(req: Request) -> Response {
    let msg = format!("no route for {} {}", req.method(), req.uri().path());
    (StatusCode::NOT_FOUND, Json(ErrorBody { error: msg })).into_response()
}

/// Rewrites error responses produced outside our handlers (the body limit,
/// method not allowed) into the `{"error": ...}` shape.
async fn json_errors(req: Request, next: Next, limit: usize) -> Response {
    let method = req.method().clone();
    let resp = next.run(req).await;
    let status = resp.status();
    let is_json = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json"));
    // 413s are rewritten even when JSON: the extractor's message cannot name the limit.
    if !(status.is_client_error() || status.is_server_error())
        || (is_json && status != StatusCode::PAYLOAD_TOO_LARGE)
    {
        return resp;
    }
    let error = match status {
        StatusCode::PAYLOAD_TOO_LARGE => {
            format!("request body too large: the limit is {limit} bytes")
        }
        StatusCode::METHOD_NOT_ALLOWED => format!("method {method} is not allowed on this path"),
        s => s.canonical_reason().unwrap_or("error").to_string(),
    };
    let (mut parts, _) = resp.into_parts();
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.insert(
        header::CONTENT_TYPE,
        header::HeaderValue::from_static("application/json"),
    );
    let body = serde_json::to_vec(&ErrorBody { error }).unwrap_or_default();
    Response::from_parts(parts, Body::from(body))
}
