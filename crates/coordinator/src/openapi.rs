//! The OpenAPI document's frame (title, bearer security scheme) and the
//! error answers every route shares.

use utoipa::openapi::path::{Operation, ParameterIn};
use utoipa::openapi::security::{ApiKey, ApiKeyValue, HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{
    ComponentsBuilder, ContentBuilder, InfoBuilder, OpenApi, OpenApiBuilder, Ref, RefOr,
    ResponseBuilder,
};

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
                     /api/v1/campaigns, GET /api/v1/jobs/{id}, /api/v1/jobs/{id}/curve and \
                     GET /api/v1/workers, the worker token for the worker endpoints, which after registration also need the \
                     worker's own secret in the X-Smectite-Worker-Secret header. \
                     Bounds the schemas cannot state (a parameter's lo below its hi, target x \
                     positive and increasing with as many y, names the model knows, a stiffness mode \
                     consistent with k1, bounds inside a parameter's physical domain) are checked on \
                     submission and answered 422 naming the field.",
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

/// Adds to every operation the error answers that come from the layers
/// around the handlers rather than from the handlers themselves, so that
/// no route can answer a status its document leaves out: 401/403 from the
/// token check, 400/413/415/422 from reading a JSON body, 400 from a path or
/// query parameter that does not parse, 503 while the database refuses
/// writes. A status a handler documents itself is kept as it wrote it.
pub(crate) fn complete(api: &mut OpenApi) {
    for (path, item) in api.paths.paths.iter_mut() {
        let stored = path != "/api/openapi.json";
        for op in [
            &mut item.get,
            &mut item.post,
            &mut item.put,
            &mut item.delete,
            &mut item.patch,
        ]
        .into_iter()
        .flatten()
        {
            shared_errors(op, stored);
        }
    }
}

fn shared_errors(op: &mut Operation, stored: bool) {
    let mut add = Vec::new();
    if op.security.as_ref().is_some_and(|s| !s.is_empty()) {
        add.push(("401", "no token, or not a token this server knows"));
        add.push(("403", "a valid token of the other scope"));
    }
    let params = op.parameters.iter().flatten();
    if params
        .clone()
        .any(|p| matches!(p.parameter_in, ParameterIn::Path | ParameterIn::Query))
    {
        add.push(("400", "a path or query parameter does not parse"));
    }
    if op.request_body.is_some() {
        add.push(("400", "the body is not JSON"));
        add.push(("413", "the body is larger than the server's body limit"));
        add.push(("415", "the body is not declared as application/json"));
        add.push((
            "422",
            "a field is missing, unknown, of the wrong type or out of bounds (the message names it)",
        ));
    }
    if stored {
        add.push((
            "503",
            "the database cannot take writes (full disk, read-only); retry later",
        ));
    }
    for (status, description) in add {
        op.responses
            .responses
            .entry(status.to_string())
            .or_insert_with(|| RefOr::T(error_response(description)));
    }
}

fn error_response(description: &str) -> utoipa::openapi::Response {
    ResponseBuilder::new()
        .description(description)
        .content(
            "application/json",
            ContentBuilder::new()
                .schema(Some(Ref::from_schema_name("ErrorBody")))
                .build(),
        )
        .build()
}
