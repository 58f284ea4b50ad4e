//! The coordinator's worker endpoints over HTTP. One method per endpoint; no
//! retries here (callers decide, see [`ClientError::is_retryable`]).
//!
//! HTTPS coordinators are verified against the system's roots, plus the CA
//! of `--ca-cert` when given ([`trust_ca_file`], shared with the CLI).

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Serialize;
use serde::de::DeserializeOwned;
use smectite_api::{
    API_PREFIX, ErrorBody, FailureResponse, HeartbeatResponse, JobFailure, JobResult, LeaseRef,
    LeaseRequest, LeaseResponse, RegisterWorker, ReleaseResponse, ResultResponse,
    WORKER_SECRET_HEADER, WorkerRegistered,
};
use thiserror::Error;

/// A failed request to the coordinator.
#[derive(Debug, Error)]
pub enum ClientError {
    /// No HTTP answer: connection refused, reset, timed out.
    #[error("coordinator unreachable ({path}): {source}")]
    Transport {
        /// The endpoint path.
        path: String,
        /// The transport error.
        source: reqwest::Error,
    },
    /// The coordinator answered with an error status.
    #[error("{path}: HTTP {status}: {message}")]
    Status {
        /// The endpoint path.
        path: String,
        /// The HTTP status code.
        status: u16,
        /// The `error` field of the reply, or its text.
        message: String,
        /// How long the coordinator asked to wait (`Retry-After`, seconds),
        /// as it does with a 503 while its storage is unavailable.
        retry_after: Option<Duration>,
    },
    /// A success status whose body is not the expected JSON.
    #[error("{path}: unexpected reply body: {source}")]
    Decode {
        /// The endpoint path.
        path: String,
        /// The decoding error.
        source: reqwest::Error,
    },
}

impl ClientError {
    /// Worth retrying: the coordinator is away, overloaded or restarting.
    pub fn is_retryable(&self) -> bool {
        match self {
            Self::Transport { .. } => true,
            Self::Status { status, .. } => *status >= 500 || *status == 429 || *status == 408,
            Self::Decode { .. } => false,
        }
    }

    /// The wait the coordinator asked for before the next try, if any.
    pub fn retry_after(&self) -> Option<Duration> {
        match self {
            Self::Status { retry_after, .. } => *retry_after,
            _ => None,
        }
    }

    /// The HTTP status, if the coordinator answered.
    pub fn status(&self) -> Option<u16> {
        match self {
            Self::Status { status, .. } => Some(*status),
            _ => None,
        }
    }
}

/// Why an HTTP client could not be built.
#[derive(Debug, Error)]
pub enum ClientSetupError {
    /// The CA certificate file is missing or holds no PEM certificate.
    #[error("CA certificate file {}: {reason}", path.display())]
    CaCert {
        /// The file.
        path: PathBuf,
        /// What was wrong with it.
        reason: String,
    },
    /// reqwest refused the settings.
    #[error(transparent)]
    Http(#[from] reqwest::Error),
}

/// Adds the PEM certificates in `path` to the roots `builder` trusts, for a
/// coordinator whose certificate a private CA signed.
pub fn trust_ca_file(
    builder: reqwest::ClientBuilder,
    path: &Path,
) -> Result<reqwest::ClientBuilder, ClientSetupError> {
    let bad = |reason: String| ClientSetupError::CaCert {
        path: path.to_path_buf(),
        reason,
    };
    let pem = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
    let certs = reqwest::Certificate::from_pem_bundle(&pem)
        .map_err(|e| bad(format!("expected PEM certificates: {e}")))?;
    if certs.is_empty() {
        return Err(bad("no CERTIFICATE block found".into()));
    }
    Ok(certs
        .into_iter()
        .fold(builder, |b, cert| b.add_root_certificate(cert)))
}

/// A `Retry-After` header in its delta-seconds form (the coordinator sends no
/// other); an HTTP date or anything else is ignored, leaving the backoff alone.
fn retry_after(headers: &reqwest::header::HeaderMap) -> Option<Duration> {
    let value = headers.get(reqwest::header::RETRY_AFTER)?.to_str().ok()?;
    value.trim().parse::<u64>().ok().map(Duration::from_secs)
}

/// Longest error text kept from a non-JSON error reply.
const MAX_ERROR_TEXT: usize = 500;

/// A client of one coordinator, authenticated with a worker-scope token and,
/// once registered, the worker's own secret. Its `Debug` form shows neither.
#[derive(Clone)]
pub struct Client {
    http: reqwest::Client,
    base: String,
    token: String,
    worker_secret: Option<String>,
}

impl std::fmt::Debug for Client {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Client")
            .field("base", &self.base)
            .finish_non_exhaustive()
    }
}

impl Client {
    /// A client of the coordinator at `base_url` (e.g.
    /// `https://login2:8443`), also trusting the CA in `ca_cert` if given.
    pub fn new(
        base_url: &str,
        token: &str,
        request_timeout: Duration,
        ca_cert: Option<&Path>,
    ) -> Result<Self, ClientSetupError> {
        let mut builder = reqwest::Client::builder()
            .timeout(request_timeout)
            .connect_timeout(request_timeout);
        if let Some(path) = ca_cert {
            builder = trust_ca_file(builder, path)?;
        }
        let http = builder.build()?;
        Ok(Self {
            http,
            base: base_url.trim_end_matches('/').to_string(),
            token: token.to_string(),
            worker_secret: None,
        })
    }

    /// This client, sending `secret` (from [`Client::register`]) in the
    /// `X-Smectite-Worker-Secret` header of every request.
    pub fn with_worker_secret(&self, secret: &str) -> Self {
        Self {
            worker_secret: Some(secret.to_string()),
            ..self.clone()
        }
    }

    async fn post<B: Serialize, R: DeserializeOwned>(
        &self,
        path: &str,
        body: &B,
    ) -> Result<R, ClientError> {
        let url = format!("{}{API_PREFIX}{path}", self.base);
        let transport = |source| ClientError::Transport {
            path: path.to_string(),
            source,
        };
        let mut request = self.http.post(&url).bearer_auth(&self.token).json(body);
        if let Some(secret) = &self.worker_secret {
            request = request.header(WORKER_SECRET_HEADER, secret);
        }
        let reply = request.send().await.map_err(transport)?;
        let status = reply.status();
        if !status.is_success() {
            let retry_after = retry_after(reply.headers());
            let text = reply.text().await.map_err(transport)?;
            let message = serde_json::from_str::<ErrorBody>(&text)
                .map(|b| b.error)
                .unwrap_or_else(|_| text.chars().take(MAX_ERROR_TEXT).collect());
            return Err(ClientError::Status {
                path: path.to_string(),
                status: status.as_u16(),
                message,
                retry_after,
            });
        }
        reply.json::<R>().await.map_err(|source| {
            if source.is_decode() {
                ClientError::Decode {
                    path: path.to_string(),
                    source,
                }
            } else {
                transport(source)
            }
        })
    }

    /// `POST /workers`.
    pub async fn register(&self, body: &RegisterWorker) -> Result<WorkerRegistered, ClientError> {
        self.post("/workers", body).await
    }

    /// `POST /leases`.
    pub async fn lease(&self, body: &LeaseRequest) -> Result<LeaseResponse, ClientError> {
        self.post("/leases", body).await
    }

    /// `POST /jobs/{id}/heartbeat`; 409 when the lease is no longer ours.
    pub async fn heartbeat(
        &self,
        job_id: i64,
        body: &LeaseRef,
    ) -> Result<HeartbeatResponse, ClientError> {
        self.post(&format!("/jobs/{job_id}/heartbeat"), body).await
    }

    /// `POST /jobs/{id}/result`; 409 when the attempt no longer holds the job.
    pub async fn result(
        &self,
        job_id: i64,
        body: &JobResult,
    ) -> Result<ResultResponse, ClientError> {
        self.post(&format!("/jobs/{job_id}/result"), body).await
    }

    /// `POST /jobs/{id}/failure`; 409 when the attempt no longer holds the job.
    pub async fn failure(
        &self,
        job_id: i64,
        body: &JobFailure,
    ) -> Result<FailureResponse, ClientError> {
        self.post(&format!("/jobs/{job_id}/failure"), body).await
    }

    /// `POST /jobs/{id}/release`; 409 when the attempt no longer holds the job.
    pub async fn release(
        &self,
        job_id: i64,
        body: &LeaseRef,
    ) -> Result<ReleaseResponse, ClientError> {
        self.post(&format!("/jobs/{job_id}/release"), body).await
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reqwest::header::{HeaderMap, HeaderValue, RETRY_AFTER};

    fn with_retry_after(value: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(RETRY_AFTER, HeaderValue::from_str(value).unwrap());
        h
    }

    #[test]
    fn retry_after_reads_delta_seconds_and_ignores_other_forms() {
        assert_eq!(
            retry_after(&with_retry_after("5")),
            Some(Duration::from_secs(5))
        );
        assert_eq!(
            retry_after(&with_retry_after(" 120 ")),
            Some(Duration::from_secs(120))
        );
        assert_eq!(
            retry_after(&with_retry_after("Wed, 21 Oct 2015 07:28:00 GMT")),
            None
        );
        assert_eq!(retry_after(&with_retry_after("-3")), None);
        assert_eq!(retry_after(&HeaderMap::new()), None);
    }
}
