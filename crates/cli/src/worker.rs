//! `smectite worker`: the worker daemon on the command line. Runs until
//! SIGTERM/SIGINT, the idle timeout or the maximum run time, then exits 0 and
//! prints its summary as one JSON line on stdout. `command` jobs run only the
//! programs given with `--allow-command`; the process is made non-dumpable
//! first, so those programs cannot read its token from /proc.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::{Args, ValueEnum};
use smectite_worker::{ShutdownPolicy, WorkerConfig};

/// What to do with running jobs on SIGTERM.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum OnSigterm {
    /// Cancel the runs and hand the leases back (no attempt counted).
    Release,
    /// Finish the running jobs and post their results first.
    Finish,
}

/// Options of `smectite worker`.
#[derive(Debug, Args)]
pub struct WorkerArgs {
    /// Coordinator base URL, e.g. http://login2:8080.
    #[arg(long, env = "SMECTITE_COORDINATOR", hide_env_values = true)]
    coordinator: String,
    /// Worker-scope token (prefer the environment variable: argv is visible in ps).
    #[arg(long, env = "SMECTITE_WORKER_TOKEN", hide_env_values = true)]
    token: String,
    /// PEM file of the CA that signed an HTTPS coordinator's certificate
    /// (trusted beside the system's roots).
    #[arg(long, env = "SMECTITE_CA_CERT", hide_env_values = true)]
    ca_cert: Option<PathBuf>,
    /// Jobs run at once [default: cores / threads per job].
    #[arg(long)]
    slots: Option<usize>,
    /// Threads each job may use.
    #[arg(long, default_value_t = 1)]
    threads_per_job: usize,
    /// A program `command` jobs may start, exactly as campaigns write
    /// `model.program` (repeat for several; the environment variable takes a
    /// `:`-separated list). None: `command` jobs are refused as not allowed.
    #[arg(
        long = "allow-command",
        value_name = "PATH",
        env = "SMECTITE_ALLOW_COMMAND",
        hide_env_values = true,
        value_delimiter = ':'
    )]
    allow_command: Vec<String>,
    /// Seconds with no job running and none to lease before exiting.
    #[arg(long, default_value = "600", value_parser = seconds)]
    idle_timeout: Duration,
    /// Seconds after which the worker stops taking work and drains.
    #[arg(long, value_parser = seconds)]
    max_run_time: Option<Duration>,
    /// On SIGTERM (and at the maximum run time): release or finish running jobs.
    #[arg(long, value_enum, default_value_t = OnSigterm::Release)]
    on_sigterm: OnSigterm,
    /// Name reported to the coordinator [default: host-pid].
    #[arg(long)]
    name: Option<String>,
    /// Longest wait, seconds, between lease requests when there is no work.
    #[arg(long, default_value = "5", value_parser = seconds)]
    poll_interval: Duration,
    /// Largest retry delay, seconds, while the coordinator is unreachable or
    /// answers 503 (its `Retry-After` is waited up to this cap).
    #[arg(long, default_value = "30", value_parser = seconds)]
    backoff_cap: Duration,
    /// Seconds a finished run keeps retrying to post its result.
    #[arg(long, default_value = "600", value_parser = seconds)]
    report_patience: Duration,
    /// Timeout of one HTTP request, seconds.
    #[arg(long, default_value = "30", value_parser = seconds)]
    request_timeout: Duration,
    /// Seed of the retry jitter [default: the process id].
    #[arg(long)]
    seed: Option<u64>,
}

/// A duration in (fractional) seconds.
fn seconds(text: &str) -> Result<Duration, String> {
    text.parse::<f64>()
        .ok()
        .and_then(|s| Duration::try_from_secs_f64(s).ok())
        .ok_or_else(|| format!("expected a non-negative number of seconds, got {text:?}"))
}

impl WorkerArgs {
    fn config(self) -> WorkerConfig {
        let mut c = WorkerConfig::new(&self.coordinator, &self.token);
        c.ca_cert = self.ca_cert;
        c.labels = smectite_worker::labels::from_environment();
        c.threads_per_job = self.threads_per_job;
        c.allowed_commands = self.allow_command.into_iter().collect::<BTreeSet<String>>();
        c.slots = self.slots.unwrap_or_else(|| {
            (smectite_worker::available_cores() / self.threads_per_job.max(1)).max(1)
        });
        c.idle_timeout = self.idle_timeout;
        c.max_run_time = self.max_run_time;
        c.on_shutdown = match self.on_sigterm {
            OnSigterm::Release => ShutdownPolicy::Release,
            OnSigterm::Finish => ShutdownPolicy::Finish,
        };
        if let Some(name) = self.name {
            c.name = name;
        }
        c.poll_interval = self.poll_interval;
        c.backoff_cap = self.backoff_cap.max(c.backoff_base);
        c.report_patience = self.report_patience;
        c.request_timeout = self.request_timeout;
        if let Some(seed) = self.seed {
            c.seed = seed;
        }
        c
    }
}

/// Resolves on the first SIGTERM or SIGINT.
async fn termination() {
    use tokio::signal::unix::{SignalKind, signal};
    let (Ok(mut term), Ok(mut int)) = (
        signal(SignalKind::terminate()),
        signal(SignalKind::interrupt()),
    ) else {
        tracing::error!(
            "could not install the signal handlers; only the idle timeout will stop this worker"
        );
        return std::future::pending().await;
    };
    tokio::select! {
        _ = term.recv() => tracing::info!("SIGTERM received"),
        _ = int.recv() => tracing::info!("SIGINT received"),
    }
}

/// Run the worker daemon.
pub fn run(args: WorkerArgs) -> anyhow::Result<()> {
    crate::logging::init();
    smectite_worker::secrets::protect_from_children()
        .context("could not make the worker non-dumpable (prctl PR_SET_DUMPABLE)")?;
    let config = args.config();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    let summary = runtime.block_on(smectite_worker::run(config, termination()))?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}
