//! Weighted summaries of the posterior: means, covariances, credible intervals, the most
//! probable sample.

use serde::{Deserialize, Serialize};

use crate::params::{Parameter, unit_to_physical, unit_to_scaled};

/// What one iteration reports about the posterior. Physical units unless the field says
/// `scaled` (log10 for log-scale parameters, the space in which their prior is uniform).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PosteriorSummary {
    /// Parameter names, in the order of every vector below.
    pub names: Vec<String>,
    /// Normalised weights over all samples so far, in sample order (failed runs: 0).
    pub weights: Vec<f64>,
    /// Kish effective sample size `1 / Σ w²` (a count, not a fraction).
    pub ess: f64,
    /// The likelihood's relative variance σ used for these weights.
    pub sigma: f64,
    /// Weighted mean.
    pub mean: Vec<f64>,
    /// Weighted standard deviation.
    pub std: Vec<f64>,
    /// Weighted covariance matrix.
    pub covariance: Vec<Vec<f64>>,
    /// Central 95 % credible interval per parameter (weighted 2.5 % and 97.5 % quantiles).
    pub credible_intervals: Vec<(f64, f64)>,
    /// The sample of highest posterior density (lowest misfit, the prior being uniform).
    pub most_probable: Vec<f64>,
    /// Index of `most_probable` among all samples.
    pub most_probable_index: usize,
    /// Root-mean-square relative residual of the most probable sample.
    pub most_probable_rel_rmse: f64,
    /// Weighted mean in scaled space.
    pub scaled_mean: Vec<f64>,
    /// Weighted standard deviation in scaled space.
    pub scaled_std: Vec<f64>,
    /// Normalised covariance `det(C_unit)^(1/d)` (the stopping measure; unit-cube variance).
    pub normalised_covariance: f64,
}

/// Weighted mean and covariance of points.
pub fn mean_cov(points: &[Vec<f64>], w: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let d = points[0].len();
    let mean: Vec<f64> = (0..d)
        .map(|j| points.iter().zip(w).map(|(x, w)| w * x[j]).sum())
        .collect();
    let mut cov = vec![vec![0.0; d]; d];
    for (x, wi) in points.iter().zip(w) {
        for a in 0..d {
            for b in 0..d {
                cov[a][b] += wi * (x[a] - mean[a]) * (x[b] - mean[b]);
            }
        }
    }
    (mean, cov)
}

/// The weighted `q`-quantile of `values` (weights normalised), interpolating the weighted
/// empirical CDF at the midpoints of each sample's mass.
pub fn weighted_quantile(values: &[f64], w: &[f64], q: f64) -> f64 {
    let mut idx: Vec<usize> = (0..values.len()).filter(|&i| w[i] > 0.0).collect();
    idx.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut acc = 0.0;
    let mut prev: Option<(f64, f64)> = None;
    for &i in &idx {
        let mid = acc + 0.5 * w[i];
        acc += w[i];
        if mid >= q {
            return match prev {
                Some((pm, pv)) if mid > pm => pv + (values[i] - pv) * (q - pm) / (mid - pm),
                _ => values[i],
            };
        }
        prev = Some((mid, values[i]));
    }
    prev.map_or(f64::NAN, |(_, v)| v)
}

/// Summarises weighted samples given in unit-cube coordinates.
pub fn summarise(
    params: &[Parameter],
    unit: &[Vec<f64>],
    w: &[f64],
    sigma: f64,
    most_probable_index: usize,
    most_probable_misfit: f64,
    n_observed: usize,
) -> PosteriorSummary {
    let d = params.len();
    let physical: Vec<Vec<f64>> = unit.iter().map(|u| unit_to_physical(params, u)).collect();
    let scaled: Vec<Vec<f64>> = unit.iter().map(|u| unit_to_scaled(params, u)).collect();
    let (mean, covariance) = mean_cov(&physical, w);
    let (scaled_mean, scaled_cov) = mean_cov(&scaled, w);
    let (_, unit_cov) = mean_cov(unit, w);
    let credible_intervals = (0..d)
        .map(|j| {
            let v: Vec<f64> = physical.iter().map(|x| x[j]).collect();
            (
                weighted_quantile(&v, w, 0.025),
                weighted_quantile(&v, w, 0.975),
            )
        })
        .collect();
    let det = nalgebra::DMatrix::from_fn(d, d, |a, b| unit_cov[a][b])
        .determinant()
        .max(0.0);
    PosteriorSummary {
        names: params.iter().map(|p| p.name.clone()).collect(),
        weights: w.to_vec(),
        ess: crate::weights::effective_sample_size(w),
        sigma,
        std: (0..d).map(|j| covariance[j][j].max(0.0).sqrt()).collect(),
        mean,
        covariance,
        credible_intervals,
        most_probable: physical[most_probable_index].clone(),
        most_probable_index,
        most_probable_rel_rmse: (most_probable_misfit / n_observed as f64).sqrt(),
        scaled_mean,
        scaled_std: (0..d).map(|j| scaled_cov[j][j].max(0.0).sqrt()).collect(),
        normalised_covariance: det.powf(1.0 / d as f64),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_moments_by_hand() {
        // Points 0 and 1 with weights 0.25 / 0.75: mean 0.75, variance 0.25·0.75 = 0.1875.
        let (m, c) = mean_cov(&[vec![0.0], vec![1.0]], &[0.25, 0.75]);
        assert!((m[0] - 0.75).abs() < 1e-15 && (c[0][0] - 0.1875).abs() < 1e-15);
    }

    #[test]
    fn quantiles_of_equal_weights_interpolate_midpoints() {
        // Four equal weights: mass midpoints at 1/8, 3/8, 5/8, 7/8 for the values 1..4.
        let v = [4.0, 1.0, 3.0, 2.0];
        let w = [0.25; 4];
        assert!((weighted_quantile(&v, &w, 0.5) - 2.5).abs() < 1e-12);
        assert_eq!(weighted_quantile(&v, &w, 0.01), 1.0);
        assert_eq!(weighted_quantile(&v, &w, 0.99), 4.0);
        // Zero-weight samples are ignored.
        assert_eq!(weighted_quantile(&[1.0, 100.0], &[1.0, 0.0], 0.9), 1.0);
    }

    #[test]
    fn summary_reports_log_parameters_in_both_spaces() {
        // rk_c on [1e-3, 1] (log): unit 1/3 and 2/3 are 1e-2 and 1e-1, equally weighted.
        let p = [Parameter::log("rk_c", 1e-3, 1.0)];
        let s = summarise(
            &p,
            &[vec![1.0 / 3.0], vec![2.0 / 3.0]],
            &[0.5, 0.5],
            1e-4,
            0,
            0.0,
            1,
        );
        assert!((s.mean[0] - 0.055).abs() < 1e-12);
        assert!((s.scaled_mean[0] + 1.5).abs() < 1e-12 && (s.scaled_std[0] - 0.5).abs() < 1e-12);
        assert!((s.ess - 2.0).abs() < 1e-12);
        // Unit-cube variance (1/6)² = 1/36 is the 1-D normalised covariance.
        assert!((s.normalised_covariance - 1.0 / 36.0).abs() < 1e-12);
    }
}
