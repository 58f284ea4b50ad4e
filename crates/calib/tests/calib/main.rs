//! The integration tests of the filter, its benchmark suite and its properties: one test binary, so that the
//! dependencies are linked once rather than once per file (`cargo test --test
//! calib NAME` runs one module's tests).

mod benchmark_suite;
mod properties;
mod synthetic_calibration;
