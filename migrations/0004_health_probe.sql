-- One row that /healthz rewrites: proof that the database takes writes.
CREATE TABLE health_probe (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    at REAL    NOT NULL
);
