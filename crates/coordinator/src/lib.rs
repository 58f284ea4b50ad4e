//! The coordinator: the REST server and the campaign scheduler.
//!
//! [`Coordinator::open`] opens the database; [`serve`] runs the HTTP API and
//! the scheduler on a bound listener until a shutdown signal, so the same
//! code runs as `smectite serve` and embedded in another process.

mod auth;
mod clock;
mod config;
mod csv_out;
mod dashboard;
pub mod discovery;
mod error;
mod extract;
mod metrics;
mod openapi;
mod routes;
mod scheduler;
mod seeds;
mod settings;
mod tls;
mod validate;

pub use auth::{Scope, Tokens};
pub use clock::Clock;
pub use config::ServeConfig;
pub use error::ApiError;
pub use seeds::job_seed;
pub use tls::{TlsFiles, TlsListener};

use smectite_store::Store;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use tokio::sync::{Notify, watch};

/// Shared by every handler and the scheduler.
#[derive(Clone)]
pub(crate) struct AppState {
    store: Store,
    tokens: Arc<Tokens>,
    clock: Clock,
    /// Poked when a job finishes, so the scheduler checks its iteration now.
    wake: Arc<Notify>,
    /// Results refused (409) since start: their attempt did not hold the job.
    refused_results: Arc<AtomicU64>,
    /// Campaigns of the `command` model kind are refused at submission.
    refuse_command_models: bool,
    /// Set when the coordinator closes: discovery workflows stop waiting for jobs.
    closing: Arc<AtomicBool>,
    /// Bumped when a job ends (result, failure) or a discovery is cancelled or the
    /// coordinator closes, so a waiting discovery batch reads its jobs' states only then.
    jobs_changed: Arc<watch::Sender<u64>>,
}

impl AppState {
    /// Wakes every discovery batch waiting on its jobs.
    fn bump_jobs_changed(&self) {
        self.jobs_changed.send_modify(|n| *n = n.wrapping_add(1));
    }
}

/// An opened coordinator: the database, the tokens and the clock.
#[derive(Clone)]
pub struct Coordinator {
    state: AppState,
    body_limit_bytes: usize,
    tick: std::time::Duration,
}

impl Coordinator {
    /// Opens the database named in `config` (creating and migrating it).
    pub async fn open(config: &ServeConfig) -> Result<Self, ApiError> {
        Self::open_with_clock(config, Clock::system()).await
    }

    /// As [`Coordinator::open`], with a given clock (tests drive time by hand).
    pub async fn open_with_clock(config: &ServeConfig, clock: Clock) -> Result<Self, ApiError> {
        let tokens = config.tokens()?;
        let store = Store::open(&config.db).await?;
        Ok(Self {
            state: AppState {
                store,
                tokens: Arc::new(tokens),
                clock,
                wake: Arc::new(Notify::new()),
                refused_results: Arc::new(AtomicU64::new(0)),
                refuse_command_models: config.refuse_command_models,
                closing: Arc::new(AtomicBool::new(false)),
                jobs_changed: Arc::new(watch::channel(0).0),
            },
            body_limit_bytes: config.body_limit_bytes,
            tick: config.tick,
        })
    }

    /// The HTTP API (every route, with authentication and limits). Building
    /// it assembles the OpenAPI document: build once and clone.
    pub fn router(&self) -> axum::Router {
        routes::router(self.state.clone(), self.body_limit_bytes)
    }

    /// The OpenAPI document the router serves at `/api/openapi.json`.
    pub fn openapi(&self) -> utoipa::openapi::OpenApi {
        routes::split(self.state.clone()).1
    }

    /// One scheduler pass: expire stale leases, then advance every running
    /// campaign whose iteration is complete. Returns how many advanced.
    pub async fn schedule_once(&self) -> Result<usize, ApiError> {
        scheduler::pass(&self.state).await
    }

    /// Starts the workflow of every running discovery (after a restart, it finds the
    /// runs already done in the jobs table). Returns how many started.
    pub async fn resume_discoveries(&self) -> Result<usize, ApiError> {
        Ok(discovery::resume_all(&self.state).await?)
    }

    /// Stops the discovery workflows and closes the database.
    pub async fn close(&self) {
        self.state.closing.store(true, Ordering::SeqCst);
        self.state.bump_jobs_changed();
        self.state.store.close().await;
    }
}

/// Serves the API on `listener` (a `tokio::net::TcpListener` for plain
/// HTTP, a [`TlsListener`] for HTTPS) and runs the scheduler until `shutdown`
/// resolves; then stops accepting, finishes requests in flight and closes the
/// database.
pub async fn serve<L, F>(coordinator: Coordinator, listener: L, shutdown: F) -> std::io::Result<()>
where
    L: axum::serve::Listener,
    L::Addr: std::fmt::Debug,
    F: Future<Output = ()> + Send + 'static,
{
    if let Err(e) = coordinator.resume_discoveries().await {
        tracing::error!("could not restart the running discoveries: {e}");
    }
    let (stop_tx, stop_rx) = watch::channel(false);
    let scheduler = tokio::spawn(scheduler::run(
        coordinator.state.clone(),
        coordinator.tick,
        stop_rx,
    ));
    let served = axum::serve(listener, coordinator.router())
        .with_graceful_shutdown(shutdown)
        .await;
    // The receiver lives until the scheduler task ends, so this cannot fail.
    let _ = stop_tx.send(true);
    if let Err(e) = scheduler.await {
        tracing::error!("scheduler task ended abnormally: {e}");
    }
    coordinator.close().await;
    served
}
