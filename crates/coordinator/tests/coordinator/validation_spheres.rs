//! A `spheres` campaign that workers would fail on is refused at submission
//! with a 422 naming the field: an unknown effect, a data file of another
//! atom style, a free parameter the law does not have (or whose effect it
//! does not list), bounds outside a parameter's physical domain, an
//! axial-strain abscissa over stages that move x or y, a data file over its
//! bound, a stage whose threshold its step limit cannot reach.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};
use smectite_api::limits::MAX_SPHERE_DATA_LEN;

/// The 200-sphere gas of `config/spheres-campaign.toml`.
const GAS: &str = include_str!("../../../../config/data/gas_N200.data");

/// A valid plain-sphere campaign: μ and k_n free, e(σ_zz) of an oedometric stage.
fn spheres_campaign() -> Value {
    let mut spec = campaign(4, 1, 1);
    spec["model"] = json!({
        "kind": "spheres",
        "data": GAS,
        "law": {"kn": 1000.0, "kt": 500.0, "gamma_n": 3.7e6, "mu": 0.3, "dt": 7.4e-9},
        "protocol": {"sample_every": 100, "stages": [
            {"name": "isotropic", "axes": [{"strain_per_step": -1e-5}, {"strain_per_step": -1e-5},
                {"strain_per_step": -1e-5}],
             "until": [{"stress_at_least": {"measure": "mean", "pa": 5e4}}], "max_steps": 100000,
             "quasi_static": false},
            {"name": "oedometric", "axes": ["fixed", "fixed", {"strain_per_step": -1e-5}],
             "until": [{"stress_at_least": {"measure": "zz", "pa": 1e6}}], "max_steps": 100000}
        ]},
        "observable": {"stages": ["oedometric"], "x": "sigma_zz_pa", "y": "e"}
    });
    spec["parameters"] = json!([
        {"name": "mu", "lo": 0.05, "hi": 0.6},
        {"name": "kn", "lo": 300.0, "hi": 3000.0, "scale": "log"}
    ]);
    spec["fixed"] = json!({});
    spec
}

#[tokio::test]
async fn a_valid_spheres_campaign_is_stored_with_its_data_file() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let id = submit_ok(&c, spheres_campaign()).await;
    let (status, view) = get(&c, &format!("/api/v1/campaigns/{id}")).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(view["spec"]["model"]["kind"], "spheres");
    assert_eq!(
        view["spec"]["model"]["data"], GAS,
        "the start state travels whole"
    );
}

#[tokio::test]
async fn an_unknown_effect_is_refused_naming_the_known_ones() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let mut spec = spheres_campaign();
    spec["model"]["law"]["effects"] = json!({"rolling_spring": {"mu_r": 0.1}});
    assert_refused(
        submit(&c, spec).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["rolling_spring", "rolling_cdt", "cohesion_sjkr"],
    );
}

#[tokio::test]
async fn a_data_file_of_another_atom_style_is_refused_with_its_line() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let mut spec = spheres_campaign();
    spec["model"]["data"] = json!(GAS.replace("Atoms\n", "Atoms # atomic\n"));
    // "Atoms" is line 10 of the gas file.
    assert_refused(
        submit(&c, spec).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.data:10", "atomic", "sphere"],
    );
    let mut empty = spheres_campaign();
    empty["model"]["data"] = json!("");
    assert_refused(
        submit(&c, empty).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.data"],
    );
}

#[tokio::test]
async fn a_data_file_over_its_bound_is_refused_naming_the_field() {
    // The default body limit (4 MiB), above the data bound, so the bound answers.
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = config(&dir.path().join("c.sqlite"));
    cfg.body_limit_bytes = 4 << 20;
    let clock = ManualClock::new(0.0);
    let c = smectite_coordinator::Coordinator::open_with_clock(&cfg, clock.clock())
        .await
        .unwrap();
    let mut spec = spheres_campaign();
    let padding = "#".repeat(MAX_SPHERE_DATA_LEN);
    spec["model"]["data"] = json!(format!("{GAS}{padding}"));
    assert_refused(
        submit(&c, spec).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.data", &MAX_SPHERE_DATA_LEN.to_string()],
    );
}

#[tokio::test]
async fn a_parameter_the_law_does_not_have_is_refused_naming_it() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let mut spec = spheres_campaign();
    spec["parameters"][1] = json!({"name": "k1", "lo": 100.0, "hi": 500.0});
    assert_refused(
        submit(&c, spec).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["parameters", "k1", "kn"],
    );
    // μ_r exists only when the law lists the rolling effect.
    let mut off = spheres_campaign();
    off["parameters"][1] = json!({"name": "mu_r", "lo": 0.0, "hi": 0.2});
    assert_refused(
        submit(&c, off.clone()).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["parameters", "mu_r", "effects.rolling_cdt"],
    );
    off["model"]["law"]["effects"] = json!({"rolling_cdt": {"mu_r": 0.05}});
    submit_ok(&c, off).await;
}

#[tokio::test]
async fn bounds_and_law_values_outside_the_physical_domain_are_refused_naming_them() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let mut negative_mu = spheres_campaign();
    negative_mu["parameters"][0] = json!({"name": "mu", "lo": -0.1, "hi": 0.5});
    assert_refused(
        submit(&c, negative_mu).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["parameters[0]", "mu", ">= 0"],
    );
    let mut zero_kn = spheres_campaign();
    zero_kn["parameters"][1] = json!({"name": "kn", "lo": 0.0, "hi": 3000.0});
    assert_refused(
        submit(&c, zero_kn).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["parameters[1]", "kn", "> 0"],
    );
    let mut fixed = spheres_campaign();
    fixed["fixed"] = json!({"gamma_n": -1.0});
    assert_refused(
        submit(&c, fixed).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["fixed.gamma_n"],
    );
    let mut law = spheres_campaign();
    law["model"]["law"]["effects"] = json!({"cohesion_sjkr": {"energy_density": -5.0}});
    assert_refused(
        submit(&c, law).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.law.effects.cohesion_sjkr.energy_density"],
    );
}

#[tokio::test]
async fn observables_and_stages_a_run_cannot_give_are_refused_naming_the_field() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    let cases: [(&str, Value, &[&str]); 4] = [
        (
            "observable",
            json!({"stages": ["uniaxial"]}),
            &["model.observable.stages[0]", "uniaxial"],
        ),
        (
            "observable",
            json!({"stages": ["isotropic"], "x": "axial_strain", "y": "sigma_zz_pa"}),
            &["model.observable.x", "isotropic"],
        ),
        (
            "observable",
            json!({"stages": ["oedometric"], "x": "delta0"}),
            &["model.observable.x", "delta0"],
        ),
        ("timeout_s", json!(0), &["model.timeout_s"]),
    ];
    for (key, value, needles) in cases {
        let mut spec = spheres_campaign();
        spec["model"][key] = value;
        assert_refused(
            submit(&c, spec).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            needles,
        );
    }
    let mut fast = spheres_campaign();
    fast["model"]["protocol"]["stages"][1]["axes"][2] = json!({"strain_per_step": -0.02});
    assert_refused(
        submit(&c, fast).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.protocol", "stages[1].axes[2]"],
    );
    let mut axial = spheres_campaign();
    axial["model"]["observable"] =
        json!({"stages": ["oedometric"], "x": "axial_strain", "y": "sigma_zz_pa"});
    submit_ok(&c, axial).await;
}

#[tokio::test]
async fn a_stage_whose_threshold_cannot_be_reached_in_its_step_limit_is_refused() {
    let (_dir, c) = open_temp(&ManualClock::new(0.0)).await;
    // 100 steps of 1e-5 isotropic strain shrink the box by 0.1 %: the gas
    // (at rest, φ = 0.3) gets no contact, so its stress stays zero.
    let mut short = spheres_campaign();
    short["model"]["protocol"]["stages"][0]["max_steps"] = json!(100);
    assert_refused(
        submit(&c, short).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.protocol", "stages[0].max_steps", "touch"],
    );
    // An extension asked to raise σ_zz.
    let mut backwards = spheres_campaign();
    backwards["model"]["protocol"]["stages"][1]["axes"][2] = json!({"strain_per_step": 1e-5});
    assert_refused(
        submit(&c, backwards).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.protocol", "stages[1].until[0]", "extension"],
    );
    // A constant-velocity compression past zero length.
    let mut through = spheres_campaign();
    through["model"]["protocol"]["stages"][1]["axes"][2] =
        json!({"engineering_strain_per_step": -1e-4});
    through["model"]["protocol"]["stages"][1]["max_steps"] = json!(20000);
    assert_refused(
        submit(&c, through).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.protocol", "stages[1].max_steps", "zero length"],
    );
}
