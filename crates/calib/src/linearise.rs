//! A Gauss–Newton (Laplace) approximation of the posterior from the curves already run: a
//! weighted linear regression of the residual vectors on the parameters gives the Jacobian,
//! and the linearised least-squares problem gives a Gaussian centred on the Gauss–Newton
//! optimum with covariance `(JᵀJ/σ + P I)⁻¹`. `P I` is a Gaussian stand-in for the uniform
//! prior, matched to its moments in the fit space: it keeps unidentified directions at
//! prior width instead of infinite.

use nalgebra::{DMatrix, DVector};

use crate::settings::MixtureSpace;

/// The Gaussian stand-in of the uniform prior in a fit space: centre and precision per
/// coordinate. On `[0, 1]` the uniform has mean 1/2 and variance 1/12; its logit is the
/// standard logistic distribution, mean 0 and variance π²/3.
pub fn prior_stand_in(space: MixtureSpace) -> (f64, f64) {
    match space {
        MixtureSpace::Scaled | MixtureSpace::Physical => (0.5, 12.0),
        MixtureSpace::Logit => (0.0, 3.0 / std::f64::consts::PI.powi(2)),
    }
}

/// Mean and covariance (fit space) of the linearised posterior at relative variance `sigma`,
/// from weighted samples (`weights` sum to 1) with their relative residual vectors, with the
/// prior stand-in `(centre, precision)` of [`prior_stand_in`]. `None` when the weighted
/// design cannot support a linear fit (fewer than d + 1 distinct points).
pub fn linearised_posterior(
    points: &[Vec<f64>],
    residuals: &[Vec<f64>],
    weights: &[f64],
    sigma: f64,
    (prior_centre, prior_precision): (f64, f64),
) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    let d = points[0].len();
    let m = residuals[0].len();
    let n = points.len();
    if n < d + 1 {
        return None;
    }
    let centre: Vec<f64> = (0..d)
        .map(|j| points.iter().zip(weights).map(|(p, w)| w * p[j]).sum())
        .collect();
    // Weighted least squares of R (n×m) on X = [1, u − centre] (n×(d+1)).
    let x = DMatrix::from_fn(n, d + 1, |i, j| {
        if j == 0 {
            1.0
        } else {
            points[i][j - 1] - centre[j - 1]
        }
    });
    let r = DMatrix::from_fn(n, m, |i, k| residuals[i][k]);
    let sw = DVector::from_iterator(n, weights.iter().map(|w| w.sqrt()));
    let xw = DMatrix::from_fn(n, d + 1, |i, j| x[(i, j)] * sw[i]);
    let rw = DMatrix::from_fn(n, m, |i, k| r[(i, k)] * sw[i]);
    let coef = xw.svd(true, true).solve(&rw, 1e-10).ok()?; // (d+1)×m
    let r0 = coef.row(0).transpose();
    let jac = coef.rows(1, d).transpose(); // m×d
    let jtj = jac.transpose() * &jac;
    let precision = &jtj / sigma + DMatrix::identity(d, d) * prior_precision;
    let cov = precision.clone().cholesky()?.inverse();
    // Minimiser of |r0 + J δ|²/σ + P |centre + δ − prior centre|².
    let prior_pull = DVector::from_iterator(
        d,
        centre.iter().map(|c| prior_precision * (prior_centre - c)),
    );
    let rhs = -(jac.transpose() * r0) / sigma + prior_pull;
    let delta = &cov * rhs;
    let mean = (0..d).map(|j| centre[j] + delta[j]).collect();
    let cov = (0..d)
        .map(|a| (0..d).map(|b| cov[(a, b)]).collect())
        .collect();
    Some((mean, cov))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_model_gives_the_exact_bayesian_linear_regression() {
        // Residuals r(u) = (u0 − 0.3, 2(u1 − 0.6)) are exactly linear, so the fit is exact and the
        // answer is the conjugate Gaussian: precision JᵀJ/σ + 12 I = diag(1/σ + 12, 4/σ + 12) and
        // mean = cov · (Jᵀ J u_ls / σ + 12 · 0.5).
        let pts: Vec<Vec<f64>> = vec![
            vec![0.1, 0.2],
            vec![0.9, 0.3],
            vec![0.4, 0.8],
            vec![0.5, 0.5],
        ];
        let res: Vec<Vec<f64>> = pts
            .iter()
            .map(|p| vec![p[0] - 0.3, 2.0 * (p[1] - 0.6)])
            .collect();
        let w = vec![0.1, 0.2, 0.3, 0.4];
        let sigma = 0.01;
        let (mean, cov) = linearised_posterior(&pts, &res, &w, sigma, (0.5, 12.0)).unwrap();
        let p0 = 1.0 / sigma + 12.0;
        let p1 = 4.0 / sigma + 12.0;
        assert!((cov[0][0] - 1.0 / p0).abs() < 1e-12 && (cov[1][1] - 1.0 / p1).abs() < 1e-12);
        assert!(cov[0][1].abs() < 1e-12);
        assert!((mean[0] - (0.3 / sigma + 6.0) / p0).abs() < 1e-10);
        assert!((mean[1] - (4.0 * 0.6 / sigma + 6.0) / p1).abs() < 1e-10);
    }

    #[test]
    fn unidentified_direction_keeps_prior_width() {
        // Residuals ignore u1 entirely: its variance must be the prior's 1/12 and its mean 1/2.
        let pts: Vec<Vec<f64>> = vec![vec![0.1, 0.2], vec![0.9, 0.3], vec![0.4, 0.8]];
        let res: Vec<Vec<f64>> = pts.iter().map(|p| vec![p[0] - 0.5]).collect();
        let (mean, cov) =
            linearised_posterior(&pts, &res, &[1.0 / 3.0; 3], 1e-4, (0.5, 12.0)).unwrap();
        assert!((cov[1][1] - 1.0 / 12.0).abs() < 1e-9 && (mean[1] - 0.5).abs() < 1e-9);
        assert!(
            linearised_posterior(&pts[..2], &res[..2], &[0.5, 0.5], 1e-4, (0.5, 12.0)).is_none()
        );
    }
}
