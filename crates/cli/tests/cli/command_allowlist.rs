//! The `command` kind is opt-in per worker (issue 19): real `smectite serve`
//! and `smectite worker` processes on 127.0.0.1. A user-token campaign cannot
//! make a worker run a program it was not started with, and nothing a program
//! prints carries the worker's token back to the API.

use crate::support;

use std::path::Path;
use std::time::Duration;

use serde_json::{Value, json};
use support::*;

/// Every answer a user-token holder can read about campaign `id`, as text.
fn everything_readable(api: &Api, id: i64) -> String {
    let mut paths = vec![
        "/api/v1/campaigns".to_string(),
        format!("/api/v1/campaigns/{id}"),
        format!("/api/v1/campaigns/{id}/iterations"),
        format!("/api/v1/campaigns/{id}/iterations/0/samples"),
        format!("/api/v1/campaigns/{id}/posterior"),
        "/metrics".to_string(),
    ];
    for s in api.samples(id, 0) {
        paths.push(format!("/api/v1/jobs/{}/curve", s["job_id"]));
    }
    paths
        .iter()
        .map(|p| {
            let (status, body) = api.get_raw(p).expect("GET");
            format!("GET {p}: {status} {body}\n")
        })
        .collect()
}

/// What the program prints before its own environment.
const OWN_ENV: &str = "--- own environment:";

/// The classic attack of the issue: `sh -c` that dumps the environment to
/// stderr and exits 1; here it also prints the worker's (its parent's)
/// environment from /proc, and leaves a marker file if it ever runs.
fn env_dumping_campaign(marker: &Path) -> Value {
    let script = format!(
        "touch {}; tr '\\0' '\\n' < /proc/$PPID/environ >&2; echo '{OWN_ENV}' >&2; env >&2; exit 1",
        marker.display()
    );
    json!({
        "name": "leak",
        "model": {"kind": "command", "program": "/bin/sh", "args": ["-c", script],
                  "timeout_s": 20, "x_column": "x", "y_column": "y"},
        "parameters": [{"name": "k", "lo": 0.0, "hi": 1.0}],
        "target": {"x": [1.0, 2.0], "y": [1.0, 2.0]},
        "filter": {"samples_per_iteration": 4, "max_iterations": 1},
        "seed": 3,
        "max_attempts": 3,
        "lease_seconds": 30.0
    })
}

#[test]
fn a_command_on_a_worker_without_the_allowlist_fails_as_not_allowed_and_nothing_runs() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    let marker = dir.path().join("the-program-ran");
    let id = api.submit(&env_dumping_campaign(&marker));
    // One slot: the refusal is posted before the worker asks for more.
    let one_slot = WorkerOpts {
        slots: 1,
        ..WorkerOpts::default()
    };
    let mut worker = Worker::start(&server.url(), dir.path(), "plain", &one_slot);

    let campaign = wait_finished(&api, id, Duration::from_secs(30));
    assert_eq!(campaign["status"], "failed", "{campaign}");
    let stop = campaign["stop_reason"].as_str().unwrap_or_default();
    assert!(stop.contains("not allowed on this worker"), "{stop}");
    let samples = api.samples(id, 0);
    let refused: Vec<&Value> = samples.iter().filter(|s| s["state"] == "failed").collect();
    assert_eq!(
        refused.len(),
        1,
        "one refusal stops the campaign: {samples:?}"
    );
    let error = refused[0]["last_error"].as_str().unwrap();
    assert!(
        error.contains("not allowed on this worker") && error.contains("/bin/sh"),
        "{error}"
    );
    assert_eq!(
        (
            refused[0]["attempts"].as_u64(),
            refused[0]["failures"].as_u64()
        ),
        (Some(1), Some(0)),
        "no retry, and a refusal is not a simulation failure: {}",
        refused[0]
    );
    assert!(
        samples
            .iter()
            .all(|s| s["state"] == "failed" || s["state"] == "queued"),
        "no other job was handed out: {samples:?}"
    );
    assert!(!marker.exists(), "the program never ran");

    let answers = everything_readable(&api, id);
    for secret in [WORKER_TOKEN, USER_TOKEN] {
        assert!(!answers.contains(secret), "a token in:\n{answers}");
    }
    let summary = worker.terminate(Duration::from_secs(20));
    assert_eq!(summary["failed"].as_u64(), Some(1), "{summary}");
}

#[test]
fn an_allowed_program_that_prints_the_workers_environment_reports_no_secret() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    let marker = dir.path().join("the-program-ran");
    let spec = env_dumping_campaign(&marker);
    let id = api.submit(&spec);
    let mut worker = Worker::start(
        &server.url(),
        dir.path(),
        "allowing",
        &WorkerOpts::allowing(&spec),
    );

    let campaign = wait_finished(&api, id, Duration::from_secs(60));
    assert!(marker.exists(), "the allowed program ran");
    let samples = api.samples(id, 0);
    assert!(
        samples.iter().all(|s| s["state"] == "failed"),
        "{samples:?}"
    );
    for s in &samples {
        assert_eq!(s["failures"].as_u64(), Some(3), "retried as usual: {s}");
        let error = s["last_error"].as_str().unwrap();
        assert!(error.len() <= 4096, "capped: {} bytes", error.len());
        // The program got its job variables, and none of the worker's own
        // (the harness starts workers with RUST_LOG and the token set).
        let (_, own) = error
            .split_once(OWN_ENV)
            .unwrap_or_else(|| panic!("the end of stderr is kept: {error}"));
        assert!(own.contains("SMECTITE_SEED="), "{own}");
        for inherited in ["SMECTITE_WORKER_TOKEN", "RUST_LOG="] {
            assert!(!own.contains(inherited), "{inherited} in {own}");
        }
    }
    let answers = everything_readable(&api, id);
    for secret in [WORKER_TOKEN, USER_TOKEN] {
        assert!(!answers.contains(secret), "a token in:\n{answers}");
    }
    assert_ne!(campaign["status"], "running");
    worker.terminate(Duration::from_secs(20));
}
