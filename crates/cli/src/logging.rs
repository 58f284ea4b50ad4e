//! The log subscriber of the long-running commands (`serve`, `worker`):
//! `RUST_LOG` filtering (default `info`) on standard error, coloured only
//! when standard error is a terminal, so a log written to a file has no
//! escape codes.

use std::io::IsTerminal;

/// Installs the subscriber.
pub fn init() {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .init();
}
