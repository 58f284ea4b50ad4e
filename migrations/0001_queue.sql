-- Campaigns, their filter iterations, jobs, results and workers.
-- Times are Unix seconds (REAL). JSON columns hold the smectite-api types.

CREATE TABLE campaigns (
    id            INTEGER PRIMARY KEY,
    name          TEXT    NOT NULL,
    spec_json     TEXT    NOT NULL,             -- the CreateCampaign as submitted
    status        TEXT    NOT NULL,             -- running | converged | finished | cancelled | failed
    iteration     INTEGER NOT NULL DEFAULT 0,   -- the iteration whose jobs are out
    max_attempts  INTEGER NOT NULL,             -- simulation failures allowed per job
    max_lease_expiries INTEGER NOT NULL,        -- expired leases allowed per job
    lease_seconds REAL    NOT NULL,
    stop_reason   TEXT,
    created_at    REAL    NOT NULL,
    updated_at    REAL    NOT NULL
);

CREATE TABLE iterations (
    campaign_id     INTEGER NOT NULL REFERENCES campaigns(id),
    iteration       INTEGER NOT NULL,
    -- the filter state whose proposals this iteration runs: the checkpoint
    state_json      TEXT    NOT NULL,
    started_at      REAL    NOT NULL,
    finished_at     REAL,
    posterior_json  TEXT,                       -- the filter's summary after this iteration
    -- the state after consuming this iteration's results, kept for the last one
    final_state_json TEXT,
    PRIMARY KEY (campaign_id, iteration)
);

CREATE TABLE jobs (
    id              INTEGER PRIMARY KEY,
    campaign_id     INTEGER NOT NULL REFERENCES campaigns(id),
    iteration       INTEGER NOT NULL,
    idx             INTEGER NOT NULL,
    parameters_json TEXT    NOT NULL,           -- free and fixed merged, by name
    seed            INTEGER NOT NULL,           -- u64 stored bit-for-bit as i64
    state           TEXT    NOT NULL,           -- queued | leased | done | failed
    attempt         INTEGER NOT NULL DEFAULT 0, -- leases handed out so far
    failures        INTEGER NOT NULL DEFAULT 0, -- simulation errors (max_attempts)
    lease_expiries  INTEGER NOT NULL DEFAULT 0, -- infrastructure retries, budgeted apart
    worker_id       INTEGER,
    leased_at       REAL,
    lease_expires_at REAL,
    finished_at     REAL,
    last_error      TEXT,
    UNIQUE (campaign_id, iteration, idx)
);

CREATE INDEX jobs_queue ON jobs(state, id);
CREATE INDEX jobs_lease ON jobs(state, lease_expires_at);

-- Every result posted, keyed by (job, attempt); at most one accepted per job.
CREATE TABLE results (
    job_id           INTEGER NOT NULL REFERENCES jobs(id),
    attempt          INTEGER NOT NULL,
    worker_id        INTEGER NOT NULL,
    accepted         INTEGER NOT NULL,          -- 1 = the job's result, 0 = stale
    curve_json       TEXT    NOT NULL,
    diagnostics_json TEXT    NOT NULL,
    received_at      REAL    NOT NULL,
    PRIMARY KEY (job_id, attempt)
);

CREATE UNIQUE INDEX results_one_accepted ON results(job_id) WHERE accepted = 1;
CREATE INDEX results_received ON results(received_at);

CREATE TABLE workers (
    id            INTEGER PRIMARY KEY,
    name          TEXT NOT NULL,
    host          TEXT NOT NULL,
    slots         INTEGER NOT NULL,
    labels_json   TEXT NOT NULL,
    registered_at REAL NOT NULL,
    last_seen_at  REAL NOT NULL
);
