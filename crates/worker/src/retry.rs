//! Retrying one request against the coordinator until it answers or a
//! patience runs out.

use std::future::Future;
use std::time::{Duration, Instant};

use crate::backoff::Backoff;
use crate::client::ClientError;

/// Call `op` until it succeeds, fails for a reason retrying cannot fix, or
/// `patience` has passed; waits between attempts follow `backoff`, and are
/// at least what the coordinator asked for in `Retry-After`.
pub async fn with_patience<T, F, Fut>(
    mut backoff: Backoff,
    patience: Duration,
    what: &str,
    mut op: F,
) -> Result<T, ClientError>
where
    F: FnMut() -> Fut,
    Fut: Future<Output = Result<T, ClientError>>,
{
    let started = Instant::now();
    loop {
        match op().await {
            Ok(v) => return Ok(v),
            Err(e) if e.is_retryable() && started.elapsed() < patience => {
                let delay = backoff.next_delay_honouring(e.retry_after());
                tracing::warn!("{what}: {e}; retrying in {delay:.1?}");
                tokio::time::sleep(delay).await;
            }
            Err(e) => return Err(e),
        }
    }
}
