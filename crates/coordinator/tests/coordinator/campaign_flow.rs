//! Campaigns end to end through the router: the filter loop, failures,
//! expired leases, refused stale and duplicate results, cancel/resume, restart.

use crate::common;

use axum::http::StatusCode;
use common::*;
use serde_json::{Value, json};
use smectite_calib::{FilterSettings, Next, Parameter, SimCurve, Target};
use std::collections::BTreeMap;

async fn status(c: &smectite_coordinator::Coordinator, id: i64) -> Value {
    let (s, v) = get(c, &format!("/api/v1/campaigns/{id}")).await;
    assert_eq!(s, StatusCode::OK, "{v}");
    v
}

#[tokio::test]
async fn a_campaign_runs_to_its_end_and_its_posterior_replays_from_the_filter() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    // A known noise, so that the posterior carries the evidence.
    let mut spec = campaign(8, 3, 2);
    spec["filter"]["relative_noise"] = json!(0.02);
    let id = submit_ok(&c, spec).await;
    let w = register(&c).await;

    // (iteration, index) -> the curve posted, or None for the job made to fail.
    let mut posted: BTreeMap<(i64, i64), Option<SimCurve>> = BTreeMap::new();
    let mut proposals: BTreeMap<(i64, i64), Value> = BTreeMap::new();
    for _round in 0..20 {
        if status(&c, id).await["status"] != "running" {
            break;
        }
        for job in lease(&c, &w, 100).await {
            let key = (
                job["iteration"].as_i64().unwrap(),
                job["index"].as_i64().unwrap(),
            );
            proposals.insert(key, job["parameters"].clone());
            if key == (0, 1) {
                let uri = format!("/api/v1/jobs/{}/failure", job["job_id"]);
                let body =
                    json!({"worker_id": w.id, "attempt": job["attempt"], "error": "diverged"});
                let (s, v) = post_as_worker(&c, &w, &uri, body).await;
                assert_eq!(s, StatusCode::OK);
                // max_attempts = 2: the first failure retries, the second does not.
                assert_eq!(v["will_retry"], json!(job["attempt"] == 1), "{v}");
                posted.insert(key, None);
                continue;
            }
            let curve = simulate(&job);
            let (s, v) = post_result(&c, &w, &job, curve.clone()).await;
            assert_eq!((s, &v["status"]), (StatusCode::OK, &json!("accepted")));
            let (_, v) = post_result(&c, &w, &job, curve.clone()).await;
            assert_eq!(v["status"], "duplicate", "the same (job, attempt) twice");
            let sim: SimCurve = serde_json::from_value(curve).unwrap();
            posted.insert(key, Some(sim));
        }
        c.schedule_once().await.unwrap();
        clock.advance(1.0);
    }
    let end = status(&c, id).await;
    assert!(
        end["status"] == "finished" || end["status"] == "converged",
        "{end}"
    );
    let jobs = &end["jobs_total"];
    assert_eq!(jobs["failed"], 1);
    assert_eq!(jobs["done"].as_i64().unwrap() + 1, posted.len() as i64);

    // Replay: the filter called directly on the same results.
    let (x, y) = synthetic_target();
    let params = [
        Parameter::linear("k1", 100.0, 5000.0),
        Parameter::linear("mu", 0.0, 1.0),
    ];
    let settings = FilterSettings {
        samples_per_iteration: 8,
        max_iterations: 3,
        seed: 11,
        sigma_rule: smectite_calib::SigmaRule::Fixed { sigma: 0.02 * 0.02 },
        ..FilterSettings::default()
    };
    let (mut state, mut next) =
        smectite_calib::start(&params, &settings, &Target { x, y, y_err: None }).unwrap();
    let iterations = end["iteration"].as_i64().unwrap() + 1;
    let mut replayed = None;
    for it in 0..iterations {
        for (i, p) in next.iter().enumerate() {
            let job = &proposals[&(it, i as i64)];
            assert_eq!(
                (job["k1"].as_f64().unwrap(), job["mu"].as_f64().unwrap()),
                (p[0], p[1]),
                "iteration {it} job {i}"
            );
        }
        let results: Vec<Option<SimCurve>> = (0..next.len())
            .map(|i| posted[&(it, i as i64)].clone())
            .collect();
        let outcome = smectite_calib::next_iteration(&state, &results).unwrap();
        replayed = Some(outcome.posterior.clone());
        state = outcome.state;
        next = match outcome.next {
            Next::Proposals(p) => p,
            Next::Stop(_) => vec![],
        };
    }
    assert!(next.is_empty(), "the replay stops where the campaign did");
    let replayed = replayed.unwrap();
    let (s, post) = get(&c, &format!("/api/v1/campaigns/{id}/posterior")).await;
    assert_eq!(s, StatusCode::OK);
    // Stored states round-trip through JSON exactly (shortest round-trip
    // formatting of f64), so the numbers are bit-identical, not just close.
    let mean: Vec<f64> = serde_json::from_value(post["mean"].clone()).unwrap();
    let cov: Vec<Vec<f64>> = serde_json::from_value(post["covariance"].clone()).unwrap();
    assert_eq!(mean, replayed.mean);
    assert_eq!(cov, replayed.covariance);
    assert_eq!(post["ess"].as_f64().unwrap(), replayed.ess);
    // The evidence and the ESS flag travel from the stored posterior to the API.
    let log_z = replayed
        .log_evidence
        .expect("a fixed σ defines the evidence");
    assert_eq!(post["log_evidence"].as_f64(), Some(log_z));
    assert_eq!(post["log_evidence_se"].as_f64(), replayed.log_evidence_se);
    assert_eq!(post["low_ess"].as_bool(), Some(replayed.low_ess));
    assert_eq!(post["min_ess"].as_f64(), Some(replayed.min_ess));

    // Samples carry the weights; the failed one weighs nothing.
    let (_, samples) = get(&c, &format!("/api/v1/campaigns/{id}/iterations/0/samples")).await;
    let samples = samples.as_array().unwrap();
    assert_eq!(samples.len(), 8);
    assert_eq!(samples[1]["state"], "failed");
    assert_eq!(samples[1]["last_error"], "diverged");
    assert_eq!(samples[1]["weight"], 0.0);
    assert!(samples.iter().all(|s| s["weight"].is_number()));

    // One accepted result per done job, and the curve reads back as CSV.
    let (_, metrics) = call(&c, "GET", "/metrics", None, None).await;
    let metrics = metrics.as_str().unwrap().to_string();
    assert!(
        metrics.contains(&format!("smectite_results_total {}\n", jobs["done"])),
        "{metrics}"
    );
    let job0 = samples[0]["job_id"].as_i64().unwrap();
    let (s, csv) = get(&c, &format!("/api/v1/jobs/{job0}/curve?format=csv")).await;
    assert_eq!(s, StatusCode::OK);
    let csv = csv.as_str().unwrap().to_string();
    assert!(csv.starts_with("x,y\n500000,"), "{csv}");
    assert_eq!(
        csv.lines().count(),
        21,
        "a header and the 20 target stresses"
    );
}

#[tokio::test]
async fn an_expired_lease_is_requeued_as_an_infrastructure_retry_and_its_late_result_is_refused() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    let id = submit_ok(&c, campaign(2, 1, 1)).await;
    let (a, b) = (register(&c).await, register(&c).await);
    let first = lease(&c, &a, 1).await.remove(0);
    let hb = |w: &Registered, job: &Value| {
        let uri = format!("/api/v1/jobs/{}/heartbeat", job["job_id"]);
        let body = json!({"worker_id": w.id, "attempt": job["attempt"]});
        let (c, w) = (c.clone(), w.clone());
        async move { post_as_worker(&c, &w, &uri, body).await }
    };
    clock.advance(20.0);
    let (s, v) = hb(&a, &first).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(
        v["lease_expires_at"], 1050.0,
        "renewed to now + lease_seconds"
    );
    clock.advance(31.0);
    c.schedule_once().await.unwrap();
    let (s, _) = hb(&a, &first).await;
    assert_eq!(s, StatusCode::CONFLICT, "the expired lease is gone");
    let jobs = lease(&c, &b, 5).await;
    assert_eq!(jobs.len(), 2);
    let second = jobs
        .iter()
        .find(|j| j["job_id"] == first["job_id"])
        .unwrap();
    assert_eq!(second["attempt"], 2);
    let (_, samples) = get(&c, &format!("/api/v1/campaigns/{id}/iterations/0/samples")).await;
    let s0 = samples
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["job_id"] == first["job_id"])
        .unwrap();
    assert_eq!(
        (s0["lease_expiries"].clone(), s0["failures"].clone()),
        (json!(1), json!(0))
    );

    // max_attempts = 1, but an expiry is not a simulation failure: the job ran again.
    let (s, v) = post_result(&c, &a, &first, simulate(&first)).await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    let (_, v) = post_result(&c, &b, second, simulate(second)).await;
    assert_eq!(v["status"], "accepted");
    let (s, v) = post_result(&c, &a, &first, simulate(&first)).await;
    assert_eq!(
        s,
        StatusCode::CONFLICT,
        "a late result never replaces the accepted one: {v}"
    );
    let (_, m) = call(&c, "GET", "/metrics", None, None).await;
    let m = m.as_str().unwrap();
    assert!(
        m.contains("smectite_leases_expired_total 1\n"),
        "only a's one lease expired: {m}"
    );
    assert!(
        m.contains("smectite_stale_results_total 2\n"),
        "each refused post is counted: {m}"
    );
    assert!(m.contains("smectite_results_total 1\n"), "{m}");
}

#[tokio::test]
async fn cancel_stops_the_queue_and_resume_restarts_it() {
    let clock = ManualClock::new(1000.0);
    let (_dir, c) = open_temp(&clock).await;
    let id = submit_ok(&c, campaign(3, 1, 1)).await;
    let w = register(&c).await;
    let held = lease(&c, &w, 1).await.remove(0);
    let (s, v) = post_as_user(&c, &format!("/api/v1/campaigns/{id}/cancel"), None).await;
    assert_eq!((s, &v["status"]), (StatusCode::OK, &json!("cancelled")));
    assert_eq!(v["jobs"]["leased"], 0, "leases return to the queue");
    assert!(
        lease(&c, &w, 10).await.is_empty(),
        "a cancelled campaign hands out nothing"
    );
    let (s, r) = post_result(&c, &w, &held, simulate(&held)).await;
    assert_eq!(s, StatusCode::CONFLICT, "{r}");
    let (s, _) = post_as_user(&c, &format!("/api/v1/campaigns/{id}/cancel"), None).await;
    assert_eq!(s, StatusCode::CONFLICT);
    let (s, v) = post_as_user(&c, &format!("/api/v1/campaigns/{id}/resume"), None).await;
    assert_eq!((s, &v["status"]), (StatusCode::OK, &json!("running")));
    assert_eq!(lease(&c, &w, 10).await.len(), 3);
}

#[tokio::test]
async fn a_restarted_coordinator_carries_on_with_nothing_lost_or_duplicated() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("c.sqlite");
    let clock = ManualClock::new(1000.0);
    let c = open(&db, &clock).await;
    let id = submit_ok(&c, campaign(4, 2, 1)).await;
    let w = register(&c).await;
    let jobs = lease(&c, &w, 10).await;
    for job in &jobs[..2] {
        post_result(&c, &w, job, simulate(job)).await;
    }
    c.close().await;
    drop(c);

    let c = open(&db, &clock).await;
    // The worker's leases survived the restart.
    for job in &jobs[2..] {
        let (_, v) = post_result(&c, &w, job, simulate(job)).await;
        assert_eq!(v["status"], "accepted");
    }
    for job in &jobs[..2] {
        let (_, v) = post_result(&c, &w, job, simulate(job)).await;
        assert_eq!(
            v["status"], "duplicate",
            "a retry after the restart is harmless"
        );
    }
    assert_eq!(c.schedule_once().await.unwrap(), 1);
    assert_eq!(status(&c, id).await["iteration"], 1);
    for job in lease(&c, &w, 10).await {
        post_result(&c, &w, &job, simulate(&job)).await;
    }
    c.schedule_once().await.unwrap();
    let end = status(&c, id).await;
    assert_ne!(end["status"], "running", "{end}");
    assert_eq!(
        end["jobs_total"],
        json!({"queued": 0, "leased": 0, "done": 8, "failed": 0})
    );
    let (_, its) = get(&c, &format!("/api/v1/campaigns/{id}/iterations")).await;
    let its = its.as_array().unwrap();
    assert_eq!(its.len(), 2);
    assert!(its.iter().all(|it| it["posterior"].is_object()));
    let (_, m) = call(&c, "GET", "/metrics", None, None).await;
    assert!(m.as_str().unwrap().contains("smectite_results_total 8\n"));

    // A stopped campaign extends from its stored posterior; a running one does not.
    let uri = format!("/api/v1/campaigns/{id}/extend");
    let (s, v) = post_as_user(&c, &uri, Some(json!({"iterations": 1}))).await;
    assert_eq!(s, StatusCode::OK, "{v}");
    assert_eq!(
        (&v["status"], &v["iteration"], &v["jobs"]["queued"]),
        (&json!("running"), &json!(2), &json!(4))
    );
    let (s, _) = post_as_user(&c, &uri, Some(json!({"iterations": 1}))).await;
    assert_eq!(s, StatusCode::CONFLICT);
}
