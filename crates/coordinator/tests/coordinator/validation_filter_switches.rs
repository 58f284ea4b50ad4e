//! The emulator's share of the proposal and the first design's repeated
//! fraction are fractions, and its kernels at most the emulated posterior's
//! draws; a value outside its range is refused naming the field, and the
//! filter's own range is the one the API states.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::json;

#[tokio::test]
async fn bad_emulator_weight_or_replicate_fraction_is_refused_naming_the_field() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    for (field, bad) in [
        ("emulator_weight", json!(-0.1)),
        ("emulator_weight", json!(1.5)),
        ("replicate_fraction", json!(-0.1)),
        // Above 0.5 more than half the first design would be repeats.
        ("replicate_fraction", json!(0.6)),
    ] {
        let mut spec = campaign(4, 1, 1);
        spec["filter"][field] = bad;
        let refused = submit(&c, spec).await;
        assert_refused(
            refused,
            StatusCode::UNPROCESSABLE_ENTITY,
            &[&format!("filter.{field}")],
        );
    }
    // The old filter (both off) and the range ends are accepted.
    for (e, r) in [(0.0, 0.0), (1.0, 0.5)] {
        let mut spec = campaign(4, 1, 1);
        spec["filter"]["emulator_weight"] = json!(e);
        spec["filter"]["replicate_fraction"] = json!(r);
        submit_ok(&c, spec).await;
    }
}

#[tokio::test]
async fn emulator_kernels_beyond_the_emulated_draws_or_negative_are_refused_naming_the_field() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let draws = smectite_calib::EMULATOR_PARTICLES;
    for bad in [json!(draws + 1), json!(-1), json!(0.5)] {
        let mut spec = campaign(4, 1, 1);
        spec["filter"]["emulator_kernels"] = bad;
        let refused = submit(&c, spec).await;
        assert_refused(
            refused,
            StatusCode::UNPROCESSABLE_ENTITY,
            &["filter.emulator_kernels"],
        );
    }
    // The mixture (0) and a kernel on every draw are accepted.
    for k in [0, draws] {
        let mut spec = campaign(4, 1, 1);
        spec["filter"]["emulator_kernels"] = json!(k);
        submit_ok(&c, spec).await;
    }
}
