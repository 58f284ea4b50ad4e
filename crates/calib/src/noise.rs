//! The simulator's own noise. A DEM sample depends on its seed, so one run's curve is the
//! mean curve plus noise; the first design repeats a few of its points (each run with its own
//! seed) to measure that noise. Repeated runs that agree exactly mean a deterministic
//! simulator, and the runs' own curves are used as they are.
//!
//! When they disagree, the likelihood is that of the mean curve `f(θ)`: the observation
//! noise and the simulator's add, so point j has relative variance `σ + τ²(f_j/y_j)²`, with
//! τ² the simulator's relative variance (per point, relative to the simulated value). One
//! noisy run would be an unbiased but very noisy estimate of that likelihood (its weight
//! varies by orders of magnitude between seeds at the same θ); instead `f` at each run is the
//! quadratic emulator of [`crate::emulator`] fitted to all runs, which averages the noise out.

use crate::curve::Target;
use crate::emulator::Emulator;
use crate::samples::Sample;
use crate::weights::Weighed;

/// The simulator's measured relative variance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SimulatorNoise {
    /// τ².
    pub tau2: f64,
    /// Its relative standard error, `sqrt(2/k)` for k squared differences (a χ²_k mean).
    pub rel_se: f64,
}

impl SimulatorNoise {
    /// τ² in the units of the residuals, averaged over the points: τ² itself for relative
    /// residuals, `τ² mean_j (y_j/y_err_j)²` with uncertainties.
    pub(crate) fn in_residual_units(&self, target: &Target) -> f64 {
        let m = target.y.len().max(1) as f64;
        self.tau2
            * (0..target.y.len())
                .map(|j| observed_in_scale(target, j).powi(2))
                .sum::<f64>()
            / m
    }
}

/// τ² from the pairs of runs at the same unit-cube point: half the mean square of their
/// relative difference `(y − y′)/((y + y′)/2)` over pairs and points. `None` without a
/// successful pair.
pub(crate) fn simulator_variance(samples: &[Sample], target: &Target) -> Option<SimulatorNoise> {
    let mut sum = 0.0;
    let mut count = 0usize;
    for (i, a) in samples.iter().enumerate() {
        let Some(ra) = &a.residuals else { continue };
        let twin = samples[i + 1..]
            .iter()
            .find(|b| b.unit == a.unit && b.residuals.is_some());
        let Some(rb) = twin.and_then(|b| b.residuals.as_ref()) else {
            continue;
        };
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            // y_sim = y_obs + r·scale_j, so the relative difference is (x − y) over this mean.
            let mean = observed_in_scale(target, j) + 0.5 * (x + y);
            sum += ((x - y) / mean).powi(2);
            count += 1;
        }
    }
    (count > 0).then(|| SimulatorNoise {
        tau2: 0.5 * sum / count as f64,
        rel_se: (2.0 / count as f64).sqrt(),
    })
}

/// Each run's misfit replaced by that of the emulated mean curve under the noise-aware
/// likelihood, as the misfit `S` that the plain likelihood `−S/(2σ) − (m/2) ln(2πσ)` turns
/// into it: `S = σ Σ_j (r_j²/v_j + ln(v_j/σ))`, `v_j = σ + τ²(f_j/scale_j)²` with
/// `f_j/scale_j = y_j/scale_j + r_j` (`1 + sign(y_j) r_j` up to sign without `y_err`). `None`
/// (use the runs as they are) if the emulator cannot be fitted.
pub(crate) fn mean_curve_misfits(
    samples: &[Sample],
    weighed: &[Weighed],
    target: &Target,
    sigma: f64,
    tau2: f64,
) -> Option<Vec<Weighed>> {
    let misfits: Vec<Option<f64>> = weighed.iter().map(|w| w.misfit).collect();
    // Every run counts (its noise averages out only over many); locality would trade that
    // for a closer fit of a curve that is far from quadratic.
    let em = Emulator::fit_local(samples, &misfits, sigma, f64::INFINITY)?;
    let mut scratch = vec![];
    Some(
        samples
            .iter()
            .zip(weighed)
            .map(|(s, w)| Weighed {
                misfit: w.misfit.map(|_| {
                    em.residuals(&s.unit, &mut scratch)
                        .iter()
                        .enumerate()
                        .map(|(j, r)| {
                            let v = sigma + tau2 * (observed_in_scale(target, j) + r).powi(2);
                            sigma * (r * r / v + (v / sigma).ln())
                        })
                        .sum()
                }),
                log_correction: w.log_correction,
            })
            .collect(),
    )
}

/// Point j's observation in the units of its residual, `y_j/scale_j`: ±1 for relative
/// residuals, `y_j/y_err_j` with uncertainties.
fn observed_in_scale(target: &Target, j: usize) -> f64 {
    target.y[j] / target.scale(j)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(unit: f64, r: Vec<f64>) -> Sample {
        Sample {
            iteration: 0,
            proposal: 0,
            unit: vec![unit],
            physical: vec![unit],
            misfit: Some(r.iter().map(|v| v * v).sum()),
            residuals: Some(r),
            covers_target: true,
        }
    }

    #[test]
    fn a_pair_of_runs_gives_half_their_mean_square_difference() {
        // Relative differences 0.02/1.0 and 0.0 (twin at 0.5; 0.3 has none): τ² = ½·(0.02² + 0)/2.
        let t = Target {
            x: vec![1.0, 2.0],
            y: vec![1.0, 1.0],
            y_err: None,
        };
        let s = [
            sample(0.5, vec![0.01, 0.0]),
            sample(0.3, vec![0.5, 0.5]),
            sample(0.5, vec![-0.01, 0.0]),
        ];
        let n = simulator_variance(&s, &t).unwrap();
        assert!(
            (n.tau2 - 0.5 * 0.02f64.powi(2) / 2.0).abs() < 1e-15,
            "{n:?}"
        );
        assert_eq!(n.rel_se, 1.0); // two squared differences: sqrt(2/2)
        // Identical twins: a deterministic simulator; no twins: nothing measured.
        let s = [sample(0.5, vec![0.01, 0.0]), sample(0.5, vec![0.01, 0.0])];
        assert_eq!(simulator_variance(&s, &t).map(|n| n.tau2), Some(0.0));
        assert_eq!(simulator_variance(&s[..1], &t), None);
    }
}
