//! Bad requests get a 4xx whose message names the problem, and the server
//! goes on serving.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};

/// A change to a valid campaign specification.
type Edit = fn(&mut Value);

#[tokio::test]
async fn each_bad_request_gets_its_status_and_a_message_naming_the_problem() {
    let (_dir, c) = open_temp(&ManualClock::new(1000.0)).await;
    let raw_campaign =
        |body: String| call_raw(&c, "POST", "/api/v1/campaigns", Some(USER), Some(body));

    let malformed = raw_campaign("{\"name\": ".into()).await;
    assert_refused(malformed, StatusCode::BAD_REQUEST, &["parse"]);

    // Each edit of a valid campaign is refused naming what it broke.
    let edits: [(Edit, &[&str]); 7] = [
        (
            |s| s["parameters"][0]["lo"] = json!("low"),
            &["parameters[0].lo"],
        ),
        (
            |s| s["parameters"][1]["lo"] = json!(2.0),
            &["parameters[1]", "lo < hi"],
        ),
        (|s| s["fixed"]["viscosity"] = json!(1.0), &["viscosity"]),
        (
            |s| {
                s["fixed"].as_object_mut().unwrap().remove("D_s");
            },
            &["D_s"],
        ),
        (|s| s["target"] = json!({"x": [], "y": []}), &["target.x"]),
        (|s| s["colour"] = json!("red"), &["colour"]),
        (
            |s| {
                s["model"] = json!({"kind": "command", "program": "sim", "args": ["{k2}"],
                    "x_column": "s", "y_column": "e"});
                s["fixed"] = json!({});
            },
            &["{k2}"],
        ),
    ];
    for (edit, needles) in edits {
        let mut spec = campaign(4, 2, 3);
        edit(&mut spec);
        assert_refused(
            submit(&c, spec).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            needles,
        );
    }

    // The harness limits bodies to 64 KiB.
    let huge = format!("{{\"name\": \"{}\"}}", "a".repeat(100 * 1024));
    let too_large = raw_campaign(huge).await;
    assert_refused(too_large, StatusCode::PAYLOAD_TOO_LARGE, &["65536 bytes"]);

    let list = |token| call(&c, "GET", "/api/v1/campaigns", token, None);
    assert_refused(
        list(None).await,
        StatusCode::UNAUTHORIZED,
        &["Authorization"],
    );
    assert_refused(list(Some("guess")).await, StatusCode::UNAUTHORIZED, &[]);
    assert_refused(
        list(Some(WORKER)).await,
        StatusCode::FORBIDDEN,
        &["user token"],
    );
    let lease_body = |worker: i64| Some(json!({"worker_id": worker, "max_jobs": 1}));
    let user_lease = post_as_user(&c, "/api/v1/leases", lease_body(1)).await;
    assert_refused(user_lease, StatusCode::FORBIDDEN, &[]);

    assert_refused(
        get(&c, "/api/v1/campaigns/abc").await,
        StatusCode::BAD_REQUEST,
        &[],
    );
    let missing = get(&c, "/api/v1/campaigns/42").await;
    assert_refused(missing, StatusCode::NOT_FOUND, &["campaign 42"]);
    let nowhere = get(&c, "/api/v1/nowhere").await;
    assert_refused(nowhere, StatusCode::NOT_FOUND, &["/api/v1/nowhere"]);
    let delete = call(&c, "DELETE", "/api/v1/campaigns", Some(USER), None).await;
    assert_refused(delete, StatusCode::METHOD_NOT_ALLOWED, &["DELETE"]);
    let unknown_body = lease_body(77).map(|b| b.to_string());
    let unknown_worker = send(
        &c,
        "POST",
        "/api/v1/leases",
        Some(WORKER),
        Some("s"),
        unknown_body,
    )
    .await;
    assert_refused(unknown_worker, StatusCode::NOT_FOUND, &["worker_id 77"]);

    // Nothing was stored, and the server still answers.
    assert_eq!(
        get(&c, "/api/v1/campaigns").await,
        (StatusCode::OK, json!([]))
    );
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
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let mut spec = campaign(4, 1, 1);
    spec["model"] = json!({"kind": "dem_oedometer", "preset": "febex-water", "clusters": 8, "particles_per_cluster": 10});
    spec["fixed"] = json!({"rk_c": 0.05});
    submit_ok(&c, spec.clone()).await;
    spec["fixed"] = json!({"stickiness": 1.0});
    let unknown = submit(&c, spec.clone()).await;
    assert_refused(unknown, StatusCode::UNPROCESSABLE_ENTITY, &["stickiness"]);
    spec["fixed"] = json!({});
    spec["model"]["preset"] = json!("granite");
    let granite = submit(&c, spec).await;
    assert_refused(granite, StatusCode::UNPROCESSABLE_ENTITY, &["granite"]);
}
