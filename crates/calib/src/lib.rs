//! The iterative Bayesian filter of smectite: quasi-random designs, likelihoods along a
//! curve, posterior weights pooled over every iteration, Gaussian-mixture resampling.
//! Pure maths, no I/O, no async: a campaign is a serialisable [`FilterState`] advanced by
//! [`start`] and [`next_iteration`], each a pure function of its inputs and the seed.

pub mod benchmark;
mod curve;
mod driver;
mod emulator;
mod error;
mod evidence;
mod filter;
mod joint;
mod linearise;
mod mixture;
mod noise;
mod params;
mod posterior;
mod proposal;
mod qmc;
mod samples;
mod settings;
pub mod synthetic;
mod weights;

pub use curve::{SimCurve, Target, misfit, relative_residuals, scored_residuals};
pub use driver::{Calibration, calibrate, calibrate_batches, run_seed};
pub use error::CalibError;
pub use filter::{
    FilterState, IterationOutcome, Next, Pending, Sample, StopReason, extend, next_iteration,
    posterior_of, start,
};
pub use joint::{joint_curve, joint_target};
pub use mixture::GaussianMixture;
pub use params::{Parameter, Scale};
pub use posterior::{Mode, ParameterModes, PosteriorSummary, weighted_quantile};
pub use proposal::{EMULATOR_PARTICLES, Proposal, ProposalInfo, ProposalKind};
pub use settings::{FilterSettings, MixtureSpace, SigmaRule, StopRule, Weighting};
