//! The OpenAPI document's frame: title, bearer security scheme.

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{ComponentsBuilder, InfoBuilder, OpenApi, OpenApiBuilder};

/// The name handlers cite in `security(...)`.
pub(crate) const BEARER: &str = "bearer";

/// The document before the routes add their paths.
pub(crate) fn base() -> OpenApi {
    OpenApiBuilder::new()
        .info(
            InfoBuilder::new()
                .title("smectite coordinator")
                .version(env!("CARGO_PKG_VERSION"))
                .description(Some(
                    "Campaigns, the job queue and results. Bearer tokens: the user token for \
                     /api/v1/campaigns, GET /api/v1/jobs/{id}, /api/v1/jobs/{id}/curve and \
                     GET /api/v1/workers, the worker token for the worker endpoints.",
                ))
                .build(),
        )
        .components(Some(
            ComponentsBuilder::new()
                .security_scheme(
                    BEARER,
                    SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
                )
                .build(),
        ))
        .build()
}
