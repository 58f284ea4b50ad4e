//! [`LaplaceImportance`]: importance sampling from a Laplace approximation, for cheap
//! simulators such as the analytic test-bed.

use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;
use smectite_calib::{Parameter, Target, relative_residuals};

use super::{Calibration, Calibrator, resample};
use crate::evidence::LogEvidence;
use crate::optimise::nelder_mead;
use crate::seeds::derive;
use crate::simulator::Run;
use crate::{DiscoverError, NoiseModel, Point, Simulator, Variant};

/// Importance sampling from a Laplace approximation: a budgeted Nelder–Mead finds the mode
/// in the unit cube (one simulator seed throughout, so the objective is smooth), the
/// Gauss–Newton Hessian of the whitened residuals there (plus the uniform prior's
/// precision, 12 per unit², so unidentified directions keep prior width) gives a Gaussian
/// whose covariance is widened by `inflation²`, mixed with a `defensive` fraction of the
/// uniform prior so that no weight can exceed `L / defensive`. Every proposal draw is run
/// with its own seed; `ln Z = ln mean(L·prior/q)`, its error by the delta method.
#[derive(Debug, Clone, PartialEq)]
pub struct LaplaceImportance {
    /// Evaluations of the mode search.
    pub optimiser_budget: usize,
    /// Importance samples.
    pub samples: usize,
    /// Posterior draws returned (systematic resampling).
    pub draws: usize,
    /// Widening of the Laplace std.
    pub inflation: f64,
    /// Fraction of proposal draws from the prior.
    pub defensive: f64,
}

impl Default for LaplaceImportance {
    fn default() -> Self {
        Self {
            optimiser_budget: 150,
            samples: 600,
            draws: 400,
            inflation: 1.5,
            defensive: 0.1,
        }
    }
}

impl Calibrator for LaplaceImportance {
    fn budget(&self, dimension: usize) -> usize {
        // The mode search, its point and one step per parameter, the importance samples.
        self.optimiser_budget + 1 + dimension + self.samples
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
        let fail = |problem: String| DiscoverError::Calibration {
            model: variant.label().into(),
            problem,
        };
        let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
        let d = params.len();
        let physical = |u: &[f64]| -> Vec<f64> {
            params.iter().zip(u).map(|(p, &v)| p.from_unit(v)).collect()
        };
        let mut runs = 0;
        let mut run = |u: &[f64], s: u64| {
            runs += 1;
            let values = physical(u);
            sim.simulate(
                variant,
                Point {
                    names: &names,
                    values: &values,
                },
                s,
            )
        };
        let s_opt = derive(seed, 1, 0);
        let nll = |c: Option<smectite_calib::SimCurve>| {
            c.and_then(|c| noise.log_likelihood(target, &c))
                .map_or(f64::INFINITY, |l| -l)
        };
        // Two passes: a broad one from the centre, a fine one from its best point.
        let half = self.optimiser_budget / 2;
        let first = nelder_mead(|u| nll(run(u, s_opt)), &vec![0.5; d], 0.25, half);
        let mode = nelder_mead(|u| nll(run(u, s_opt)), &first.x, 0.05, half).x;
        let standardised = |c: Option<smectite_calib::SimCurve>| -> Option<Vec<f64>> {
            let r = relative_residuals(target, &c?)?;
            Some(noise.whiten(&r))
        };
        let r0 = standardised(run(&mode, s_opt))
            .ok_or_else(|| fail("the mode search found no run that succeeded".into()))?;
        let h = 1e-3;
        let mut jac = DMatrix::<f64>::zeros(r0.len(), d);
        for j in 0..d {
            let mut u = mode.clone();
            let step = if u[j] + h <= 1.0 { h } else { -h };
            u[j] += step;
            if let Some(r) = standardised(run(&u, s_opt)) {
                for i in 0..r0.len() {
                    jac[(i, j)] = (r[i] - r0[i]) / step;
                }
            }
        }
        let precision =
            (jac.transpose() * &jac + DMatrix::identity(d, d) * 12.0) / self.inflation.powi(2);
        let chol_p = precision
            .clone()
            .cholesky()
            .ok_or_else(|| fail("the Laplace precision is not positive definite".into()))?;
        let cov_chol = chol_p
            .inverse()
            .cholesky()
            .ok_or_else(|| fail("the Laplace covariance is not positive definite".into()))?
            .l();
        let log_det_precision = 2.0 * chol_p.l().diagonal().iter().map(|v| v.ln()).sum::<f64>();
        let mu = DVector::from_column_slice(&mode);
        let log_gauss = |u: &DVector<f64>| {
            let dv = u - &mu;
            -0.5 * (dv.transpose() * &precision * &dv)[(0, 0)] + 0.5 * log_det_precision
                - 0.5 * d as f64 * (2.0 * std::f64::consts::PI).ln()
        };
        let mut rng = Pcg64::seed_from_u64(derive(seed, 2, 0));
        let points: Vec<Vec<f64>> = (0..self.samples)
            .map(|_| {
                let u: DVector<f64> = if rng.random::<f64>() < self.defensive {
                    DVector::from_fn(d, |_, _| rng.random::<f64>())
                } else {
                    let z = DVector::from_fn(d, |_, _| rng.sample::<f64, _>(StandardNormal));
                    &mu + &cov_chol * z
                };
                u.as_slice().to_vec()
            })
            .collect();
        // The draws inside the prior's cube, run as one batch, each with its own seed.
        let inside: Vec<usize> = (0..points.len())
            .filter(|&k| points[k].iter().all(|v| (0.0..=1.0).contains(v)))
            .collect();
        let batch: Vec<Run> = inside
            .iter()
            .map(|&k| Run {
                values: physical(&points[k]),
                seed: derive(seed, 3, k as u64),
            })
            .collect();
        runs += batch.len();
        let curves = sim.simulate_batch(variant, &names, &batch);
        let mut log_w = vec![f64::NEG_INFINITY; points.len()];
        for (&k, c) in inside.iter().zip(curves) {
            let u = DVector::from_column_slice(&points[k]);
            // Mixture density on the cube: the prior's is 1.
            let q = self.defensive + (1.0 - self.defensive) * log_gauss(&u).exp();
            let ll = c.and_then(|c| noise.log_likelihood(target, &c));
            log_w[k] = ll.map_or(f64::NEG_INFINITY, |l| l - q.ln());
        }
        let max = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !max.is_finite() {
            return Err(fail(
                "every importance sample failed or fell outside the prior".into(),
            ));
        }
        let w: Vec<f64> = log_w.iter().map(|l| (l - max).exp()).collect();
        let n = w.len() as f64;
        let mean = w.iter().sum::<f64>() / n;
        let var = w.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let sum2: f64 = w.iter().map(|v| v * v).sum();
        let ess = (mean * n).powi(2) / sum2;
        let log_evidence = LogEvidence {
            value: max + mean.ln(),
            se: (var / n).sqrt() / mean,
        };
        let physical_points: Vec<Vec<f64>> = points.iter().map(|u| physical(u)).collect();
        let draws = resample(&w, &physical_points, self.draws, rng.random());
        Ok(Calibration {
            log_evidence,
            draws,
            ess,
            runs,
        })
    }
}
