//! Gaussian mixtures in the unit cube: weighted EM fitting with the component count chosen by
//! BIC, densities truncated to the cube, and sampling inside it.

use nalgebra::{DMatrix, DVector};
use rand::RngExt;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::settings::MixtureSpace;

/// Diagonal jitter added to every fitted covariance, in unit-cube units² (keeps a component
/// fitted to nearly collinear samples invertible; 1e-6 is sklearn's `reg_covar`).
const REG_COVAR: f64 = 1e-6;
/// EM stops when the weighted mean log-density improves by less than this.
const EM_TOL: f64 = 1e-9;
const EM_MAX_ITER: usize = 300;
/// Independent k-means++ starts per component count; the best likelihood wins.
const RESTARTS: usize = 4;
/// Draws used to estimate the mass a mixture puts inside the unit cube (relative error of
/// the estimate ≈ 1/sqrt(n) ≈ 0.4 %).
const MASS_DRAWS: usize = 65_536;

/// A Gaussian mixture with full covariances, serialisable as plain vectors. Components may
/// share a covariance (the kernels of a kernel density estimate share their fitted
/// component's), which is then stored and factorised once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "Stored")]
pub struct GaussianMixture {
    /// Component weights (sum 1).
    pub weights: Vec<f64>,
    /// Component means.
    pub means: Vec<Vec<f64>>,
    /// The distinct covariances, row-major.
    pub covariances: Vec<Vec<Vec<f64>>>,
    /// Per component, the index of its covariance in `covariances`.
    pub covariance_of: Vec<usize>,
}

/// A mixture as stored: one stored before covariances were shared has no `covariance_of`
/// and one covariance per component.
#[derive(Deserialize)]
struct Stored {
    weights: Vec<f64>,
    means: Vec<Vec<f64>>,
    covariances: Vec<Vec<Vec<f64>>>,
    #[serde(default)]
    covariance_of: Vec<usize>,
}

impl From<Stored> for GaussianMixture {
    fn from(s: Stored) -> Self {
        let covariance_of = if s.covariance_of.is_empty() {
            (0..s.weights.len()).collect()
        } else {
            s.covariance_of
        };
        Self {
            weights: s.weights,
            means: s.means,
            covariances: s.covariances,
            covariance_of,
        }
    }
}

/// A mixture ready for density evaluation and sampling (Cholesky factors computed once per
/// distinct covariance). A density whitens the point once per distinct covariance `L Lᵀ`
/// (`L⁻¹x`) and compares it with each component's whitened mean `L⁻¹μ`: kernels that share a
/// covariance then cost a difference of vectors each, not a triangular solve.
pub struct Prepared {
    /// Per component, ln(weight) plus the Gaussian's normaliser.
    log_scales: Vec<f64>,
    means: Vec<DVector<f64>>,
    white_means: Vec<Vec<f64>>,
    chol: Vec<DMatrix<f64>>,
    /// `L⁻¹` of each distinct covariance, lower triangle, row by row.
    inv_chol: Vec<Vec<Vec<f64>>>,
    chol_of: Vec<usize>,
    cum_weights: Vec<f64>,
}

impl GaussianMixture {
    /// A mixture whose every component has its own covariance.
    pub fn new(weights: Vec<f64>, means: Vec<Vec<f64>>, covariances: Vec<Vec<Vec<f64>>>) -> Self {
        let covariance_of = (0..covariances.len()).collect();
        Self {
            weights,
            means,
            covariances,
            covariance_of,
        }
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.means[0].len()
    }

    /// Component `k`'s covariance.
    pub fn covariance(&self, k: usize) -> &[Vec<f64>] {
        &self.covariances[self.covariance_of[k]]
    }

    /// Adds a component with its own covariance (weights are the caller's to renormalise).
    pub fn push(&mut self, weight: f64, mean: Vec<f64>, covariance: Vec<Vec<f64>>) {
        self.weights.push(weight);
        self.means.push(mean);
        self.covariance_of.push(self.covariances.len());
        self.covariances.push(covariance);
    }

    /// Appends `other`'s components, their weights scaled by `scale`.
    pub fn extend(&mut self, other: Self, scale: f64) {
        let offset = self.covariances.len();
        self.weights.extend(other.weights.iter().map(|w| w * scale));
        self.means.extend(other.means);
        self.covariances.extend(other.covariances);
        self.covariance_of
            .extend(other.covariance_of.iter().map(|c| c + offset));
    }

    /// Factorises the covariances. `None` if one is not positive definite.
    pub fn prepare(&self) -> Option<Prepared> {
        let d = self.dim();
        let (mut chol, mut log_norm) = (vec![], vec![]);
        let mut inv_chol: Vec<Vec<Vec<f64>>> = vec![];
        for c in &self.covariances {
            let m = DMatrix::from_fn(d, d, |i, j| c[i][j]);
            let l = m.cholesky()?.unpack();
            let log_det: f64 = (0..d).map(|i| 2.0 * l[(i, i)].ln()).sum();
            log_norm.push(-0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + log_det));
            let inv = l.solve_lower_triangular(&DMatrix::identity(d, d))?;
            inv_chol.push(
                (0..d)
                    .map(|i| (0..=i).map(|j| inv[(i, j)]).collect())
                    .collect(),
            );
            chol.push(l);
        }
        if self.covariance_of.len() != self.weights.len()
            || self.covariance_of.iter().any(|&c| c >= chol.len())
        {
            return None;
        }
        let white_means = self
            .means
            .iter()
            .zip(&self.covariance_of)
            .map(|(m, &c)| whiten(&inv_chol[c], m))
            .collect();
        let mut acc = 0.0;
        let cum_weights = self
            .weights
            .iter()
            .map(|w| {
                acc += w;
                acc
            })
            .collect();
        Some(Prepared {
            log_scales: self
                .weights
                .iter()
                .zip(&self.covariance_of)
                .map(|(w, &c)| w.ln() + log_norm[c])
                .collect(),
            means: self
                .means
                .iter()
                .map(|m| DVector::from_column_slice(m))
                .collect(),
            white_means,
            chol,
            inv_chol,
            chol_of: self.covariance_of.clone(),
            cum_weights,
        })
    }

    /// Scales every covariance by `factor`.
    pub fn inflated(mut self, factor: f64) -> Self {
        for c in &mut self.covariances {
            c.iter_mut().flatten().for_each(|v| *v *= factor);
        }
        self
    }
}

impl Prepared {
    /// Log-density of each component (weight included) at `x`.
    fn component_log_densities(&self, x: &[f64]) -> Vec<f64> {
        let white: Vec<Vec<f64>> = self.inv_chol.iter().map(|l| whiten(l, x)).collect();
        self.white_means
            .iter()
            .zip(&self.chol_of)
            .zip(&self.log_scales)
            .map(|((m, &c), s)| {
                let q: f64 = white[c].iter().zip(m).map(|(a, b)| (a - b) * (a - b)).sum();
                s - 0.5 * q
            })
            .collect()
    }

    /// The component most responsible for `x` (the largest weighted density).
    pub fn nearest_component(&self, x: &[f64]) -> usize {
        let c = self.component_log_densities(x);
        (0..c.len())
            .max_by(|&a, &b| c[a].total_cmp(&c[b]))
            .unwrap_or(0)
    }

    /// Log-density of the (untruncated) mixture at `x`.
    pub fn log_density(&self, x: &[f64]) -> f64 {
        log_sum_exp(&self.component_log_densities(x))
    }

    /// One draw from the (untruncated) mixture.
    pub fn sample(&self, rng: &mut Pcg64) -> Vec<f64> {
        let u: f64 = rng.random();
        let k = self
            .cum_weights
            .iter()
            .position(|&c| u < c)
            .unwrap_or(self.means.len() - 1);
        let z = DVector::from_fn(self.means[k].len(), |_, _| {
            rng.sample::<f64, _>(StandardNormal)
        });
        (&self.means[k] + &self.chol[self.chol_of[k]] * z)
            .as_slice()
            .to_vec()
    }

    /// Monte Carlo estimate of the mass inside the box, in the coordinates of `space` (at
    /// least one draw's worth; 1 in the logit space, which holds nothing outside the box).
    pub fn mass_in_box(&self, space: MixtureSpace, rng: &mut Pcg64) -> f64 {
        if space == MixtureSpace::Logit {
            return 1.0;
        }
        let inside = (0..MASS_DRAWS)
            .filter(|_| space.contains(&self.sample(rng)))
            .count();
        inside.max(1) as f64 / MASS_DRAWS as f64
    }

    /// `n` draws from the mixture truncated to the box, in the coordinates of `space`
    /// (rejection); `None` if the box holds too little mass to find them in `1000 n` tries.
    pub fn sample_in_box(
        &self,
        n: usize,
        space: MixtureSpace,
        rng: &mut Pcg64,
    ) -> Option<Vec<Vec<f64>>> {
        let mut out = Vec::with_capacity(n);
        for _ in 0..1000 * n.max(1) {
            if out.len() == n {
                break;
            }
            let x = self.sample(rng);
            if space.contains(&x) {
                out.push(x);
            }
        }
        (out.len() == n).then_some(out)
    }
}

/// `L⁻¹x` for the lower triangle of `L⁻¹` given row by row.
fn whiten(inv_chol: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    inv_chol
        .iter()
        .map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum())
        .collect()
}

/// Whether a point lies in `[0, 1]^d`.
pub fn in_cube(x: &[f64]) -> bool {
    x.iter().all(|v| (0.0..=1.0).contains(v))
}

/// `ln Σ exp(v)` without overflow; `-inf` for an empty or all `-inf` input.
pub fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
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

/// Fits mixtures of 1..=`max_k` components to weighted points (weights sum to 1) and returns
/// the one with the lowest BIC, counting `n_eff` effective observations. With `use_bic`
/// false, fits exactly `max_k` components.
pub fn fit_selected(
    points: &[Vec<f64>],
    weights: &[f64],
    max_k: usize,
    use_bic: bool,
    n_eff: f64,
    rng: &mut Pcg64,
) -> Option<GaussianMixture> {
    let d = points.first()?.len() as f64;
    let ks: Vec<usize> = if use_bic {
        (1..=max_k).collect()
    } else {
        vec![max_k]
    };
    let mut best: Option<(f64, GaussianMixture)> = None;
    for k in ks {
        // A component needs more effective points than its mean and covariance have entries.
        if use_bic && k > 1 && n_eff < k as f64 * (d + 1.0) {
            break;
        }
        let Some((gm, ll)) = fit_em(points, weights, k, rng) else {
            continue;
        };
        let n_par = (k - 1) as f64 + k as f64 * (d + d * (d + 1.0) / 2.0);
        let bic = -2.0 * n_eff * ll + n_par * n_eff.max(1.0).ln();
        if best.as_ref().is_none_or(|(b, _)| bic < *b) {
            best = Some((bic, gm));
        }
    }
    best.map(|(_, gm)| gm)
}

/// Weighted EM for `k` components from `RESTARTS` k-means++ starts; returns the fit and its
/// weighted mean log-density `Σ w_i ln p(x_i)`.
pub fn fit_em(
    points: &[Vec<f64>],
    weights: &[f64],
    k: usize,
    rng: &mut Pcg64,
) -> Option<(GaussianMixture, f64)> {
    let mut best: Option<(GaussianMixture, f64)> = None;
    for _ in 0..RESTARTS {
        let resp = kmeans_pp_assignment(points, weights, k, rng);
        let Some(fit) = em_from(points, weights, resp) else {
            continue;
        };
        if best.as_ref().is_none_or(|b| fit.1 > b.1) {
            best = Some(fit);
        }
        if k == 1 {
            break; // one component has a closed form: restarts cannot differ
        }
    }
    best
}

/// EM iterations from initial responsibilities (`resp[i][k]`).
fn em_from(
    points: &[Vec<f64>],
    weights: &[f64],
    mut resp: Vec<Vec<f64>>,
) -> Option<(GaussianMixture, f64)> {
    let mut prev = f64::NEG_INFINITY;
    let mut gm = m_step(points, weights, &resp)?;
    for _ in 0..EM_MAX_ITER {
        let prep = gm.prepare()?;
        let mut ll = 0.0;
        for (i, x) in points.iter().enumerate() {
            let c = prep.component_log_densities(x);
            let total = log_sum_exp(&c);
            ll += weights[i] * total;
            resp[i] = c.iter().map(|v| (v - total).exp()).collect();
        }
        if ll - prev < EM_TOL * ll.abs().max(1.0) {
            return Some((gm, ll));
        }
        prev = ll;
        gm = m_step(points, weights, &resp)?;
    }
    let ll = gm.prepare().map(|p| {
        points
            .iter()
            .zip(weights)
            .map(|(x, w)| w * p.log_density(x))
            .sum()
    })?;
    Some((gm, ll))
}

/// Weighted maximum-likelihood components from responsibilities; components with no mass
/// are dropped.
fn m_step(points: &[Vec<f64>], weights: &[f64], resp: &[Vec<f64>]) -> Option<GaussianMixture> {
    let d = points[0].len();
    let k = resp[0].len();
    let mut gm = GaussianMixture::new(vec![], vec![], vec![]);
    for c in 0..k {
        let r: Vec<f64> = weights.iter().zip(resp).map(|(w, rc)| w * rc[c]).collect();
        let mass: f64 = r.iter().sum();
        if mass <= 1e-12 {
            continue;
        }
        let r: Vec<f64> = r.iter().map(|v| v / mass).collect();
        let (mean, mut cov) = mean_cov(points, &r);
        (0..d).for_each(|a| cov[a][a] += REG_COVAR);
        gm.push(mass, mean, cov);
    }
    let total: f64 = gm.weights.iter().sum();
    if gm.weights.is_empty() {
        return None;
    }
    gm.weights.iter_mut().for_each(|w| *w /= total);
    Some(gm)
}

/// Hard responsibilities from weighted k-means++ seeding (each point to its nearest seed).
fn kmeans_pp_assignment(
    points: &[Vec<f64>],
    weights: &[f64],
    k: usize,
    rng: &mut Pcg64,
) -> Vec<Vec<f64>> {
    let dist2 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let mut seeds: Vec<usize> = vec![draw_index(weights, rng)];
    while seeds.len() < k {
        let score: Vec<f64> = points
            .iter()
            .zip(weights)
            .map(|(x, w)| {
                w * seeds
                    .iter()
                    .map(|&s| dist2(x, &points[s]))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        if score.iter().sum::<f64>() <= 0.0 {
            break;
        }
        seeds.push(draw_index(&score, rng));
    }
    points
        .iter()
        .map(|x| {
            let near = (0..seeds.len())
                .min_by(|&a, &b| {
                    dist2(x, &points[seeds[a]]).total_cmp(&dist2(x, &points[seeds[b]]))
                })
                .unwrap_or(0);
            (0..seeds.len())
                .map(|c| if c == near { 1.0 } else { 0.0 })
                .collect()
        })
        .collect()
}

/// An index drawn with probability proportional to the (non-negative) scores.
fn draw_index(scores: &[f64], rng: &mut Pcg64) -> usize {
    let total: f64 = scores.iter().sum();
    let mut u = rng.random::<f64>() * total;
    for (i, s) in scores.iter().enumerate() {
        if u < *s {
            return i;
        }
        u -= s;
    }
    scores.iter().rposition(|s| *s > 0.0).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn gaussian_cloud(rng: &mut Pcg64, n: usize, mean: [f64; 2], sd: f64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| {
                mean.iter()
                    .map(|m| m + sd * rng.sample::<f64, _>(StandardNormal))
                    .collect()
            })
            .collect()
    }

    #[test]
    fn one_component_density_is_the_normal_pdf() {
        // N(0.5, 0.01) in 1-D at x = 0.6: exp(-0.5) / sqrt(2π · 0.01).
        let gm = GaussianMixture::new(vec![1.0], vec![vec![0.5]], vec![vec![vec![0.01]]]);
        let want = (-0.5f64).exp() / (2.0 * std::f64::consts::PI * 0.01).sqrt();
        assert!((gm.prepare().unwrap().log_density(&[0.6]).exp() - want).abs() < 1e-12);
    }

    #[test]
    fn recovers_a_known_two_component_sample() {
        // 300 + 100 points at (0.25, 0.25) and (0.75, 0.7), sd 0.05: BIC must pick 2 components,
        // weights within 0.05 of 0.75/0.25 (binomial sd ≈ 0.02) and means within 0.02 (≈ 4 standard errors).
        let mut rng = Pcg64::seed_from_u64(3);
        let mut pts = gaussian_cloud(&mut rng, 300, [0.25, 0.25], 0.05);
        pts.extend(gaussian_cloud(&mut rng, 100, [0.75, 0.7], 0.05));
        let w = vec![1.0 / 400.0; 400];
        let gm = fit_selected(&pts, &w, 4, true, 400.0, &mut rng).unwrap();
        assert_eq!(gm.weights.len(), 2);
        let big = if gm.weights[0] > gm.weights[1] { 0 } else { 1 };
        assert!((gm.weights[big] - 0.75).abs() < 0.05);
        assert!(
            (gm.means[big][0] - 0.25).abs() < 0.02 && (gm.means[1 - big][1] - 0.7).abs() < 0.02
        );
        // Each component's variance ≈ 0.0025 (sample-variance relative sd ≈ sqrt(2/100) = 14 %): within 40 %.
        assert!((gm.covariances[1 - big][0][0] / 0.0025 - 1.0).abs() < 0.4);
    }

    #[test]
    fn weights_act_like_repeated_points() {
        // Weight 3 on a point equals three copies of it: the single-component fits coincide.
        let mut rng = Pcg64::seed_from_u64(1);
        let pts = vec![vec![0.1], vec![0.4], vec![0.9]];
        let (a, _) = fit_em(&pts, &[0.6, 0.2, 0.2], 1, &mut rng).unwrap();
        let rep = vec![vec![0.1], vec![0.1], vec![0.1], vec![0.4], vec![0.9]];
        let (b, _) = fit_em(&rep, &[0.2; 5], 1, &mut rng).unwrap();
        assert!((a.means[0][0] - b.means[0][0]).abs() < 1e-12);
        assert!((a.covariances[0][0][0] - b.covariances[0][0][0]).abs() < 1e-12);
    }

    #[test]
    fn truncated_sampling_stays_in_the_cube_and_mass_is_right() {
        // N(0, 1) per axis in 2-D: the cube [0,1]² holds (Φ(1) − 1/2)² = 0.11651.
        let gm = GaussianMixture::new(
            vec![1.0],
            vec![vec![0.0, 0.0]],
            vec![vec![vec![1.0, 0.0], vec![0.0, 1.0]]],
        );
        let p = gm.prepare().unwrap();
        let mut rng = Pcg64::seed_from_u64(5);
        // MC sd = sqrt(0.1165 · 0.8835 / 65536) = 0.00125; 4 sd tolerance.
        assert!((p.mass_in_box(MixtureSpace::Scaled, &mut rng) - 0.11651).abs() < 0.005);
        let s = p
            .sample_in_box(200, MixtureSpace::Scaled, &mut rng)
            .unwrap();
        assert!(s.len() == 200 && s.iter().all(|x| in_cube(x)));
    }

    #[test]
    fn a_mixture_stored_without_shared_covariances_reads_as_one_covariance_each() {
        // The format before covariances were shared: two components, two covariances.
        let old = r#"{"weights":[0.5,0.5],"means":[[0.0],[1.0]],"covariances":[[[1.0]],[[4.0]]]}"#;
        let gm: GaussianMixture = serde_json::from_str(old).unwrap();
        assert_eq!(gm.covariance_of, vec![0, 1]);
        assert_eq!((gm.covariance(0)[0][0], gm.covariance(1)[0][0]), (1.0, 4.0));
        // And a shared one round-trips with its index.
        let mut shared = gm.clone();
        shared.covariance_of = vec![1, 1];
        let back: GaussianMixture =
            serde_json::from_str(&serde_json::to_string(&shared).unwrap()).unwrap();
        assert_eq!(back, shared);
    }

    #[test]
    fn log_sum_exp_handles_extremes() {
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(log_sum_exp(&[f64::NEG_INFINITY]), f64::NEG_INFINITY);
    }
}
