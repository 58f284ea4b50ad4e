//! `smectite serve`: the coordinator (REST API, job queue, scheduler).

use anyhow::Context;
use clap::Args;
use smectite_coordinator::{Coordinator, ServeConfig, TlsFiles, TlsListener};
use std::net::SocketAddr;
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
    /// Accept requests without tokens (local development only; binds
    /// loopback addresses only).
    #[arg(long)]
    insecure_dev: bool,
    /// PEM certificate chain to serve HTTPS with (needs --tls-key).
    #[arg(
        long,
        env = "SMECTITE_TLS_CERT",
        hide_env_values = true,
        requires = "tls_key"
    )]
    tls_cert: Option<PathBuf>,
    /// PEM private key of --tls-cert.
    #[arg(
        long,
        env = "SMECTITE_TLS_KEY",
        hide_env_values = true,
        requires = "tls_cert"
    )]
    tls_key: Option<PathBuf>,
    /// Serve plain HTTP on a non-loopback address (tokens then cross the
    /// network in clear; for a network that is private end to end).
    #[arg(long)]
    allow_plain_http: bool,
    /// Largest request body accepted, bytes.
    #[arg(long, default_value_t = 4 << 20)]
    body_limit_bytes: usize,
    /// Refuse the submission of campaigns whose model.kind is `command` (422);
    /// campaigns already stored are not affected.
    #[arg(long, env = "SMECTITE_REFUSE_COMMAND_MODELS", hide_env_values = true)]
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

    fn tls(&self) -> Option<TlsFiles> {
        match (&self.tls_cert, &self.tls_key) {
            (Some(cert), Some(key)) => Some(TlsFiles {
                cert: cert.clone(),
                key: key.clone(),
            }),
            _ => None,
        }
    }
}

/// Refuses a bound address the options do not allow: `--insecure-dev` only
/// on loopback, and plain HTTP off loopback only with `--allow-plain-http`.
fn check_bind(
    addr: SocketAddr,
    tls: bool,
    allow_plain_http: bool,
    insecure_dev: bool,
) -> anyhow::Result<()> {
    let loopback = addr.ip().is_loopback();
    if insecure_dev && !loopback {
        anyhow::bail!(
            "--listen {addr}: --insecure-dev accepts requests without tokens, so it binds \
             loopback addresses only (e.g. 127.0.0.1:8080)"
        );
    }
    if !tls && !loopback && !allow_plain_http {
        anyhow::bail!(
            "--listen {addr}: refusing plain HTTP on a non-loopback address (tokens would \
             cross the network in clear): give --tls-cert and --tls-key, or --allow-plain-http"
        );
    }
    Ok(())
}

/// Runs the coordinator until SIGINT or SIGTERM.
pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    crate::logging::init();
    let config = args.config()?;
    let tls = args.tls().map(|files| files.server_config()).transpose()?;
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
        let addr = listener.local_addr()?;
        check_bind(
            addr,
            tls.is_some(),
            args.allow_plain_http,
            config.insecure_dev,
        )?;
        match tls {
            Some(tls) => {
                tracing::info!("coordinator listening on https://{addr}");
                let listener = TlsListener::new(listener, tls)?;
                smectite_coordinator::serve(coordinator, listener, shutdown_signal()).await?;
            }
            None => {
                tracing::info!("coordinator listening on http://{addr}");
                smectite_coordinator::serve(coordinator, listener, shutdown_signal()).await?;
            }
        }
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

#[cfg(test)]
mod tests {
    use super::check_bind;

    fn addr(s: &str) -> std::net::SocketAddr {
        s.parse().unwrap()
    }

    #[test]
    fn plain_http_is_refused_off_loopback_unless_allowed() {
        assert!(check_bind(addr("127.0.0.1:8080"), false, false, false).is_ok());
        assert!(check_bind(addr("[::1]:8080"), false, false, false).is_ok());
        let err = check_bind(addr("0.0.0.0:8080"), false, false, false).unwrap_err();
        assert!(err.to_string().contains("--allow-plain-http"), "{err}");
        assert!(check_bind(addr("0.0.0.0:8080"), false, true, false).is_ok());
        assert!(check_bind(addr("10.1.2.3:8080"), true, false, false).is_ok());
    }

    #[test]
    fn insecure_dev_binds_loopback_only_whatever_else_is_given() {
        assert!(check_bind(addr("127.0.0.1:8080"), false, false, true).is_ok());
        for (tls, plain) in [(false, true), (true, false), (true, true)] {
            let err = check_bind(addr("0.0.0.0:8080"), tls, plain, true).unwrap_err();
            assert!(err.to_string().contains("loopback"), "{err}");
        }
    }
}
