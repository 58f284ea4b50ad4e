//! The worker daemon: lease a job, simulate it, report the curve.
//!
//! [`run`] registers with a coordinator, leases up to `slots` jobs, runs each
//! on a blocking thread (simulations never run on the async runtime), sends
//! heartbeats at a fraction of the lease, and posts the curve with run
//! diagnostics, or the error. A coordinator that is away is retried with
//! capped, seeded-jitter exponential backoff. It stops on the shutdown signal
//! (handing back or finishing its leases, see [`ShutdownPolicy`]), at the
//! maximum run time, or after the idle timeout, so a batch allocation is not
//! held without work.
//!
//! Model kinds live in [`model`]: `synthetic` (the analytic test model),
//! `dem_oedometer` (the built-in DEM engine) and `command` (an external
//! simulator that writes a CSV curve), which runs only the programs the worker
//! was started with ([`WorkerConfig::allowed_commands`]); a job asking for
//! another is failed at once as not allowed. Error texts posted back are
//! scrubbed of the worker's token and secret and capped ([`secrets`]).

mod backoff;
mod client;
mod config;
mod daemon;
mod job;
pub mod labels;
pub mod model;
mod retry;
pub mod secrets;

pub use backoff::Backoff;
pub use client::{Client, ClientError, ClientSetupError, trust_ca_file};
pub use config::{ConfigError, ShutdownPolicy, WorkerConfig, available_cores, host_name};
pub use daemon::{RunSummary, StopReason, WorkerError, run};
