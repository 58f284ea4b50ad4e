//! The worker daemon: lease a job, simulate it, report the curve.
