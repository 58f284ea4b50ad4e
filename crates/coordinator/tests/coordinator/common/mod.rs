//! In-process harness: a coordinator on a temporary database, a hand-driven
//! clock, and one-shot requests through the router.

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use smectite_coordinator::{Clock, Coordinator, ServeConfig};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use tower::ServiceExt;

pub const USER: &str = "user-token-for-tests";
pub const WORKER: &str = "worker-token-for-tests";

/// A clock that only moves when told to.
#[derive(Clone)]
pub struct ManualClock(Arc<AtomicU64>);

impl ManualClock {
    pub fn new(t: f64) -> Self {
        Self(Arc::new(AtomicU64::new(t.to_bits())))
    }
    pub fn advance(&self, dt: f64) {
        let t = f64::from_bits(self.0.load(Ordering::SeqCst)) + dt;
        self.0.store(t.to_bits(), Ordering::SeqCst);
    }
    pub fn clock(&self) -> Clock {
        let inner = self.0.clone();
        Clock::from_fn(move || f64::from_bits(inner.load(Ordering::SeqCst)))
    }
}

pub fn config(db: &std::path::Path) -> ServeConfig {
    let mut c = ServeConfig::new(db);
    c.user_token = Some(USER.into());
    c.worker_token = Some(WORKER.into());
    c.body_limit_bytes = 64 * 1024;
    c
}

pub async fn open(db: &std::path::Path, clock: &ManualClock) -> Coordinator {
    Coordinator::open_with_clock(&config(db), clock.clock())
        .await
        .unwrap()
}

/// A coordinator on a fresh temporary database, which lives as long as the
/// returned directory.
pub async fn open_temp(clock: &ManualClock) -> (tempfile::TempDir, Coordinator) {
    let dir = tempfile::tempdir().unwrap();
    let c = open(&dir.path().join("c.sqlite"), clock).await;
    (dir, c)
}

/// Sends one request; returns the status and the body (JSON, or a string).
pub async fn call(
    c: &Coordinator,
    method: &str,
    uri: &str,
    token: Option<&str>,
    body: Option<Value>,
) -> (StatusCode, Value) {
    let raw = body.map(|b| b.to_string());
    call_raw(c, method, uri, token, raw).await
}

pub async fn call_raw(
    c: &Coordinator,
    method: &str,
    uri: &str,
    token: Option<&str>,
    body: Option<String>,
) -> (StatusCode, Value) {
    send(c, method, uri, token, None, body).await
}

/// Sends one request, with a worker secret header when `secret` is given.
pub async fn send(
    c: &Coordinator,
    method: &str,
    uri: &str,
    token: Option<&str>,
    secret: Option<&str>,
    body: Option<String>,
) -> (StatusCode, Value) {
    let mut req = Request::builder().method(method).uri(uri);
    if let Some(t) = token {
        req = req.header(header::AUTHORIZATION, format!("Bearer {t}"));
    }
    if let Some(secret) = secret {
        req = req.header(smectite_api::WORKER_SECRET_HEADER, secret);
    }
    let req = match body {
        Some(b) => req
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from(b)),
        None => req.body(Body::empty()),
    }
    .unwrap();
    let resp = c.router().oneshot(req).await.unwrap();
    let status = resp.status();
    let bytes = resp.into_body().collect().await.unwrap().to_bytes();
    let value = serde_json::from_slice(&bytes)
        .unwrap_or_else(|_| Value::String(String::from_utf8_lossy(&bytes).into()));
    (status, value)
}

/// A GET with the user token.
pub async fn get(c: &Coordinator, uri: &str) -> (StatusCode, Value) {
    call(c, "GET", uri, Some(USER), None).await
}

/// A POST with the user token.
pub async fn post_as_user(c: &Coordinator, uri: &str, body: Option<Value>) -> (StatusCode, Value) {
    call(c, "POST", uri, Some(USER), body).await
}

/// Submits a campaign with the user token.
pub async fn submit(c: &Coordinator, spec: Value) -> (StatusCode, Value) {
    post_as_user(c, "/api/v1/campaigns", Some(spec)).await
}

/// Submits a campaign that must be accepted; returns its id.
pub async fn submit_ok(c: &Coordinator, spec: Value) -> i64 {
    let (s, v) = submit(c, spec).await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    v["id"].as_i64().unwrap()
}

/// The `error` message of a refusal's body.
pub fn error_of(v: &Value) -> String {
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error field in {v}"))
        .to_string()
}

/// Asserts a response's status, a non-empty error message, and that the
/// message names every one of `needles`.
pub fn assert_refused((s, v): (StatusCode, Value), status: StatusCode, needles: &[&str]) {
    assert_eq!(s, status, "{v}");
    let message = error_of(&v);
    assert!(!message.is_empty(), "an empty error message in {v}");
    for needle in needles {
        assert!(message.contains(needle), "{needle:?} not in {v}");
    }
}

/// The synthetic benchmark's target at the true parameters (x in Pa).
pub fn synthetic_target() -> (Vec<f64>, Vec<f64>) {
    let kpa = smectite_calib::synthetic::target_stresses_kpa();
    let y = smectite_calib::synthetic::void_ratio_ordered(&kpa, &smectite_calib::synthetic::TRUTH);
    (kpa.iter().map(|s| s * 1000.0).collect(), y)
}

/// A synthetic campaign with k1 and mu free.
pub fn campaign(samples: usize, iterations: usize, max_attempts: u32) -> Value {
    let (x, y) = synthetic_target();
    json!({
        "name": "synthetic",
        "model": {"kind": "synthetic"},
        "parameters": [{"name": "k1", "lo": 100.0, "hi": 5000.0}, {"name": "mu", "lo": 0.0, "hi": 1.0}],
        "fixed": {"rk_c": 0.05, "rk_t": 0.4, "D_s": 4.0},
        "target": {"x": x, "y": y},
        "filter": {"samples_per_iteration": samples, "max_iterations": iterations},
        "seed": 11,
        "max_attempts": max_attempts,
        "lease_seconds": 30.0
    })
}

/// Runs the synthetic model on a leased job's parameters.
pub fn simulate(job: &Value) -> Value {
    let params: std::collections::BTreeMap<String, f64> =
        serde_json::from_value(job["parameters"].clone()).unwrap();
    let (x, _) = synthetic_target();
    let kpa: Vec<f64> = x.iter().map(|s| s / 1000.0).collect();
    let y = smectite_calib::synthetic::void_ratio(&kpa, &params).unwrap();
    json!({"x": x, "y": y})
}

/// A registered worker: its id and the secret its later requests carry.
#[derive(Debug, Clone)]
pub struct Registered {
    pub id: i64,
    pub secret: String,
}

pub async fn register(c: &Coordinator) -> Registered {
    let (s, v) = call(
        c,
        "POST",
        "/api/v1/workers",
        Some(WORKER),
        Some(json!({"name": "w", "host": "h", "slots": 4})),
    )
    .await;
    assert_eq!(s, StatusCode::CREATED, "{v}");
    Registered {
        id: v["worker_id"].as_i64().unwrap(),
        secret: v["worker_secret"].as_str().unwrap().to_string(),
    }
}

/// A POST to a worker endpoint with the worker token and `worker`'s secret.
pub async fn post_as_worker(
    c: &Coordinator,
    worker: &Registered,
    uri: &str,
    body: Value,
) -> (StatusCode, Value) {
    let body = Some(body.to_string());
    send(c, "POST", uri, Some(WORKER), Some(&worker.secret), body).await
}

pub async fn lease(c: &Coordinator, worker: &Registered, n: u32) -> Vec<Value> {
    let body = json!({"worker_id": worker.id, "max_jobs": n});
    let (s, v) = post_as_worker(c, worker, "/api/v1/leases", body).await;
    assert_eq!(s, StatusCode::OK, "{v}");
    v["jobs"].as_array().unwrap().clone()
}

/// The body of a result for `job` naming `worker_id`.
pub fn result_body(worker_id: i64, job: &Value, curve: Value) -> Value {
    json!({"worker_id": worker_id, "attempt": job["attempt"], "curve": curve,
           "diagnostics": {"wall_time_s": 0.01, "warnings": []}})
}

pub async fn post_result(
    c: &Coordinator,
    worker: &Registered,
    job: &Value,
    curve: Value,
) -> (StatusCode, Value) {
    let uri = format!("/api/v1/jobs/{}/result", job["job_id"]);
    let body = result_body(worker.id, job, curve);
    post_as_worker(c, worker, &uri, body).await
}
