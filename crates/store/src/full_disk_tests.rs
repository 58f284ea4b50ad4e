//! A full disk without root: `PRAGMA max_page_count` on the writer makes
//! SQLite answer SQLITE_FULL as it does when the file system is full, and
//! raising it is space returning. Inside the crate, since only the writer's
//! own connection carries the limit.

use crate::{NewJob, Store, StoreError};
use smectite_api::*;
use std::collections::BTreeMap;

/// Jobs in the campaign: enough results to fill the headroom several times.
const JOBS: usize = 12;
/// Pages the database may still grow by before it is "full": less than one
/// result's curve, so the first result already fails.
const HEADROOM_PAGES: i64 = 2;

fn spec() -> CreateCampaign {
    CreateCampaign {
        name: "full".into(),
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
        max_attempts: 3,
        max_lease_expiries: 3,
        lease_seconds: 1e6,
    }
}

/// A curve of 1000 points: its JSON (~40 kB) needs about ten 4 kB pages.
fn big_curve(job: i64) -> Curve {
    let x: Vec<f64> = (0..1000).map(|i| f64::from(i) / 7.0).collect();
    let y = x.iter().map(|v| v * job as f64 / 3.0).collect();
    Curve {
        x,
        y,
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

/// Caps the database at its current size plus `headroom` pages (`None`: no cap).
async fn cap_pages(store: &Store, headroom: Option<i64>) {
    let limit = match headroom {
        Some(extra) => {
            let pages: i64 = sqlx::query_scalar("PRAGMA page_count")
                .fetch_one(&store.writer)
                .await
                .unwrap();
            pages + extra
        }
        None => i64::from(u32::MAX - 1),
    };
    sqlx::query(&format!("PRAGMA max_page_count = {limit}"))
        .execute(&store.writer)
        .await
        .unwrap();
}

/// What a fresh connection sees of a campaign: jobs done, and how many of
/// `jobs` have the curve posted for them. Closes `store`.
async fn seen(store: Store, campaign: i64, jobs: &[i64]) -> Result<(i64, usize), StoreError> {
    let counts = store.job_counts(campaign, None).await?;
    let mut curves = 0;
    for &job in jobs {
        curves += usize::from(store.curve(job).await? == Some(big_curve(job)));
    }
    store.close().await;
    Ok((counts.done, curves))
}

#[tokio::test]
async fn results_accepted_after_a_full_disk_are_committed_and_the_refused_ones_can_be_posted_again()
{
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("full.sqlite");
    let store = Store::open(&path).await.unwrap();
    let jobs: Vec<NewJob> = (0..JOBS)
        .map(|i| NewJob {
            parameters: BTreeMap::from([("k1".to_string(), i as f64)]),
            seed: i as u64,
        })
        .collect();
    let campaign = store
        .create_campaign(&spec(), "{}", &jobs, 0.0)
        .await
        .unwrap();
    let worker = RegisterWorker {
        name: "w".into(),
        host: "h".into(),
        slots: JOBS as u32,
        labels: BTreeMap::new(),
    };
    let w = store.register_worker(&worker, &[7; 32], 0.0).await.unwrap();
    let claimed = store.claim(w, JOBS as u32, 1.0).await.unwrap();
    assert_eq!(claimed.len(), JOBS);

    // The disk is full: every result is refused as a storage fault, while the
    // small writes of a running service (heartbeats, the health probe) go on
    // failing or succeeding around them.
    let (full, rest) = claimed.split_at(JOBS / 2);
    for (n, job) in full.iter().enumerate() {
        // Again each time: the cap is a setting of the connection, and a
        // writer left unclean by the last failure is replaced by a new one.
        cap_pages(&store, Some(HEADROOM_PAGES)).await;
        let posted = store
            .post_result(
                job.job_id,
                w,
                job.attempt,
                &big_curve(job.job_id),
                &diag(),
                2.0,
            )
            .await;
        match posted {
            Err(e) if e.is_storage_fault() => {}
            other => panic!("job {}: expected SQLITE_FULL, got {other:?}", job.job_id),
        }
        let _ = store
            .heartbeat(job.job_id, w, job.attempt, 2.0 + n as f64)
            .await;
        let _ = store.probe_write(2.0 + n as f64).await;
    }

    // Space returns. A stale attempt is refused first, as one can be at any
    // time; then the refused results are posted again and the rest for the
    // first time, each accepted once.
    cap_pages(&store, None).await;
    let stale = &claimed[0];
    let refused = store
        .post_result(
            stale.job_id,
            w,
            stale.attempt - 1,
            &big_curve(0),
            &diag(),
            9.0,
        )
        .await;
    assert!(
        matches!(refused, Err(StoreError::Conflict(_))),
        "{refused:?}"
    );
    for job in full.iter().chain(rest) {
        let posted = store
            .post_result(
                job.job_id,
                w,
                job.attempt,
                &big_curve(job.job_id),
                &diag(),
                10.0,
            )
            .await;
        assert!(
            matches!(posted, Ok(ResultStatus::Accepted)),
            "job {}: {posted:?}",
            job.job_id
        );
    }

    // Every accepted result is committed: another connection sees it, and so
    // does the database opened again.
    let ids: Vec<i64> = claimed.iter().map(|j| j.job_id).collect();
    assert_eq!(
        seen(store, campaign, &ids).await.unwrap(),
        (JOBS as i64, JOBS)
    );
    let reopened = Store::open(&path).await.unwrap();
    assert_eq!(
        seen(reopened, campaign, &ids).await.unwrap(),
        (JOBS as i64, JOBS)
    );
}
