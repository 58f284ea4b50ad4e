//! [`FilterCalibrator`]: the iterative Bayesian filter of `smectite-calib`, run to its stop
//! with every batch simulated in turn, under the discovery's noise model.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use smectite_calib::{FilterSettings, Next, Parameter, SigmaRule, Target, next_iteration, start};

use super::{Calibration, Calibrator, resample};
use crate::evidence::LogEvidence;
use crate::seeds::derive;
use crate::{DiscoverError, NoiseModel, Point, Simulator, Variant};

/// The filter with the given settings, except two the discovery owns: σ is fixed to the
/// noise model's relative variance (the same noise model for every model compared, and
/// one under which the filter's evidence is defined) and the seed is the calibration's.
/// The default budget is 8 iterations × 40 samples: at the filter's own 5 × 28 the base
/// calibration of the hidden-effect suite missed its mode often enough to turn null data
/// into claims (`crates/discover/README.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct FilterCalibrator {
    /// The filter's settings (`sigma_rule` and `seed` are replaced).
    pub settings: FilterSettings,
    /// Posterior draws returned (systematic resampling of the filter's weights).
    pub draws: usize,
}

impl Default for FilterCalibrator {
    fn default() -> Self {
        Self {
            settings: FilterSettings {
                max_iterations: 8,
                samples_per_iteration: 40,
                ..FilterSettings::default()
            },
            draws: 400,
        }
    }
}

impl Calibrator for FilterCalibrator {
    fn calibrate(
        &self,
        sim: &dyn Simulator,
        variant: Variant<'_>,
        params: &[Parameter],
        target: &Target,
        noise: &NoiseModel,
        seed: u64,
    ) -> Result<Calibration, DiscoverError> {
        let settings = FilterSettings {
            sigma_rule: SigmaRule::Fixed {
                sigma: noise.total().powi(2),
            },
            seed,
            ..self.settings.clone()
        };
        let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
        let (mut state, mut batch) = start(params, &settings, target)?;
        let mut runs = 0;
        let posterior = loop {
            let results: Vec<_> = batch
                .iter()
                .enumerate()
                .map(|(j, values)| {
                    let point = Point {
                        names: &names,
                        values,
                    };
                    sim.simulate(variant, point, derive(seed, 4, (runs + j) as u64))
                })
                .collect();
            runs += batch.len();
            let out = next_iteration(&state, &results)?;
            state = out.state;
            match out.next {
                Next::Proposals(next) => batch = next,
                Next::Stop(_) => break out.posterior,
            }
        };
        let (value, se) = posterior
            .log_evidence
            .zip(posterior.log_evidence_se)
            .ok_or_else(|| DiscoverError::Calibration {
                model: variant.label().into(),
                problem: "the filter gave no evidence; expected importance-corrected weights (weighting other than last_batch)".into(),
            })?;
        let points: Vec<Vec<f64>> = state.samples.iter().map(|s| s.physical.clone()).collect();
        let offset = Pcg64::seed_from_u64(derive(seed, 5, 0)).random();
        Ok(Calibration {
            log_evidence: LogEvidence { value, se },
            draws: resample(&posterior.weights, &points, self.draws, offset),
            ess: posterior.ess,
            runs,
        })
    }
}
