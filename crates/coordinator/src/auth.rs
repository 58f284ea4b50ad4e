//! Bearer tokens with two scopes. Only SHA-256 digests are kept, and they
//! are compared in constant time.

use crate::{ApiError, AppState};
use axum::extract::{Request, State};
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::Response;
use sha2::{Digest, Sha256};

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
}
