//! The OpenAPI document lists exactly the routes the router serves.

mod common;

use axum::http::StatusCode;
use common::*;

/// The service contract's routes (method, path).
const CONTRACT: &[(&str, &str)] = &[
    ("post", "/api/v1/workers"),
    ("post", "/api/v1/leases"),
    ("post", "/api/v1/jobs/{job_id}/heartbeat"),
    ("post", "/api/v1/jobs/{job_id}/result"),
    ("post", "/api/v1/jobs/{job_id}/failure"),
    ("post", "/api/v1/jobs/{job_id}/release"),
    ("post", "/api/v1/campaigns"),
    ("get", "/api/v1/campaigns"),
    ("get", "/api/v1/campaigns/{id}"),
    ("post", "/api/v1/campaigns/{id}/cancel"),
    ("post", "/api/v1/campaigns/{id}/resume"),
    ("post", "/api/v1/campaigns/{id}/extend"),
    ("get", "/api/v1/campaigns/{id}/iterations"),
    ("get", "/api/v1/campaigns/{id}/iterations/{n}/samples"),
    ("get", "/api/v1/campaigns/{id}/posterior"),
    ("get", "/api/v1/jobs/{job_id}/curve"),
    ("get", "/api/v1/jobs/{job_id}"),
    ("get", "/api/v1/workers"),
    ("get", "/api/openapi.json"),
    ("get", "/healthz"),
    ("get", "/metrics"),
];

#[tokio::test]
async fn the_document_lists_every_route_and_every_listed_route_is_served() {
    let dir = tempfile::tempdir().unwrap();
    let c = open(&dir.path().join("c.sqlite"), &ManualClock::new(0.0)).await;
    let (s, doc) = call(&c, "GET", "/api/openapi.json", None, None).await;
    assert_eq!(s, StatusCode::OK);
    let mut listed = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in item
            .as_object()
            .unwrap()
            .keys()
            .filter(|k| ["get", "post", "put", "delete", "patch"].contains(&k.as_str()))
        {
            listed.push((method.clone(), path.clone()));
        }
    }
    let mut contract: Vec<(String, String)> = CONTRACT
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    listed.sort();
    contract.sort();
    assert_eq!(listed, contract, "the document and the contract differ");
    for (method, path) in &listed {
        let uri = path
            .replace("{job_id}", "1")
            .replace("{id}", "1")
            .replace("{n}", "0");
        let (status, body) = call(&c, &method.to_uppercase(), &uri, None, None).await;
        let unrouted = status == StatusCode::METHOD_NOT_ALLOWED
            || body["error"]
                .as_str()
                .is_some_and(|e| e.starts_with("no route"));
        assert!(
            !unrouted,
            "{method} {path} is listed but not served: {status} {body}"
        );
    }
    // Schemas the handlers cite are in the document.
    for schema in [
        "CreateCampaign",
        "LeaseResponse",
        "JobResult",
        "PosteriorView",
        "ErrorBody",
    ] {
        assert!(
            doc["components"]["schemas"][schema].is_object(),
            "schema {schema} missing"
        );
    }
}
