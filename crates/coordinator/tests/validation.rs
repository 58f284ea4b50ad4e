//! Bad requests get a 4xx whose message names the problem, and the server
//! goes on serving.

mod common;

use axum::http::StatusCode;
use common::*;
use serde_json::json;

fn error_of(v: &serde_json::Value) -> String {
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error field in {v}"))
        .to_string()
}

#[tokio::test]
async fn each_bad_request_gets_its_status_and_a_message_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let c = open(&dir.path().join("c.sqlite"), &ManualClock::new(1000.0)).await;
    let post = |body: serde_json::Value| {
        let c = c.clone();
        async move { call(&c, "POST", "/api/v1/campaigns", Some(USER), Some(body)).await }
    };

    let (s, v) = call_raw(
        &c,
        "POST",
        "/api/v1/campaigns",
        Some(USER),
        Some("{\"name\": ".into()),
    )
    .await;
    assert_eq!(s, StatusCode::BAD_REQUEST);
    assert!(error_of(&v).contains("parse"), "{v}");

    let mut wrong_type = campaign(4, 2, 3);
    wrong_type["parameters"][0]["lo"] = json!("low");
    let (s, v) = post(wrong_type).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("parameters[0].lo"), "{v}");

    let mut inverted = campaign(4, 2, 3);
    inverted["parameters"][1]["lo"] = json!(2.0);
    let (s, v) = post(inverted).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        error_of(&v).contains("parameters[1]") && error_of(&v).contains("lo < hi"),
        "{v}"
    );

    let mut unknown = campaign(4, 2, 3);
    unknown["fixed"]["viscosity"] = json!(1.0);
    let (s, v) = post(unknown).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("viscosity"), "{v}");

    let mut missing = campaign(4, 2, 3);
    missing["fixed"].as_object_mut().unwrap().remove("D_s");
    let (s, v) = post(missing).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("D_s"), "{v}");

    let mut empty = campaign(4, 2, 3);
    empty["target"] = json!({"x": [], "y": []});
    let (s, v) = post(empty).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("target.x"), "{v}");

    let mut extra = campaign(4, 2, 3);
    extra["colour"] = json!("red");
    let (s, v) = post(extra).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("colour"), "{v}");

    let mut bad_placeholder = campaign(4, 2, 3);
    bad_placeholder["model"] = json!({"kind": "command", "program": "sim", "args": ["{k2}"], "x_column": "s", "y_column": "e"});
    bad_placeholder["fixed"] = json!({});
    let (s, v) = post(bad_placeholder).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("{k2}"), "{v}");

    // The harness limits bodies to 64 KiB.
    let huge = format!("{{\"name\": \"{}\"}}", "a".repeat(100 * 1024));
    let (s, v) = call_raw(&c, "POST", "/api/v1/campaigns", Some(USER), Some(huge)).await;
    assert_eq!(s, StatusCode::PAYLOAD_TOO_LARGE);
    assert!(error_of(&v).contains("65536 bytes"), "{v}");

    let (s, v) = call(&c, "GET", "/api/v1/campaigns", None, None).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    assert!(error_of(&v).contains("Authorization"), "{v}");
    let (s, _) = call(&c, "GET", "/api/v1/campaigns", Some("guess"), None).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let (s, v) = call(&c, "GET", "/api/v1/campaigns", Some(WORKER), None).await;
    assert_eq!(s, StatusCode::FORBIDDEN);
    assert!(error_of(&v).contains("user token"), "{v}");
    let (s, _) = call(
        &c,
        "POST",
        "/api/v1/leases",
        Some(USER),
        Some(json!({"worker_id": 1, "max_jobs": 1})),
    )
    .await;
    assert_eq!(s, StatusCode::FORBIDDEN);

    let (s, v) = call(&c, "GET", "/api/v1/campaigns/abc", Some(USER), None).await;
    assert_eq!(s, StatusCode::BAD_REQUEST);
    assert!(!error_of(&v).is_empty());
    let (s, v) = call(&c, "GET", "/api/v1/campaigns/42", Some(USER), None).await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(error_of(&v).contains("campaign 42"), "{v}");
    let (s, v) = call(&c, "GET", "/api/v1/nowhere", Some(USER), None).await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(error_of(&v).contains("/api/v1/nowhere"), "{v}");
    let (s, v) = call(&c, "DELETE", "/api/v1/campaigns", Some(USER), None).await;
    assert_eq!(s, StatusCode::METHOD_NOT_ALLOWED);
    assert!(error_of(&v).contains("DELETE"), "{v}");

    let (s, v) = call(
        &c,
        "POST",
        "/api/v1/leases",
        Some(WORKER),
        Some(json!({"worker_id": 77, "max_jobs": 1})),
    )
    .await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(error_of(&v).contains("worker_id 77"), "{v}");

    // Nothing was stored, and the server still answers.
    let (s, v) = call(&c, "GET", "/api/v1/campaigns", Some(USER), None).await;
    assert_eq!((s, v), (StatusCode::OK, json!([])));
    assert_eq!(
        call(&c, "GET", "/healthz", None, None).await.0,
        StatusCode::OK
    );
}

#[tokio::test]
async fn a_server_without_tokens_refuses_to_start_unless_insecure() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = smectite_coordinator::ServeConfig::new(dir.path().join("c.sqlite"));
    let err = smectite_coordinator::Coordinator::open(&cfg)
        .await
        .err()
        .expect("refused");
    assert!(err.message.contains("--insecure-dev"), "{}", err.message);
    cfg.insecure_dev = true;
    let c = smectite_coordinator::Coordinator::open(&cfg).await.unwrap();
    assert_eq!(
        call(&c, "GET", "/api/v1/campaigns", None, None).await.0,
        StatusCode::OK
    );
}

#[tokio::test]
async fn dem_campaigns_are_checked_against_the_preset() {
    let dir = tempfile::tempdir().unwrap();
    let c = open(&dir.path().join("c.sqlite"), &ManualClock::new(0.0)).await;
    let mut spec = campaign(4, 1, 1);
    spec["model"] = json!({"kind": "dem_oedometer", "preset": "febex-water", "clusters": 8, "particles_per_cluster": 10});
    spec["fixed"] = json!({"rk_c": 0.05});
    let (s, v) = call(
        &c,
        "POST",
        "/api/v1/campaigns",
        Some(USER),
        Some(spec.clone()),
    )
    .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    spec["fixed"] = json!({"stickiness": 1.0});
    let (s, v) = call(
        &c,
        "POST",
        "/api/v1/campaigns",
        Some(USER),
        Some(spec.clone()),
    )
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("stickiness"), "{v}");
    spec["fixed"] = json!({});
    spec["model"]["preset"] = json!("granite");
    let (s, v) = call(&c, "POST", "/api/v1/campaigns", Some(USER), Some(spec)).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(error_of(&v).contains("granite"), "{v}");
}
