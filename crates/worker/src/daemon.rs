//! The worker's main loop: register, lease while slots are free, run jobs
//! concurrently, and stop on shutdown, at the maximum run time, or when idle.

use std::future::Future;
use std::sync::Arc;
use std::time::Duration;

use serde::Serialize;
use smectite_api::{LeaseRequest, RegisterWorker};
use thiserror::Error;
use tokio::task::JoinSet;
use tokio::time::Instant;
use tokio_util::sync::CancellationToken;

use crate::backoff::Backoff;
use crate::client::{Client, ClientError, ClientSetupError};
use crate::config::{ConfigError, ShutdownPolicy, WorkerConfig};
use crate::job::{self, JobEnv, JobOutcome};
use crate::model::Policy;
use crate::retry::with_patience;
use crate::secrets::Secrets;

/// Why the worker could not run.
#[derive(Debug, Error)]
pub enum WorkerError {
    /// A setting is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The HTTP client could not be built.
    #[error("could not build the HTTP client: {0}")]
    Http(#[from] ClientSetupError),
    /// Registration failed (coordinator unreachable for the whole idle
    /// timeout, or the token was refused).
    #[error("could not register with the coordinator: {0}")]
    Register(ClientError),
    /// The coordinator refused to lease for a reason retrying cannot fix.
    #[error("the coordinator refused to lease jobs: {0}")]
    Lease(ClientError),
}

/// Why the worker stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The shutdown signal arrived.
    Shutdown,
    /// No work for the whole idle timeout.
    Idle,
    /// The maximum run time was reached.
    MaxRunTime,
}

/// What a worker did before it stopped.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct RunSummary {
    /// Why it stopped (`None` only in a default value).
    pub stop: Option<StopReason>,
    /// The id it registered under.
    pub worker_id: i64,
    /// Jobs leased.
    pub leased: usize,
    /// Results posted and accepted.
    pub completed: usize,
    /// Results or failures refused because the attempt no longer held the job.
    pub stale: usize,
    /// Simulation failures and refused jobs posted.
    pub failed: usize,
    /// Leases handed back at shutdown.
    pub released: usize,
    /// Runs abandoned because the lease was lost.
    pub lease_lost: usize,
    /// Outcomes the coordinator could not be told.
    pub unreported: usize,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StopReason::Shutdown => "shutdown requested",
            StopReason::Idle => "idle for the whole idle timeout",
            StopReason::MaxRunTime => "maximum run time reached",
        })
    }
}

/// "worker 7 stopped (idle …): 5 jobs leased, 4 done, 1 failed": the
/// outcomes that happened, in words.
impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "worker {} stopped", self.worker_id)?;
        if let Some(stop) = self.stop {
            write!(f, " ({stop})")?;
        }
        write!(
            f,
            ": {} job{} leased",
            self.leased,
            if self.leased == 1 { "" } else { "s" }
        )?;
        for (n, what) in [
            (self.completed, "done"),
            (self.failed, "failed"),
            (self.stale, "stale (lease gone before the report)"),
            (self.released, "handed back"),
            (self.lease_lost, "abandoned (lease lost)"),
            (self.unreported, "not reported"),
        ] {
            if n > 0 {
                write!(f, ", {n} {what}")?;
            }
        }
        Ok(())
    }
}

impl RunSummary {
    fn count(&mut self, outcome: JobOutcome) {
        let counter = match outcome {
            JobOutcome::Completed => &mut self.completed,
            JobOutcome::Stale => &mut self.stale,
            JobOutcome::Failed => &mut self.failed,
            JobOutcome::Released => &mut self.released,
            JobOutcome::LeaseLost => &mut self.lease_lost,
            JobOutcome::Unreported => &mut self.unreported,
        };
        *counter += 1;
    }
}

/// Registers, and returns what the jobs share: the id, and a client carrying
/// the worker secret.
async fn register(
    config: &WorkerConfig,
    client: &Client,
    backoff: &mut Backoff,
) -> Result<Arc<JobEnv>, WorkerError> {
    let body = RegisterWorker {
        name: config.name.clone(),
        host: config.host.clone(),
        slots: u32::try_from(config.slots).unwrap_or(u32::MAX),
        labels: config.labels.clone(),
    };
    let reply = with_patience(backoff.clone(), config.idle_timeout, "registering", || {
        client.register(&body)
    })
    .await
    .map_err(WorkerError::Register)?;
    backoff.reset();
    tracing::info!(
        "registered as worker {} with {} slots",
        reply.worker_id,
        config.slots
    );
    Ok(Arc::new(JobEnv {
        client: client.with_worker_secret(&reply.worker_secret),
        worker_id: reply.worker_id,
        threads: config.threads_per_job,
        policy: Policy {
            allowed_commands: config.allowed_commands.clone(),
            secrets: Secrets::new([config.token.clone(), reply.worker_secret]),
        },
        heartbeat_fraction: config.heartbeat_fraction,
        report_patience: config.report_patience,
        shutdown_grace: config.shutdown_grace,
        backoff: (config.backoff_base, config.backoff_cap),
    }))
}

/// Run the worker until `shutdown` resolves, the maximum run time passes, or
/// it has been idle for the idle timeout. Always drains its jobs (per
/// [`WorkerConfig::on_shutdown`]) before returning.
pub async fn run(
    config: WorkerConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<RunSummary, WorkerError> {
    config.validate()?;
    let anonymous = Client::new(
        &config.coordinator,
        &config.token,
        config.request_timeout,
        config.ca_cert.as_deref(),
    )?;
    let mut backoff = Backoff::new(config.backoff_base, config.backoff_cap, config.seed);
    let mut env = register(&config, &anonymous, &mut backoff).await?;
    let release_all = CancellationToken::new();

    let started = Instant::now();
    let deadline = config.max_run_time.map(|d| started + d);
    let mut summary = RunSummary {
        worker_id: env.worker_id,
        ..RunSummary::default()
    };
    let mut running: JoinSet<JobOutcome> = JoinSet::new();
    let mut last_activity = started;
    let mut next_lease = started;
    let mut stop: Option<StopReason> = None;
    tokio::pin!(shutdown);

    loop {
        let free = config.slots.saturating_sub(running.len());
        if stop.is_none() && free > 0 && Instant::now() >= next_lease {
            let request = LeaseRequest {
                worker_id: env.worker_id,
                max_jobs: u32::try_from(free).unwrap_or(u32::MAX),
            };
            match env.client.lease(&request).await {
                Ok(reply) => {
                    backoff.reset();
                    if reply.jobs.is_empty() {
                        let wait = Duration::from_secs_f64(reply.retry_after_s.max(0.0));
                        next_lease = Instant::now() + wait.min(config.poll_interval);
                    } else {
                        last_activity = Instant::now();
                        summary.leased += reply.jobs.len();
                        for leased in reply.jobs {
                            tracing::info!(
                                "job {} (campaign {}, iteration {}, sample {}, attempt {}) leased",
                                leased.job_id,
                                leased.campaign_id,
                                leased.iteration,
                                leased.index,
                                leased.attempt
                            );
                            running.spawn(job::run(env.clone(), leased, release_all.clone()));
                        }
                    }
                }
                // The coordinator forgot us (a fresh database: 404) or our
                // secret (401): register again; running jobs keep the old one.
                Err(e) if matches!(e.status(), Some(404 | 401)) => {
                    tracing::warn!("{e}; registering again");
                    env = register(&config, &anonymous, &mut backoff).await?;
                }
                Err(e) if e.is_retryable() => {
                    let delay = backoff.next_delay_honouring(e.retry_after());
                    tracing::warn!("leasing: {e}; retrying in {delay:.1?}");
                    next_lease = Instant::now() + delay;
                }
                Err(e) => {
                    release_all.cancel();
                    while running.join_next().await.is_some() {}
                    return Err(WorkerError::Lease(e));
                }
            }
        }

        if stop.is_none() && running.is_empty() && last_activity.elapsed() >= config.idle_timeout {
            tracing::info!("idle for {:?}; exiting", config.idle_timeout);
            stop = Some(StopReason::Idle);
        }
        if stop.is_none() && deadline.is_some_and(|d| Instant::now() >= d) {
            tracing::info!("maximum run time reached; draining");
            stop = Some(StopReason::MaxRunTime);
            if config.on_shutdown == ShutdownPolicy::Release {
                release_all.cancel();
            }
        }
        if stop.is_some() && running.is_empty() {
            break;
        }

        // Sleep until the next thing to do: a lease, the idle or run-time limit.
        let mut wake = last_activity + config.idle_timeout;
        if running.len() < config.slots {
            wake = wake.min(next_lease);
        }
        if let Some(d) = deadline {
            wake = wake.min(d);
        }
        tokio::select! {
            _ = &mut shutdown, if stop.is_none() => {
                tracing::info!("shutdown requested; {} running job(s), policy {:?}", running.len(), config.on_shutdown);
                stop = Some(StopReason::Shutdown);
                if config.on_shutdown == ShutdownPolicy::Release {
                    release_all.cancel();
                }
            }
            Some(done) = running.join_next(), if !running.is_empty() => {
                last_activity = Instant::now();
                match done {
                    Ok(outcome) => summary.count(outcome),
                    Err(e) => {
                        tracing::error!("a job task failed: {e}");
                        summary.unreported += 1;
                    }
                }
            }
            _ = tokio::time::sleep_until(wake), if stop.is_none() => {}
        }
    }
    summary.stop = stop;
    summary.worker_id = env.worker_id;
    tracing::info!("{summary}");
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stop_summary_reads_as_words_with_only_the_outcomes_that_happened() {
        let summary = RunSummary {
            stop: Some(StopReason::Idle),
            worker_id: 7,
            leased: 5,
            completed: 4,
            failed: 1,
            ..RunSummary::default()
        };
        assert_eq!(
            summary.to_string(),
            "worker 7 stopped (idle for the whole idle timeout): 5 jobs leased, 4 done, 1 failed"
        );
        let one = RunSummary {
            stop: Some(StopReason::Shutdown),
            worker_id: 2,
            leased: 1,
            released: 1,
            ..RunSummary::default()
        };
        assert_eq!(
            one.to_string(),
            "worker 2 stopped (shutdown requested): 1 job leased, 1 handed back"
        );
    }
}
