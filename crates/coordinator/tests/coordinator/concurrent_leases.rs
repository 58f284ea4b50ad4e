//! Many workers leasing at once: the claim is atomic, so no job is ever
//! handed to two workers, and every job ends with exactly one result.

use crate::common;

use common::*;
use serde_json::json;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_workers_never_share_a_job() {
    const JOBS: usize = 300;
    const WORKERS: usize = 16;
    let dir = tempfile::tempdir().unwrap();
    // The clock never moves, so no lease can expire and every job must be
    // leased exactly once.
    let clock = ManualClock::new(1000.0);
    let c = open(&dir.path().join("c.sqlite"), &clock).await;
    let mut spec = campaign(JOBS, 1, 1);
    spec["lease_seconds"] = json!(60.0);
    let (s, v) = call(&c, "POST", "/api/v1/campaigns", Some(USER), Some(spec)).await;
    assert!(s.is_success(), "{v}");
    let leases: Arc<Mutex<BTreeMap<i64, Vec<i64>>>> = Arc::default();
    let mut tasks = Vec::new();
    for _ in 0..WORKERS {
        let (c, leases) = (c.clone(), leases.clone());
        tasks.push(tokio::spawn(async move {
            let w = register(&c).await;
            loop {
                let jobs = lease(&c, &w, 3).await;
                if jobs.is_empty() {
                    return;
                }
                for job in jobs {
                    leases
                        .lock()
                        .unwrap()
                        .entry(job["job_id"].as_i64().unwrap())
                        .or_default()
                        .push(w.id);
                    let (_, r) = post_result(&c, &w, &job, simulate(&job)).await;
                    assert_eq!(r["status"], "accepted");
                }
            }
        }));
    }
    for t in tasks {
        t.await.unwrap();
    }
    let leases = std::mem::take(&mut *leases.lock().unwrap());
    assert_eq!(leases.len(), JOBS);
    assert!(
        leases.values().all(|holders| holders.len() == 1),
        "a job was leased twice"
    );
    let (_, m) = call(&c, "GET", "/metrics", None, None).await;
    assert!(
        m.as_str()
            .unwrap()
            .contains(&format!("smectite_results_total {JOBS}\n"))
    );
}
