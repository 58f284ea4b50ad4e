//! The OpenAPI document lists exactly the routes the router serves.

use crate::common;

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
    ("post", "/api/v1/discoveries"),
    ("get", "/api/v1/discoveries"),
    ("get", "/api/v1/discoveries/{id}"),
    ("get", "/api/v1/discoveries/{id}/report"),
    ("post", "/api/v1/discoveries/{id}/cancel"),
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
        "CreateDiscovery",
        "DiscoveryView",
        "DiscoveryReportView",
    ] {
        assert!(
            doc["components"]["schemas"][schema].is_object(),
            "schema {schema} missing"
        );
    }
}

#[tokio::test]
async fn the_document_states_the_bounds_the_server_enforces_and_its_error_answers() {
    use smectite_api::limits::*;
    let dir = tempfile::tempdir().unwrap();
    let c = open(&dir.path().join("c.sqlite"), &ManualClock::new(0.0)).await;
    let (_, doc) = call(&c, "GET", "/api/openapi.json", None, None).await;
    let schemas = &doc["components"]["schemas"];
    // The schema attributes are literals; these are the constants the server checks.
    let create = &schemas["CreateCampaign"]["properties"];
    assert_eq!(create["name"]["maxLength"], MAX_NAME_LEN);
    assert_eq!(create["parameters"]["maxItems"], MAX_FREE_PARAMETERS);
    assert_eq!(create["fixed"]["maxProperties"], MAX_FIXED_PARAMETERS);
    assert_eq!(create["lease_seconds"]["maximum"], MAX_TIMEOUT_S);
    let param = &schemas["ParameterSpec"]["properties"]["name"];
    assert_eq!(param["maxLength"], MAX_KEY_LEN);
    let target = &schemas["TargetSpec"]["properties"];
    assert_eq!(target["x"]["maxItems"], MAX_TARGET_POINTS);
    assert_eq!(target["y"]["maxItems"], MAX_TARGET_POINTS);
    assert_eq!(target["y_err"]["maxItems"], MAX_TARGET_POINTS);
    let curve = &schemas["Curve"]["properties"];
    assert_eq!(curve["x"]["maxItems"], MAX_CURVE_POINTS);
    assert_eq!(curve["series"]["maxProperties"], MAX_CURVE_SERIES);
    let failure = &schemas["JobFailure"]["properties"]["error"];
    assert_eq!(failure["maxLength"], MAX_ERROR_LEN);
    let discovery = &schemas["CreateDiscovery"]["properties"];
    assert_eq!(discovery["name"]["maxLength"], MAX_NAME_LEN);
    assert_eq!(discovery["parameters"]["maxItems"], MAX_FREE_PARAMETERS);
    let discover = &schemas["DiscoverSpec"]["properties"];
    assert_eq!(
        discover["max_runs"]["maximum"],
        smectite_api::MAX_DISCOVERY_RUNS
    );
    assert_eq!(discover["candidates"]["maxItems"], MAX_LIST_ITEMS);
    assert_eq!(discover["micro_porosity_preset"]["maxLength"], MAX_KEY_LEN);
    let extend = &schemas["ExtendCampaign"]["properties"]["iterations"];
    assert_eq!(extend["maximum"], MAX_ITERATIONS);
    let text = doc.to_string();
    assert!(
        text.contains(&format!("\"maximum\":{MAX_DEM_PARTICLES}")),
        "the DEM sample bound is in the document"
    );
    // The plain-sphere kind: its data bound, its parts, the observable's new ends.
    assert!(
        text.contains(&format!("\"maxLength\":{MAX_SPHERE_DATA_LEN}")),
        "the sphere data bound is in the document"
    );
    for schema in ["SphereLaw", "SphereProtocol", "SphereStage", "SphereStop"] {
        assert!(schemas[schema].is_object(), "schema {schema} missing");
    }
    let stage = &schemas["SphereStage"]["properties"];
    assert_eq!(stage["max_steps"]["maximum"], MAX_STAGE_STEPS);
    assert_eq!(stage["until"]["maxItems"], MAX_LIST_ITEMS);
    let protocol = &schemas["SphereProtocol"]["properties"];
    assert_eq!(protocol["sample_every"]["maximum"], MAX_SAMPLE_EVERY);
    assert_eq!(protocol["stages"]["maxItems"], MAX_LIST_ITEMS);
    let effects = schemas["SphereEffects"]["properties"].as_object().unwrap();
    assert_eq!(
        effects.keys().collect::<Vec<_>>(),
        ["cohesion_sjkr", "rolling_cdt"],
        "the effects the engine knows"
    );
    for end in ["axial_strain", "sigma_zz_pa"] {
        assert!(
            text.contains(&format!("\"{end}\"")),
            "observable value {end} in the document"
        );
    }

    // Every operation documents what the layers around its handler answer.
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let responses = op["responses"].as_object().unwrap();
            let has = |s: &str| responses.contains_key(s);
            let mut expected = Vec::new();
            if op["security"].as_array().is_some_and(|s| !s.is_empty()) {
                expected.extend(["401", "403"]);
            }
            if op.get("requestBody").is_some() {
                expected.extend(["400", "413", "415", "422"]);
            }
            if op["parameters"].as_array().is_some_and(|p| !p.is_empty()) {
                expected.push("400");
            }
            for status in expected {
                assert!(has(status), "{method} {path} does not document {status}");
            }
        }
    }
    // The curve's format is an enum, not any string.
    let curve_op = &doc["paths"]["/api/v1/jobs/{job_id}/curve"]["get"];
    let format = curve_op["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "format")
        .expect("a format parameter");
    assert!(
        format.to_string().contains("\"json\"") && format.to_string().contains("\"csv\""),
        "{format}"
    );
}
