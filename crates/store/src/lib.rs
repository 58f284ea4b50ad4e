//! SQLite access through sqlx: the only crate that writes SQL.
