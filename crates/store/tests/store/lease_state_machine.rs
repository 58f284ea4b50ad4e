//! The job queue against a temporary SQLite file: claims, heartbeats,
//! expiry, failures, results, restart. Times are passed explicitly, so no
//! test sleeps.

use smectite_api::*;
use smectite_store::{Decision, NewJob, Store, StoreError};
use std::collections::BTreeMap;

fn spec(max_attempts: u32, max_lease_expiries: u32) -> CreateCampaign {
    CreateCampaign {
        name: "t".into(),
        model: ModelSpec::Synthetic {},
        parameters: vec![ParameterSpec {
            name: "k1".into(),
            lo: 1.0,
            hi: 2.0,
            scale: Scale::Linear,
        }],
        fixed: BTreeMap::new(),
        target: Some(TargetSpec {
            x: vec![1.0],
            y: vec![1.0],
            y_err: None,
        }),
        targets: vec![],
        filter: FilterSpec::default(),
        seed: 1,
        max_attempts,
        max_lease_expiries,
        lease_seconds: 10.0,
    }
}

fn jobs(n: usize) -> Vec<NewJob> {
    (0..n)
        .map(|i| NewJob {
            parameters: BTreeMap::from([("k1".to_string(), i as f64)]),
            seed: u64::MAX - i as u64,
        })
        .collect()
}

fn curve() -> Curve {
    Curve {
        x: vec![1.0, 2.0],
        y: vec![0.5, 0.4],
        series: BTreeMap::new(),
    }
}

fn diag() -> Diagnostics {
    Diagnostics {
        wall_time_s: 1.0,
        particle_steps_per_second: None,
        warnings: vec![],
    }
}

/// Registers a one-slot worker named `name` at t = 0, with a secret digest
/// made of its name's first byte.
async fn register(store: &Store, name: &str) -> i64 {
    let worker = RegisterWorker {
        name: name.into(),
        host: "h".into(),
        slots: 1,
        labels: BTreeMap::new(),
    };
    store
        .register_worker(&worker, &[name.as_bytes()[0]; 32], 0.0)
        .await
        .unwrap()
}

/// Asserts that a store call was refused because the attempt does not hold
/// the lease.
fn assert_not_holding<T: std::fmt::Debug>(r: Result<T, StoreError>) {
    match r {
        Err(StoreError::Conflict(m)) => assert!(m.contains("does not hold the lease"), "{m}"),
        other => panic!("expected a conflict, got {other:?}"),
    }
}

/// A campaign of `n` jobs whose filter state is `state_json`, and a worker:
/// their ids.
async fn populate(
    store: &Store,
    n: usize,
    attempts: u32,
    expiries: u32,
    state_json: &str,
) -> (i64, i64) {
    let c = store
        .create_campaign(&spec(attempts, expiries), state_json, &jobs(n), 0.0)
        .await
        .unwrap();
    (c, register(store, "w").await)
}

async fn setup(n: usize, max_attempts: u32, max_exp: u32) -> (tempfile::TempDir, Store, i64, i64) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("q.sqlite")).await.unwrap();
    let (c, w) = populate(&store, n, max_attempts, max_exp, "{}").await;
    (dir, store, c, w)
}

/// Posts `curve` for attempt `attempt` of `job` from `worker` at time `now`.
async fn post(
    store: &Store,
    job: i64,
    worker: i64,
    attempt: i64,
    curve: &Curve,
    now: f64,
) -> Result<ResultStatus, StoreError> {
    store
        .post_result(job, worker, attempt, curve, &diag(), now)
        .await
}

/// Posts a simulation failure of attempt `attempt` of `job` from `worker` at
/// time `now`.
async fn fail(
    store: &Store,
    job: i64,
    worker: i64,
    attempt: i64,
    error: &str,
    now: f64,
) -> Result<FailureStatus, StoreError> {
    store
        .post_failure(job, worker, attempt, error, FailureKind::Simulation, now)
        .await
}

/// The first sample of a campaign's first iteration.
async fn first_sample(store: &Store, campaign: i64) -> SampleRecord {
    store.samples(campaign, 0).await.unwrap().remove(0)
}

#[tokio::test]
async fn a_claim_leases_each_job_once_and_records_the_seed() {
    let (_d, store, _c, w) = setup(5, 3, 3).await;
    let first = store.claim(w, 3, 1.0).await.unwrap();
    let second = store.claim(w, 3, 1.0).await.unwrap();
    assert_eq!(first.len(), 3);
    assert_eq!(second.len(), 2, "only 5 jobs exist");
    assert!(store.claim(w, 3, 1.0).await.unwrap().is_empty());
    let mut ids: Vec<i64> = first.iter().chain(&second).map(|j| j.job_id).collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 5, "no job leased twice");
    assert!(
        first
            .iter()
            .all(|j| j.attempt == 1 && j.lease_expires_at == 11.0)
    );
    assert_eq!(
        first[0].seed,
        u64::MAX,
        "a u64 seed survives the i64 column"
    );
}

#[tokio::test]
async fn an_unregistered_worker_is_refused() {
    let (_d, store, _c, _w) = setup(1, 3, 3).await;
    let err = store.claim(999, 1, 1.0).await.unwrap_err();
    assert!(err.to_string().contains("worker_id 999"), "{err}");
}

#[tokio::test]
async fn heartbeats_renew_and_expiry_requeues_with_an_infrastructure_retry() {
    let (_d, store, _c, w) = setup(1, 3, 2).await;
    let j = store.claim(w, 1, 0.0).await.unwrap().remove(0);
    assert_eq!(
        store.heartbeat(j.job_id, w, 1, 5.0).await.unwrap(),
        Some(15.0)
    );
    assert!(
        store.expire_leases(14.0).await.unwrap().is_empty(),
        "renewed to 15"
    );
    let expired = store.expire_leases(16.0).await.unwrap();
    assert_eq!(expired.len(), 1);
    assert!(!expired[0].failed);
    assert_eq!(
        store.heartbeat(j.job_id, w, 1, 16.5).await.unwrap(),
        None,
        "lease gone"
    );
    let again = store.claim(w, 1, 17.0).await.unwrap().remove(0);
    assert_eq!((again.job_id, again.attempt), (j.job_id, 2));
    let s = first_sample(&store, j.campaign_id).await;
    assert_eq!(
        (s.lease_expiries, s.failures),
        (1, 0),
        "an expiry is not a simulation failure"
    );
    // The second expiry exhausts max_lease_expiries = 2.
    assert!(store.expire_leases(100.0).await.unwrap()[0].failed);
    let s = first_sample(&store, j.campaign_id).await;
    assert_eq!(s.state, "failed");
    assert!(s.last_error.as_deref().unwrap().contains("expired 2 times"));
}

#[tokio::test]
async fn simulation_failures_requeue_until_max_attempts() {
    let (_d, store, c, w) = setup(1, 2, 5).await;
    let j = store.claim(w, 1, 0.0).await.unwrap().remove(0);
    let requeued = fail(&store, j.job_id, w, 1, "diverged", 1.0).await;
    assert_eq!(requeued.unwrap(), FailureStatus::Requeued);
    assert_not_holding(fail(&store, j.job_id, w, 1, "again", 1.0).await);
    let j2 = store.claim(w, 1, 2.0).await.unwrap().remove(0);
    let last = fail(&store, j2.job_id, w, 2, "nan", 3.0).await;
    assert_eq!(last.unwrap(), FailureStatus::Failed);
    let s = first_sample(&store, c).await;
    assert_eq!(
        (s.state.as_str(), s.failures, s.last_error.as_deref()),
        ("failed", 2, Some("nan"))
    );
}

#[tokio::test]
async fn results_are_accepted_once_and_stale_attempts_are_refused_unstored() {
    let (_d, store, c, w) = setup(1, 3, 3).await;
    let w2 = register(&store, "b").await;
    let j = store.claim(w, 1, 0.0).await.unwrap().remove(0);
    store.expire_leases(20.0).await.unwrap();
    let j2 = store.claim(w2, 1, 21.0).await.unwrap().remove(0);
    let mut other = curve();
    other.y[0] = 9.0;
    assert_not_holding(post(&store, j.job_id, w, 1, &other, 22.0).await);
    // The holder's attempt number from another worker is not the holder either.
    assert_not_holding(post(&store, j.job_id, w, 2, &other, 22.5).await);
    let accepted = post(&store, j.job_id, w2, 2, &curve(), 23.0).await;
    assert_eq!(accepted.unwrap(), ResultStatus::Accepted);
    let duplicate = post(&store, j.job_id, w2, 2, &curve(), 24.0).await;
    assert_eq!(duplicate.unwrap(), ResultStatus::Duplicate);
    assert_not_holding(post(&store, j.job_id, w, 1, &other, 25.0).await);
    assert_eq!(j2.attempt, 2);
    assert_eq!(
        store.curve(j.job_id).await.unwrap(),
        Some(curve()),
        "the accepted curve is untouched"
    );
    let m = store.metrics(30.0).await.unwrap();
    assert_eq!(
        (m.results_total, m.leases_expired_total),
        (1, 1),
        "one result row: refused attempts store nothing"
    );
    assert_eq!(store.job_counts(c, None).await.unwrap().done, 1);
}

#[tokio::test]
async fn a_refused_job_fails_at_once_and_fails_its_campaign() {
    let (_d, store, c, w) = setup(3, 5, 3).await;
    let j = store.claim(w, 1, 0.0).await.unwrap().remove(0);
    let refused = store
        .post_failure(
            j.job_id,
            w,
            1,
            "model.program \"/bin/sh\" is not allowed on this worker",
            FailureKind::NotAllowed,
            1.0,
        )
        .await
        .unwrap();
    assert_eq!(refused, FailureStatus::Failed, "no retry, max_attempts = 5");
    let s = first_sample(&store, c).await;
    assert_eq!(
        (s.state.as_str(), s.failures),
        ("failed", 0),
        "a refusal is not a simulation failure"
    );
    let row = store.campaign(c).await.unwrap().unwrap();
    assert_eq!(row.status, CampaignStatus::Failed);
    let reason = row.stop_reason.unwrap();
    assert!(
        reason.contains("not allowed on this worker")
            && reason.contains(&format!("job {}", j.job_id)),
        "{reason}"
    );
    assert!(
        store.claim(w, 5, 2.0).await.unwrap().is_empty(),
        "no other job of the campaign goes to another worker to be refused again"
    );
}

#[tokio::test]
async fn a_worker_secret_digest_is_kept_per_worker() {
    let (_d, store, _c, w) = setup(1, 3, 3).await;
    let w2 = register(&store, "b").await;
    assert_eq!(
        store.worker_secret_digest(w).await.unwrap(),
        Some(vec![b'w'; 32])
    );
    assert_eq!(
        store.worker_secret_digest(w2).await.unwrap(),
        Some(vec![b'b'; 32])
    );
    let err = store.worker_secret_digest(999).await.unwrap_err();
    assert!(err.to_string().contains("worker_id 999"), "{err}");
}

#[tokio::test]
async fn release_requeues_without_counting() {
    let (_d, store, c, w) = setup(1, 3, 3).await;
    let j = store.claim(w, 1, 0.0).await.unwrap().remove(0);
    assert_eq!(
        store.release(j.job_id, w, 1).await.unwrap(),
        ReleaseStatus::Released
    );
    assert_not_holding(store.release(j.job_id, w, 1).await);
    let s = first_sample(&store, c).await;
    assert_eq!(
        (s.state.as_str(), s.failures, s.lease_expiries),
        ("queued", 0, 0)
    );
}

#[tokio::test]
async fn an_iteration_is_decided_only_once_complete_and_its_decision_applies_once_after_reopen() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.sqlite");
    let (c, w) = {
        let store = Store::open(&path).await.unwrap();
        let (c, w) = populate(&store, 2, 1, 3, "state0").await;
        let js = store.claim(w, 2, 0.0).await.unwrap();
        post(&store, js[0].job_id, w, 1, &curve(), 1.0)
            .await
            .unwrap();
        assert!(
            store.iteration_inputs(c).await.unwrap().is_none(),
            "not complete yet"
        );
        fail(&store, js[1].job_id, w, 1, "boom", 2.0).await.unwrap();
        store.close().await;
        (c, w)
    };
    let store = Store::open(&path).await.unwrap();
    let inputs = store.iteration_inputs(c).await.unwrap().expect("complete");
    assert_eq!(inputs.state_json, "state0");
    assert_eq!(
        inputs.results,
        vec![Some(curve()), None],
        "failed job is None, in index order"
    );
    let next = || Decision::Next {
        posterior_json: "{}".into(),
        state_json: "state1".into(),
        jobs: jobs(3),
    };
    let advanced = store.apply_decision(c, inputs.iteration, next(), 3.0).await;
    assert!(advanced.unwrap());
    let again = store.apply_decision(c, inputs.iteration, next(), 3.5).await;
    assert!(
        !again.unwrap(),
        "a decision on an iteration already applied writes nothing"
    );
    let row = store.campaign(c).await.unwrap().unwrap();
    assert_eq!(row.iteration, 1);
    assert_eq!(store.job_counts(c, Some(1)).await.unwrap().queued, 3);
    let its = store.iterations(c).await.unwrap();
    assert_eq!((its.len(), its[0].finished_at), (2, Some(3.0)));
    assert_eq!(store.claim(w, 10, 4.0).await.unwrap().len(), 3);
}
