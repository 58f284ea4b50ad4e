//! The integration tests of the `smectite` binary, started as real processes on loopback: one test binary, so that the
//! dependencies are linked once rather than once per file (`cargo test --test
//! cli NAME` runs one module's tests).

mod support;
#[path = "support/webdriver.rs"]
mod webdriver;

mod calibrate_e2e;
mod calibrate_spheres;
mod calibrate_targets;
mod campaign_cli;
mod command_allowlist;
mod command_line;
mod compare;
mod dashboard_browser;
mod discover;
mod discover_remote;
mod discover_spheres;
mod figures;
mod limits;
mod load;
mod service;
mod simulate_spheres;
mod storage_faults;
mod tls;
