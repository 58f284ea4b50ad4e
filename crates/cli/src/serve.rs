//! `smectite serve`: the coordinator (REST API, job queue, scheduler).

use anyhow::Context;
use clap::Args;
use smectite_coordinator::{Coordinator, ServeConfig};
use std::path::PathBuf;

/// Arguments of `smectite serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// The SQLite database (created if missing; only this process opens it).
    #[arg(long)]
    db: PathBuf,
    /// Address to listen on, e.g. 127.0.0.1:8080.
    #[arg(long, default_value = "127.0.0.1:8080")]
    listen: String,
    /// The user-scope token (campaigns and reads).
    #[arg(long, env = "SMECTITE_USER_TOKEN", hide_env_values = true)]
    user_token: Option<String>,
    /// The worker-scope token (leases and results).
    #[arg(long, env = "SMECTITE_WORKER_TOKEN", hide_env_values = true)]
    worker_token: Option<String>,
    /// A TOML file with `user_token = "..."` and `worker_token = "..."`
    /// (used for whichever token is not given otherwise).
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// Accept requests without tokens (local development only).
    #[arg(long)]
    insecure_dev: bool,
    /// Largest request body accepted, bytes.
    #[arg(long, default_value_t = 4 << 20)]
    body_limit_bytes: usize,
    /// Refuse campaigns whose model.kind is `command` (422).
    #[arg(long, env = "SMECTITE_REFUSE_COMMAND_MODELS")]
    refuse_command_models: bool,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TokenFile {
    user_token: Option<String>,
    worker_token: Option<String>,
}

impl ServeArgs {
    fn config(&self) -> anyhow::Result<ServeConfig> {
        let mut config = ServeConfig::new(&self.db);
        config.user_token = self.user_token.clone();
        config.worker_token = self.worker_token.clone();
        if let Some(path) = &self.token_file {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("--token-file {}", path.display()))?;
            let file: TokenFile = toml::from_str(&text)
                .with_context(|| format!("--token-file {}", path.display()))?;
            config.user_token = config.user_token.or(file.user_token);
            config.worker_token = config.worker_token.or(file.worker_token);
        }
        config.insecure_dev = self.insecure_dev;
        config.body_limit_bytes = self.body_limit_bytes;
        config.refuse_command_models = self.refuse_command_models;
        Ok(config)
    }
}

/// Runs the coordinator until SIGINT or SIGTERM.
pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .init();
    let config = args.config()?;
    if config.insecure_dev {
        tracing::warn!("--insecure-dev: every request is accepted without a token");
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("could not start the async runtime")?;
    runtime.block_on(async {
        let coordinator = Coordinator::open(&config).await?;
        let listener = tokio::net::TcpListener::bind(&args.listen)
            .await
            .with_context(|| format!("--listen {}", args.listen))?;
        tracing::info!("coordinator listening on {}", listener.local_addr()?);
        smectite_coordinator::serve(coordinator, listener, shutdown_signal()).await?;
        Ok(())
    })
}

async fn shutdown_signal() {
    use tokio::signal::unix::{SignalKind, signal};
    let (Ok(mut term), Ok(mut int)) = (
        signal(SignalKind::terminate()),
        signal(SignalKind::interrupt()),
    ) else {
        tracing::error!("could not install signal handlers; stop with SIGKILL");
        return std::future::pending().await;
    };
    tokio::select! {
        _ = term.recv() => tracing::info!("SIGTERM received"),
        _ = int.recv() => tracing::info!("SIGINT received"),
    }
}
