//! A coordinator and local workers inside this process: the coordinator
//! library on a SQLite file, served on a loopback port chosen by the system,
//! with fresh random tokens so no other local user can post to it.

use anyhow::Context;
use smectite_coordinator::{Coordinator, ServeConfig, serve};
use smectite_worker::{ShutdownPolicy, WorkerConfig};
use std::hash::{BuildHasher, Hasher};
use std::path::Path;
use std::time::Duration;
use tokio::sync::watch;
use tokio::task::JoinHandle;

/// How often the embedded scheduler looks at the queue: short, since the
/// filter's step between iterations is otherwise idle time.
const SCHEDULER_TICK: Duration = Duration::from_millis(250);

/// A running embedded coordinator.
pub struct Embedded {
    /// Its base URL.
    pub url: String,
    /// The user-scope token.
    pub user_token: String,
    worker_token: String,
    /// Stops the server; sent only once the workers have handed back their leases.
    stop_server: watch::Sender<bool>,
    /// Stops the workers.
    stop_workers: watch::Sender<bool>,
    server: JoinHandle<std::io::Result<()>>,
    workers: Vec<JoinHandle<Result<smectite_worker::RunSummary, smectite_worker::WorkerError>>>,
}

/// 128 random bits as hex, from the process's randomly keyed hasher.
fn random_token() -> String {
    let state = std::collections::hash_map::RandomState::new();
    (0..2)
        .map(|i| {
            let mut h = state.build_hasher();
            h.write_u64(i);
            format!("{:016x}", h.finish())
        })
        .collect()
}

async fn stopped(mut rx: watch::Receiver<bool>) {
    // An error means the sender is gone, which also means stop.
    let _ = rx.wait_for(|stop| *stop).await;
}

impl Embedded {
    /// Opens (or creates) `db` and serves it on 127.0.0.1.
    pub async fn start(db: &Path) -> anyhow::Result<Self> {
        let (user_token, worker_token) = (random_token(), random_token());
        let mut config = ServeConfig::new(db);
        config.user_token = Some(user_token.clone());
        config.worker_token = Some(worker_token.clone());
        config.tick = SCHEDULER_TICK;
        let coordinator = Coordinator::open(&config)
            .await
            .with_context(|| format!("opening the campaign database {}", db.display()))?;
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
            .await
            .context("binding a loopback port")?;
        let url = format!("http://{}", listener.local_addr()?);
        let (stop_server, rx) = watch::channel(false);
        let server = tokio::spawn(serve(coordinator, listener, stopped(rx)));
        Ok(Self {
            url,
            user_token,
            worker_token,
            stop_server,
            stop_workers: watch::channel(false).0,
            server,
            workers: Vec::new(),
        })
    }

    /// Starts one worker running `slots` jobs at once, `threads` engine
    /// threads each, allowed to start `program` for `command` jobs (the
    /// campaign file's own, run by the person who wrote it); it hands its
    /// leases back when stopped.
    pub fn start_workers(&mut self, slots: usize, threads: usize, program: Option<&str>) {
        let mut config = WorkerConfig::new(&self.url, &self.worker_token);
        config.name = format!("calibrate-{}", std::process::id());
        config.slots = slots;
        config.threads_per_job = threads;
        config.allowed_commands = program.map(str::to_string).into_iter().collect();
        // Stopped explicitly, never for idleness (the filter's step between
        // iterations leaves it without work for a moment).
        config.idle_timeout = Duration::from_secs(365 * 86_400);
        config.poll_interval = Duration::from_millis(250);
        config.on_shutdown = ShutdownPolicy::Release;
        self.workers.push(tokio::spawn(smectite_worker::run(
            config,
            stopped(self.stop_workers.subscribe()),
        )));
    }

    /// Stops the workers (their leases go back to the queue), then the server.
    pub async fn shutdown(self) -> anyhow::Result<()> {
        let _ = self.stop_workers.send(true);
        for w in self.workers {
            match w.await {
                Ok(Ok(_)) => {}
                Ok(Err(e)) => tracing::warn!("local worker: {e}"),
                Err(e) => tracing::warn!("local worker task: {e}"),
            }
        }
        let _ = self.stop_server.send(true);
        self.server
            .await
            .context("the coordinator task")?
            .context("the coordinator")?;
        Ok(())
    }
}
