//! The noise model, the same for every model compared: relative Gaussian noise on each
//! observed point, from the measurement and from the simulator's seed-to-seed scatter.

use serde::{Deserialize, Serialize};
use smectite_calib::{SimCurve, Target, relative_residuals};

use crate::simulator::Run;
use crate::{DiscoverError, Point, Simulator, Variant};

/// Relative standard deviations (noise std at point i = `std × |y_obs_i|`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// Measurement noise of the data.
    pub observation: f64,
    /// The simulator's seed-to-seed scatter at fixed parameters.
    pub simulator: f64,
}

impl NoiseModel {
    /// Checks both are finite, non-negative, and not both zero.
    pub fn validate(&self) -> Result<(), DiscoverError> {
        for (field, v) in [
            ("noise.observation", self.observation),
            ("noise.simulator", self.simulator),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DiscoverError::field(
                    field,
                    format!("{v}; expected a finite relative std ≥ 0"),
                ));
            }
        }
        if self.total() == 0.0 {
            return Err(DiscoverError::field(
                "noise.observation",
                "observation and simulator noise are both 0; expected a positive total",
            ));
        }
        Ok(())
    }

    /// The relative std of one simulated curve against the data: both sources in quadrature.
    pub fn total(&self) -> f64 {
        self.observation.hypot(self.simulator)
    }

    /// Gaussian log-likelihood of one run, `None` for a failed run.
    pub fn log_likelihood(&self, target: &Target, sim: &SimCurve) -> Option<f64> {
        let r = relative_residuals(target, sim)?;
        let s = self.total();
        let norm = 0.5 * (2.0 * std::f64::consts::PI).ln();
        Some(
            r.iter()
                .zip(&target.y)
                .map(|(ri, yi)| -0.5 * (ri / s).powi(2) - (s * yi.abs()).ln() - norm)
                .sum(),
        )
    }
}

/// A simulated curve read at the target's abscissae (log-x interpolation, missing points
/// scored as the filter scores them), or `None` for a failed run.
pub fn at_target(target: &Target, sim: &SimCurve) -> Option<Vec<f64>> {
    let r = relative_residuals(target, sim)?;
    Some(
        r.iter()
            .zip(&target.y)
            .map(|(ri, yi)| yi + ri * yi.abs())
            .collect(),
    )
}

/// The simulator's seed-to-seed scatter as the noise model takes it: runs at one point
/// with each of `seeds`, read at the target's abscissae; the RMS over the points of the
/// relative std across runs. `None` with fewer than 2 successful runs.
pub fn simulator_scatter(
    sim: &dyn Simulator,
    variant: Variant<'_>,
    point: Point<'_>,
    target: &Target,
    seeds: impl IntoIterator<Item = u64>,
) -> Option<f64> {
    let batch: Vec<Run> = seeds
        .into_iter()
        .map(|seed| Run {
            values: point.values.to_vec(),
            seed,
        })
        .collect();
    let runs: Vec<Vec<f64>> = sim
        .simulate_batch(variant, point.names, &batch)
        .into_iter()
        .filter_map(|c| at_target(target, &c?))
        .collect();
    let n = runs.len() as f64;
    if runs.len() < 2 {
        return None;
    }
    let m = target.x.len();
    let rel2: f64 = (0..m)
        .map(|i| {
            let mean = runs.iter().map(|r| r[i]).sum::<f64>() / n;
            let var = runs.iter().map(|r| (r[i] - mean).powi(2)).sum::<f64>() / (n - 1.0);
            var / (mean * mean)
        })
        .sum();
    Some((rel2 / m as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_likelihood_of_a_perfect_fit_is_the_gaussian_normalisation() {
        let t = Target {
            x: vec![1.0, 10.0],
            y: vec![1.0, 2.0],
            y_err: None,
        };
        let n = NoiseModel {
            observation: 0.03,
            simulator: 0.04,
        };
        assert!((n.total() - 0.05).abs() < 1e-15);
        let sim = SimCurve {
            x: t.x.clone(),
            y: t.y.clone(),
        };
        let expected = -(0.05f64.ln() + 0.1f64.ln()) - (2.0 * std::f64::consts::PI).ln();
        assert!((n.log_likelihood(&t, &sim).unwrap() - expected).abs() < 1e-12);
        // One std off at both points costs exactly 1 in log-likelihood.
        let off = SimCurve {
            x: t.x.clone(),
            y: vec![1.05, 2.1],
        };
        let d = n.log_likelihood(&t, &sim).unwrap() - n.log_likelihood(&t, &off).unwrap();
        assert!((d - 1.0).abs() < 1e-12, "{d}");
        assert_eq!(at_target(&t, &off).unwrap(), vec![1.05, 2.1]);
    }

    #[test]
    fn bad_noise_names_its_field() {
        let n = NoiseModel {
            observation: -1.0,
            simulator: 0.0,
        };
        assert!(
            n.validate()
                .unwrap_err()
                .to_string()
                .contains("noise.observation")
        );
        let n = NoiseModel {
            observation: 0.0,
            simulator: 0.0,
        };
        assert!(n.validate().is_err());
    }
}
