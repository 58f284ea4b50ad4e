//! Calibrating one model variant: a posterior (as equally weighted draws) and its log
//! evidence with a Monte Carlo error. [`Calibrator`] is what the workflow needs of a
//! filter; [`LaplaceImportance`] implements it for cheap simulators, [`FilterCalibrator`]
//! with the iterative Bayesian filter of `smectite-calib`.

mod filter;
mod laplace;

pub use filter::FilterCalibrator;
pub use laplace::LaplaceImportance;

use smectite_calib::{Parameter, Target};

use crate::evidence::LogEvidence;
use crate::{DiscoverError, NoiseModel, Simulator, Variant};

/// What a calibration returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// ln Z under the prior (uniform in each parameter's scaled space) and the noise model.
    pub log_evidence: LogEvidence,
    /// Equally weighted posterior draws, physical units, in the parameters' order.
    pub draws: Vec<Vec<f64>>,
    /// Effective sample size of the weights the draws came from.
    pub ess: f64,
    /// Simulator runs spent.
    pub runs: usize,
}

/// Calibrates `params` of `variant` against `target` under `noise`; deterministic in `seed`.
pub trait Calibrator {
    /// One calibration.
    fn calibrate(
        &self,
        sim: &dyn Simulator,
        variant: Variant<'_>,
        params: &[Parameter],
        target: &Target,
        noise: &NoiseModel,
        seed: u64,
    ) -> Result<Calibration, DiscoverError>;

    /// The most simulator runs one calibration of `dimension` free parameters spends.
    fn budget(&self, dimension: usize) -> usize;
}

/// `n` equally weighted draws from weighted points by systematic resampling: one offset
/// in [0, 1), draws at equal steps of the weights' cumulative sum (weights need not be
/// normalised; at least one must be positive).
fn resample(weights: &[f64], points: &[Vec<f64>], n: usize, offset: f64) -> Vec<Vec<f64>> {
    let total: f64 = weights.iter().sum();
    let mut draws = Vec::with_capacity(n);
    let (mut k, mut cum) = (0, weights[0]);
    for j in 0..n {
        let t = (j as f64 + offset) / n as f64 * total;
        while cum < t && k + 1 < weights.len() {
            k += 1;
            cum += weights[k];
        }
        draws.push(points[k].clone());
    }
    draws
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn systematic_resampling_keeps_the_weights_proportions() {
        // Weights 1 : 3 : 0 : 4 over 8 draws: exactly 1, 3, 0 and 4 copies.
        let points: Vec<Vec<f64>> = (0..4).map(|i| vec![f64::from(i)]).collect();
        let d = resample(&[1.0, 3.0, 0.0, 4.0], &points, 8, 0.5);
        let count = |v: f64| d.iter().filter(|p| p[0] == v).count();
        assert_eq!(
            [count(0.0), count(1.0), count(2.0), count(3.0)],
            [1, 3, 0, 4]
        );
    }
}
