//! A `dem_oedometer` campaign's observable is checked against the preset's
//! protocol at submission; every refusal is a 4xx naming the field.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::json;

#[tokio::test]
async fn a_bad_observable_is_refused_naming_the_field() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let mut spec = campaign(4, 1, 1);
    spec["model"] = json!({"kind": "dem_oedometer", "preset": "febex-water", "clusters": 8,
        "particles_per_cluster": 10,
        "observable": {"stages": ["uniaxial"], "x": "step", "y": "volumetric_strain"}});
    spec["fixed"] = json!({"rk_c": 0.05});
    submit_ok(&c, spec.clone()).await;

    // febex-water has no chemical stage.
    spec["model"]["observable"]["stages"] = json!(["uniaxial", "chemical"]);
    let refused = submit(&c, spec.clone()).await;
    let needles = ["model.observable.stages[1]", "chemical"];
    assert_refused(refused, StatusCode::UNPROCESSABLE_ENTITY, &needles);

    // A chemical-loading preset has `chemical` stages; a name outside its
    // grammar is refused with the grammar.
    let mut chemical = spec.clone();
    chemical["model"]["preset"] = json!("DW_NC_Sa_Mo_1600");
    submit_ok(&c, chemical.clone()).await;
    chemical["model"]["preset"] = json!("DW_NC_Des_Mo_1600");
    let refused = submit(&c, chemical).await;
    let needles = ["model.preset", "DW_NC_Sa_Mo_1600"];
    assert_refused(refused, StatusCode::UNPROCESSABLE_ENTITY, &needles);

    // serde names the tagged model, the bad value and the accepted ones.
    spec["model"]["observable"] = json!({"x": "pressure"});
    let (s, v) = submit(&c, spec).await;
    assert!(s.is_client_error(), "{s} {v}");
    let err = error_of(&v);
    assert!(
        err.contains("model") && err.contains("pressure") && err.contains("sigma_zz_pa"),
        "{v}"
    );
}
