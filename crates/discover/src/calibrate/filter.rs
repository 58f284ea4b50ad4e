//! [`FilterCalibrator`]: the iterative Bayesian filter of `smectite-calib`, run to its stop
//! by the filter's own driver (`smectite_calib::calibrate_batches`, one batch per iteration), under the discovery's noise
//! model.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use smectite_calib::{FilterSettings, Parameter, SigmaRule, Target};

use super::{Calibration, Calibrator, resample};
use crate::evidence::LogEvidence;
use crate::noise::Whitened;
use crate::seeds::derive;
use crate::simulator::Run;
use crate::{DiscoverError, NoiseModel, Simulator, Variant};

/// The filter with the given settings, except two the discovery owns: σ is fixed to the
/// noise model's relative variance (the same noise model for every model compared, and
/// one under which the filter's evidence is defined) and the seed is the calibration's.
/// Under a common mode the filter scores each run's whitened residuals at σ = 1
/// ([`Whitened`]), so its likelihood and ln Z are those of the correlated noise model.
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
    fn budget(&self, _dimension: usize) -> usize {
        self.settings.max_iterations * self.settings.samples_per_iteration
    }

    fn calibrate(
        &self,
        sim: &dyn Simulator,
        variant: Variant<'_>,
        params: &[Parameter],
        target: &Target,
        noise: &NoiseModel,
        seed: u64,
    ) -> Result<Calibration, DiscoverError> {
        let whitened = (noise.common > 0.0).then(|| Whitened::new(target, *noise));
        let (scored, sigma) = match &whitened {
            Some(w) => (&w.target, 1.0),
            None => (target, noise.total().powi(2)),
        };
        let settings = FilterSettings {
            sigma_rule: SigmaRule::Fixed { sigma },
            seed,
            ..self.settings.clone()
        };
        let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
        let run = smectite_calib::calibrate_batches(params, &settings, scored, |batch| {
            let runs: Vec<Run> = batch
                .iter()
                .map(|(values, seed)| Run {
                    values: values.clone(),
                    seed: *seed,
                })
                .collect();
            let curves = sim.simulate_batch(variant, &names, &runs);
            match &whitened {
                Some(w) => curves.into_iter().map(|c| w.curve(&c?)).collect(),
                None => curves,
            }
        })?;
        let posterior = run.posterior();
        let (value, se) = posterior
            .log_evidence
            .zip(posterior.log_evidence_se)
            .ok_or_else(|| DiscoverError::Calibration {
                model: variant.label().into(),
                problem: "the filter gave no evidence; expected importance-corrected weights (weighting other than last_batch)".into(),
            })?;
        let points: Vec<Vec<f64>> = run
            .state
            .samples
            .iter()
            .map(|s| s.physical.clone())
            .collect();
        let offset = Pcg64::seed_from_u64(derive(seed, 5, 0)).random();
        Ok(Calibration {
            log_evidence: LogEvidence { value, se },
            draws: resample(&posterior.weights, &points, self.draws, offset),
            ess: posterior.ess,
            runs: run.calls,
        })
    }
}
