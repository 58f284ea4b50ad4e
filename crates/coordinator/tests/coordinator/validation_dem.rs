//! A `dem_oedometer` campaign that workers would fail on, or whose
//! parameters leave their physical domain, is refused at submission with a
//! 422 naming the field or the parameter.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};

/// A valid DEM campaign: the default campaign's anchored stiffness mode with
/// kc/k2 and μ free (k1 chosen by the anchor).
fn dem_campaign() -> Value {
    let mut spec = campaign(4, 1, 1);
    spec["model"] = json!({"kind": "dem_oedometer", "preset": "febex-water-nc",
        "clusters": 8, "particles_per_cluster": 10, "templates": 2,
        "stiffness": {"mode": "anchored", "reference_k1": 327.0,
            "void_ratio": 0.96, "stress_pa": 5e5}});
    spec["parameters"] = json!([
        {"name": "rk_c", "lo": 0.01, "hi": 10.0, "scale": "log"},
        {"name": "mu", "lo": 0.0, "hi": 0.5}
    ]);
    spec["fixed"] = json!({"rk_t": 0.48});
    spec
}

#[tokio::test]
async fn a_stiffness_mode_contradicting_k1_is_refused_naming_the_mode() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    submit_ok(&c, dem_campaign()).await;

    // Anchored chooses k1 itself: a free or fixed k1 would be overwritten.
    let mut free_k1 = dem_campaign();
    free_k1["parameters"][1] = json!({"name": "k1", "lo": 100.0, "hi": 500.0});
    let needles = ["parameters", "k1", "anchored"];
    assert_refused(
        submit(&c, free_k1).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &needles,
    );
    let mut fixed_k1 = dem_campaign();
    fixed_k1["fixed"]["k1"] = json!(327.0);
    let needles = ["fixed", "k1", "anchored"];
    assert_refused(
        submit(&c, fixed_k1).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &needles,
    );

    // Rescaled scales by k1/reference_k1: without k1 there is nothing to scale by.
    let mut rescaled = dem_campaign();
    rescaled["model"]["stiffness"] = json!({"mode": "rescaled", "reference_k1": 327.0});
    let needles = ["model.stiffness", "rescaled", "k1"];
    assert_refused(
        submit(&c, rescaled.clone()).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &needles,
    );
    rescaled["fixed"]["k1"] = json!(400.0);
    submit_ok(&c, rescaled.clone()).await;
    rescaled["model"]["stiffness"]["reference_k1"] = json!(0.0);
    let needles = ["model.stiffness.reference_k1"];
    assert_refused(
        submit(&c, rescaled).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &needles,
    );
}

#[tokio::test]
async fn a_sample_workers_cannot_build_is_refused_naming_the_field() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let cases: [(&str, Value, &[&str]); 4] = [
        (
            "particles_per_cluster",
            json!(1),
            &["model.particles_per_cluster", "at least 2"],
        ),
        ("templates", json!(0), &["model.templates"]),
        ("clusters", json!(0), &["model.clusters"]),
        // 1000 × 1000 spheres: past the bound of 200 000 particles.
        (
            "clusters",
            json!(1000),
            &["model.clusters × model.particles_per_cluster"],
        ),
    ];
    for (field, value, needles) in cases {
        let mut spec = dem_campaign();
        spec["model"][field] = value.clone();
        if value == json!(1000) {
            spec["model"]["particles_per_cluster"] = json!(1000);
        }
        assert_refused(
            submit(&c, spec).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            needles,
        );
    }
    // One sphere per aggregate is the single-porosity model's sample: accepted.
    let mut single = dem_campaign();
    single["model"]["preset"] = json!("single-porosity");
    single["model"]["particles_per_cluster"] = json!(1);
    single["parameters"] = json!([{"name": "mu", "lo": 0.0, "hi": 0.5}]);
    submit_ok(&c, single).await;
}

#[tokio::test]
async fn bounds_or_values_outside_a_parameters_physical_domain_are_refused_naming_it() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    // The issue's campaign: μ over [-0.5, 0.5] ran and reported μ = -0.436.
    let mut mu = dem_campaign();
    mu["parameters"][1] = json!({"name": "mu", "lo": -0.5, "hi": 0.5});
    let needles = ["parameters[1]", "\"mu\"", ">= 0"];
    assert_refused(
        submit(&c, mu).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &needles,
    );
    // k1 over [-100, 500] in the simulated mode.
    let mut k1 = dem_campaign();
    k1["model"]["stiffness"] = json!({"mode": "simulated"});
    k1["parameters"][1] = json!({"name": "k1", "lo": -100.0, "hi": 500.0});
    let needles = ["parameters[1]", "\"k1\"", "> 0"];
    assert_refused(
        submit(&c, k1).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &needles,
    );
    // Fixed values too, named by the calibration name.
    for (name, value, domain) in [
        ("rk_t", 0.0, "> 0"),
        ("D_s", 0.9, ">= 1"),
        ("delta0", 1.5, "[0, 1]"),
        ("restitution", 0.0, "(0, 1]"),
        ("r", -1e-6, "> 0"),
    ] {
        let mut spec = dem_campaign();
        spec["fixed"][name] = json!(value);
        let field = format!("fixed.{name}");
        let needles = [field.as_str(), domain];
        assert_refused(
            submit(&c, spec).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            &needles,
        );
    }
    // The domain's closed end is inside: μ from 0 is accepted.
    let mut from_zero = dem_campaign();
    from_zero["parameters"][1] = json!({"name": "mu", "lo": 0.0, "hi": 0.2});
    submit_ok(&c, from_zero).await;
}
