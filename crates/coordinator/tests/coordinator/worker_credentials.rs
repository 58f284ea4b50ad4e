//! Per-worker credentials and the `command` kind's gates, through the router:
//! a worker acts only on its own leases, a refused job fails its campaign at
//! once, and a coordinator can refuse the `command` kind outright.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};

/// The job's row among its iteration's samples.
async fn sample(c: &smectite_coordinator::Coordinator, id: i64, job: &Value) -> Value {
    let (_, samples) = get(c, &format!("/api/v1/campaigns/{id}/iterations/0/samples")).await;
    samples
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["job_id"] == job["job_id"])
        .unwrap()
        .clone()
}

#[tokio::test]
async fn a_forged_worker_id_cannot_touch_another_workers_lease() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    let id = submit_ok(&c, campaign(2, 1, 3)).await;
    let (victim, forger) = (register(&c).await, register(&c).await);
    assert_ne!(victim.secret, forger.secret);
    let job = lease(&c, &victim, 1).await.remove(0);
    let uri = |what: &str| format!("/api/v1/jobs/{}/{what}", job["job_id"]);
    let lease_ref = json!({"worker_id": victim.id, "attempt": job["attempt"]});
    let failure = json!({"worker_id": victim.id, "attempt": job["attempt"], "error": "forged"});

    // The forger's own secret with the victim's worker_id, on every endpoint.
    let forged = [
        (uri("heartbeat"), lease_ref.clone()),
        (uri("result"), result_body(victim.id, &job, simulate(&job))),
        (uri("failure"), failure.clone()),
        (uri("release"), lease_ref.clone()),
        (
            "/api/v1/leases".to_string(),
            json!({"worker_id": victim.id, "max_jobs": 1}),
        ),
    ];
    for (path, body) in &forged {
        let refused = post_as_worker(&c, &forger, path, body.clone()).await;
        assert_refused(refused, StatusCode::CONFLICT, &["is not this worker's"]);
    }
    // Its own worker_id with the victim's attempt: not the holder.
    let mine = result_body(forger.id, &job, simulate(&job));
    let refused = post_as_worker(&c, &forger, &uri("result"), mine).await;
    assert_refused(refused, StatusCode::CONFLICT, &["does not hold the lease"]);
    let mine = json!({"worker_id": forger.id, "attempt": job["attempt"]});
    let refused = post_as_worker(&c, &forger, &uri("release"), mine).await;
    assert_refused(refused, StatusCode::CONFLICT, &["does not hold the lease"]);
    // No secret at all: 401 naming the header.
    let body = Some(lease_ref.to_string());
    let bare = send(&c, "POST", &uri("heartbeat"), Some(WORKER), None, body).await;
    assert_refused(
        bare,
        StatusCode::UNAUTHORIZED,
        &["x-smectite-worker-secret"],
    );

    // Nothing was stored: the job is still the victim's, unfailed, with no curve.
    let s = sample(&c, id, &job).await;
    assert_eq!(
        (&s["state"], &s["failures"], &s["last_error"]),
        (&json!("leased"), &json!(0), &Value::Null),
        "{s}"
    );
    let (status, _) = get(&c, &uri("curve")).await;
    assert_eq!(status, StatusCode::NOT_FOUND, "no curve was stored");
    let (_, m) = call(&c, "GET", "/metrics", None, None).await;
    assert!(
        m.as_str().unwrap().contains("smectite_results_total 0\n"),
        "{m}"
    );
    // The victim still holds it and finishes it.
    let (status, v) = post_result(&c, &victim, &job, simulate(&job)).await;
    assert_eq!((status, &v["status"]), (StatusCode::OK, &json!("accepted")));
}

#[tokio::test]
async fn a_job_refused_as_not_allowed_fails_at_once_with_its_campaign() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    let id = submit_ok(&c, campaign(4, 1, 3)).await;
    let w = register(&c).await;
    let job = lease(&c, &w, 1).await.remove(0);
    let reason = "model.program \"/bin/sh\" is not allowed on this worker";
    let body = json!({"worker_id": w.id, "attempt": job["attempt"], "error": reason,
                      "kind": "not_allowed"});
    let uri = format!("/api/v1/jobs/{}/failure", job["job_id"]);
    let (s, v) = post_as_worker(&c, &w, &uri, body).await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(
        (&v["status"], &v["will_retry"]),
        (&json!("failed"), &json!(false)),
        "max_attempts = 3, yet no retry"
    );
    let campaign = get(&c, &format!("/api/v1/campaigns/{id}")).await.1;
    assert_eq!(campaign["status"], "failed", "{campaign}");
    let stop = campaign["stop_reason"].as_str().unwrap();
    assert!(stop.contains("not allowed on this worker"), "{stop}");
    assert!(
        lease(&c, &w, 10).await.is_empty(),
        "the other three jobs are not handed out to be refused again"
    );
    assert_eq!(sample(&c, id, &job).await["last_error"], reason);
}

#[tokio::test]
async fn a_coordinator_told_to_refuse_command_models_answers_422_naming_model_kind() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = config(&dir.path().join("c.sqlite"));
    config.refuse_command_models = true;
    let c = smectite_coordinator::Coordinator::open(&config)
        .await
        .unwrap();
    let mut spec = campaign(2, 1, 1);
    spec["model"] = json!({"kind": "command", "program": "/bin/sh", "args": ["-c", "true"],
                           "x_column": "x", "y_column": "y"});
    assert_refused(
        submit(&c, spec).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        &["model.kind", "command"],
    );
    assert_eq!(get(&c, "/api/v1/campaigns").await.1, json!([]));
    // Other kinds are still accepted.
    submit_ok(&c, campaign(2, 1, 1)).await;
}
