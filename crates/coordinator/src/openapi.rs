//! The OpenAPI document's frame: title, bearer security scheme.

use utoipa::openapi::security::{ApiKey, ApiKeyValue, HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{ComponentsBuilder, InfoBuilder, OpenApi, OpenApiBuilder};

/// The name handlers cite in `security(...)`.
pub(crate) const BEARER: &str = "bearer";
/// The per-worker secret the worker routes after registration also need.
pub(crate) const WORKER_SECRET: &str = "worker_secret";

/// The document before the routes add their paths.
pub(crate) fn base() -> OpenApi {
    OpenApiBuilder::new()
        .info(
            InfoBuilder::new()
                .title("smectite coordinator")
                .version(env!("CARGO_PKG_VERSION"))
                .description(Some(
                    "Campaigns, the job queue and results. Bearer tokens: the user token for \
                     /api/v1/campaigns and /api/v1/jobs/{id}/curve, the worker token for the worker endpoints, which after registration also need the \
                     worker's own secret in the X-Smectite-Worker-Secret header.",
                ))
                .build(),
        )
        .components(Some(
            ComponentsBuilder::new()
                .security_scheme(BEARER, SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()))
                .security_scheme(
                    WORKER_SECRET,
                    SecurityScheme::ApiKey(ApiKey::Header(ApiKeyValue::with_description(
                        smectite_api::WORKER_SECRET_HEADER,
                        "the worker_secret answered by POST /api/v1/workers, with the worker token",
                    ))),
                )
                .build(),
        ))
        .build()
}
