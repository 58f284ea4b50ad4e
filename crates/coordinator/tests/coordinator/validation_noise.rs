//! A campaign's known relative noise must be a positive finite number; the
//! refusal names the field.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::json;

#[tokio::test]
async fn a_bad_relative_noise_is_refused_naming_the_field() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    for bad in [json!(0.0), json!(-0.02)] {
        let mut spec = campaign(4, 1, 1);
        spec["filter"]["relative_noise"] = bad;
        let refused = submit(&c, spec).await;
        assert_refused(
            refused,
            StatusCode::UNPROCESSABLE_ENTITY,
            &["filter.relative_noise"],
        );
    }
    let mut spec = campaign(4, 1, 1);
    spec["filter"]["relative_noise"] = json!(0.02);
    submit_ok(&c, spec).await;
}
