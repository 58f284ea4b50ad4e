//! The service end to end (issue 5): real `smectite serve` and `smectite
//! worker` processes on 127.0.0.1, a temporary database each.

use crate::support;

use std::time::Duration;

use serde_json::{Value, json};
use support::*;

/// A Prometheus sample's value from /metrics (no labels).
fn metric(api: &Api, name: &str) -> f64 {
    let (status, text) = api.get_raw("/metrics").expect("GET /metrics");
    assert_eq!(status, 200);
    text.lines()
        .find_map(|l| l.strip_prefix(name).and_then(|rest| rest.strip_prefix(' ')))
        .unwrap_or_else(|| panic!("metric {name} in:\n{text}"))
        .trim()
        .parse()
        .unwrap()
}

/// Every job of every iteration done exactly once: one accepted result per
/// job in the database, none failed.
fn assert_one_result_per_job(api: &Api, campaign: &Value, jobs: usize) {
    let total = &campaign["jobs_total"];
    assert_eq!(total["done"].as_u64(), Some(jobs as u64), "{campaign}");
    assert_eq!(total["failed"].as_u64(), Some(0), "{campaign}");
    assert_eq!(metric(api, "smectite_results_total"), jobs as f64);
}

#[test]
fn two_workers_run_a_campaign_whose_posterior_replays_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    let spec = synthetic_campaign(20, 3, 2024, 30.0);
    let id = api.submit(&spec);
    let mut workers = start_workers(&server, dir.path(), 2, &WorkerOpts::default());

    let campaign = wait_finished(&api, id, Duration::from_secs(120));
    assert!(
        matches!(campaign["status"].as_str(), Some("finished" | "converged")),
        "{campaign}"
    );
    let iterations = check_replay(&api, id, &spec);
    assert_one_result_per_job(&api, &campaign, 20 * iterations);

    // Both processes took part, and together they did every job once.
    let summaries: Vec<Value> = workers
        .iter_mut()
        .map(|w| w.terminate(Duration::from_secs(20)))
        .collect();
    let completed: u64 = summaries
        .iter()
        .map(|s| s["completed"].as_u64().unwrap())
        .sum();
    assert_eq!(completed, 20 * iterations as u64, "{summaries:?}");
    for s in &summaries {
        assert!(
            s["completed"].as_u64().unwrap() > 0,
            "each worker ran jobs: {s}"
        );
        assert_eq!(s["stop"], "shutdown");
    }
}

#[test]
fn a_worker_killed_mid_job_loses_its_lease_to_another() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    // 1.5 s runs under a 2 s lease: the heartbeat keeps a live worker's lease.
    let spec = line_campaign(dir.path(), 4, 1, 1.5, 2.0);
    let id = api.submit(&spec);
    let one_slot = WorkerOpts {
        slots: 1,
        ..WorkerOpts::allowing(&spec)
    };
    let victim = Worker::start(&server.url(), dir.path(), "victim", &one_slot);
    wait_leased(&api, id, 1, Duration::from_secs(20));
    victim.proc.signal(libc::SIGKILL);
    drop(victim);

    let rescue = WorkerOpts::allowing(&spec);
    let mut rescuer = Worker::start(&server.url(), dir.path(), "rescuer", &rescue);
    let campaign = wait_finished(&api, id, Duration::from_secs(60));
    assert_one_result_per_job(&api, &campaign, 4);
    let samples = api.samples(id, 0);
    let expired: Vec<&Value> = samples
        .iter()
        .filter(|s| s["lease_expiries"].as_u64() > Some(0))
        .collect();
    assert_eq!(
        expired.len(),
        1,
        "exactly the victim's job expired: {samples:?}"
    );
    assert_eq!(
        expired[0]["failures"].as_u64(),
        Some(0),
        "an expiry is not a simulation failure"
    );
    assert_eq!(expired[0]["state"], "done");
    let summary = rescuer.terminate(Duration::from_secs(20));
    assert_eq!(summary["completed"].as_u64(), Some(4), "{summary}");
    assert_eq!(metric(&api, "smectite_stale_results_total"), 0.0);
    assert_eq!(summary["stale"].as_u64(), Some(0), "{summary}");
}

#[test]
fn a_coordinator_killed_mid_iteration_restarts_and_the_campaign_completes() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let mut server = Server::start(dir.path(), port);
    let api = server.api();
    let spec = line_campaign(dir.path(), 10, 2, 0.3, 30.0);
    let id = api.submit(&spec);
    let mut workers = start_workers(&server, dir.path(), 2, &WorkerOpts::allowing(&spec));
    wait_for(
        "some results of iteration 0",
        Duration::from_secs(30),
        || {
            let c = api.campaign(id);
            let done = c["jobs_total"]["done"].as_u64().unwrap();
            (done >= 3).then_some(())
        },
    );
    server.proc.signal(libc::SIGKILL);
    assert!(server.proc.wait(Duration::from_secs(10)).is_some());
    drop(server);
    // Workers keep running (and retrying) while it is away.
    std::thread::sleep(Duration::from_secs(2));
    for w in &mut workers {
        assert!(
            w.proc.child.try_wait().unwrap().is_none(),
            "a worker died with the coordinator"
        );
    }

    let server = Server::start(dir.path(), port);
    let api = server.api();
    let campaign = wait_finished(&api, id, Duration::from_secs(90));
    let iterations = check_replay(&api, id, &spec);
    assert_one_result_per_job(&api, &campaign, 10 * iterations);
    let summaries: Vec<Value> = workers
        .iter_mut()
        .map(|w| w.terminate(Duration::from_secs(20)))
        .collect();
    assert_each_counter(&summaries, "unreported", 0, "no outcome was lost");
}

#[test]
fn sigterm_hands_running_leases_back_and_exits_zero() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    let spec = line_campaign(dir.path(), 2, 1, 30.0, 60.0);
    let id = api.submit(&spec);
    let mut worker = Worker::start(&server.url(), dir.path(), "w", &WorkerOpts::allowing(&spec));
    wait_leased(&api, id, 2, Duration::from_secs(20));
    let summary = worker.terminate(Duration::from_secs(20));
    assert_eq!(summary["released"].as_u64(), Some(2), "{summary}");
    let c = api.campaign(id);
    assert_eq!(
        c["jobs"]["queued"].as_u64(),
        Some(2),
        "released jobs are queued again: {c}"
    );
    let samples = api.samples(id, 0);
    assert_each_counter(&samples, "failures", 0, "a release is not a failure");
}

#[test]
fn an_idle_worker_exits_by_itself() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let opts = WorkerOpts {
        idle_timeout_s: 1.0,
        ..WorkerOpts::default()
    };
    let mut worker = Worker::start(&server.url(), dir.path(), "idle", &opts);
    let status = worker
        .proc
        .wait(Duration::from_secs(20))
        .expect("the idle worker exits");
    assert!(status.success(), "{}", worker.proc.log_text());
    assert_eq!(worker.summary()["stop"], "idle");
}

/// A failed check: the status and that the message names `needle`.
fn assert_rejected(what: &str, (status, body): (u16, String), expected: u16, needle: &str) {
    assert_eq!(status, expected, "{what}: {body}");
    let msg = serde_json::from_str::<Value>(&body)
        .ok()
        .and_then(|v| v["error"].as_str().map(str::to_string))
        .unwrap_or_else(|| panic!("{what}: error body is not {{\"error\": ...}}: {body}"));
    assert!(
        msg.to_lowercase().contains(&needle.to_lowercase()),
        "{what}: {msg:?} should name {needle:?}"
    );
}

#[test]
fn bad_requests_get_a_4xx_naming_the_problem_and_the_server_keeps_serving() {
    let dir = tempfile::tempdir().unwrap();
    let mut server = Server::start_with(dir.path(), free_port(), &["--body-limit-bytes", "65536"]);
    let api = server.api();
    let path = "/api/v1/campaigns";
    let good = synthetic_campaign(8, 1, 1, 30.0);
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut v = good.clone();
        edit(&mut v);
        v.to_string()
    };

    assert_rejected(
        "malformed JSON",
        api.post_raw(path, "{\"name\": "),
        400,
        "json",
    );
    assert_rejected(
        "wrong type",
        api.post_raw(path, with(&|v| v["seed"] = json!("seven"))),
        422,
        "seed",
    );
    assert_rejected(
        "lo >= hi",
        api.post_raw(path, with(&|v| v["parameters"][0]["lo"] = json!(6000.0))),
        422,
        "k1",
    );
    assert_rejected(
        "unknown parameter",
        api.post_raw(
            path,
            with(&|v| v["parameters"][0]["name"] = json!("k_unknown")),
        ),
        422,
        "k_unknown",
    );
    assert_rejected(
        "empty target",
        api.post_raw(path, with(&|v| v["target"] = json!({"x": [], "y": []}))),
        422,
        "target",
    );
    assert_rejected(
        "huge body",
        api.post_announcing(path, 100_000),
        413,
        "65536 bytes",
    );

    let anonymous = Api::new(&server.url(), "");
    assert_rejected(
        "missing token",
        anonymous.post_raw(path, good.to_string()),
        401,
        "token",
    );
    let wrong = Api::new(&server.url(), "not-the-token");
    assert_rejected(
        "wrong token",
        wrong.post_raw(path, good.to_string()),
        401,
        "token",
    );
    let worker_scope = Api::new(&server.url(), WORKER_TOKEN);
    assert_rejected(
        "worker token on a user endpoint",
        worker_scope.post_raw(path, good.to_string()),
        403,
        "user token",
    );
    assert_rejected(
        "user token on a worker endpoint",
        api.post_raw(
            "/api/v1/leases",
            json!({"worker_id": 1, "max_jobs": 1}).to_string(),
        ),
        403,
        "worker token",
    );

    // Still serving: a good campaign goes in and can be read back.
    let id = api.submit(&good);
    assert_eq!(api.campaign(id)["status"], "running");
    assert!(
        server.proc.wait(Duration::ZERO).is_none(),
        "the coordinator is still up"
    );
}

#[test]
fn heartbeats_keep_a_run_longer_than_its_lease_and_finish_policy_completes_it() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    // 3 s runs under a 1 s lease: only the heartbeats (every lease/3) keep them.
    let spec = line_campaign(dir.path(), 2, 1, 3.0, 1.0);
    let id = api.submit(&spec);
    let finish = WorkerOpts {
        on_sigterm: "finish",
        ..WorkerOpts::allowing(&spec)
    };
    let mut worker = Worker::start(&server.url(), dir.path(), "w", &finish);
    wait_leased(&api, id, 2, Duration::from_secs(20));
    let summary = worker.terminate(Duration::from_secs(30));
    assert_eq!(summary["completed"].as_u64(), Some(2), "{summary}");
    let campaign = wait_finished(&api, id, Duration::from_secs(20));
    assert_one_result_per_job(&api, &campaign, 2);
    let samples = api.samples(id, 0);
    assert_each_counter(&samples, "lease_expiries", 0, "the lease never lapsed");
}

#[test]
fn failing_runs_are_reported_with_stderr_and_the_campaign_goes_on_without_them() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    let mut spec = line_campaign(dir.path(), 12, 2, 0.0, 30.0);
    spec["model"] = sleepy_line_model(dir.path(), 0.0, Some(0.15));
    spec["max_attempts"] = serde_json::json!(2);
    let id = api.submit(&spec);
    let mut worker = Worker::start(&server.url(), dir.path(), "w", &WorkerOpts::allowing(&spec));
    let campaign = wait_finished(&api, id, Duration::from_secs(60));
    assert!(
        matches!(campaign["status"].as_str(), Some("finished" | "converged")),
        "{campaign}"
    );
    // The filter saw the failed runs as missing and still replays exactly.
    check_replay(&api, id, &spec);

    let mut failed = 0;
    for s in api.samples(id, 0) {
        let k = s["parameters"]["k"].as_f64().unwrap();
        if k > 0.15 {
            failed += 1;
            assert_eq!(s["state"], "failed", "{s}");
            assert_eq!(
                s["failures"].as_u64(),
                Some(2),
                "retried up to max_attempts: {s}"
            );
            let error = s["last_error"].as_str().unwrap();
            assert!(
                error.contains("exit status: 3") && error.contains("is above"),
                "{error}"
            );
        } else {
            assert_eq!(s["state"], "done", "{s}");
        }
    }
    assert!(
        failed > 0,
        "the uniform first design has samples above 0.15 of [0, 0.2]"
    );
    let summary = worker.terminate(Duration::from_secs(20));
    assert_eq!(summary["failed"].as_u64(), Some(2 * failed), "{summary}");
}

#[test]
fn a_worker_stops_taking_work_at_its_maximum_run_time() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let mut worker = smectite();
    worker
        .args([
            "worker",
            "--coordinator",
            &server.url(),
            "--max-run-time",
            "1",
        ])
        .args(["--poll-interval", "0.1"])
        .env("SMECTITE_WORKER_TOKEN", WORKER_TOKEN);
    let out = worker.output().expect("run the worker");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: Value = serde_json::from_slice(&out.stdout).expect("summary");
    assert_eq!(summary["stop"], "max_run_time");
}

/// The worker expands `{{`/`}}` to literal braces and fills `{threads}`
/// (crates/worker/src/model/command/template.rs), so an awk or JSON argument
/// can be passed inline; the coordinator's submit-time check must accept what
/// the worker runs.
#[test]
fn command_templates_with_escaped_braces_and_threads_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let mut spec = line_campaign(dir.path(), 4, 1, 0.0, 30.0);
    spec["model"]["args"] = json!([
        "{k}",
        "{out}",
        "--threads={threads}",
        "--config={{\"k\": {k}}}"
    ]);
    let (status, body) = server.api().post_raw("/api/v1/campaigns", spec.to_string());
    assert_eq!(status, 201, "{body}");
}
