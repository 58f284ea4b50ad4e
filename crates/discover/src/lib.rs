//! The discovery workflow's core: does a calibrated base model miss something, which
//! candidate effect (a nested extension of the base) explains it, and does the evidence for
//! it survive re-tuning of the base parameters. Plain library: no HTTP, no SQL, no I/O.
//!
//! The criterion is a set of pure functions ([`check`], [`evidence`], [`absorb`],
//! [`decide`]); [`workflow::discover`] runs them over an abstract [`Simulator`] and
//! [`Calibrator`] ([`LaplaceImportance`] for cheap simulators, [`FilterCalibrator`] for the
//! iterative Bayesian filter), and [`report`] holds the `report.json` shape and its text
//! rendering. [`testbed`] and [`suite`] are the analytic test-bed and the hidden-effect
//! suite.

pub mod absorb;
pub mod calibrate;
pub mod candidate;
pub mod check;
pub mod decide;
mod error;
pub mod evidence;
pub mod noise;
mod optimise;
pub mod report;
pub mod seeds;
pub mod simulator;
pub mod suite;
pub mod testbed;
pub mod workflow;

pub use calibrate::{Calibration, Calibrator, FilterCalibrator, LaplaceImportance};
pub use candidate::{Candidate, ExtraParameter};
pub use decide::{Thresholds, Verdict};
pub use error::DiscoverError;
pub use noise::NoiseModel;
pub use report::DiscoveryReport;
pub use simulator::{Point, Run, Simulator, Variant, via_batch};
pub use workflow::{
    DiscoverySettings, Problem, Progress, Silent, discover, discover_with_progress, expected_runs,
    validate,
};
