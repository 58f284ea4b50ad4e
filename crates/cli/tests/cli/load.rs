//! Load test (issue 5): 100 concurrent simulated workers (tokio tasks with
//! their own HTTP clients) lease and complete 5000 synthetic jobs on a real
//! `smectite serve` over loopback. Asserts that no job is ever leased to two
//! live workers at once and that every job has exactly one accepted result;
//! prints the leases per second reached (a benchmark figure, not asserted).
//!
//! About 10 s on 2 cores; see the figure with
//! `cargo test -p smectite --release --test cli load:: -- --nocapture`.

use crate::support;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use smectite_api::{
    Curve, Diagnostics, JobResult, LeaseRequest, LeaseResponse, RegisterWorker, ResultResponse,
    ResultStatus, WORKER_SECRET_HEADER, WorkerRegistered,
};
use support::*;

const WORKERS: usize = 100;
const JOBS: usize = 5000;
/// Bound on the whole run: the test fails rather than hangs.
const DEADLINE: Duration = Duration::from_secs(300);

/// What the simulated fleet observed.
#[derive(Default)]
struct Ledger {
    /// Job id -> the worker holding it (removed when its result is accepted).
    holders: HashMap<i64, usize>,
    /// Job id -> how many times it was leased.
    leases: HashMap<i64, usize>,
    /// Job id -> accepted results.
    accepted: HashMap<i64, usize>,
    /// Leases of a job some other live worker still held.
    double_leases: Vec<(i64, usize, usize)>,
}

/// POSTs `body` with the worker token and, once registered, the worker's secret.
async fn post<B: serde::Serialize, R: serde::de::DeserializeOwned>(
    http: &reqwest::Client,
    url: &str,
    secret: Option<&str>,
    body: &B,
) -> R {
    let mut request = http.post(url).bearer_auth(WORKER_TOKEN).json(body);
    if let Some(secret) = secret {
        request = request.header(WORKER_SECRET_HEADER, secret);
    }
    let reply = request
        .send()
        .await
        .unwrap_or_else(|e| panic!("POST {url}: {e}"));
    let status = reply.status();
    let text = reply.text().await.unwrap();
    assert!(status.is_success(), "POST {url}: {status} {text}");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("POST {url}: {e}: {text}"))
}

async fn simulated_worker(me: usize, base: String, ledger: Arc<Mutex<Ledger>>, started: Instant) {
    let http = reqwest::Client::new();
    let api = format!("{base}/api/v1");
    let reg: WorkerRegistered = post(
        &http,
        &format!("{api}/workers"),
        None,
        &RegisterWorker {
            name: format!("sim-{me}"),
            host: "loopback".into(),
            slots: 1,
            labels: Default::default(),
        },
    )
    .await;
    let stress = smectite_calib::synthetic::target_stresses_kpa();
    loop {
        if ledger.lock().unwrap().accepted.len() >= JOBS || started.elapsed() > DEADLINE {
            return;
        }
        let lease: LeaseResponse = post(
            &http,
            &format!("{api}/leases"),
            Some(&reg.worker_secret),
            &LeaseRequest {
                worker_id: reg.worker_id,
                max_jobs: 1,
            },
        )
        .await;
        if lease.jobs.is_empty() {
            tokio::time::sleep(Duration::from_secs_f64(
                lease.retry_after_s.clamp(0.01, 0.2),
            ))
            .await;
            continue;
        }
        for job in lease.jobs {
            {
                let mut l = ledger.lock().unwrap();
                if let Some(&other) = l.holders.get(&job.job_id) {
                    l.double_leases.push((job.job_id, other, me));
                }
                l.holders.insert(job.job_id, me);
                *l.leases.entry(job.job_id).or_default() += 1;
            }
            let y = smectite_calib::synthetic::void_ratio(&stress, &job.parameters)
                .expect("synthetic model");
            let reply: ResultResponse = post(
                &http,
                &format!("{api}/jobs/{}/result", job.job_id),
                Some(&reg.worker_secret),
                &JobResult {
                    worker_id: reg.worker_id,
                    attempt: job.attempt,
                    curve: Curve {
                        x: stress.iter().map(|s| s * 1e3).collect(),
                        y,
                        series: Default::default(),
                    },
                    diagnostics: Diagnostics {
                        wall_time_s: 0.0,
                        particle_steps_per_second: None,
                        warnings: vec![],
                    },
                },
            )
            .await;
            let mut l = ledger.lock().unwrap();
            if reply.status == ResultStatus::Accepted {
                *l.accepted.entry(job.job_id).or_default() += 1;
            }
            l.holders.remove(&job.job_id);
        }
    }
}

#[test]
fn hundred_workers_complete_five_thousand_jobs_with_no_double_lease() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(dir.path(), free_port());
    let api = server.api();
    // One iteration of 5000: the lease is long enough never to expire, so a
    // second lease of a job could only be a double lease.
    let spec = synthetic_campaign(JOBS, 1, 77, 600.0);
    let id = api.post("/api/v1/campaigns", &spec)["id"].as_i64().unwrap();

    let ledger = Arc::new(Mutex::new(Ledger::default()));
    let started = Instant::now();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    runtime.block_on(async {
        let tasks: Vec<_> = (0..WORKERS)
            .map(|me| tokio::spawn(simulated_worker(me, server.url(), ledger.clone(), started)))
            .collect();
        for t in tasks {
            t.await.expect("a simulated worker panicked");
        }
    });
    let elapsed = started.elapsed().as_secs_f64();

    let l = ledger.lock().unwrap();
    let leases: usize = l.leases.values().sum();
    println!(
        "load: {WORKERS} workers, {leases} leases and {} accepted results in {elapsed:.1} s: \
         {:.0} leases/s",
        l.accepted.len(),
        leases as f64 / elapsed
    );
    assert!(
        l.double_leases.is_empty(),
        "jobs leased to two live workers: {:?}",
        l.double_leases
    );
    assert_eq!(l.leases.len(), JOBS, "every job was leased");
    assert!(l.leases.values().all(|&n| n == 1), "no job leased twice");
    assert_eq!(l.accepted.len(), JOBS, "every job has a result");
    assert!(
        l.accepted.values().all(|&n| n == 1),
        "exactly one accepted result per job"
    );
    let campaign = wait_finished(&api, id, Duration::from_secs(120));
    assert_eq!(
        campaign["jobs_total"]["done"].as_u64(),
        Some(JOBS as u64),
        "{campaign}"
    );
}
