//! The integration tests of the REST server and scheduler, in process: one test binary, so that the
//! dependencies are linked once rather than once per file (`cargo test --test
//! coordinator NAME` runs one module's tests).

mod common;

mod campaign_flow;
mod campaign_targets;
mod concurrent_leases;
mod dashboard_routes;
mod discovery_flow;
mod openapi_routes;
mod validation;
mod validation_dem;
mod validation_filter_switches;
mod validation_noise;
mod validation_observable;
mod validation_spheres;
mod worker_credentials;
