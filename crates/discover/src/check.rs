//! Step 1 of the criterion: is the data inside the model's posterior predictive
//! distribution, with the check calibrated by re-simulation, and where along the curve do
//! the residuals run systematically beyond the noise.
//!
//! Each replicate is one run at one posterior draw with its own simulator seed (so it
//! carries the simulator's seed-to-seed noise) plus fresh observation noise. For
//! independent noise the discrepancy is `T(y) = Σ_i z_i²`, `z_i = (y_i − μ_i) / s_i`, μ and
//! s the replicates' mean and std at each point. Under a common mode it is the noise
//! model's form with its variances taken from the replicates: `T(y) = rᵀ Σ⁻¹ r` on the
//! relative residuals `r_i = (y_i − μ_i)/|μ_i|`, `Σ = diag(rest_i²) + c² 1 1ᵀ`, one
//! amplitude common to the curve plus a rest of each point's own, both measured on the
//! replicates. A deviation of the whole curve then weighs as the replicates' amplitude
//! says, one in its shape as each point's own rest says: where the rest is small (on the
//! plain spheres' unloading branch, 0.7 % mid-branch against 3 % at its first point), a
//! shape difference counts in full. A replicate is scored against the *other* replicates
//! (leave one out), as the data is scored against all of them, so the data and the
//! replicates are judged alike. The p-value is `(1 + #{T_rep ≥ T_obs}) / (K + 1)`.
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
/// `obs_std`, whether the noise model has a `common_mode`, and `rng` for the noise added to
/// each replicate. Needs at least 3 curves.
pub fn predictive_check(
    y_obs: &[f64],
    curves: &[Vec<f64>],
    obs_std: &[f64],
    common_mode: bool,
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
    let all: Vec<&[f64]> = replicates.iter().map(Vec::as_slice).collect();
    let floor: Vec<f64> = obs_std
        .iter()
        .zip(y_obs)
        .map(|(s, y)| (s / y.abs()).powi(2).max(f64::MIN_POSITIVE))
        .collect();
    let reference = Reference::of(&all, common_mode, &floor);
    let t_obs = reference.discrepancy(y_obs);
    let exceed = (0..k)
        .filter(|&j| {
            let others: Vec<&[f64]> = (0..k).filter(|&l| l != j).map(|l| all[l]).collect();
            Reference::of(&others, common_mode, &floor).discrepancy(all[j]) >= t_obs
        })
        .count();
    let mean: Vec<f64> = (0..m)
        .map(|i| curves.iter().map(|c| c[i]).sum::<f64>() / k as f64)
        .collect();
    let z = (0..m)
        .map(|i| (y_obs[i] - reference.mean[i]) / reference.std[i].max(f64::MIN_POSITIVE))
        .collect();
    Some(PredictiveCheck {
        p_value: (1 + exceed) as f64 / (k + 1) as f64,
        t_obs,
        replicates: k,
        exceedances: exceed,
        gap: rmse(y_obs, &mean),
        mean,
        std: reference.std,
        z,
    })
}

/// What a curve is scored against: a set of replicates' mean and std at each point and,
/// under a common mode, their scatter as one relative amplitude plus a rest of its own
/// at each point.
struct Reference {
    mean: Vec<f64>,
    std: Vec<f64>,
    /// The relative residuals' covariance `diag(rest_i²) + c² 1 1ᵀ`, under a common mode.
    covariance: Option<LowRank>,
}

impl Reference {
    /// The reference of `runs` (at least 2); `floor` is each point's least relative rest
    /// variance, the observation noise every replicate carries. Under a common mode (and
    /// at least 3 points) the runs' relative deviations from their mean, `d_ki = a_k + e_ki`,
    /// are split as in [`crate::noise::scatter_of`] but with a rest of each point's own:
    /// each run's amplitude `a_k` (its mean over the m points) is taken off first, so the
    /// rest is never the small difference of two large variances; with `v_i` the variance
    /// of `d_ki − a_k`, `E v_i = D_i (1 − 2/m) + Σ_j D_j / m²` gives `Σ D = Σ v m/(m − 1)`
    /// and `rest_i² = D_i = (v_i − Σ D / m²)/(1 − 2/m)` (at least `floor_i`), and `c² =
    /// var_k a_k − Σ D / m²`.
    fn of(runs: &[&[f64]], common_mode: bool, floor: &[f64]) -> Self {
        let n = runs.len() as f64;
        let m = runs[0].len();
        let mean: Vec<f64> = (0..m)
            .map(|i| runs.iter().map(|r| r[i]).sum::<f64>() / n)
            .collect();
        let std = (0..m)
            .map(|i| {
                let ss: f64 = runs.iter().map(|r| (r[i] - mean[i]).powi(2)).sum();
                (ss / (n - 1.0)).sqrt()
            })
            .collect();
        let covariance = (common_mode && m > 2).then(|| {
            let (mf, mut v, mut amp2) = (m as f64, vec![0.0; m], 0.0);
            for r in runs {
                let d: Vec<f64> = (0..m).map(|i| (r[i] - mean[i]) / mean[i].abs()).collect();
                let a = d.iter().sum::<f64>() / mf;
                amp2 += a * a;
                for i in 0..m {
                    v[i] += (d[i] - a).powi(2) / (n - 1.0);
                }
            }
            let in_mean = v.iter().sum::<f64>() / (mf * (mf - 1.0));
            LowRank {
                diag: v
                    .iter()
                    .zip(floor)
                    .map(|(v, f)| ((v - in_mean) / (1.0 - 2.0 / mf)).max(*f))
                    .collect(),
                u: vec![1.0; m],
                lambda: (amp2 / (n - 1.0) - in_mean).max(0.0),
            }
        });
        Self {
            mean,
            std,
            covariance,
        }
    }

    /// `T(y)`: `Σ z_i²` without a common mode (infinite where the reference has no
    /// spread), `rᵀ Σ⁻¹ r` on the relative residuals `r_i = (y_i − μ_i)/|μ_i|` with it.
    fn discrepancy(&self, y: &[f64]) -> f64 {
        match &self.covariance {
            None => {
                if self.std.iter().any(|s| *s <= 0.0) {
                    return f64::INFINITY;
                }
                y.iter()
                    .zip(&self.mean)
                    .zip(&self.std)
                    .map(|((y, mu), s)| ((y - mu) / s).powi(2))
                    .sum()
            }
            Some(sigma) => {
                let r: Vec<f64> = y
                    .iter()
                    .zip(&self.mean)
                    .map(|(y, mu)| (y - mu) / mu.abs())
                    .collect();
                sigma.quadratic(&r)
            }
        }
    }
}

/// Root-mean-square difference of two equally long vectors.
pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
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
            let c = predictive_check(&y, &curves, &obs_std, false, &mut rng).unwrap();
            if c.p_value < 0.05 {
                below += 1;
            }
        }
        let frac = below as f64 / trials as f64;
        assert!((0.02..=0.09).contains(&frac), "{frac}");
    }

    /// A curve of m = 8 points under a common mode: a relative amplitude of 3 % per run and
    /// a rest of each point's own, 0.5 % in the middle and 3 % at the ends; `bend` adds a
    /// relative shape (±bend alternately, orthogonal to the amplitude).
    fn common_mode_curve(rng: &mut Pcg64, bend: f64) -> Vec<f64> {
        let rest = [0.03, 0.015, 0.005, 0.005, 0.005, 0.005, 0.015, 0.03];
        let a: f64 = 0.03 * rng.sample::<f64, _>(StandardNormal);
        (0..8)
            .map(|i| {
                let e: f64 = rng.sample(StandardNormal);
                let shape = if i % 2 == 0 { bend } else { -bend };
                (1.0 - 0.05 * i as f64) * (1.0 + a + shape + rest[i] * e)
            })
            .collect()
    }

    /// Data and replicates from that model: the common-mode p-value is uniform (the band
    /// of the independent test above, 400 trials).
    #[test]
    fn common_mode_p_value_is_uniform_when_the_data_come_from_the_model() {
        let mut rng = Pcg64::seed_from_u64(11);
        let obs_std = vec![0.001; 8];
        let trials = 400;
        let below = (0..trials)
            .filter(|_| {
                let y: Vec<f64> = common_mode_curve(&mut rng, 0.0)
                    .iter()
                    .map(|v| v + 0.001 * rng.sample::<f64, _>(StandardNormal))
                    .collect();
                let curves: Vec<Vec<f64>> =
                    (0..40).map(|_| common_mode_curve(&mut rng, 0.0)).collect();
                let c = predictive_check(&y, &curves, &obs_std, true, &mut rng).unwrap();
                c.p_value < 0.05
            })
            .count();
        let frac = below as f64 / trials as f64;
        assert!((0.02..=0.09).contains(&frac), "{frac}");
    }

    /// A bend of ±2 % under the 3 % amplitude, four times the middle points' own rest:
    /// beyond every one of 40 replicates for the common-mode discrepancy, on each of 5
    /// data sets.
    #[test]
    fn the_common_mode_discrepancy_finds_a_bend_under_a_larger_amplitude() {
        let mut rng = Pcg64::seed_from_u64(5);
        let obs_std = vec![0.001; 8];
        for _ in 0..5 {
            let y = common_mode_curve(&mut rng, 0.02);
            let curves: Vec<Vec<f64>> = (0..40).map(|_| common_mode_curve(&mut rng, 0.0)).collect();
            let c = predictive_check(&y, &curves, &obs_std, true, &mut rng).unwrap();
            assert_eq!(c.p_value, 1.0 / 41.0, "{c:?}");
        }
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
        let c = predictive_check(&y, &curves, &[0.01; 6], false, &mut rng).unwrap();
        assert_eq!(c.p_value, 1.0 / 51.0);
        assert!(c.z.iter().all(|z| *z > 3.0), "{:?}", c.z);
        assert!((c.gap - 5.0 * 0.01 * 2f64.sqrt()).abs() < 0.01);
        assert!(predictive_check(&y, &curves[..2], &[0.01; 6], false, &mut rng).is_none());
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
