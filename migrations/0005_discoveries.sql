-- Discoveries (POST /api/v1/discoveries). A discovery's runs are ordinary jobs:
-- each model variant (the base, each candidate) owns one campaign row whose
-- spec carries that variant's model, with discovery_id and variant set; the
-- scheduler's filter never advances those campaigns (the discovery's workflow
-- does), and campaign listings leave them out. The jobs table is the
-- discovery's journal: after a restart the workflow, a pure function of its
-- seed, asks for the same runs and finds them by (variant, parameters, seed).

CREATE TABLE discoveries (
    id          INTEGER PRIMARY KEY,
    name        TEXT    NOT NULL,
    spec_json   TEXT    NOT NULL,             -- the CreateDiscovery as submitted
    status      TEXT    NOT NULL,             -- running | done | cancelled | failed
    stage       TEXT,                         -- the workflow's current stage
    runs_most   INTEGER NOT NULL,             -- the most runs it may spend
    report_json TEXT,
    report_md   TEXT,
    error       TEXT,
    created_at  REAL    NOT NULL,
    updated_at  REAL    NOT NULL
);

-- discoveries(id); no foreign key, so that the column can be dropped again.
ALTER TABLE campaigns ADD COLUMN discovery_id INTEGER;
ALTER TABLE campaigns ADD COLUMN variant TEXT;

CREATE UNIQUE INDEX campaigns_discovery_variant ON campaigns(discovery_id, variant)
    WHERE discovery_id IS NOT NULL;
CREATE INDEX jobs_campaign_seed ON jobs(campaign_id, seed);
