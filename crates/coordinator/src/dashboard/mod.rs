//! The campaign dashboard: a static page at `/` and its assets under
//! `/dashboard/`, all compiled into the binary so an air-gapped cluster
//! serves it as is. The page holds no data: it asks for the user token and
//! reads the user-scope API with it, so these routes need no token.

use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderName, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

/// The assets by file name, with their media types.
const ASSETS: &[(&str, &str, &str)] = &[
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../../assets/style.css"),
    ),
    (
        "api.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/api.js"),
    ),
    (
        "dom.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/dom.js"),
    ),
    (
        "plot.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/plot.js"),
    ),
    (
        "csv.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/csv.js"),
    ),
    (
        "curves.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/curves.js"),
    ),
    (
        "lists.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/lists.js"),
    ),
    (
        "campaign.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/campaign.js"),
    ),
    (
        "job.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/job.js"),
    ),
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/app.js"),
    ),
];

const INDEX: &str = include_str!("../../assets/index.html");

/// Only this origin's scripts and styles, no inline script, no framing, and
/// no referrer (so a campaign's address never leaves the page).
const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; connect-src 'self'; \
                   img-src 'self' data: blob:; form-action 'none'; frame-ancestors 'none'; base-uri 'none'";

/// `GET /` and `GET /dashboard/{file}`.
pub(crate) fn routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route(
            "/",
            get(|| async { page("text/html; charset=utf-8", INDEX) }),
        )
        .route("/dashboard/{file}", get(asset))
}

async fn asset(Path(file): Path<String>) -> Response {
    match ASSETS.iter().find(|(name, _, _)| *name == file) {
        Some((_, mime, body)) => page(mime, body),
        None => (
            StatusCode::NOT_FOUND,
            axum::Json(smectite_api::ErrorBody {
                error: format!("no dashboard asset {file:?}"),
            }),
        )
            .into_response(),
    }
}

fn page(mime: &'static str, body: &'static str) -> Response {
    let headers = [
        (header::CONTENT_TYPE, HeaderValue::from_static(mime)),
        (
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CSP),
        ),
        (
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        ),
        (
            header::REFERRER_POLICY,
            HeaderValue::from_static("no-referrer"),
        ),
        (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
        (
            HeaderName::from_static("x-frame-options"),
            HeaderValue::from_static("DENY"),
        ),
    ];
    (headers, body).into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nothing may come from another origin: no absolute URL in any asset
    /// other than the SVG namespace, which names rather than fetches.
    #[test]
    fn no_asset_loads_anything_from_another_origin() {
        let all = ASSETS
            .iter()
            .map(|(n, _, b)| (*n, *b))
            .chain([("index.html", INDEX)]);
        for (name, body) in all {
            let stripped = body.replace("http://www.w3.org/2000/svg", "");
            for scheme in ["http://", "https://"] {
                assert!(
                    !stripped.contains(scheme),
                    "{name} contains {scheme:?}: every asset must be served by the coordinator"
                );
            }
        }
    }

    /// Every script the page names is served, and every served asset is named
    /// by the page or imported by a script.
    #[test]
    fn the_page_and_the_asset_table_agree() {
        for (name, _, _) in ASSETS {
            let named = INDEX.contains(&format!("/dashboard/{name}"))
                || ASSETS
                    .iter()
                    .any(|(_, _, b)| b.contains(&format!("./{name}")));
            assert!(named, "{name} is served but nothing loads it");
        }
        for part in INDEX.split("/dashboard/").skip(1) {
            let file = part.split('"').next().unwrap_or_default();
            assert!(
                ASSETS.iter().any(|(n, _, _)| *n == file),
                "index.html loads {file}, which is not served"
            );
        }
    }
}
