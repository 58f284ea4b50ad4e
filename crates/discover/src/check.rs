//! Step 1 of the criterion: is the data inside the model's posterior predictive
//! distribution, with the check calibrated by re-simulation, and where along the curve do
//! the residuals run systematically beyond the noise.
//!
//! Each replicate is one run at one posterior draw with its own simulator seed (so it
//! carries the simulator's seed-to-seed noise) plus fresh observation noise. The
//! discrepancy is `T(y) = zᵀ C⁻¹ z`, `z_i = (y_i − μ_i) / s_i`, μ and s the replicates'
//! mean and std at each point and C the noise model's correlation between points (the
//! identity for independent noise, where `T = Σ_i z_i²`; under a common mode a deviation
//! of the whole curve weighs less than one in its shape). A replicate is scored against the mean and std of the *other*
//! replicates (leave one out), as the data is scored against all of them, so the data and
//! the replicates are judged alike. The p-value is `(1 + #{T_rep ≥ T_obs}) / (K + 1)`.
//!
//! The replicates come in batches of [`MIN_REPLICATES`] up to the check's most, `N`: the
//! workflow stops early once the exceedances `g` alone keep the p-value at `N` at or above
//! the threshold α whatever the rest would give, `(g + 1)/(N + 1) ≥ α` ([`settled`]). So
//! an early stop only ever passes, a model fails only on all `N` replicates, and the check
//! fails on a subset of the data the fixed-`N` check fails on: its false-alarm rate is at
//! most that one's, while a p-value near the threshold is resolved in steps of `1/(N + 1)`
//! rather than of the first batch's `1/21`.

use rand::RngExt;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::noise::LowRank;

/// The outcome of the predictive check for one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictiveCheck {
    /// The p-value of the data's discrepancy against the replicates'.
    pub p_value: f64,
    /// The data's discrepancy.
    pub t_obs: f64,
    /// Number of replicates the reference distribution has.
    pub replicates: usize,
    /// Replicates whose discrepancy reaches the data's.
    pub exceedances: usize,
    /// Posterior-predictive mean at each observed point (the simulated curves' mean).
    pub mean: Vec<f64>,
    /// Posterior-predictive std at each point (replicates, observation noise included).
    pub std: Vec<f64>,
    /// Standardised residuals of the data, `(y_i − μ_i) / s_i`.
    pub z: Vec<f64>,
    /// RMSE between the data and the predictive mean (the gap).
    pub gap: f64,
}

/// The check from the replicate curves read at the target's points (`curves[k][i]`, one per
/// posterior draw and seed, failed runs left out), the observation noise's std at each point
/// `obs_std`, the noise model's `correlation` between the points and `rng` for the noise
/// added to each replicate. Needs at least 3 curves.
pub fn predictive_check(
    y_obs: &[f64],
    curves: &[Vec<f64>],
    obs_std: &[f64],
    correlation: &LowRank,
    rng: &mut impl RngExt,
) -> Option<PredictiveCheck> {
    let k = curves.len();
    let m = y_obs.len();
    if k < 3 || curves.iter().any(|c| c.len() != m) || obs_std.len() != m {
        return None;
    }
    let replicates: Vec<Vec<f64>> = curves
        .iter()
        .map(|c| {
            c.iter()
                .zip(obs_std)
                .map(|(v, s)| v + s * rng.sample::<f64, _>(StandardNormal))
                .collect()
        })
        .collect();
    // Sums over replicates, from which every leave-one-out mean and variance follows.
    let mut sum_c = vec![0.0; m];
    let mut sum = vec![0.0; m];
    let mut sum2 = vec![0.0; m];
    for (c, r) in curves.iter().zip(&replicates) {
        for i in 0..m {
            sum_c[i] += c[i];
            sum[i] += r[i];
            sum2[i] += r[i] * r[i];
        }
    }
    let moments = |n: f64, s: f64, s2: f64| {
        let mean = s / n;
        let var = ((s2 - n * mean * mean) / (n - 1.0)).max(0.0);
        (mean, var.sqrt())
    };
    let discrepancy = |y: &[f64], mean: &dyn Fn(usize) -> (f64, f64)| -> f64 {
        let mut z = Vec::with_capacity(m);
        for (i, yi) in y.iter().enumerate() {
            let (mu, s) = mean(i);
            if s <= 0.0 {
                return f64::INFINITY;
            }
            z.push((yi - mu) / s);
        }
        correlation.quadratic(&z)
    };
    let all = |i: usize| moments(k as f64, sum[i], sum2[i]);
    let t_obs = discrepancy(y_obs, &all);
    let exceed = replicates
        .iter()
        .filter(|r| {
            let loo = |i: usize| moments((k - 1) as f64, sum[i] - r[i], sum2[i] - r[i] * r[i]);
            discrepancy(r, &loo) >= t_obs
        })
        .count();
    let mean: Vec<f64> = sum_c.iter().map(|s| s / k as f64).collect();
    let std: Vec<f64> = (0..m).map(|i| all(i).1).collect();
    let z = (0..m)
        .map(|i| (y_obs[i] - all(i).0) / std[i].max(f64::MIN_POSITIVE))
        .collect();
    Some(PredictiveCheck {
        p_value: (1 + exceed) as f64 / (k + 1) as f64,
        t_obs,
        replicates: k,
        exceedances: exceed,
        gap: rmse(y_obs, &mean),
        mean,
        std,
        z,
    })
}

/// The least replicates a check runs, and the batch it adds while its outcome is open.
pub const MIN_REPLICATES: usize = 20;

/// Whether a check with `exceedances` replicates at or beyond the data's discrepancy has
/// passed at threshold `alpha` whatever its remaining replicates, up to `most`, give: the
/// p-value at `most` replicates is then at least `(exceedances + 1)/(most + 1) ≥ alpha`.
pub fn settled(exceedances: usize, most: usize, alpha: f64) -> bool {
    (exceedances + 1) as f64 >= alpha * (most + 1) as f64
}

/// The posterior draw (of `draws`) of replicate `j`: the van der Corput sequence in base 2
/// (0, 1/2, 1/4, 3/4, …), so that the replicates of any batch prefix spread evenly over
/// the draws, which systematic resampling leaves ordered by sample.
pub fn draw_index(j: usize, draws: usize) -> usize {
    let u = (j as u64).reverse_bits() as f64 / 2f64.powi(64);
    ((u * draws as f64) as usize).min(draws - 1)
}

/// Root-mean-square difference of two equally long vectors.
pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// A contiguous stretch of the curve whose standardised residuals share a sign and all lie
/// beyond the threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stretch {
    /// First and last point index (inclusive).
    pub first: usize,
    /// Last point index (inclusive).
    pub last: usize,
    /// Abscissae at both ends.
    pub x_from: f64,
    /// Abscissa of the last point.
    pub x_to: f64,
    /// +1 when the data lie above the model, −1 below.
    pub sign: i8,
    /// Mean standardised residual over the stretch.
    pub mean_z: f64,
}

/// The maximal runs of at least `min_points` consecutive points with `|z| ≥ z_min` and one
/// sign. Under the model each point is beyond `z_min = 1` with probability about 0.32, so
/// three in a row of one sign happen by chance with probability about 0.004 per start.
pub fn systematic_stretches(x: &[f64], z: &[f64], z_min: f64, min_points: usize) -> Vec<Stretch> {
    let sign = |v: f64| -> i8 {
        if v >= z_min {
            1
        } else if v <= -z_min {
            -1
        } else {
            0
        }
    };
    let mut out = Vec::new();
    let mut start = 0;
    while start < z.len() {
        let s = sign(z[start]);
        let mut end = start;
        while end + 1 < z.len() && s != 0 && sign(z[end + 1]) == s {
            end += 1;
        }
        if s != 0 && end + 1 - start >= min_points.max(1) {
            out.push(Stretch {
                first: start,
                last: end,
                x_from: x[start],
                x_to: x[end],
                sign: s,
                mean_z: z[start..=end].iter().sum::<f64>() / (end + 1 - start) as f64,
            });
        }
        start = end + 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    fn identity(m: usize) -> LowRank {
        crate::NoiseModel::independent(0.01, 0.0).correlation(m)
    }

    /// Replicates drawn from the same Gaussian as the data: the p-value must be uniform.
    /// Over 400 trials the fraction below 0.05 is 0.05 ± 0.011 (binomial std), so 0.02–0.09
    /// is a 3.5-std band.
    #[test]
    fn p_value_is_uniform_when_the_data_come_from_the_model() {
        let mut rng = Pcg64::seed_from_u64(7);
        let m = 8;
        let obs_std = vec![0.01; m];
        let truth: Vec<f64> = (0..m).map(|i| 1.0 - 0.05 * i as f64).collect();
        let mut below = 0;
        let trials = 400;
        for _ in 0..trials {
            let noisy = |rng: &mut Pcg64, s: f64| -> Vec<f64> {
                truth
                    .iter()
                    .map(|t| t + s * rng.sample::<f64, _>(StandardNormal))
                    .collect()
            };
            // Simulator noise 0.01 in every curve, observation noise 0.01 on top.
            let y: Vec<f64> = noisy(&mut rng, 0.01 * 2f64.sqrt());
            let curves: Vec<Vec<f64>> = (0..60).map(|_| noisy(&mut rng, 0.01)).collect();
            let c = predictive_check(&y, &curves, &obs_std, &identity(m), &mut rng).unwrap();
            if c.p_value < 0.05 {
                below += 1;
            }
        }
        let frac = below as f64 / trials as f64;
        assert!((0.02..=0.09).contains(&frac), "{frac}");
    }

    /// A shift of 5 predictive stds at every point is far outside any replicate.
    #[test]
    fn a_shifted_curve_gets_the_smallest_p_value() {
        let mut rng = Pcg64::seed_from_u64(1);
        let m = 6;
        let curves: Vec<Vec<f64>> = (0..50)
            .map(|_| {
                (0..m)
                    .map(|_| 1.0 + 0.01 * rng.sample::<f64, _>(StandardNormal))
                    .collect()
            })
            .collect();
        let y = vec![1.0 + 5.0 * 0.01 * 2f64.sqrt(); m];
        let c = predictive_check(&y, &curves, &[0.01; 6], &identity(m), &mut rng).unwrap();
        assert_eq!(c.p_value, 1.0 / 51.0);
        assert!(c.z.iter().all(|z| *z > 3.0), "{:?}", c.z);
        assert!((c.gap - 5.0 * 0.01 * 2f64.sqrt()).abs() < 0.01);
        assert!(predictive_check(&y, &curves[..2], &[0.01; 6], &identity(m), &mut rng).is_none());
    }

    /// At the cut budget (20 replicates) the rule is the fixed check's (p ≥ 0.1 with two
    /// exceedances: 3/21); at 100 it takes ten, the least that keeps 11/101 ≥ 0.1.
    #[test]
    fn a_check_settles_once_its_exceedances_keep_the_p_value_above_the_threshold() {
        assert!(!settled(1, 20, 0.1) && settled(2, 20, 0.1));
        assert!(!settled(9, 100, 0.1) && settled(10, 100, 0.1));
        for (g, n) in [(2, 20), (10, 100), (5, 60)] {
            assert_eq!(settled(g, n, 0.1), (g + 1) as f64 / (n + 1) as f64 >= 0.1);
        }
    }

    /// The first 2^k replicates take one draw in each 2^k-th of the posterior's draws (here
    /// the first 16 of 400: one in each run of 25), so a batch that stops early has still
    /// seen the whole posterior.
    #[test]
    fn replicate_draws_spread_evenly_over_the_posterior() {
        let first: Vec<usize> = (0..16).map(|j| draw_index(j, 400)).collect();
        assert_eq!(&first[..4], &[0, 200, 100, 300]);
        let mut sixteenths: Vec<usize> = first.iter().map(|i| i / 25).collect();
        sixteenths.sort_unstable();
        assert_eq!(sixteenths, (0..16).collect::<Vec<_>>());
        assert!((0..1000).all(|j| draw_index(j, 3) < 3));
    }

    #[test]
    fn stretches_are_maximal_same_sign_runs_beyond_the_threshold() {
        let x: Vec<f64> = (1..=10).map(f64::from).collect();
        let z = [0.2, 1.5, 2.0, 1.1, -1.2, -1.3, -2.0, -1.0, 0.5, 3.0];
        let s = systematic_stretches(&x, &z, 1.0, 3);
        assert_eq!(s.len(), 2, "{s:?}");
        assert_eq!((s[0].first, s[0].last, s[0].sign), (1, 3, 1));
        assert_eq!((s[1].first, s[1].last, s[1].sign), (4, 7, -1));
        assert_eq!((s[1].x_from, s[1].x_to), (5.0, 8.0));
        assert!((s[0].mean_z - 4.6 / 3.0).abs() < 1e-12);
        // A lone point beyond the threshold is not a stretch of three.
        assert!(systematic_stretches(&x[..1], &[5.0], 1.0, 3).is_empty());
    }
}
