//! A campaign's known relative noise must be a positive finite number; the
//! refusal names the field.

mod common;

use axum::http::StatusCode;
use common::*;
use serde_json::json;

#[tokio::test]
async fn a_bad_relative_noise_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let c = open(&dir.path().join("c.sqlite"), &ManualClock::new(0.0)).await;
    let post = |body: serde_json::Value| {
        let c = c.clone();
        async move { call(&c, "POST", "/api/v1/campaigns", Some(USER), Some(body)).await }
    };
    for bad in [json!(0.0), json!(-0.02)] {
        let mut spec = campaign(4, 1, 1);
        spec["filter"]["relative_noise"] = bad.clone();
        let (s, v) = post(spec).await;
        assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{bad}: {v}");
        let err = v["error"].as_str().unwrap();
        assert!(err.contains("filter.relative_noise"), "{v}");
    }
    let mut spec = campaign(4, 1, 1);
    spec["filter"]["relative_noise"] = json!(0.02);
    let (s, v) = post(spec).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
}
