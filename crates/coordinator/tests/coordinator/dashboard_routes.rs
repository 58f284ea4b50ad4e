//! The dashboard's page and the monitoring reads it needs: the page is
//! public and inert, the reads answer the user token only.

use crate::common;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use common::*;
use http_body_util::BodyExt;
use serde_json::json;
use tower::ServiceExt;

/// GET without a token: status, headers, body text.
async fn get_public(
    c: &smectite_coordinator::Coordinator,
    uri: &str,
) -> (StatusCode, axum::http::HeaderMap, String) {
    let req = Request::get(uri).body(Body::empty()).unwrap();
    let resp = c.router().oneshot(req).await.unwrap();
    let (parts, body) = resp.into_parts();
    let bytes = body.collect().await.unwrap().to_bytes();
    (
        parts.status,
        parts.headers,
        String::from_utf8_lossy(&bytes).into(),
    )
}

#[tokio::test]
async fn the_page_and_its_scripts_are_served_without_a_token_under_a_same_origin_policy() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let (s, headers, body) = get_public(&c, "/").await;
    assert_eq!(s, StatusCode::OK);
    assert!(
        headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/html")
    );
    let csp = headers[header::CONTENT_SECURITY_POLICY].to_str().unwrap();
    assert!(
        csp.contains("script-src 'self'") && csp.contains("connect-src 'self'"),
        "{csp}"
    );
    assert_eq!(headers[header::REFERRER_POLICY], "no-referrer");
    assert!(body.contains(r#"src="/dashboard/app.js""#), "{body}");
    // The page carries no data: it is the same with or without campaigns.
    submit_ok(&c, campaign(4, 1, 3)).await;
    assert_eq!(get_public(&c, "/").await.2, body);

    let (s, headers, js) = get_public(&c, "/dashboard/app.js").await;
    assert_eq!(s, StatusCode::OK);
    assert!(
        headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/javascript")
    );
    assert!(js.contains("sessionStorage") || js.contains("./api.js"));
    let (s, _, err) = get_public(&c, "/dashboard/missing.js").await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(err.contains("missing.js"), "{err}");
}

#[tokio::test]
async fn job_and_worker_reads_answer_only_the_user_token() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    submit_ok(&c, campaign(4, 1, 3)).await;
    let job = lease(&c, &register(&c).await, 1).await.remove(0);
    let uri = format!("/api/v1/jobs/{}", job["job_id"]);
    for path in [uri.as_str(), "/api/v1/workers"] {
        let (s, _) = call(&c, "GET", path, None, None).await;
        assert_eq!(s, StatusCode::UNAUTHORIZED, "{path} without a token");
        let (s, _) = call(&c, "GET", path, Some(WORKER), None).await;
        assert_eq!(s, StatusCode::FORBIDDEN, "{path} with the worker token");
        let (s, v) = get(&c, path).await;
        assert_eq!(s, StatusCode::OK, "{path}: {v}");
    }
    assert_refused(
        get(&c, "/api/v1/jobs/999").await,
        StatusCode::NOT_FOUND,
        &["job 999"],
    );
}

#[tokio::test]
async fn a_job_shows_its_worker_attempts_warnings_and_failure_and_the_worker_its_counts() {
    let clock = ManualClock::new(100.0);
    let (_dir, c) = open_temp(&clock).await;
    submit_ok(&c, campaign(4, 1, 3)).await;
    let w = register(&c).await;
    let jobs = lease(&c, &w, 2).await;
    let (_, workers) = get(&c, "/api/v1/workers").await;
    assert_eq!(workers[0]["leases"], 2, "{workers}");
    assert_eq!(workers[0]["slots"], 4);

    clock.advance(5.0);
    let body = json!({"worker_id": w.id, "attempt": jobs[0]["attempt"], "curve": simulate(&jobs[0]),
                      "diagnostics": {"wall_time_s": 1.5, "warnings": ["quasi-static criterion not met"]}});
    let uri = format!("/api/v1/jobs/{}/result", jobs[0]["job_id"]);
    let (s, v) = post_as_worker(&c, &w, &uri, body).await;
    assert_eq!(s, StatusCode::OK, "{v}");
    let failure = json!({"worker_id": w.id, "attempt": jobs[1]["attempt"], "error": "solver diverged at step 12"});
    let uri = format!("/api/v1/jobs/{}/failure", jobs[1]["job_id"]);
    let (s, v) = post_as_worker(&c, &w, &uri, failure).await;
    assert_eq!(s, StatusCode::OK, "{v}");

    let (_, done) = get(&c, &format!("/api/v1/jobs/{}", jobs[0]["job_id"])).await;
    assert_eq!(done["state"], "done", "{done}");
    assert_eq!(done["worker_id"], w.id);
    assert_eq!(
        (done["worker_name"].as_str(), done["worker_host"].as_str()),
        (Some("w"), Some("h"))
    );
    assert_eq!(done["attempts"], 1);
    assert_eq!(done["parameters"], jobs[0]["parameters"]);
    assert_eq!(
        done["diagnostics"]["warnings"][0],
        "quasi-static criterion not met"
    );
    assert_eq!(done["leased_at"], 100.0);
    assert_eq!(done["finished_at"], 105.0);

    // One failure of three allowed: requeued, its error kept, no worker now.
    let (_, failed) = get(&c, &format!("/api/v1/jobs/{}", jobs[1]["job_id"])).await;
    assert_eq!(failed["state"], "queued", "{failed}");
    assert_eq!(failed["failures"], 1);
    assert_eq!(failed["last_error"], "solver diverged at step 12");
    assert_eq!(failed["worker_id"], serde_json::Value::Null);
    assert_eq!(failed["diagnostics"], serde_json::Value::Null);

    let (_, workers) = get(&c, "/api/v1/workers").await;
    let wv = &workers[0];
    assert_eq!(
        (
            wv["leases"].as_i64(),
            wv["done"].as_i64(),
            wv["failed"].as_i64()
        ),
        (Some(0), Some(1), Some(1)),
        "{wv}"
    );
    assert_eq!(wv["last_seen_at"], 100.0, "the lease request at t = 100 s");
}
