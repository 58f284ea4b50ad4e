//! A whole calibration in one call: the filter driven to its end over a simulator closure,
//! for callers that run the simulations themselves (the benchmark suite, model comparison).

use crate::CalibError;
use crate::curve::{SimCurve, Target};
use crate::filter::{FilterState, Next, StopReason, next_iteration, start};
use crate::params::Parameter;
use crate::posterior::PosteriorSummary;
use crate::settings::FilterSettings;

/// The end of a calibration run by [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The final state (every sample, every proposal).
    pub state: FilterState,
    /// The posterior after each iteration, the last one final.
    pub posteriors: Vec<PosteriorSummary>,
    /// Why the filter stopped.
    pub stop: StopReason,
    /// Simulator calls made.
    pub calls: usize,
}

impl Calibration {
    /// The final posterior (with the evidence when the noise model defines it).
    pub fn posterior(&self) -> &PosteriorSummary {
        self.posteriors.last().expect("at least one iteration ran")
    }
}

/// Runs the filter to its stop over `simulate(physical parameters, run seed)`, `None`
/// meaning a failed run. Run seeds are distinct per call and derive from `settings.seed`
/// and the call's index, so the same settings replay the same calibration.
pub fn calibrate(
    params: &[Parameter],
    settings: &FilterSettings,
    target: &Target,
    simulate: impl Fn(&[f64], u64) -> Option<SimCurve>,
) -> Result<Calibration, CalibError> {
    calibrate_batches(params, settings, target, |batch| {
        batch.iter().map(|(p, seed)| simulate(p, *seed)).collect()
    })
}

/// [`calibrate`] with each iteration's runs handed over at once, as `(physical
/// parameters, run seed)` pairs, so a caller can run them in parallel; `simulate` returns
/// one result per pair, in order. The seeds are [`calibrate`]'s: both give the same numbers.
pub fn calibrate_batches(
    params: &[Parameter],
    settings: &FilterSettings,
    target: &Target,
    simulate: impl Fn(&[(Vec<f64>, u64)]) -> Vec<Option<SimCurve>>,
) -> Result<Calibration, CalibError> {
    let (mut state, mut batch) = start(params, settings, target)?;
    let mut posteriors = vec![];
    let mut calls = 0u64;
    loop {
        let runs: Vec<(Vec<f64>, u64)> = batch
            .into_iter()
            .enumerate()
            .map(|(i, p)| (p, run_seed(settings.seed, calls + i as u64)))
            .collect();
        calls += runs.len() as u64;
        let results = simulate(&runs);
        if results.len() != runs.len() {
            return Err(CalibError::State(format!(
                "{} results for {} runs; expected one per run",
                results.len(),
                runs.len()
            )));
        }
        let out = next_iteration(&state, &results)?;
        state = out.state;
        posteriors.push(out.posterior);
        match out.next {
            Next::Proposals(p) => batch = p,
            Next::Stop(stop) => {
                return Ok(Calibration {
                    state,
                    posteriors,
                    stop,
                    calls: calls as usize,
                });
            }
        }
    }
}

/// The seed of run `call` of a campaign seeded `seed` (splitmix64 of both).
pub fn run_seed(seed: u64, call: u64) -> u64 {
    let mut z = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ call.wrapping_add(0x6a09_e667_f3bc_c909);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
