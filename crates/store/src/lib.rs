//! SQLite access through sqlx: the only crate that writes SQL.
//!
//! A [`Store`] owns two pools on one database file: a single-connection
//! writer through which every write goes (so SQLite never sees two writers
//! and a deferred transaction can never fail to upgrade its lock), and a
//! read-only pool for the read API. Both use WAL mode and a busy timeout, set
//! explicitly, and `synchronous=FULL`: a commit is on disk before the
//! request that made it is answered, so an acknowledged result survives a
//! power loss. Queries are runtime-checked so the crate builds with no
//! database; the migrations in `migrations/` are embedded, and an existing
//! database is copied aside ([`backup`]) before any of them is applied.

mod campaigns;
mod discoveries;
mod error;
mod iterations;
mod jobs;
mod metrics;
mod monitor;
mod workers;

#[cfg(test)]
mod full_disk_tests;

pub use campaigns::{CampaignRow, NewJob};
pub use discoveries::{DiscoveryRow, RunState};
pub use error::StoreError;
pub use iterations::{Decision, IterationInputs, IterationRow};
pub use jobs::{ClaimedJob, ExpiredLease};
pub use metrics::MetricsSnapshot;

use sqlx::migrate::Migrator;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The schema, embedded.
static MIGRATOR: Migrator = sqlx::migrate!("../../migrations");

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
    /// migrations, after copying an existing database to
    /// `PATH.<unix time>.before-migration-<version>.bak` if any is pending.
    pub async fn open(path: &Path) -> Result<Self, StoreError> {
        let base = SqliteConnectOptions::new()
            .filename(path)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true);
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .idle_timeout(None)
            .max_lifetime(None)
            .after_release(|conn, _| Box::pin(clean_after_release(conn)))
            .connect_with(base.clone().create_if_missing(true))
            .await?;
        backup_before_migrating(&writer, path).await?;
        MIGRATOR.run(&writer).await?;
        let reader = SqlitePoolOptions::new()
            .max_connections(READERS)
            .connect_with(base.read_only(true))
            .await?;
        Ok(Self { writer, reader })
    }

    /// Whether the database takes a write: one row rewritten through the
    /// writer and committed to disk, so a full disk or a read-only file
    /// shows here as it would on the next result.
    pub async fn probe_write(&self, now: f64) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO health_probe (id, at) VALUES (1, ?) ON CONFLICT (id) DO UPDATE SET at = excluded.at",
        )
        .bind(now)
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    /// Closes both pools, waiting for queries in flight.
    pub async fn close(&self) {
        self.reader.close().await;
        self.writer.close().await;
    }
}

/// Whether the writer's connection may be reused: not if it comes back still
/// inside a transaction. After SQLITE_FULL or an I/O error SQLite may roll the
/// whole transaction back by itself; sqlx's `ROLLBACK` then fails and sqlx
/// keeps counting the transaction as open, so its next `begin` would issue a
/// `SAVEPOINT` and its "commit" a `RELEASE`. A rollback to such a savepoint
/// leaves SQLite's transaction open, and every later write, acknowledged as
/// committed, would sit in it uncommitted. A closed connection rolls back
/// whatever it holds; the pool opens a clean one.
async fn clean_after_release(conn: &mut sqlx::SqliteConnection) -> Result<bool, sqlx::Error> {
    use sqlx::Connection;
    // Let the rollback of a dropped transaction, queued on the connection, run first.
    conn.ping().await?;
    if conn.is_in_transaction() {
        tracing::warn!(
            "the database writer came back inside a transaction after an error: \
             reopening it so nothing later runs in that transaction"
        );
        return Ok(false);
    }
    Ok(true)
}

/// Copies the database at `db` into the new file `out` (`VACUUM INTO`: a
/// consistent snapshot, compacted) through a read-only connection of its
/// own, so it works while a coordinator has the database open.
pub async fn backup(db: &Path, out: &Path) -> Result<(), StoreError> {
    if out.exists() {
        return Err(StoreError::Conflict(format!(
            "{} exists: a backup is written to a new file",
            out.display()
        )));
    }
    let options = SqliteConnectOptions::new()
        .filename(db)
        .read_only(true)
        .busy_timeout(BUSY_TIMEOUT);
    let mut conn = sqlx::ConnectOptions::connect(&options).await?;
    vacuum_into(&mut conn, out).await?;
    sqlx::Connection::close(conn).await?;
    Ok(())
}

async fn vacuum_into(conn: &mut sqlx::SqliteConnection, out: &Path) -> Result<(), StoreError> {
    let out = out
        .to_str()
        .ok_or_else(|| StoreError::Conflict(format!("{}: expected a UTF-8 path", out.display())))?;
    sqlx::query("VACUUM INTO ?")
        .bind(out)
        .execute(&mut *conn)
        .await?;
    Ok(())
}

/// Before a migration changes the schema of a database that already has
/// one, its copy as it was.
async fn backup_before_migrating(writer: &SqlitePool, path: &Path) -> Result<(), StoreError> {
    let mut conn = writer.acquire().await?;
    let tables: Vec<String> =
        sqlx::query_scalar("SELECT name FROM sqlite_master WHERE type = 'table'")
            .fetch_all(&mut *conn)
            .await?;
    if tables.is_empty() {
        return Ok(()); // a new database: nothing to lose
    }
    let applied: Vec<i64> = if tables.iter().any(|t| t == "_sqlx_migrations") {
        sqlx::query_scalar("SELECT version FROM _sqlx_migrations WHERE success")
            .fetch_all(&mut *conn)
            .await?
    } else {
        Vec::new()
    };
    let Some(first) = MIGRATOR
        .iter()
        .map(|m| m.version)
        .find(|v| !applied.contains(v))
    else {
        return Ok(());
    };
    let out = backup_path(path, first);
    vacuum_into(&mut conn, &out).await?;
    Ok(())
}

/// `PATH.<unix seconds>.before-migration-<version>.bak`, beside the database.
fn backup_path(path: &Path, version: i64) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".{secs}.before-migration-{version:04}.bak"));
    path.with_file_name(name)
}

/// u64 seeds are stored bit-for-bit in SQLite's signed 64-bit integers.
fn seed_to_db(seed: u64) -> i64 {
    i64::from_ne_bytes(seed.to_ne_bytes())
}

fn seed_from_db(seed: i64) -> u64 {
    u64::from_ne_bytes(seed.to_ne_bytes())
}
