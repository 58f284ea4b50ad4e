//! Lease throughput of the coordinator's queue, through the router in
//! process (no sockets): `WORKERS` simulated workers register, then lease one
//! job at a time and post a result at once (each request carrying the
//! worker's secret), until `JOBS` jobs are done.
//!
//! A job counts as completed only when its result post is answered
//! `accepted`; a refused lease or result is counted and retried, never
//! silently dropped. The run fails if any job was leased twice, or if the
//! completed count is not `JOBS`.
//!
//! `cargo run --release -p smectite-coordinator --example lease_throughput [JOBS] [WORKERS]`

use axum::Router;
use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use smectite_coordinator::{Coordinator, ServeConfig};
use std::collections::HashMap;
use std::time::{Duration, Instant};
use tower::ServiceExt;

/// Consecutive refusals of one request before the run is declared broken.
const MAX_TRIES: usize = 100;

async fn call(
    app: &Router,
    uri: &str,
    token: &str,
    secret: Option<&str>,
    body: &Value,
) -> (StatusCode, Value) {
    let mut req = Request::post(uri)
        .header(header::AUTHORIZATION, format!("Bearer {token}"))
        .header(header::CONTENT_TYPE, "application/json");
    if let Some(secret) = secret {
        req = req.header(smectite_api::WORKER_SECRET_HEADER, secret);
    }
    let req = req.body(Body::from(body.to_string())).unwrap();
    let resp = app.clone().oneshot(req).await.unwrap();
    let status = resp.status();
    let bytes = resp.into_body().collect().await.unwrap().to_bytes();
    (
        status,
        serde_json::from_slice(&bytes).unwrap_or(Value::Null),
    )
}

/// POSTs until the answer is 200, counting refusals in `refused`; panics
/// after [`MAX_TRIES`] in a row, naming the last answer.
async fn call_ok(
    app: &Router,
    uri: &str,
    token: &str,
    secret: Option<&str>,
    body: &Value,
    refused: &mut usize,
) -> Value {
    for _ in 0..MAX_TRIES {
        let (status, reply) = call(app, uri, token, secret, body).await;
        if status == StatusCode::OK || status == StatusCode::CREATED {
            return reply;
        }
        *refused += 1;
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    panic!("{uri}: refused {MAX_TRIES} times in a row");
}

/// What one simulated worker saw.
#[derive(Default)]
struct Tally {
    /// Result posts answered `accepted`.
    completed: usize,
    /// Leases and result posts answered with an error status (then retried).
    refused: usize,
    /// Result posts answered `duplicate` or `stale`.
    not_accepted: usize,
    /// Every job id this worker was leased.
    leased: Vec<i64>,
}

#[tokio::main]
async fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("JOBS and WORKERS are counts"))
        .collect();
    let jobs = args.first().copied().unwrap_or(5000);
    let workers = args.get(1).copied().unwrap_or(100);
    let dir = tempfile::tempdir().unwrap();
    let mut config = ServeConfig::new(dir.path().join("bench.sqlite"));
    config.user_token = Some("u".into());
    config.worker_token = Some("w".into());
    let c = Coordinator::open(&config).await.unwrap();
    // Built once, as `serve` does: building it assembles the OpenAPI document.
    let app = c.router();
    let campaign = json!({
        "name": "bench", "model": {"kind": "command", "program": "true", "x_column": "x", "y_column": "y"},
        "parameters": [{"name": "a", "lo": 0.0, "hi": 1.0}],
        "target": {"x": [1.0, 2.0], "y": [1.0, 2.0]},
        "filter": {"samples_per_iteration": jobs, "max_iterations": 1}, "seed": 1
    });
    let (status, created) = call(&app, "/api/v1/campaigns", "u", None, &campaign).await;
    assert!(created["id"].is_number(), "{status}: {created}");
    let start = Instant::now();
    let mut tasks = Vec::new();
    for i in 0..workers {
        let c = app.clone();
        tasks.push(tokio::spawn(async move {
            let mut t = Tally::default();
            let body = json!({"name": format!("w{i}"), "host": "h", "slots": 1});
            let reg = call_ok(&c, "/api/v1/workers", "w", None, &body, &mut t.refused).await;
            let w = reg["worker_id"].as_i64().unwrap();
            let secret = reg["worker_secret"].as_str().map(str::to_string);
            let secret = secret.as_deref();
            loop {
                let body = json!({"worker_id": w, "max_jobs": 1});
                let r = call_ok(&c, "/api/v1/leases", "w", secret, &body, &mut t.refused).await;
                let Some(job) = r["jobs"].as_array().and_then(|j| j.first().cloned()) else {
                    return t;
                };
                t.leased.push(job["job_id"].as_i64().unwrap());
                let body = json!({"worker_id": w, "attempt": job["attempt"], "curve": {"x": [1.0, 2.0], "y": [1.0, 2.0]},
                                  "diagnostics": {"wall_time_s": 0.0}});
                let uri = format!("/api/v1/jobs/{}/result", job["job_id"]);
                let reply = call_ok(&c, &uri, "w", secret, &body, &mut t.refused).await;
                if reply["status"] == "accepted" {
                    t.completed += 1;
                } else {
                    t.not_accepted += 1;
                }
            }
        }));
    }
    let mut total = Tally::default();
    for task in tasks {
        let t = task.await.unwrap();
        total.completed += t.completed;
        total.refused += t.refused;
        total.not_accepted += t.not_accepted;
        total.leased.extend(t.leased);
    }
    let secs = start.elapsed().as_secs_f64();
    let mut leases_per_job: HashMap<i64, usize> = HashMap::new();
    for id in &total.leased {
        *leases_per_job.entry(*id).or_default() += 1;
    }
    let leased_twice = leases_per_job.values().filter(|&&n| n > 1).count();
    println!(
        "{} jobs completed (result accepted) by {workers} workers in {secs:.2} s: {:.0} lease+result cycles per second",
        total.completed,
        total.completed as f64 / secs
    );
    println!(
        "{} leases of {} distinct jobs; {leased_twice} job(s) leased twice; {} refused request(s) retried; {} result(s) not accepted",
        total.leased.len(),
        leases_per_job.len(),
        total.refused,
        total.not_accepted
    );
    assert_eq!(leased_twice, 0, "a job was leased twice");
    assert_eq!(total.completed, jobs, "every job completed exactly once");
}
