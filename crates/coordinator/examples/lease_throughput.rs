//! Lease throughput of the coordinator's queue, through the router in
//! process (no sockets): `WORKERS` simulated workers register, then lease one
//! job at a time and post a result at once (each request carrying the
//! worker's secret), until `JOBS` jobs are done.
//!
//! `cargo run --release -p smectite-coordinator --example lease_throughput [JOBS] [WORKERS]`

use axum::Router;
use axum::body::Body;
use axum::http::{Request, header};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use smectite_coordinator::{Coordinator, ServeConfig};
use std::time::Instant;
use tower::ServiceExt;

async fn call(app: &Router, uri: &str, token: &str, secret: Option<&str>, body: Value) -> Value {
    let mut req = Request::post(uri)
        .header(header::AUTHORIZATION, format!("Bearer {token}"))
        .header(header::CONTENT_TYPE, "application/json");
    if let Some(secret) = secret {
        req = req.header(smectite_api::WORKER_SECRET_HEADER, secret);
    }
    let req = req.body(Body::from(body.to_string())).unwrap();
    let resp = app.clone().oneshot(req).await.unwrap();
    serde_json::from_slice(&resp.into_body().collect().await.unwrap().to_bytes()).unwrap()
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
    let created = call(&app, "/api/v1/campaigns", "u", None, campaign).await;
    assert!(created["id"].is_number(), "{created}");
    let start = Instant::now();
    let mut tasks = Vec::new();
    for i in 0..workers {
        let c = app.clone();
        tasks.push(tokio::spawn(async move {
            let reg = call(&c, "/api/v1/workers", "w", None, json!({"name": format!("w{i}"), "host": "h", "slots": 1})).await;
            let w = reg["worker_id"].as_i64().unwrap();
            let secret = reg["worker_secret"].as_str().map(str::to_string);
            let secret = secret.as_deref();
            let mut completed = 0usize;
            loop {
                let r = call(&c, "/api/v1/leases", "w", secret, json!({"worker_id": w, "max_jobs": 1})).await;
                let jobs = r["jobs"].as_array().unwrap_or_else(|| panic!("worker {w}: lease refused: {r}"));
                let Some(job) = jobs.first() else {
                    return completed;
                };
                let body = json!({"worker_id": w, "attempt": job["attempt"], "curve": {"x": [1.0, 2.0], "y": [1.0, 2.0]},
                                  "diagnostics": {"wall_time_s": 0.0}});
                let posted = call(&c, &format!("/api/v1/jobs/{}/result", job["job_id"]), "w", secret, body).await;
                // Only an accepted result completes a job.
                assert_eq!(posted["status"], "accepted", "worker {w}: result refused: {posted}");
                completed += 1;
            }
        }));
    }
    let mut total = 0;
    for t in tasks {
        total += t.await.unwrap();
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{total} jobs leased and completed (result accepted) by {workers} workers in {secs:.2} s: {:.0} lease+result cycles per second",
        total as f64 / secs
    );
}
