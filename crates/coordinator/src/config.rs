//! What `serve` needs: the database, the tokens and the limits.

use crate::{ApiError, Tokens};
use std::path::PathBuf;
use std::time::Duration;

/// Coordinator settings.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// The SQLite file (created if missing).
    pub db: PathBuf,
    /// The user-scope token (campaigns and reads).
    pub user_token: Option<String>,
    /// The worker-scope token (leases and results).
    pub worker_token: Option<String>,
    /// Accept any request without a token (local development only).
    pub insecure_dev: bool,
    /// Largest request body accepted, bytes.
    pub body_limit_bytes: usize,
    /// How often the scheduler expires leases and checks iterations.
    pub tick: Duration,
    /// Refuse campaigns whose `model.kind` is `command` (422), so no user
    /// token can ask workers to start an external program.
    pub refuse_command_models: bool,
}

impl ServeConfig {
    /// Defaults for a database path: no tokens, 4 MiB bodies, 1 s tick,
    /// `command` campaigns accepted.
    pub fn new(db: impl Into<PathBuf>) -> Self {
        Self {
            db: db.into(),
            user_token: None,
            worker_token: None,
            insecure_dev: false,
            body_limit_bytes: 4 << 20,
            tick: Duration::from_secs(1),
            refuse_command_models: false,
        }
    }

    /// The hashed tokens; refuses a configuration without both tokens
    /// (unless `insecure_dev`) or with the same token for both scopes.
    pub fn tokens(&self) -> Result<Tokens, ApiError> {
        match (&self.user_token, &self.worker_token) {
            (Some(u), Some(w)) => Tokens::new(u, w),
            _ if self.insecure_dev => Ok(Tokens::insecure()),
            _ => Err(ApiError::config(
                "both a user token and a worker token are required (SMECTITE_USER_TOKEN and \
                 SMECTITE_WORKER_TOKEN, or a token file); pass --insecure-dev to run without",
            )),
        }
    }
}
