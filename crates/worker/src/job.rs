//! One leased job, start to finish: refuse it at once if this worker does not
//! allow its program, else run the model on a blocking thread, heartbeat
//! while it runs, then post the curve, the failure, or the release. Every text
//! posted (errors, warnings, series names) is scrubbed of the worker's secrets.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use smectite_api::{Diagnostics, FailureKind, JobFailure, JobResult, LeaseRef, LeasedJob};
use tokio_util::sync::CancellationToken;

use crate::backoff::Backoff;
use crate::client::{Client, ClientError};
use crate::model::{self, ModelError, Policy, RunContext, RunInput, RunOutput};
use crate::retry::with_patience;

/// Shortest heartbeat period, whatever the lease length.
const MIN_HEARTBEAT: Duration = Duration::from_millis(50);

/// What the worker's job tasks share.
#[derive(Debug, Clone)]
pub struct JobEnv {
    /// The coordinator, with this worker's secret.
    pub client: Client,
    /// Our registration id.
    pub worker_id: i64,
    /// Threads per run.
    pub threads: usize,
    /// What jobs may run, and the secrets they must not echo.
    pub policy: Policy,
    /// Heartbeat period as a fraction of the lease.
    pub heartbeat_fraction: f64,
    /// How long results and failures are retried.
    pub report_patience: Duration,
    /// How long releases are retried.
    pub shutdown_grace: Duration,
    /// First and largest retry delay.
    pub backoff: (Duration, Duration),
}

/// How a job ended, from the worker's side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobOutcome {
    /// The curve was posted (and accepted, or recognised as a duplicate).
    Completed,
    /// The curve or failure was posted, but the attempt no longer held the
    /// job (409: its lease had expired or gone to another worker).
    Stale,
    /// The simulation failed, or the job was refused, and that was posted.
    Failed,
    /// Cancelled by shutdown and handed back.
    Released,
    /// The lease was lost while running; the run was abandoned.
    LeaseLost,
    /// The coordinator could not be told the outcome.
    Unreported,
}

/// Renew the lease every `period` until `stop`; on 409 mark it lost and
/// cancel the run.
async fn heartbeat(
    env: Arc<JobEnv>,
    job_id: i64,
    lease: LeaseRef,
    period: Duration,
    stop: CancellationToken,
    lost: Arc<AtomicBool>,
    run: CancellationToken,
) {
    loop {
        tokio::select! {
            _ = stop.cancelled() => return,
            _ = tokio::time::sleep(period) => {}
        }
        match env.client.heartbeat(job_id, &lease).await {
            Ok(_) => {}
            Err(e) if e.status() == Some(409) || e.status() == Some(404) => {
                tracing::warn!("job {job_id}: lease lost ({e}); abandoning the run");
                lost.store(true, Ordering::SeqCst);
                run.cancel();
                return;
            }
            // Transient: the next beat may get through before the lease expires.
            Err(e) => tracing::warn!("job {job_id}: heartbeat failed: {e}"),
        }
    }
}

fn backoff(env: &JobEnv, job: &LeasedJob) -> Backoff {
    // Per-job jitter stream: jobs retrying together do not retry in lockstep.
    Backoff::new(env.backoff.0, env.backoff.1, job.seed ^ job.job_id as u64)
}

/// Run `job` to the end. `shutdown` is cancelled when running jobs must be
/// handed back.
pub async fn run(env: Arc<JobEnv>, job: LeasedJob, shutdown: CancellationToken) -> JobOutcome {
    let model = match model::build(&job.model, &env.policy) {
        Ok(model) => model,
        Err(refused) => {
            return post_failure(&env, &job, refused.0, FailureKind::NotAllowed).await;
        }
    };
    let lease = LeaseRef {
        worker_id: env.worker_id,
        attempt: job.attempt,
    };
    let run_token = shutdown.child_token();
    let lost = Arc::new(AtomicBool::new(false));
    let stop_beats = CancellationToken::new();
    let period = Duration::from_secs_f64((job.lease_seconds * env.heartbeat_fraction).max(0.0))
        .max(MIN_HEARTBEAT);
    let beats = tokio::spawn(heartbeat(
        env.clone(),
        job.job_id,
        lease.clone(),
        period,
        stop_beats.clone(),
        lost.clone(),
        run_token.clone(),
    ));

    let input = RunInput {
        parameters: job.parameters.clone(),
        seed: job.seed,
    };
    let ctx = RunContext {
        cancel: run_token,
        threads: env.threads,
    };
    let started = Instant::now();
    let result = tokio::task::spawn_blocking(move || model.run(&input, &ctx))
        .await
        .unwrap_or_else(|panic| Err(ModelError::Failed(format!("the model panicked: {panic}"))));
    let wall = started.elapsed();
    stop_beats.cancel();
    let _ = beats.await;

    if lost.load(Ordering::SeqCst) {
        return JobOutcome::LeaseLost;
    }
    match result {
        Ok(output) => post_result(&env, &job, output, wall).await,
        Err(ModelError::Cancelled) => release(&env, &job, &lease).await,
        Err(ModelError::Failed(error)) => {
            post_failure(&env, &job, error, FailureKind::Simulation).await
        }
    }
}

async fn post_result(
    env: &JobEnv,
    job: &LeasedJob,
    output: RunOutput,
    wall: Duration,
) -> JobOutcome {
    let wall_time_s = wall.as_secs_f64();
    let secrets = &env.policy.secrets;
    let mut curve = output.curve;
    curve.series = curve
        .series
        .into_iter()
        .map(|(name, values)| (secrets.scrub(&name), values))
        .collect();
    let body = JobResult {
        worker_id: env.worker_id,
        attempt: job.attempt,
        curve,
        diagnostics: Diagnostics {
            wall_time_s,
            particle_steps_per_second: output
                .particle_steps
                .filter(|_| wall_time_s > 0.0)
                .map(|n| n / wall_time_s),
            warnings: output.warnings.iter().map(|w| secrets.report(w)).collect(),
        },
    };
    let what = format!("job {}: posting the result", job.job_id);
    let posted = with_patience(backoff(env, job), env.report_patience, &what, || {
        env.client.result(job.job_id, &body)
    })
    .await;
    match posted {
        Ok(_) => {
            tracing::info!(
                "{}",
                done_message(
                    job.job_id,
                    wall,
                    body.curve.x.len(),
                    &body.diagnostics.warnings
                )
            );
            JobOutcome::Completed
        }
        Err(e) if e.status() == Some(409) => {
            tracing::warn!("{what}: {e}");
            JobOutcome::Stale
        }
        // The coordinator refused the curve itself (e.g. 422): report that as
        // the run's failure rather than leaving the lease to expire.
        Err(ClientError::Status {
            status: 422,
            message,
            ..
        }) => {
            post_failure(
                env,
                job,
                format!("the coordinator rejected the curve: {message}"),
                FailureKind::Simulation,
            )
            .await
        }
        Err(e) => {
            tracing::error!("{what}: giving up: {e}");
            JobOutcome::Unreported
        }
    }
}

/// The log line of an accepted result, e.g. "job 12 done in 3.2 s: 54
/// points, 1 warning: …".
fn done_message(job_id: i64, wall: Duration, points: usize, warnings: &[String]) -> String {
    let mut line = format!(
        "job {job_id} done in {:.1} s: {points} point{}",
        wall.as_secs_f64(),
        if points == 1 { "" } else { "s" }
    );
    match warnings {
        [] => {}
        [one] => line += &format!(", 1 warning: {one}"),
        many => line += &format!(", {} warnings: {}", many.len(), many.join("; ")),
    }
    line
}

async fn post_failure(
    env: &JobEnv,
    job: &LeasedJob,
    error: String,
    kind: FailureKind,
) -> JobOutcome {
    let error = env.policy.secrets.report(&error);
    match kind {
        FailureKind::Simulation => tracing::warn!("job {}: simulation failed: {error}", job.job_id),
        FailureKind::NotAllowed => tracing::warn!("job {}: refused: {error}", job.job_id),
    }
    let body = JobFailure {
        worker_id: env.worker_id,
        attempt: job.attempt,
        error,
        kind,
    };
    let what = format!("job {}: posting the failure", job.job_id);
    match with_patience(backoff(env, job), env.report_patience, &what, || {
        env.client.failure(job.job_id, &body)
    })
    .await
    {
        Ok(_) => JobOutcome::Failed,
        Err(e) if e.status() == Some(409) => {
            tracing::warn!("{what}: {e}");
            JobOutcome::Stale
        }
        Err(e) => {
            tracing::error!("{what}: giving up: {e}");
            JobOutcome::Unreported
        }
    }
}

async fn release(env: &JobEnv, job: &LeasedJob, lease: &LeaseRef) -> JobOutcome {
    let what = format!("job {}: releasing the lease", job.job_id);
    match with_patience(backoff(env, job), env.shutdown_grace, &what, || {
        env.client.release(job.job_id, lease)
    })
    .await
    {
        Ok(_) => {
            tracing::info!("job {}: handed back unfinished", job.job_id);
            JobOutcome::Released
        }
        Err(e) if e.status() == Some(409) => {
            tracing::warn!("{what}: {e}");
            JobOutcome::LeaseLost
        }
        Err(e) => {
            // The lease will simply expire on the coordinator.
            tracing::warn!("{what}: {e}");
            JobOutcome::Unreported
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_finished_job_is_logged_in_words_with_its_points_and_warnings() {
        let wall = Duration::from_millis(3_240);
        assert_eq!(
            done_message(12, wall, 54, &[]),
            "job 12 done in 3.2 s: 54 points"
        );
        assert_eq!(
            done_message(3, wall, 1, &["K/U high".into()]),
            "job 3 done in 3.2 s: 1 point, 1 warning: K/U high"
        );
        assert_eq!(
            done_message(4, wall, 2, &["a".into(), "b".into()]),
            "job 4 done in 3.2 s: 2 points, 2 warnings: a; b"
        );
    }
}
