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
