//! The noise model, the same for every model compared: relative Gaussian noise on each
//! observed point, from the measurement and from the simulator's seed-to-seed scatter.
//!
//! The scatter is either independent at every point, or carries a *common mode*: one
//! relative amplitude shared by every point of a run (a DEM packing that rebounds a
//! little more or less as a whole), on top of an independent rest. The relative residuals
//! `r` of a run then have the covariance `Σ = s² I + c² 1 1ᵀ`, `s² = observation² +
//! simulator² − c²`, `c` the common mode's relative std: a deviation along the whole
//! curve costs little, one in its shape costs at `s`. [`LowRank`] holds the algebra
//! (Sherman–Morrison); with `c = 0` it is the independent model.

use serde::{Deserialize, Serialize};
use smectite_calib::{SimCurve, Target, relative_residuals, scored_residuals};

use crate::simulator::Run;
use crate::{DiscoverError, Point, Simulator, Variant};

/// Relative standard deviations (noise std at point i = `std × |y_obs_i|`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// Measurement noise of the data.
    pub observation: f64,
    /// The simulator's seed-to-seed scatter at fixed parameters (its RMS over the points).
    pub simulator: f64,
    /// The part of `simulator` common to every point of a run, as a relative std (one
    /// amplitude per run); 0, the default, takes the scatter as independent at each point.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub common: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl NoiseModel {
    /// Independent noise at every point.
    pub fn independent(observation: f64, simulator: f64) -> Self {
        Self {
            observation,
            simulator,
            common: 0.0,
        }
    }

    /// Checks all are finite, non-negative, not both zero, and the common mode no larger
    /// than the scatter it is part of.
    pub fn validate(&self) -> Result<(), DiscoverError> {
        for (field, v) in [
            ("noise.observation", self.observation),
            ("noise.simulator", self.simulator),
            ("noise.common", self.common),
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
        if self.common > self.simulator {
            return Err(DiscoverError::field(
                "noise.common",
                format!(
                    "{}; expected at most the simulator scatter {} it is part of",
                    self.common, self.simulator
                ),
            ));
        }
        Ok(())
    }

    /// The relative std of one simulated curve against the data at one point: both
    /// sources in quadrature.
    pub fn total(&self) -> f64 {
        self.observation.hypot(self.simulator)
    }

    /// The share of the simulator's variance the common mode takes.
    pub fn common_share(&self) -> f64 {
        if self.simulator > 0.0 {
            (self.common / self.simulator).powi(2)
        } else {
            0.0
        }
    }

    /// `Σ` of the relative residuals at `m` points.
    pub fn covariance(&self, m: usize) -> LowRank {
        let total2 = self.observation.powi(2) + self.simulator.powi(2);
        LowRank {
            diag: vec![total2 - self.common.powi(2); m],
            u: vec![1.0; m],
            lambda: self.common.powi(2),
        }
    }

    /// Relative residuals whitened by `Σ^{-1/2}` ([`LowRank::whiten`]): independent
    /// standard normals under the model.
    pub fn whiten(&self, r: &[f64]) -> Vec<f64> {
        self.covariance(r.len()).whiten(r)
    }

    /// Gaussian log-likelihood of one run, `None` for a failed run.
    pub fn log_likelihood(&self, target: &Target, sim: &SimCurve) -> Option<f64> {
        let r = relative_residuals(target, sim)?;
        let m = r.len() as f64;
        let sigma = self.covariance(r.len());
        let log_scale: f64 = target.y.iter().map(|y| y.abs().ln()).sum();
        Some(
            -0.5 * sigma.quadratic(&r)
                - 0.5 * sigma.log_det()
                - log_scale
                - 0.5 * m * (2.0 * std::f64::consts::PI).ln(),
        )
    }
}

/// A covariance `diag(d) + λ u uᵀ`: a diagonal plus one rank-one term.
#[derive(Debug, Clone, PartialEq)]
pub struct LowRank {
    /// The diagonal `d` (positive).
    pub diag: Vec<f64>,
    /// The direction `u`.
    pub u: Vec<f64>,
    /// Its variance `λ ≥ 0`.
    pub lambda: f64,
}

impl LowRank {
    /// `uᵀ D⁻¹ u`.
    fn u_norm2(&self) -> f64 {
        self.u.iter().zip(&self.diag).map(|(u, d)| u * u / d).sum()
    }

    /// `rᵀ Σ⁻¹ r = rᵀ D⁻¹ r − λ (uᵀ D⁻¹ r)² / (1 + λ uᵀ D⁻¹ u)` (Sherman–Morrison).
    pub fn quadratic(&self, r: &[f64]) -> f64 {
        let plain: f64 = r.iter().zip(&self.diag).map(|(r, d)| r * r / d).sum();
        if self.lambda == 0.0 {
            return plain;
        }
        let ur: f64 = r
            .iter()
            .zip(&self.u)
            .zip(&self.diag)
            .map(|((r, u), d)| r * u / d)
            .sum();
        plain - self.lambda * ur * ur / (1.0 + self.lambda * self.u_norm2())
    }

    /// `ln det Σ = Σ ln d_i + ln(1 + λ uᵀ D⁻¹ u)` (the matrix determinant lemma).
    pub fn log_det(&self) -> f64 {
        self.diag.iter().map(|d| d.ln()).sum::<f64>() + (self.lambda * self.u_norm2()).ln_1p()
    }

    /// `W r` with `W = (I − c ũ ũᵀ) D^{-1/2}`, `ũ = D^{-1/2} u`, `c = (1 − 1/√(1 + λ|ũ|²)) /
    /// |ũ|²`: `W Σ Wᵀ = I`, so `|W r|² = rᵀ Σ⁻¹ r` (with `D ∝ I`, as in the noise model,
    /// `W` is the symmetric `Σ^{-1/2}`).
    pub fn whiten(&self, r: &[f64]) -> Vec<f64> {
        let scaled: Vec<f64> = r
            .iter()
            .zip(&self.diag)
            .map(|(r, d)| r / d.sqrt())
            .collect();
        let k = self.u_norm2();
        if self.lambda == 0.0 || k == 0.0 {
            return scaled;
        }
        let ut: Vec<f64> = self
            .u
            .iter()
            .zip(&self.diag)
            .map(|(u, d)| u / d.sqrt())
            .collect();
        let c = (1.0 - 1.0 / (1.0 + self.lambda * k).sqrt()) / k;
        let proj: f64 = ut.iter().zip(&scaled).map(|(u, w)| u * w).sum();
        scaled
            .iter()
            .zip(&ut)
            .map(|(w, u)| w - c * proj * u)
            .collect()
    }
}

/// The target and runs as `smectite_calib` scores them under a common mode: each run's
/// curve replaced by one whose residuals against [`Whitened::target`] are the run's
/// whitened residuals at σ = 1; the target's point scales carry `scale_i · det(Σ)^{1/2m}`,
/// so the filter's normalising constant, and its ln Z, are those of the true likelihood.
#[derive(Debug, Clone)]
pub struct Whitened<'a> {
    original: &'a Target,
    noise: NoiseModel,
    /// The target the filter sees.
    pub target: Target,
}

impl<'a> Whitened<'a> {
    /// The whitened view of `original` under `noise`.
    pub fn new(original: &'a Target, noise: NoiseModel) -> Self {
        let m = original.y.len();
        let root = (noise.covariance(m).log_det() / (2.0 * m as f64)).exp();
        let target = Target {
            x: original.x.clone(),
            y: original.y.clone(),
            y_err: Some((0..m).map(|i| original.scale(i) * root).collect()),
        };
        Self {
            original,
            noise,
            target,
        }
    }

    /// A run's curve as the filter sees it, `None` for a failed run. A run that reaches
    /// none of the target's points is passed on as it is, so that the filter still sees
    /// it reach none and scores it as it scores such runs (never better than the worst
    /// that reaches some).
    pub fn curve(&self, sim: &SimCurve) -> Option<SimCurve> {
        let (r, covered) = scored_residuals(self.original, sim)?;
        if covered == 0 {
            return Some(sim.clone());
        }
        let w = self.noise.whiten(&r);
        let e = self.target.y_err.as_ref()?;
        Some(SimCurve {
            x: self.original.x.clone(),
            y: (0..w.len())
                .map(|i| self.original.y[i] + w[i] * e[i])
                .collect(),
        })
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

/// The simulator's seed-to-seed scatter measured by replicate runs at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scatter {
    /// The RMS over the points of the relative std across runs.
    pub total: f64,
    /// The relative std of the runs' common amplitude (their mean relative deviation over
    /// the points, less what independent scatter puts into a mean of `m` points), at
    /// most `total`.
    pub common: f64,
}

/// The simulator's seed-to-seed scatter as the noise model takes it: runs at one point
/// with each of `seeds`, read at the target's abscissae. With `d_ki` run k's relative
/// deviation from the runs' mean at point i and `a_k` its mean over the `m` points, the
/// total variance `mean_i var_k d_ki` splits exactly into `var_k a_k` and the within-run
/// rest, whose per-point variance `σ_e² = Σ (d_ki − a_k)² / ((n − 1)(m − 1))` puts
/// `σ_e² / m` into `var_k a_k`; the common mode is what is left, `var_k a_k − σ_e² / m`.
/// `None` with fewer than 2 successful runs.
pub fn simulator_scatter(
    sim: &dyn Simulator,
    variant: Variant<'_>,
    point: Point<'_>,
    target: &Target,
    seeds: impl IntoIterator<Item = u64>,
) -> Option<Scatter> {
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
    scatter_of(&runs)
}

/// [`simulator_scatter`] of curves already read at the target's points.
pub fn scatter_of(runs: &[Vec<f64>]) -> Option<Scatter> {
    let n = runs.len() as f64;
    if runs.len() < 2 {
        return None;
    }
    let m = runs[0].len();
    let mean: Vec<f64> = (0..m)
        .map(|i| runs.iter().map(|r| r[i]).sum::<f64>() / n)
        .collect();
    let rel2: f64 = (0..m)
        .map(|i| {
            let var = runs.iter().map(|r| (r[i] - mean[i]).powi(2)).sum::<f64>() / (n - 1.0);
            var / (mean[i] * mean[i])
        })
        .sum();
    let total2 = rel2 / m as f64;
    let (mut amp2, mut within) = (0.0, 0.0);
    for r in runs {
        let d: Vec<f64> = (0..m).map(|i| (r[i] - mean[i]) / mean[i]).collect();
        let a = d.iter().sum::<f64>() / m as f64;
        amp2 += a * a;
        within += d.iter().map(|v| (v - a).powi(2)).sum::<f64>();
    }
    let var_a = amp2 / (n - 1.0);
    let common2 = if m > 1 {
        let sigma_e2 = within / ((n - 1.0) * (m - 1) as f64);
        (var_a - sigma_e2 / m as f64).clamp(0.0, total2)
    } else {
        0.0
    };
    Some(Scatter {
        total: total2.sqrt(),
        common: common2.sqrt(),
    })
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
        let n = NoiseModel::independent(0.03, 0.04);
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
        let n = NoiseModel::independent(-1.0, 0.0);
        assert!(
            n.validate()
                .unwrap_err()
                .to_string()
                .contains("noise.observation")
        );
        let n = NoiseModel::independent(0.0, 0.0);
        assert!(n.validate().is_err());
        let n = NoiseModel {
            common: 0.05,
            ..NoiseModel::independent(0.01, 0.04)
        };
        assert!(
            n.validate()
                .unwrap_err()
                .to_string()
                .contains("noise.common")
        );
    }

    /// A diagonal-plus-rank-one covariance with unequal entries, as a dense matrix.
    fn dense_case() -> (LowRank, nalgebra::DMatrix<f64>, Vec<f64>) {
        let sigma = LowRank {
            diag: vec![0.4, 1.3, 0.7, 2.1, 0.9],
            u: vec![1.0, -0.5, 2.0, 0.3, 1.1],
            lambda: 0.8,
        };
        let m = sigma.diag.len();
        let u = nalgebra::DVector::from_column_slice(&sigma.u);
        let dense =
            nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&sigma.diag))
                + &u * u.transpose() * sigma.lambda;
        let r = (0..m).map(|i| (i as f64 * 1.7).sin() + 0.2).collect();
        (sigma, dense, r)
    }

    /// Sherman–Morrison and the determinant lemma against a dense inverse and
    /// determinant; 1e-12 relative is rounding on numbers of order 1.
    #[test]
    fn low_rank_algebra_matches_the_dense_matrix() {
        let (sigma, dense, r) = dense_case();
        let rv = nalgebra::DVector::from_column_slice(&r);
        let inv = dense.clone().try_inverse().unwrap();
        let quad = (rv.transpose() * &inv * &rv)[(0, 0)];
        assert!((sigma.quadratic(&r) - quad).abs() < 1e-12 * quad, "{quad}");
        let log_det = dense.determinant().ln();
        assert!((sigma.log_det() - log_det).abs() < 1e-12, "{log_det}");
        // The whitening matrix W (its columns the whitened unit vectors): W Σ Wᵀ = I.
        let m = r.len();
        let w = nalgebra::DMatrix::from_fn(m, m, |i, j| {
            let e: Vec<f64> = (0..m).map(|k| f64::from(u8::from(k == j))).collect();
            sigma.whiten(&e)[i]
        });
        let id = &w * &dense * w.transpose();
        assert!((id - nalgebra::DMatrix::identity(m, m)).abs().max() < 1e-12);
        let wr: f64 = sigma.whiten(&r).iter().map(|v| v * v).sum();
        assert!((wr - quad).abs() < 1e-12 * quad);
    }

    /// With the common mode the likelihood is the dense Gaussian's; a shift of the whole
    /// curve by a costs `m a² / (s² + m c²)` in `rᵀ Σ⁻¹ r`, one in its shape (orthogonal to
    /// the whole curve) `|r|² / s²`, s² the independent part.
    #[test]
    fn common_mode_likelihood_is_the_dense_gaussian_and_spares_the_amplitude() {
        let t = Target {
            x: vec![1.0, 2.0, 4.0, 8.0],
            y: vec![1.0, 0.8, 0.5, 0.2],
            y_err: None,
        };
        let n = NoiseModel {
            common: 0.03,
            ..NoiseModel::independent(0.01, 0.035)
        };
        n.validate().unwrap();
        let rel = [0.02, -0.01, 0.03, 0.0];
        let sim = SimCurve {
            x: t.x.clone(),
            y: t.y.iter().zip(rel).map(|(y, r)| y * (1.0 + r)).collect(),
        };
        // Dense: absolute residuals with covariance Y Σ Y.
        let m = t.y.len();
        let s2 = 0.01f64.powi(2) + 0.035f64.powi(2) - 0.03f64.powi(2);
        let cov = nalgebra::DMatrix::from_fn(m, m, |i, j| {
            t.y[i] * t.y[j] * (0.03f64.powi(2) + if i == j { s2 } else { 0.0 })
        });
        let d = nalgebra::DVector::from_fn(m, |i, _| sim.y[i] - t.y[i]);
        let dense = -0.5 * (d.transpose() * cov.clone().try_inverse().unwrap() * &d)[(0, 0)]
            - 0.5 * cov.determinant().ln()
            - 0.5 * m as f64 * (2.0 * std::f64::consts::PI).ln();
        let ll = n.log_likelihood(&t, &sim).unwrap();
        assert!((ll - dense).abs() < 1e-9, "{ll} {dense}");
        // The filter's view: its residuals are the whitened ones, its scales carry the
        // log-determinant.
        let w = Whitened::new(&t, n);
        let seen = relative_residuals(&w.target, &w.curve(&sim).unwrap()).unwrap();
        let white = n.whiten(&relative_residuals(&t, &sim).unwrap());
        assert!(seen.iter().zip(&white).all(|(a, b)| (a - b).abs() < 1e-12));
        // A run short of every point stays short of every point.
        let short = SimCurve {
            x: vec![10.0, 20.0],
            y: vec![0.1, 0.1],
        };
        assert_eq!(w.curve(&short), Some(short.clone()));
        let log_scale: f64 = w
            .target
            .y_err
            .as_ref()
            .unwrap()
            .iter()
            .map(|e| e.ln())
            .sum();
        let expected: f64 =
            t.y.iter().map(|y| y.abs().ln()).sum::<f64>() + 0.5 * n.covariance(m).log_det();
        assert!((log_scale - expected).abs() < 1e-12);
        let curve = |r: [f64; 4]| SimCurve {
            x: t.x.clone(),
            y: t.y.iter().zip(r).map(|(y, r)| y * (1.0 + r)).collect(),
        };
        let zero = n.log_likelihood(&t, &curve([0.0; 4])).unwrap();
        let cost = |r: [f64; 4]| 2.0 * (zero - n.log_likelihood(&t, &curve(r)).unwrap());
        let whole = 4.0 * 0.03f64.powi(2) / (s2 + 4.0 * 0.03f64.powi(2));
        assert!((cost([0.03; 4]) - whole).abs() < 1e-9, "{whole}");
        let shape = 4.0 * 0.03f64.powi(2) / s2;
        assert!(
            (cost([0.03, -0.03, 0.03, -0.03]) - shape).abs() < 1e-9,
            "{shape}"
        );
    }

    /// Runs that differ by one amplitude only give a common mode equal to the total;
    /// deviations that average to zero over the points give none.
    #[test]
    fn scatter_splits_into_its_common_mode_and_the_rest() {
        let base = [1.0, 0.7, 0.4, 0.2];
        let amp = [0.03, -0.02, 0.01, -0.04, 0.02];
        let runs: Vec<Vec<f64>> = amp
            .iter()
            .map(|a| base.iter().map(|y| y * (1.0 + a)).collect())
            .collect();
        let s = scatter_of(&runs).unwrap();
        assert!(
            (s.common - s.total).abs() < 1e-9 * s.total && s.total > 0.01,
            "{s:?}"
        );
        let runs: Vec<Vec<f64>> = amp
            .iter()
            .map(|a| {
                let d = [*a, -*a, *a, -*a];
                base.iter().zip(d).map(|(y, d)| y * (1.0 + d)).collect()
            })
            .collect();
        let s = scatter_of(&runs).unwrap();
        assert!(s.common < 1e-3 * s.total && s.total > 0.01, "{s:?}");
        assert!(scatter_of(&runs[..1]).is_none());
    }
}
