-- Simulation failures each worker reported (the jobs table forgets the
-- worker once a failure requeues or fails the job).
ALTER TABLE workers ADD COLUMN failures INTEGER NOT NULL DEFAULT 0;
