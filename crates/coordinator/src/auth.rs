//! Bearer tokens with two scopes, and per-worker secrets: a worker-scope
//! request after registration must also carry, in `X-Smectite-Worker-Secret`,
//! the secret of the `worker_id` it names, so one worker cannot act on
//! another's leases. Only SHA-256 digests are kept, and they are compared in
//! constant time.

use crate::{ApiError, AppState};
use axum::extract::{Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::middleware::Next;
use axum::response::Response;
use sha2::{Digest, Sha256};
use smectite_api::WORKER_SECRET_HEADER;
use std::fmt::Write;

/// Random bytes in a worker secret.
const WORKER_SECRET_BYTES: usize = 32;

/// Who a token speaks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Campaigns and reads.
    User,
    /// Worker registration, leases and results.
    Worker,
}

impl Scope {
    fn name(self) -> &'static str {
        match self {
            Scope::User => "user",
            Scope::Worker => "worker",
        }
    }
}

/// The accepted tokens, hashed.
#[derive(Debug, Clone)]
pub struct Tokens {
    /// `None`: development mode, every request is let through.
    digests: Option<[[u8; 32]; 2]>,
}

impl Tokens {
    /// Distinct, non-empty user and worker tokens.
    pub fn new(user: &str, worker: &str) -> Result<Self, ApiError> {
        let (user, worker) = (user.trim(), worker.trim());
        if user.is_empty() || worker.is_empty() {
            return Err(ApiError::config(
                "the user and worker tokens must not be empty",
            ));
        }
        if user == worker {
            return Err(ApiError::config(
                "the user and worker tokens must differ, or scopes mean nothing",
            ));
        }
        Ok(Self {
            digests: Some([digest(user), digest(worker)]),
        })
    }

    /// No authentication at all (`--insecure-dev`).
    pub fn insecure() -> Self {
        Self { digests: None }
    }

    /// Checks an `Authorization` header value for `scope`.
    pub fn check(&self, header: Option<&str>, scope: Scope) -> Result<(), ApiError> {
        let Some([user, worker]) = &self.digests else {
            return Ok(());
        };
        let unauthorized = |m: &str| ApiError::new(StatusCode::UNAUTHORIZED, m);
        let header = header.ok_or_else(|| {
            unauthorized("missing Authorization header: expected `Bearer <token>`")
        })?;
        let token = header
            .strip_prefix("Bearer ")
            .ok_or_else(|| unauthorized("Authorization header: expected `Bearer <token>`"))?;
        let d = digest(token.trim());
        let (is_user, is_worker) = (ct_eq(&d, user), ct_eq(&d, worker));
        let granted = match scope {
            Scope::User => is_user,
            Scope::Worker => is_worker,
        };
        if granted {
            Ok(())
        } else if is_user || is_worker {
            Err(ApiError::new(
                StatusCode::FORBIDDEN,
                format!("this endpoint needs the {} token", scope.name()),
            ))
        } else {
            Err(unauthorized("the bearer token is not valid"))
        }
    }
}

/// A fresh worker secret (hex) and its digest, from the operating system's
/// random source.
pub(crate) fn new_worker_secret() -> Result<(String, [u8; 32]), ApiError> {
    let mut bytes = [0u8; WORKER_SECRET_BYTES];
    getrandom::fill(&mut bytes).map_err(|e| {
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("no randomness for a worker secret: {e}"),
        )
    })?;
    let secret = bytes.iter().fold(String::new(), |mut hex, b| {
        let _ = write!(hex, "{b:02x}");
        hex
    });
    let d = digest(&secret);
    Ok((secret, d))
}

/// Checks that `headers` carry the secret of `worker_id`: 401 when the header
/// is missing (or the worker registered before secrets existed), 404 when the
/// worker never registered, 409 when the secret is another worker's.
pub(crate) async fn check_worker_secret(
    state: &AppState,
    headers: &HeaderMap,
    worker_id: i64,
) -> Result<(), ApiError> {
    let unauthorized = |m: String| ApiError::new(StatusCode::UNAUTHORIZED, m);
    let secret = headers
        .get(WORKER_SECRET_HEADER)
        .and_then(|v| v.to_str().ok())
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .ok_or_else(|| {
            unauthorized(format!(
                "missing {WORKER_SECRET_HEADER} header: expected the worker_secret answered by POST /api/v1/workers"
            ))
        })?;
    let stored = state.store.worker_secret_digest(worker_id).await?;
    let Some(stored) = stored.and_then(|d| <[u8; 32]>::try_from(d).ok()) else {
        return Err(unauthorized(format!(
            "worker_id {worker_id} has no secret (registered by an older coordinator): register again"
        )));
    };
    if !ct_eq(&digest(secret), &stored) {
        return Err(ApiError::conflict(format!(
            "worker_id {worker_id}: the {WORKER_SECRET_HEADER} is not this worker's; \
             a worker acts only on its own leases, and nothing was done"
        )));
    }
    Ok(())
}

fn digest(token: &str) -> [u8; 32] {
    Sha256::digest(token.as_bytes()).into()
}

/// Equality whose time does not depend on where the inputs differ.
fn ct_eq(a: &[u8; 32], b: &[u8; 32]) -> bool {
    std::hint::black_box(a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y))) == 0
}

async fn require(
    state: &AppState,
    req: Request,
    next: Next,
    scope: Scope,
) -> Result<Response, ApiError> {
    let header = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok());
    state.tokens.check(header, scope)?;
    Ok(next.run(req).await)
}

/// Middleware: the request must carry the user token.
pub(crate) async fn require_user(
    State(state): State<AppState>,
    req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    require(&state, req, next, Scope::User).await
}

/// Middleware: the request must carry the worker token.
pub(crate) async fn require_worker(
    State(state): State<AppState>,
    req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    require(&state, req, next, Scope::Worker).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scopes_are_kept_apart() {
        let t = Tokens::new("u-secret", "w-secret").unwrap();
        assert!(t.check(Some("Bearer u-secret"), Scope::User).is_ok());
        assert_eq!(
            t.check(Some("Bearer w-secret"), Scope::User)
                .unwrap_err()
                .status,
            StatusCode::FORBIDDEN
        );
        assert_eq!(
            t.check(Some("Bearer nope"), Scope::Worker)
                .unwrap_err()
                .status,
            StatusCode::UNAUTHORIZED
        );
        assert_eq!(
            t.check(None, Scope::Worker).unwrap_err().status,
            StatusCode::UNAUTHORIZED
        );
        assert_eq!(
            t.check(Some("Basic abc"), Scope::User).unwrap_err().status,
            StatusCode::UNAUTHORIZED
        );
        assert!(Tokens::new("same", "same").is_err());
        assert!(Tokens::insecure().check(None, Scope::User).is_ok());
    }

    #[test]
    fn worker_secrets_are_fresh_hex_and_hashed() {
        let (a, da) = new_worker_secret().unwrap();
        let (b, db) = new_worker_secret().unwrap();
        assert_eq!(a.len(), 2 * WORKER_SECRET_BYTES);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()), "{a}");
        assert_ne!(a, b, "two registrations never share a secret");
        assert_eq!(da, digest(&a));
        assert!(!ct_eq(&da, &db));
    }
}
