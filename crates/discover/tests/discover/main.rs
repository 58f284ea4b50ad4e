//! The integration tests of the discovery criterion: one test binary, so that the
//! dependencies are linked once rather than once per file (`cargo test --test
//! discover NAME` runs one module's tests).

mod common_mode;
mod criterion;
mod hidden_effects;
mod sequential_check;
