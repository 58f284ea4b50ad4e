//! `smectite discover FILE --coordinator URL`: the discovery file submitted to a running
//! `smectite serve`, its jobs run by a `smectite worker`, and the report written into the
//! output folder equal to the in-process command's on the same file and seed.

use crate::support;

use serde_json::Value;
use std::path::Path;
use std::time::Duration;
use support::*;

/// The analytic example with the test-bed's data for `hardening` at h = 0.01 (seed 0), at
/// a small budget with the filter calibrator (few sequential batches, each a round trip
/// through the worker's poll): filter 3 × 12, 20 replicates, 10 absorbability
/// evaluations of one seed, the candidate `hardening`.
fn file() -> String {
    let example = include_str!("../../../../config/discover-analytic.toml");
    let start = example.find("[target]").unwrap();
    let t = smectite_discover::testbed::target(Some(("hardening", 0.01)), 0);
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{}[target]\nstress_kpa = [{}]\nvoid_ratio = [{}]\n\n\
         [filter]\nsamples_per_iteration = 12\nmax_iterations = 3\n\n[discover]\n\
         candidates = [\"hardening\"]\nobservation = 0.003\nsimulator = 0.0017\n\
         replicates = 20\nabsorb_evaluations = 10\nabsorb_seeds = 1\n",
        &example[..start],
        list(&t.x),
        list(&t.y)
    )
}

fn report(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

#[test]
fn a_discovery_through_the_coordinator_reports_what_the_local_command_reports() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("discover.toml");
    std::fs::write(&path, file()).unwrap();
    let server = Server::start(dir.path(), free_port());
    let mut worker = Worker::start(&server.url(), dir.path(), "w1", &WorkerOpts::default());
    let remote = smectite()
        .arg("discover")
        .arg(&path)
        .args(["--coordinator", &server.url(), "--out"])
        .arg(dir.path().join("remote"))
        .env("SMECTITE_USER_TOKEN", USER_TOKEN)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&remote.stderr);
    assert!(
        remote.status.success(),
        "{err}\nserver:\n{}",
        server.proc.log_text()
    );
    assert!(err.contains("done: runs base "), "{err}");
    let local = smectite()
        .arg("discover")
        .arg(&path)
        .arg("--out")
        .arg(dir.path().join("local"))
        .output()
        .unwrap();
    assert!(
        local.status.success(),
        "{}",
        String::from_utf8_lossy(&local.stderr)
    );
    let (r, l) = (
        report(&dir.path().join("remote")),
        report(&dir.path().join("local")),
    );
    assert_eq!(r, l, "the coordinator's report is the in-process one");
    assert_eq!(r["verdict"], "effect", "{}", r["reason"]);
    assert_eq!(r["effect"], "hardening");
    for name in ["report.md", "fit.svg", "residuals.svg"] {
        assert!(dir.path().join("remote").join(name).exists(), "{name}");
    }
    // The same stdout line as the local command.
    assert_eq!(remote.stdout, local.stdout);
    // A worker token cannot submit one.
    let refused = smectite()
        .arg("discover")
        .arg(&path)
        .args(["--coordinator", &server.url(), "--out"])
        .arg(dir.path().join("refused"))
        .env("SMECTITE_USER_TOKEN", WORKER_TOKEN)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success() && err.contains("403"), "{err}");
    worker.terminate(Duration::from_secs(30));
}
