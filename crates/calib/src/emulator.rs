//! A quadratic emulator of the residual vector, fitted to the runs so far, and a sampler of
//! the posterior it implies. The emulator only guides where the next batch is drawn: the
//! posterior itself stays the importance-weighted one over real runs, so an emulator that is
//! wrong costs efficiency, never correctness.
//!
//! Each relative residual `r_k(u)` is regressed on a full quadratic in the unit-cube
//! coordinates (1, u_j, u_j u_l: `(d + 1)(d + 2)/2` terms), by weighted least squares with
//! weights that favour the runs near the posterior. The emulated misfit `Σ_k r_k(u)²` is then
//! quartic, so a curved ridge or mirror modes are representable. Its posterior on the cube
//! is sampled by sequential Monte Carlo from the prior: adaptive tempering (each exponent
//! keeps half the particles effective), systematic resampling and random-walk Metropolis
//! moves, so separated modes keep the masses the tempering gives them.

use nalgebra::DMatrix;
use rand::RngExt;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

use crate::mixture::{in_cube, mean_cov};
use crate::qmc::scrambled_halton;
use crate::samples::Sample;
use crate::weights::{Weighed, effective_sample_size, sigma_for_ess, weights};

/// Metropolis moves per tempering step (and after the last one).
const MOVES: usize = 5;
/// Tempering steps at most (each halves the effective particles; 60 reach any posterior
/// the emulator can express).
const MAX_STEPS: usize = 60;

/// Residuals as quadratics in the unit-cube coordinates.
pub(crate) struct Emulator {
    d: usize,
    /// (terms × residuals) coefficients.
    coef: DMatrix<f64>,
    /// The fit's own error: the weighted mean over runs and points of the squared
    /// difference between a run's residual and its emulation (0 for an exact quadratic).
    error_variance: f64,
}

/// Number of terms of a full quadratic in `d` variables.
pub(crate) fn n_terms(d: usize) -> usize {
    (d + 1) * (d + 2) / 2
}

/// The quadratic basis at `u`, centred on the middle of the cube (better conditioned).
fn basis(u: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.push(1.0);
    out.extend(u.iter().map(|v| v - 0.5));
    for j in 0..u.len() {
        for l in j..u.len() {
            out.push((u[j] - 0.5) * (u[l] - 0.5));
        }
    }
}

impl Emulator {
    /// The fit to every run with residuals, each weighed by its likelihood (`misfits[i]`,
    /// `None` = failed) tempered to the σ (≥ `sigma`) at which `ess` runs carry the weight
    /// (all of them if there are fewer): local to the posterior, yet enough for the fit.
    pub(crate) fn fit_local(
        samples: &[Sample],
        misfits: &[Option<f64>],
        sigma: f64,
        ess: f64,
    ) -> Option<Self> {
        let (pts, res, plain): (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Weighed>) = samples
            .iter()
            .zip(misfits)
            .filter_map(|(s, m)| Some((s.unit.clone(), s.residuals.clone()?, (*m)?)))
            .fold(
                (vec![], vec![], vec![]),
                |(mut p, mut r, mut w), (u, res, m)| {
                    p.push(u);
                    r.push(res);
                    w.push(Weighed {
                        misfit: Some(m),
                        log_correction: 0.0,
                    });
                    (p, r, w)
                },
            );
        let target = ess.min(plain.len() as f64);
        let sigma_fit = sigma.max(sigma_for_ess(&plain, target)?);
        Self::fit(&pts, &res, &weights(&plain, sigma_fit))
    }

    /// Weighted least-squares fit of `residuals[i]` at `points[i]` (unit cube). `None` with
    /// fewer distinct weighted points than terms, or if the solve fails.
    fn fit(points: &[Vec<f64>], residuals: &[Vec<f64>], w: &[f64]) -> Option<Self> {
        let d = points.first()?.len();
        let p = n_terms(d);
        let used: Vec<usize> = (0..points.len()).filter(|&i| w[i] > 0.0).collect();
        if used.len() < p {
            return None;
        }
        let m = residuals[used[0]].len();
        let mut b = Vec::with_capacity(p);
        let mut x = DMatrix::zeros(used.len(), p);
        let mut y = DMatrix::zeros(used.len(), m);
        for (row, &i) in used.iter().enumerate() {
            let sw = w[i].sqrt();
            basis(&points[i], &mut b);
            for (c, v) in b.iter().enumerate() {
                x[(row, c)] = sw * v;
            }
            for (k, r) in residuals[i].iter().enumerate() {
                y[(row, k)] = sw * r;
            }
        }
        // Singular values below 1e-10 of the largest are dropped (a design that cannot
        // separate some terms fits the others).
        let tol = 1e-10 * x.norm();
        let coef = x.clone().svd(true, true).solve(&y, tol).ok()?;
        if !coef.iter().all(|v| v.is_finite()) {
            return None;
        }
        // Rows are already scaled by √w: the squared misfit of the fit is Σ w_i |r_i − r̃_i|².
        let w_sum: f64 = used.iter().map(|&i| w[i]).sum();
        let error_variance = (&x * &coef - &y).norm_squared() / (w_sum * m as f64);
        Some(Self {
            d,
            coef,
            error_variance,
        })
    }

    /// The fit's own error per point (see the field), in the units of σ.
    pub(crate) fn error_variance(&self) -> f64 {
        self.error_variance
    }

    /// The emulated residuals at `u`.
    pub(crate) fn residuals(&self, u: &[f64], scratch: &mut Vec<f64>) -> Vec<f64> {
        basis(u, scratch);
        (0..self.coef.ncols())
            .map(|k| {
                scratch
                    .iter()
                    .enumerate()
                    .map(|(c, b)| b * self.coef[(c, k)])
                    .sum()
            })
            .collect()
    }

    /// The emulated misfit `Σ_k r_k(u)²`.
    pub(crate) fn misfit(&self, u: &[f64], scratch: &mut Vec<f64>) -> f64 {
        self.residuals(u, scratch).iter().map(|r| r * r).sum()
    }

    /// `n` equally weighted draws (unit cube) from the emulated posterior
    /// `∝ exp(−S̃(u)/(2σ))` on the cube, by tempered SMC from the uniform prior.
    pub(crate) fn sample_posterior(&self, sigma: f64, n: usize, rng: &mut Pcg64) -> Vec<Vec<f64>> {
        let mut scratch = Vec::new();
        let mut ll = |u: &[f64]| -0.5 * self.misfit(u, &mut scratch) / sigma;
        let mut x = scrambled_halton(n, self.d, rng);
        let mut l: Vec<f64> = x.iter().map(|u| ll(u)).collect();
        let mut beta = 0.0;
        let mut scale = 2.38 / (self.d as f64).sqrt();
        for _ in 0..MAX_STEPS {
            let next = next_exponent(&l, beta, 0.5 * n as f64);
            let w = normalised(&l, next - beta);
            beta = next;
            let idx = systematic_resample(&w, rng);
            x = idx.iter().map(|&i| x[i].clone()).collect();
            l = idx.iter().map(|&i| l[i]).collect();
            scale = self.rwm_moves(&mut x, &mut l, beta, scale, &mut ll, rng);
            if beta >= 1.0 {
                break;
            }
        }
        x
    }

    /// `MOVES` random-walk Metropolis steps of every particle at exponent `beta`, proposals
    /// `N(0, scale² Cov)` of the particle cloud, rejected outside the cube; the scale adapts to
    /// keep the acceptance near 0.3. Returns the adapted scale.
    fn rwm_moves(
        &self,
        x: &mut [Vec<f64>],
        l: &mut [f64],
        beta: f64,
        mut scale: f64,
        ll: &mut impl FnMut(&[f64]) -> f64,
        rng: &mut Pcg64,
    ) -> f64 {
        let d = self.d;
        let n = x.len();
        let (_, cov) = mean_cov(x, &vec![1.0 / n as f64; n]);
        let c = DMatrix::from_fn(d, d, |a, b| cov[a][b] + if a == b { 1e-12 } else { 0.0 });
        let Some(chol) = c.cholesky() else {
            return scale;
        };
        let lo = chol.l();
        for _ in 0..MOVES {
            let mut accepted = 0usize;
            for (xi, li) in x.iter_mut().zip(l.iter_mut()) {
                let z = nalgebra::DVector::from_fn(d, |_, _| rng.sample::<f64, _>(StandardNormal));
                let step = &lo * z * scale;
                let y: Vec<f64> = (0..d).map(|j| xi[j] + step[j]).collect();
                if !in_cube(&y) {
                    continue;
                }
                let ly = ll(&y);
                let u: f64 = rng.random();
                if u.ln() < beta * (ly - *li) {
                    *xi = y;
                    *li = ly;
                    accepted += 1;
                }
            }
            let rate = accepted as f64 / n as f64;
            scale *= (1.0 + rate - 0.3).clamp(0.5, 1.5);
        }
        scale
    }
}

/// The exponent after `beta` at which the incremental weights `exp((β' − β) ℓ)` keep an
/// effective sample size of `target` (bisection; 1 if reaching 1 keeps it).
fn next_exponent(l: &[f64], beta: f64, target: f64) -> f64 {
    let ess = |b: f64| effective_sample_size(&normalised(l, b - beta));
    if ess(1.0) >= target {
        return 1.0;
    }
    let (mut a, mut b) = (beta, 1.0);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if ess(m) >= target { a = m } else { b = m }
    }
    a.max(beta + 1e-12)
}

/// Normalised weights `∝ exp(db · ℓ_i)`.
fn normalised(l: &[f64], db: f64) -> Vec<f64> {
    let top = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let r: Vec<f64> = l.iter().map(|v| (db * (v - top)).exp()).collect();
    let s: f64 = r.iter().sum();
    r.iter().map(|v| v / s).collect()
}

/// Systematic resampling: `n` indices, index i repeated ≈ n·w_i times.
fn systematic_resample(w: &[f64], rng: &mut Pcg64) -> Vec<usize> {
    let n = w.len();
    let u0: f64 = rng.random::<f64>() / n as f64;
    let mut out = Vec::with_capacity(n);
    let (mut acc, mut i) = (w[0], 0);
    for k in 0..n {
        let u = u0 + k as f64 / n as f64;
        while u > acc && i + 1 < n {
            i += 1;
            acc += w[i];
        }
        out.push(i);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quadratic_residual_is_fitted_exactly() {
        // r(u) = (u0 − 0.3)² − u1 + 0.2 is in the basis: the fit reproduces it anywhere.
        let mut rng = Pcg64::new(1, 2);
        let pts = scrambled_halton(30, 2, &mut rng);
        let res: Vec<Vec<f64>> = pts
            .iter()
            .map(|u| vec![(u[0] - 0.3).powi(2) - u[1] + 0.2])
            .collect();
        let em = Emulator::fit(&pts, &res, &[1.0 / 30.0; 30]).unwrap();
        let mut s = vec![];
        let u = [0.9, 0.1];
        let exact = ((0.9f64 - 0.3).powi(2) - 0.1 + 0.2).powi(2);
        assert!((em.misfit(&u, &mut s) - exact).abs() < 1e-12);
        assert!(em.error_variance() < 1e-24, "{}", em.error_variance());
        // r = 10 u0³ is not in the basis: the fit's error is what least squares leaves of it,
        // the same as a direct evaluation at the points (equal weights), and below the
        // variance of r itself (a quadratic explains most of a cubic on [0, 1]).
        let res: Vec<Vec<f64>> = pts.iter().map(|u| vec![10.0 * u[0].powi(3)]).collect();
        let em = Emulator::fit(&pts, &res, &[1.0 / 30.0; 30]).unwrap();
        let direct = pts
            .iter()
            .zip(&res)
            .map(|(u, r)| (em.residuals(u, &mut s)[0] - r[0]).powi(2))
            .sum::<f64>()
            / 30.0;
        let mean = res.iter().map(|r| r[0]).sum::<f64>() / 30.0;
        let var = res.iter().map(|r| (r[0] - mean).powi(2)).sum::<f64>() / 30.0;
        assert!(
            (em.error_variance() - direct).abs() < 1e-12 * direct,
            "{direct}"
        );
        assert!(direct > 0.0 && direct < 0.1 * var, "{direct} {var}");
    }

    #[test]
    fn the_sampler_recovers_two_mirror_modes_and_their_width() {
        // r(u) = ((u0 − 0.5)² − 0.04)/0.01: modes at u0 = 0.3 and 0.7 of equal mass; near each,
        // r ≈ ±0.4 (u0 − mode)/0.01, so at σ = 1 the mode's std is 0.01/0.4 = 0.025.
        // u1 is absent: uniform, std 1/√12.
        let mut rng = Pcg64::new(3, 4);
        let pts = scrambled_halton(40, 2, &mut rng);
        let res: Vec<Vec<f64>> = pts
            .iter()
            .map(|u| vec![((u[0] - 0.5).powi(2) - 0.04) / 0.01])
            .collect();
        let em = Emulator::fit(&pts, &res, &[1.0 / 40.0; 40]).unwrap();
        let draws = em.sample_posterior(1.0, 4000, &mut rng);
        let upper: Vec<&Vec<f64>> = draws.iter().filter(|u| u[0] > 0.5).collect();
        let frac = upper.len() as f64 / draws.len() as f64;
        // Equal masses; SMC resampling noise on 4000 particles is a few percent.
        assert!((frac - 0.5).abs() < 0.1, "{frac}");
        let m: f64 = upper.iter().map(|u| u[0]).sum::<f64>() / upper.len() as f64;
        let sd =
            (upper.iter().map(|u| (u[0] - m).powi(2)).sum::<f64>() / upper.len() as f64).sqrt();
        // The mode is slightly skewed (the quadratic's curvature); 20 % covers it and the noise.
        assert!(
            (m - 0.7).abs() < 0.01 && (sd / 0.025 - 1.0).abs() < 0.2,
            "{m} {sd}"
        );
        let m1: f64 = draws.iter().map(|u| u[1]).sum::<f64>() / draws.len() as f64;
        assert!((m1 - 0.5).abs() < 0.05, "{m1}");
    }
}
