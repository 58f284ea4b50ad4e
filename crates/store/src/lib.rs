//! SQLite access through sqlx: the only crate that writes SQL.
//!
//! A [`Store`] owns two pools on one database file: a single-connection
//! writer through which every write goes (so SQLite never sees two writers
//! and a deferred transaction can never fail to upgrade its lock), and a
//! read-only pool for the read API. Both use WAL mode and a busy timeout, set
//! explicitly. Queries are runtime-checked so the crate builds with no
//! database; the migrations in `migrations/` are embedded.

mod campaigns;
mod error;
mod iterations;
mod jobs;
mod metrics;
mod monitor;
mod workers;

pub use campaigns::{CampaignRow, NewJob};
pub use error::StoreError;
pub use iterations::{Decision, IterationInputs, IterationRow};
pub use jobs::{ClaimedJob, ExpiredLease};
pub use metrics::MetricsSnapshot;

use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::path::Path;
use std::time::Duration;

/// How long a statement waits on a lock before giving up.
const BUSY_TIMEOUT: Duration = Duration::from_secs(10);
/// Read connections: enough for concurrent dashboards on a small machine.
const READERS: u32 = 4;

/// The coordinator's database.
#[derive(Clone, Debug)]
pub struct Store {
    writer: SqlitePool,
    reader: SqlitePool,
}

impl Store {
    /// Opens (creating if missing) the database at `path` and applies the
    /// migrations.
    pub async fn open(path: &Path) -> Result<Self, StoreError> {
        let base = SqliteConnectOptions::new()
            .filename(path)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true);
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .idle_timeout(None)
            .max_lifetime(None)
            .connect_with(base.clone().create_if_missing(true))
            .await?;
        sqlx::migrate!("../../migrations").run(&writer).await?;
        let reader = SqlitePoolOptions::new()
            .max_connections(READERS)
            .connect_with(base.read_only(true))
            .await?;
        Ok(Self { writer, reader })
    }

    /// Whether the database answers a trivial query.
    pub async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.reader).await?;
        Ok(())
    }

    /// Closes both pools, waiting for queries in flight.
    pub async fn close(&self) {
        self.reader.close().await;
        self.writer.close().await;
    }
}

/// u64 seeds are stored bit-for-bit in SQLite's signed 64-bit integers.
fn seed_to_db(seed: u64) -> i64 {
    i64::from_ne_bytes(seed.to_ne_bytes())
}

fn seed_from_db(seed: i64) -> u64 {
    u64::from_ne_bytes(seed.to_ne_bytes())
}
