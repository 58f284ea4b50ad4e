//! The worker's settings, with the defaults a cluster deployment wants; tests
//! shorten the intervals.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::time::Duration;

use thiserror::Error;

/// What the worker does with its running jobs when told to stop (SIGTERM) or
/// when its maximum run time is reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShutdownPolicy {
    /// Cancel the runs and hand the leases back at once (no attempt is
    /// counted against the jobs): right for preemption and Slurm time limits.
    #[default]
    Release,
    /// Finish the running jobs and post their results, then exit.
    Finish,
}

/// An invalid setting, naming the field and what was expected.
#[derive(Debug, Error, PartialEq)]
#[error("worker setting {field}: {expected}")]
pub struct ConfigError {
    /// The setting.
    pub field: &'static str,
    /// What it must be.
    pub expected: String,
}

/// Everything [`crate::run`] needs.
#[derive(Debug, Clone)]
pub struct WorkerConfig {
    /// Base URL of the coordinator, e.g. `http://10.0.0.5:8080`.
    pub coordinator: String,
    /// A worker-scope bearer token.
    pub token: String,
    /// A PEM file of CA certificates trusted for an HTTPS coordinator, beside
    /// the system's roots.
    pub ca_cert: Option<PathBuf>,
    /// Name reported at registration.
    pub name: String,
    /// Host reported at registration.
    pub host: String,
    /// Labels reported at registration (e.g. Slurm job and array task ids).
    pub labels: BTreeMap<String, String>,
    /// Jobs run at once.
    pub slots: usize,
    /// Threads each job may use.
    pub threads_per_job: usize,
    /// Programs `command` jobs may start (`--allow-command`), matched exactly
    /// as a campaign writes `model.program`; empty refuses the `command` kind.
    pub allowed_commands: BTreeSet<String>,
    /// Exit after this long with no job running and none to lease.
    pub idle_timeout: Duration,
    /// Stop taking work after this long (then drain as on SIGTERM).
    pub max_run_time: Option<Duration>,
    /// What to do with running jobs on SIGTERM or at `max_run_time`.
    pub on_shutdown: ShutdownPolicy,
    /// Heartbeat period as a fraction of the lease length, in (0, 1).
    pub heartbeat_fraction: f64,
    /// Longest wait between two lease requests when there is no work (the
    /// coordinator's `retry_after_s` is obeyed when shorter).
    pub poll_interval: Duration,
    /// First retry delay when the coordinator cannot be reached.
    pub backoff_base: Duration,
    /// Longest retry delay; also bounds a `Retry-After` the coordinator sends.
    pub backoff_cap: Duration,
    /// Timeout of one HTTP request.
    pub request_timeout: Duration,
    /// How long a finished run keeps trying to post its result (or a failure)
    /// while the coordinator is away, before giving up on it.
    pub report_patience: Duration,
    /// How long releases are retried during shutdown.
    pub shutdown_grace: Duration,
    /// Seed of the backoff jitter.
    pub seed: u64,
}

/// The cores this process may use (1 if unknown).
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The host name, or `"unknown-host"`.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown-host".to_string())
}

impl WorkerConfig {
    /// Defaults for a worker of `coordinator` using `token`: one job per core,
    /// ten minutes of idleness, releasing leases on shutdown, no `command`
    /// program allowed.
    pub fn new(coordinator: &str, token: &str) -> Self {
        let host = host_name();
        Self {
            coordinator: coordinator.to_string(),
            token: token.to_string(),
            ca_cert: None,
            name: format!("{host}-{}", std::process::id()),
            host,
            labels: BTreeMap::new(),
            slots: available_cores(),
            threads_per_job: 1,
            allowed_commands: BTreeSet::new(),
            idle_timeout: Duration::from_secs(600),
            max_run_time: None,
            on_shutdown: ShutdownPolicy::Release,
            heartbeat_fraction: 1.0 / 3.0,
            poll_interval: Duration::from_secs(5),
            backoff_base: Duration::from_millis(250),
            backoff_cap: Duration::from_secs(30),
            request_timeout: Duration::from_secs(30),
            report_patience: Duration::from_secs(600),
            shutdown_grace: Duration::from_secs(20),
            seed: u64::from(std::process::id()),
        }
    }

    /// Check every setting; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |field, expected: &str| {
            Err(ConfigError {
                field,
                expected: expected.to_string(),
            })
        };
        if !(self.coordinator.starts_with("http://") || self.coordinator.starts_with("https://")) {
            return err("coordinator", "an http:// or https:// URL");
        }
        if self.token.is_empty() {
            return err("token", "a non-empty worker token");
        }
        if self.slots == 0 {
            return err("slots", "at least 1");
        }
        if self.threads_per_job == 0 {
            return err("threads_per_job", "at least 1");
        }
        if self.allowed_commands.iter().any(|p| p.trim().is_empty()) {
            return err("allow_command", "non-empty program paths");
        }
        if !(self.heartbeat_fraction > 0.0 && self.heartbeat_fraction < 1.0) {
            return err("heartbeat_fraction", "a fraction strictly between 0 and 1");
        }
        for (field, d) in [
            ("idle_timeout", self.idle_timeout),
            ("poll_interval", self.poll_interval),
            ("backoff_base", self.backoff_base),
            ("request_timeout", self.request_timeout),
        ] {
            if d.is_zero() {
                return err(field, "a positive duration");
            }
        }
        if self.backoff_cap < self.backoff_base {
            return err("backoff_cap", "at least backoff_base");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(
            WorkerConfig::new("http://127.0.0.1:8080", "t").validate(),
            Ok(())
        );
    }

    #[test]
    fn each_bad_setting_is_named() {
        let base = WorkerConfig::new("http://127.0.0.1:8080", "t");
        type Spoil = fn(&mut WorkerConfig);
        let cases: [(&str, Spoil); 7] = [
            ("coordinator", |c| c.coordinator = "127.0.0.1:8080".into()),
            ("token", |c| c.token.clear()),
            ("slots", |c| c.slots = 0),
            ("allow_command", |c| {
                c.allowed_commands.insert(" ".into());
            }),
            ("heartbeat_fraction", |c| c.heartbeat_fraction = 1.0),
            ("idle_timeout", |c| c.idle_timeout = Duration::ZERO),
            ("backoff_cap", |c| c.backoff_cap = Duration::from_millis(1)),
        ];
        for (field, spoil) in cases {
            let mut c = base.clone();
            spoil(&mut c);
            let e = c.validate().unwrap_err();
            assert_eq!(e.field, field);
            assert!(e.to_string().contains(field));
        }
    }
}
