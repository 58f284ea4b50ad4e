//! Store errors.

/// Why a store operation failed.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database refused or failed.
    #[error("database: {0}")]
    Sqlx(#[from] sqlx::Error),
    /// A migration could not be applied.
    #[error("migration: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// A JSON column did not hold what it should.
    #[error("stored JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The named row does not exist.
    #[error("{0}")]
    NotFound(String),
    /// The request conflicts with the row's current state.
    #[error("{0}")]
    Conflict(String),
}

impl StoreError {
    /// A fault of the storage rather than of the request: the disk is full,
    /// the database or its directory is read-only, an I/O error, or the
    /// database stayed locked past the busy timeout. SQLite rolled the
    /// statement back; the same request can succeed once the fault is gone.
    pub fn is_storage_fault(&self) -> bool {
        let e = match self {
            Self::Sqlx(e) => e,
            Self::Migrate(sqlx::migrate::MigrateError::Execute(e)) => e,
            _ => return false,
        };
        match e {
            sqlx::Error::Io(_) | sqlx::Error::PoolTimedOut => true,
            sqlx::Error::Database(db) => db
                .code()
                .and_then(|c| c.parse::<i32>().ok())
                .is_some_and(|code| STORAGE_FAULTS.contains(&(code & 0xff))),
            _ => false,
        }
    }
}

/// SQLite primary result codes of storage faults: BUSY, READONLY, IOERR,
/// FULL, CANTOPEN.
const STORAGE_FAULTS: [i32; 5] = [5, 8, 10, 13, 14];
