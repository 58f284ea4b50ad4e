//! The integration tests of the wire format: one test binary, so that the
//! dependencies are linked once rather than once per file (`cargo test --test
//! api NAME` runs one module's tests).

mod wire_format;
