//! The coordinator's disk filling up during a campaign: its database on a
//! small tmpfs that a ballast file fills, then frees. Needs root (mount).

use crate::support;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde_json::json;
use support::*;

/// A tmpfs of `size` mounted on a new directory; unmounted on drop.
struct Tmpfs {
    dir: PathBuf,
}

impl Tmpfs {
    fn mount(dir: PathBuf, size: &str) -> Self {
        std::fs::create_dir_all(&dir).unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .output()
            .expect("run mount");
        assert!(
            out.status.success(),
            "this test mounts a small tmpfs to fill, and needs root for it: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        Self { dir }
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.dir).status();
    }
}

/// Writes `path` until the file system refuses: the disk is then full.
fn fill(path: &Path) {
    let mut f = std::fs::File::create(path).expect("ballast file");
    let chunk = vec![0u8; 64 * 1024];
    loop {
        if f.write_all(&chunk).and_then(|_| f.sync_data()).is_err() {
            break;
        }
    }
    // The last partial chunk may have taken the final pages; try small writes too.
    while f.write_all(&[0u8; 512]).and_then(|_| f.sync_data()).is_ok() {}
}

/// GET /healthz: its status and Retry-After header.
fn health(url: &str) -> Option<(u16, Option<String>)> {
    let r = reqwest::blocking::Client::new()
        .get(format!("{url}/healthz"))
        .timeout(Duration::from_secs(10))
        .send()
        .ok()?;
    let retry_after = r
        .headers()
        .get("retry-after")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    Some((r.status().as_u16(), retry_after))
}

/// The disk fills while results are being posted, then space returns. A
/// result transaction that failed with SQLITE_FULL once left the writer's
/// connection in a state where a later rolled-back transaction (a 409 here)
/// kept SQLite's transaction open, and every result acknowledged after it was
/// lost: the campaign then never finished.
#[test]
fn a_full_disk_answers_503_and_the_campaign_finishes_with_every_result_once_after_space_returns() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let disk = Tmpfs::mount(dir.join("disk"), "8m");
    let port = free_port();
    let db = disk.dir.join("campaigns.sqlite");
    let mut cmd = smectite();
    cmd.args(["serve", "--db"])
        .arg(&db)
        .args(["--listen", &format!("127.0.0.1:{port}")])
        .env("SMECTITE_USER_TOKEN", USER_TOKEN)
        .env("SMECTITE_WORKER_TOKEN", WORKER_TOKEN)
        .env("RUST_LOG", "warn");
    // The log lives off the small disk, so it survives the fault.
    let server = Server {
        proc: Proc::spawn(cmd, dir.join("serve.log"), None),
        port,
        db,
    };
    let url = server.url();
    let api = server.api();
    wait_for("/healthz", Duration::from_secs(30), || {
        health(&url).filter(|(s, _)| *s == 200)
    });

    // Sixteen one-second jobs on four slots: work goes on while the disk is full.
    let (samples, iterations) = (8, 2);
    let spec = line_campaign(dir, samples, iterations, 1.0, 30.0);
    let id = api.submit(&spec);
    let workers = start_workers(&server, dir, 2, &WorkerOpts::allowing(&spec));
    wait_for("the first results", Duration::from_secs(60), || {
        (api.campaign(id)["jobs_total"]["done"].as_u64() >= Some(2)).then_some(())
    });

    fill(&disk.dir.join("ballast"));
    // SQLite may still commit a small write into space a failed one had
    // allocated, so /healthz can flicker; a write that needs room fails.
    let (_, retry_after) = wait_for("/healthz to answer 503", Duration::from_secs(30), || {
        health(&url).filter(|(s, _)| *s == 503)
    });
    assert_eq!(
        retry_after.as_deref(),
        Some("5"),
        "a 503 says when to retry"
    );
    let worker_logs = || -> String { workers.iter().map(|w| w.proc.log_text()).collect() };
    // A result post refused with 503: its transaction met the full disk.
    wait_for(
        "a worker to back off a result post after a 503",
        Duration::from_secs(30),
        || {
            worker_logs()
                .lines()
                .any(|l| l.contains("posting the result") && l.contains("HTTP 503"))
                .then_some(())
        },
    );

    std::fs::remove_file(disk.dir.join("ballast")).unwrap();
    wait_for(
        "/healthz to recover by itself",
        Duration::from_secs(30),
        || health(&url).filter(|(s, _)| *s == 200),
    );
    // A result for a job this worker does not hold: refused, nothing stored;
    // the writer must come out of it clean for the results after it to count.
    let (intruder, intruder_id) = registered_worker(&server, "intruder");
    let body = json!({"worker_id": intruder_id, "attempt": 1,
        "curve": {"x": [1.0], "y": [1.0]}, "diagnostics": {"wall_time_s": 1.0}});
    let (status, text) = intruder.post_raw("/api/v1/jobs/1/result", body.to_string());
    assert_eq!(status, 409, "{text}");
    let finished = wait_finished(&api, id, Duration::from_secs(180));
    let jobs = (samples * iterations) as u64;
    let total = &finished["jobs_total"];
    assert_eq!(total["done"].as_u64(), Some(jobs), "{finished}");
    assert_eq!(total["failed"].as_u64(), Some(0), "{finished}");
    let (status, metrics) = api.get_raw("/metrics").unwrap();
    assert_eq!(status, 200);
    let accepted: f64 = metrics
        .lines()
        .find_map(|l| l.strip_prefix("smectite_results_total "))
        .expect("smectite_results_total")
        .trim()
        .parse()
        .unwrap();
    assert_eq!(
        accepted, jobs as f64,
        "one accepted result per job, none lost, none twice"
    );
    for it in 0..iterations {
        for s in api.samples(id, it) {
            assert_eq!(s["state"], "done", "{s}");
        }
    }
    // The workers backed off and retried: none gave up on a result. After a
    // 503 each waited what it asked (Retry-After: 5 s), bounded by the test
    // workers' backoff cap of 0.5 s; their plain first retry would be shorter.
    let logs = worker_logs();
    let after_503: Vec<&str> = logs
        .lines()
        .filter(|l| l.contains("HTTP 503") && l.contains("retrying in"))
        .collect();
    assert!(!after_503.is_empty(), "worker logs:\n{logs}");
    for line in &after_503 {
        assert!(line.ends_with("retrying in 500.0ms"), "{line}");
    }
    assert!(
        !logs.contains("giving up"),
        "no result was abandoned:\n{logs}"
    );
}
