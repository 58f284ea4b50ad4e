//! Weighted summaries of the posterior: means, covariances, credible intervals, modes, the
//! most probable sample, the evidence. Every moment, quantile and mode comes from the one set
//! of weights the summary carries.

use serde::{Deserialize, Serialize};

use crate::mixture::{GaussianMixture, fit_em, mean_cov};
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
    /// The effective sample size below which this summary is flagged [`Self::low_ess`]:
    /// `max(d + 1, ess_target × samples_per_iteration)`.
    #[serde(default)]
    pub min_ess: f64,
    /// True when `ess < min_ess`: too few effective samples for the moments and intervals
    /// to be trusted (they describe a handful of runs, not the posterior).
    #[serde(default)]
    pub low_ess: bool,
    /// Natural log of the evidence (marginal likelihood of the target under the model and
    /// its prior), when the noise model defines one (`sigma_rule` fixed or marginal, with
    /// importance-corrected weights); `None` otherwise.
    #[serde(default)]
    pub log_evidence: Option<f64>,
    /// Monte Carlo standard error of `log_evidence`.
    #[serde(default)]
    pub log_evidence_se: Option<f64>,
    /// Parameters whose weighted marginal separates into two modes (see [`modes_of`]); a
    /// parameter absent here is unimodal.
    #[serde(default)]
    pub modes: Vec<ParameterModes>,
}

/// The separated modes of one parameter's marginal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterModes {
    /// Parameter name.
    pub name: String,
    /// The modes, by increasing mean.
    pub modes: Vec<Mode>,
}

/// One mode of a marginal: its posterior mass and the weighted moments of its samples, in
/// physical units and in scaled space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// Posterior mass (the modes of a parameter sum to 1).
    pub mass: f64,
    /// Mean (physical units).
    pub mean: f64,
    /// Standard deviation (physical units).
    pub std: f64,
    /// Mean in scaled space.
    pub scaled_mean: f64,
    /// Standard deviation in scaled space.
    pub scaled_std: f64,
}

/// What the filter passes to [`summarise`] besides the weighted samples.
pub(crate) struct SummaryInputs {
    pub sigma: f64,
    pub most_probable_index: usize,
    pub most_probable_misfit: f64,
    pub n_observed: usize,
    pub min_ess: f64,
    pub log_evidence: Option<(f64, f64)>,
}

/// The weighted `q`-quantile of `values` (weights normalised): the smallest value whose
/// cumulative weight reaches `q` (the inverse of the weighted empirical CDF). It never
/// interpolates between samples, so a sample that holds most of the mass holds the interval
/// too, as it holds the standard deviation.
pub fn weighted_quantile(values: &[f64], w: &[f64], q: f64) -> f64 {
    let mut idx: Vec<usize> = (0..values.len()).filter(|&i| w[i] > 0.0).collect();
    idx.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let total: f64 = idx.iter().map(|&i| w[i]).sum();
    let mut acc = 0.0;
    for &i in &idx {
        acc += w[i];
        if acc >= q * total {
            return values[i];
        }
    }
    idx.last().map_or(f64::NAN, |&i| values[i])
}

/// Valley-to-peak density ratio below which a two-component fit counts as two modes.
const VALLEY_RATIO: f64 = 0.2;
/// Smallest mass a mode must carry to be reported.
const MIN_MODE_MASS: f64 = 0.03;

/// Splits one parameter's weighted marginal (unit-cube coordinates `u`) into two modes when
/// they separate: a two-component weighted Gaussian fit whose density between the two means
/// falls below [`VALLEY_RATIO`] of its lower peak, each side holding at least
/// [`MIN_MODE_MASS`]. Returns, per mode, the indices of the samples assigned to it (by
/// responsibility), or `None` for a unimodal marginal.
fn split_modes(u: &[f64], w: &[f64], ess: f64) -> Option<[Vec<usize>; 2]> {
    // Two components need a few effective samples each.
    if ess < 6.0 {
        return None;
    }
    let (pts, wts): (Vec<Vec<f64>>, Vec<f64>) = u
        .iter()
        .zip(w)
        .filter(|(_, w)| **w > 0.0)
        .map(|(x, w)| (vec![*x], *w))
        .unzip();
    // A fixed stream: the summary is a pure function of the weighted samples.
    let mut rng = rand_pcg::Pcg64::new(0x6d6f_6465, 0x0073_706c_6974);
    let (gm, _) = fit_em(&pts, &wts, 2, &mut rng)?;
    if gm.weights.len() != 2 {
        return None;
    }
    let density = |x: f64| -> Vec<f64> { component_densities_1d(&gm, x) };
    let (m0, m1) = (gm.means[0][0], gm.means[1][0]);
    let (lo, hi) = if m0 < m1 { (m0, m1) } else { (m1, m0) };
    let peak = density(lo)
        .iter()
        .sum::<f64>()
        .min(density(hi).iter().sum::<f64>());
    let valley = (1..64)
        .map(|k| {
            density(lo + (hi - lo) * k as f64 / 64.0)
                .iter()
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min);
    // A NaN density (a degenerate fit) is no evidence of two modes either.
    if valley.partial_cmp(&(VALLEY_RATIO * peak)) != Some(std::cmp::Ordering::Less) {
        return None;
    }
    let mut groups = [vec![], vec![]];
    for (i, x) in u.iter().enumerate() {
        let d = density(*x);
        let c = usize::from(d[1] > d[0]);
        // Index 0 is the lower mode.
        groups[usize::from((c == 1) == (m1 > m0))].push(i);
    }
    let mass = |g: &[usize]| g.iter().map(|&i| w[i]).sum::<f64>();
    (mass(&groups[0]) >= MIN_MODE_MASS && mass(&groups[1]) >= MIN_MODE_MASS).then_some(groups)
}

/// The weighted densities of each component of a one-dimensional mixture at `x`.
fn component_densities_1d(gm: &GaussianMixture, x: f64) -> Vec<f64> {
    gm.weights
        .iter()
        .zip(&gm.means)
        .zip((0..gm.weights.len()).map(|k| gm.covariance(k)))
        .map(|((w, m), c)| {
            let v = c[0][0].max(1e-300);
            w * (-(x - m[0]).powi(2) / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt()
        })
        .collect()
}

/// The separated modes of every parameter (see [`split_modes`]), each mode's moments from the
/// summary's own weights restricted to its samples.
fn modes_of(
    params: &[Parameter],
    unit: &[Vec<f64>],
    physical: &[Vec<f64>],
    scaled: &[Vec<f64>],
    w: &[f64],
    ess: f64,
) -> Vec<ParameterModes> {
    let moments = |vals: &dyn Fn(usize) -> f64, g: &[usize]| {
        let m: f64 = g.iter().map(|&i| w[i]).sum();
        let mean = g.iter().map(|&i| w[i] * vals(i)).sum::<f64>() / m;
        let var = g
            .iter()
            .map(|&i| w[i] * (vals(i) - mean).powi(2))
            .sum::<f64>()
            / m;
        (m, mean, var.max(0.0).sqrt())
    };
    (0..params.len())
        .filter_map(|j| {
            let u: Vec<f64> = unit.iter().map(|x| x[j]).collect();
            let groups = split_modes(&u, w, ess)?;
            let modes = groups
                .iter()
                .map(|g| {
                    let (mass, mean, std) = moments(&|i| physical[i][j], g);
                    let (_, scaled_mean, scaled_std) = moments(&|i| scaled[i][j], g);
                    Mode {
                        mass,
                        mean,
                        std,
                        scaled_mean,
                        scaled_std,
                    }
                })
                .collect();
            Some(ParameterModes {
                name: params[j].name.clone(),
                modes,
            })
        })
        .collect()
}

/// Summarises weighted samples given in unit-cube coordinates.
pub(crate) fn summarise(
    params: &[Parameter],
    unit: &[Vec<f64>],
    w: &[f64],
    inputs: &SummaryInputs,
) -> PosteriorSummary {
    let most_probable_index = inputs.most_probable_index;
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
    let ess = crate::weights::effective_sample_size(w);
    PosteriorSummary {
        names: params.iter().map(|p| p.name.clone()).collect(),
        weights: w.to_vec(),
        ess,
        sigma: inputs.sigma,
        modes: modes_of(params, unit, &physical, &scaled, w, ess),
        std: (0..d).map(|j| covariance[j][j].max(0.0).sqrt()).collect(),
        mean,
        covariance,
        credible_intervals,
        most_probable: physical[most_probable_index].clone(),
        most_probable_index,
        most_probable_rel_rmse: (inputs.most_probable_misfit / inputs.n_observed as f64).sqrt(),
        scaled_mean,
        scaled_std: (0..d).map(|j| scaled_cov[j][j].max(0.0).sqrt()).collect(),
        normalised_covariance: det.powf(1.0 / d as f64),
        min_ess: inputs.min_ess,
        low_ess: ess < inputs.min_ess,
        log_evidence: inputs.log_evidence.map(|e| e.0),
        log_evidence_se: inputs.log_evidence.map(|e| e.1),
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
    fn quantiles_invert_the_weighted_cdf() {
        // Four equal weights on 1..4: the CDF reaches 0.5 at 2, 0.01 at 1, 0.99 at 4.
        let v = [4.0, 1.0, 3.0, 2.0];
        let w = [0.25; 4];
        assert_eq!(weighted_quantile(&v, &w, 0.5), 2.0);
        assert_eq!(weighted_quantile(&v, &w, 0.01), 1.0);
        assert_eq!(weighted_quantile(&v, &w, 0.99), 4.0);
        // Zero-weight samples are ignored.
        assert_eq!(weighted_quantile(&[1.0, 100.0], &[1.0, 0.0], 0.9), 1.0);
        // A sample holding 98 % of the mass holds both ends of the 95 % interval, as its
        // near-zero standard deviation says.
        let (v, w) = ([0.036, 0.1, 0.327], [0.01, 0.98, 0.01]);
        assert_eq!(weighted_quantile(&v, &w, 0.025), 0.1);
        assert_eq!(weighted_quantile(&v, &w, 0.975), 0.1);
    }

    fn inputs() -> SummaryInputs {
        SummaryInputs {
            sigma: 1e-4,
            most_probable_index: 0,
            most_probable_misfit: 0.0,
            n_observed: 1,
            min_ess: 2.0,
            log_evidence: None,
        }
    }

    #[test]
    fn two_separated_clusters_are_reported_as_modes_with_their_masses() {
        // 30 samples at 0.2 ± 0.01 carrying 0.3 of the mass, 70 at 0.8 ± 0.01 carrying 0.7:
        // two modes, masses 0.3 / 0.7, means 0.2 / 0.8 (to rounding of the symmetric offsets).
        let p = [Parameter::linear("a", 0.0, 1.0)];
        let mut unit = vec![];
        let mut w = vec![];
        for i in 0..30 {
            unit.push(vec![0.2 + 0.01 * ((i % 3) as f64 - 1.0)]);
            w.push(0.3 / 30.0);
        }
        for i in 0..70 {
            unit.push(vec![0.8 + 0.01 * ((i % 5) as f64 - 2.0) / 2.0]);
            w.push(0.7 / 70.0);
        }
        let s = summarise(&p, &unit, &w, &inputs());
        assert_eq!(s.modes.len(), 1, "{:?}", s.modes);
        let m = &s.modes[0].modes;
        assert!((m[0].mass - 0.3).abs() < 1e-12 && (m[1].mass - 0.7).abs() < 1e-12);
        assert!((m[0].mean - 0.2).abs() < 1e-12 && (m[1].mean - 0.8).abs() < 1e-12);
        // One broad cluster (evenly spread samples, the prior) has no modes.
        let unit: Vec<Vec<f64>> = (0..100).map(|i| vec![(i as f64 + 0.5) / 100.0]).collect();
        let s = summarise(&p, &unit, &[0.01; 100], &inputs());
        assert!(s.modes.is_empty(), "{:?}", s.modes);
    }

    #[test]
    fn summary_reports_log_parameters_in_both_spaces() {
        // rk_c on [1e-3, 1] (log): unit 1/3 and 2/3 are 1e-2 and 1e-1, equally weighted.
        let p = [Parameter::log("rk_c", 1e-3, 1.0)];
        let s = summarise(
            &p,
            &[vec![1.0 / 3.0], vec![2.0 / 3.0]],
            &[0.5, 0.5],
            &inputs(),
        );
        assert!((s.mean[0] - 0.055).abs() < 1e-12);
        assert!((s.scaled_mean[0] + 1.5).abs() < 1e-12 && (s.scaled_std[0] - 0.5).abs() < 1e-12);
        assert!((s.ess - 2.0).abs() < 1e-12 && !s.low_ess);
        // Unit-cube variance (1/6)² = 1/36 is the 1-D normalised covariance.
        assert!((s.normalised_covariance - 1.0 / 36.0).abs() < 1e-12);
    }
}
