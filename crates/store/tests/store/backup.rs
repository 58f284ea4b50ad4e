//! Copies of the database: `backup` while a store has it open, and the
//! automatic copy before a pending migration changes the schema.

use smectite_api::CreateCampaign;
use smectite_store::{NewJob, Store};
use std::collections::BTreeMap;
use std::path::Path;

/// A one-parameter synthetic campaign as a user would submit it.
fn spec(name: &str) -> CreateCampaign {
    serde_json::from_value(serde_json::json!({
        "name": name,
        "model": {"kind": "synthetic"},
        "parameters": [{"name": "k1", "lo": 1.0, "hi": 2.0}],
        "target": {"x": [1.0], "y": [1.0]},
        "seed": 1
    }))
    .unwrap()
}

fn two_jobs() -> Vec<NewJob> {
    (0..2)
        .map(|i| NewJob {
            parameters: BTreeMap::from([("k1".to_string(), 1.0 + i as f64)]),
            seed: i,
        })
        .collect()
}

async fn campaign_names(db: &Path) -> Vec<String> {
    let store = Store::open(db).await.unwrap();
    let names = store
        .campaigns()
        .await
        .unwrap()
        .into_iter()
        .map(|c| c.spec.name)
        .collect();
    store.close().await;
    names
}

/// Files beside `db` named as pre-migration copies.
fn pre_migration_copies(db: &Path) -> Vec<std::path::PathBuf> {
    let mut copies: Vec<_> = std::fs::read_dir(db.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains(".before-migration-"))
        .collect();
    copies.sort();
    copies
}

#[tokio::test]
async fn a_backup_taken_while_the_store_is_open_holds_every_committed_campaign() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("live.sqlite");
    let store = Store::open(&db).await.unwrap();
    for name in ["first", "second"] {
        store
            .create_campaign(&spec(name), "{}", &two_jobs(), 0.0)
            .await
            .unwrap();
    }
    let out = dir.path().join("copy.sqlite");
    smectite_store::backup(&db, &out).await.unwrap();
    // The store is still open and writing: the copy is a snapshot.
    store
        .create_campaign(&spec("after"), "{}", &two_jobs(), 1.0)
        .await
        .unwrap();
    assert_eq!(campaign_names(&out).await, ["first", "second"]);
    let again = smectite_store::backup(&db, &out).await;
    assert!(
        again.unwrap_err().to_string().contains("exists"),
        "an existing file is never overwritten"
    );
    store.close().await;
}

#[tokio::test]
async fn an_existing_database_is_copied_aside_before_a_pending_migration_and_only_then() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("q.sqlite");
    let store = Store::open(&db).await.unwrap();
    store
        .create_campaign(&spec("kept"), "{}", &two_jobs(), 0.0)
        .await
        .unwrap();
    store.close().await;
    assert!(
        pre_migration_copies(&db).is_empty(),
        "a new database has nothing to back up"
    );
    assert_eq!(campaign_names(&db).await, ["kept"]);
    assert!(
        pre_migration_copies(&db).is_empty(),
        "reopening with no migration pending copies nothing"
    );

    // Roll the schema back to before the last migration, as a database
    // written by the previous release would be.
    let last = {
        use sqlx::{Connection, Executor};
        let url = format!("sqlite://{}", db.display());
        let mut conn = sqlx::SqliteConnection::connect(&url).await.unwrap();
        let last: i64 = sqlx::query_scalar("SELECT MAX(version) FROM _sqlx_migrations")
            .fetch_one(&mut conn)
            .await
            .unwrap();
        // Migration 0005: the discoveries and the columns tying campaigns to them.
        for undo in [
            "DROP INDEX campaigns_discovery_variant",
            "DROP INDEX jobs_campaign_seed",
            "ALTER TABLE campaigns DROP COLUMN variant",
            "ALTER TABLE campaigns DROP COLUMN discovery_id",
            "DROP TABLE discoveries",
        ] {
            conn.execute(undo).await.unwrap();
        }
        sqlx::query("DELETE FROM _sqlx_migrations WHERE version = ?")
            .bind(last)
            .execute(&mut conn)
            .await
            .unwrap();
        conn.close().await.unwrap();
        last
    };
    let store = Store::open(&db).await.unwrap();
    store.probe_write(2.0).await.expect("migrated again");
    store.close().await;
    let copies = pre_migration_copies(&db);
    assert_eq!(copies.len(), 1, "{copies:?}");
    assert!(
        copies[0]
            .to_string_lossy()
            .ends_with(&format!(".before-migration-{last:04}.bak")),
        "{copies:?}"
    );
    assert_eq!(
        campaign_names(&copies[0]).await,
        ["kept"],
        "the copy holds the data"
    );
}
