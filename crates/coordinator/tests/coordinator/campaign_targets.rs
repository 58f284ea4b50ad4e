//! Several targets per campaign through the router: one job per target and
//! parameter set, each leased with its target's model and parameters, the
//! parameter set scored on the sum of its targets' misfits; and each bad
//! `targets` field refused naming it.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};
use smectite_calib::{FilterState, SimCurve, Target, misfit};

/// Two synthetic targets made at the truth with D_s 4 (`a`) and 1.5 (`b`):
/// one free parameter set, D_s scoped per target.
fn two_targets(samples: usize) -> Value {
    let (x, ya) = synthetic_target();
    let kpa: Vec<f64> = x.iter().map(|s| s / 1000.0).collect();
    let mut truth = smectite_calib::synthetic::TRUTH;
    truth[4] = 1.5;
    let yb = smectite_calib::synthetic::void_ratio_ordered(&kpa, &truth);
    let mut spec = campaign(samples, 1, 1);
    let fixed = spec["fixed"].as_object_mut().unwrap();
    fixed.remove("D_s");
    fixed.insert("D_s@a".into(), json!(4.0));
    fixed.insert("D_s@b".into(), json!(1.5));
    spec.as_object_mut().unwrap().remove("target");
    spec["targets"] = json!([
        {"name": "a", "x": x, "y": ya},
        {"name": "b", "x": x, "y": yb},
    ]);
    spec["filter"]["relative_noise"] = json!(0.01);
    spec
}

fn curve(v: &Value) -> SimCurve {
    serde_json::from_value(v.clone()).unwrap()
}

#[tokio::test]
async fn each_parameter_set_runs_once_per_target_and_scores_the_sum_of_their_misfits() {
    let (dir, c) = open_temp(&ManualClock::new(1000.0)).await;
    let spec = two_targets(4);
    let id = submit_ok(&c, spec.clone()).await;
    let w = register(&c).await;
    let jobs = lease(&c, &w, 100).await;
    assert_eq!(jobs.len(), 8, "4 parameter sets × 2 targets");
    let targets: Vec<Target> = spec["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| serde_json::from_value(json!({"x": t["x"], "y": t["y"]})).unwrap())
        .collect();
    let mut posted = Vec::new();
    for (i, job) in jobs.iter().enumerate() {
        assert_eq!(job["index"], json!(i), "target fastest");
        let (set, k) = (i / 2, i % 2);
        let pair = &jobs[2 * set + 1 - k];
        assert_eq!(job["seed"], pair["seed"], "one seed per parameter set");
        assert_eq!(job["parameters"]["k1"], pair["parameters"]["k1"]);
        assert_eq!(job["parameters"]["D_s"], json!([4.0, 1.5][k]));
        assert!(job["parameters"].get("D_s@a").is_none(), "scopes resolved");
        // Set 0 fits both targets (the truth of each); set 1 fits a only (b
        // gets a's curve); the others run the model.
        let y = match (set, k) {
            (0, _) | (1, 0) => targets[k].y.clone(),
            (1, 1) => targets[0].y.clone(),
            _ => curve(&simulate(job)).y,
        };
        let body = json!({"x": targets[k].x, "y": y});
        let (s, _) = post_result(&c, &w, job, body.clone()).await;
        assert_eq!(s, StatusCode::OK);
        posted.push(curve(&body));
    }
    c.schedule_once().await.unwrap();
    let (s, v) = get(&c, &format!("/api/v1/campaigns/{id}")).await;
    assert_eq!(
        (s, &v["status"]),
        (StatusCode::OK, &json!("finished")),
        "{v}"
    );

    let (_, samples) = get(&c, &format!("/api/v1/campaigns/{id}/iterations/0/samples")).await;
    let samples = samples.as_array().unwrap();
    assert_eq!(samples.len(), 8);
    for (i, s) in samples.iter().enumerate() {
        assert_eq!(s["target"], json!(["a", "b"][i % 2]));
        assert_eq!(s["weight"], samples[i - i % 2]["weight"], "a set's weight");
    }
    let weight = |set: usize| samples[2 * set]["weight"].as_f64().unwrap();
    // Good on both beats good on one only: the second target counts.
    assert!(weight(0) > weight(1), "{} vs {}", weight(0), weight(1));
    let b_miss = misfit(&targets[1], &posted[3]).unwrap();
    assert!(b_miss > 0.0);
    // The filter holds one sample per parameter set, scored on both targets.
    let state = final_state(&dir.path().join("c.sqlite"), id).await;
    assert_eq!(state.samples.len(), 4);
    for (set, sample) in state.samples.iter().enumerate() {
        let sum = misfit(&targets[0], &posted[2 * set]).unwrap()
            + misfit(&targets[1], &posted[2 * set + 1]).unwrap();
        let got = sample.misfit.unwrap();
        // The joint curve carries each residual through y + r·scale: ulps.
        assert!(
            (got - sum).abs() <= 1e-12 * sum.max(1e-12),
            "set {set}: {got} vs {sum}"
        );
    }
}

/// The final filter state, as stored.
async fn final_state(db: &std::path::Path, id: i64) -> FilterState {
    let store = smectite_store::Store::open(db).await.unwrap();
    let states = store.filter_states(id).await.unwrap();
    store.close().await;
    let last = states
        .last()
        .and_then(|s| s.2.clone())
        .expect("a final state");
    serde_json::from_str(&last).unwrap()
}

#[tokio::test]
async fn each_bad_targets_field_is_refused_naming_it() {
    let (_dir, c) = open_temp(&ManualClock::new(1000.0)).await;
    type Edit = fn(&mut Value);
    let edits: [(Edit, &[&str]); 9] = [
        (
            |s| s["target"] = json!({"x": [1.0], "y": [1.0]}),
            &["targets", "not both"],
        ),
        (
            |s| s["targets"][1]["name"] = json!("a"),
            &["targets[1].name", "twice"],
        ),
        (
            |s| s["targets"][0]["name"] = json!("a@b"),
            &["targets[0].name", "@"],
        ),
        (
            |s| {
                let x = s["targets"][1]["x"].as_array_mut().unwrap();
                x.reverse();
            },
            &["targets[1].x", "increasing"],
        ),
        (
            |s| s["targets"][1]["y"] = json!([1.0]),
            &["targets[1]", "equal lengths"],
        ),
        (
            |s| {
                let n = s["targets"][1]["y"].as_array().unwrap().len();
                s["targets"][1]["y_err"] = json!(vec![0.01; n]);
            },
            &["targets[1].y_err", "every target or for none"],
        ),
        (
            |s| s["fixed"]["D_s@c"] = json!(1.0),
            &["fixed.D_s@c", "a target of"],
        ),
        (
            |s| s["targets"][1]["model"] = json!({"kind": "command"}),
            &["targets[1].model", "kind"],
        ),
        (
            |s| {
                s["fixed"].as_object_mut().unwrap().remove("D_s@b");
            },
            &["targets[1] (\"b\")", "D_s"],
        ),
    ];
    for (edit, needles) in edits {
        let mut spec = two_targets(4);
        edit(&mut spec);
        assert_refused(
            submit(&c, spec).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            needles,
        );
    }
    let mut many = two_targets(4);
    many["targets"] = json!(vec![many["targets"][0].clone(); 17]);
    let (s, v) = submit(&c, many).await;
    assert!(
        s.is_client_error() && error_of(&v).contains("at most 16"),
        "{s} {v}"
    );
    submit_ok(&c, two_targets(4)).await;
}
