//! The integration tests of the SQLite queue: one test binary, so that the
//! dependencies are linked once rather than once per file (`cargo test --test
//! store NAME` runs one module's tests).

mod backup;
mod lease_state_machine;
