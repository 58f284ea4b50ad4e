-- Per-worker credentials: registration answers a random secret and keeps only
-- its SHA-256 digest. Every later worker request must carry the secret of the
-- worker_id it names. Workers registered before this migration have none and
-- must register again (their lease requests answer 401).

ALTER TABLE workers ADD COLUMN secret_sha256 BLOB;
